"""CLI flags and overrides (get_args / apply_args) and the count checks done before anything is built."""

from __future__ import annotations

import pytest

from legged_gym_style_configs.go2.go2_config import Go2FlatCfg, Go2FlatCfgPPO
from squid.utils.config import class_to_dict
from squid.utils.helpers import apply_args, get_args



def test_flags_and_overrides_land_in_the_configs():
    args = get_args("t", argv=[
        "--task=go2_flat", "--num_envs", "16", "--seed", "7", "--device", "cpu", "--max_iterations", "3",
        "--experiment_name", "exp", "--run_name", "r1", "--resume", "--load_run", "runA", "--checkpoint", "50",
        "--headless", "env.sim.dt=0.0025", "env.rewards.scales.torques=-0.001",
        "env.control.stiffness.joint=25.0", "train.runner.save_interval=7", "train.algorithm.learning_rate=3e-4",
        "train.policy.actor_hidden_dims=[64, 64]",
    ])
    env_cfg, train_cfg = Go2FlatCfg(), Go2FlatCfgPPO()
    try:
        apply_args(env_cfg, train_cfg, args)
        assert env_cfg.env.num_envs == 16
        assert env_cfg.seed == 7 and train_cfg.seed == 7
        assert env_cfg.sim.device == "cpu"
        r = train_cfg.runner
        assert (r.max_iterations, r.experiment_name, r.run_name) == (3, "exp", "r1")
        assert (r.resume, r.load_run, r.checkpoint) == (True, "runA", 50)
        assert env_cfg.sim.dt == 0.0025 and env_cfg.rewards.scales.torques == -0.001
        assert env_cfg.control.stiffness["joint"] == 25.0
        assert r.save_interval == 7 and train_cfg.algorithm.learning_rate == 3e-4
        assert train_cfg.policy.actor_hidden_dims == [64, 64]
    finally:
        Go2FlatCfg.control.stiffness["joint"] = 20.0  # dict overrides write through to the class (see test_config)


def test_overrides_before_and_after_flags_all_apply():
    """The shape of tools/device/distill_eval.sh's command: overrides, then --resume --load_run, then more."""
    extra = [(("--teachers",), {"nargs": "+", "default": None})]
    args = get_args("t", extra=extra, argv=[
        "--teachers", "logs/a", "logs/b", "--num_envs", "8", "--max_time", "90", "train.runner.save_interval=25",
        "--resume", "--load_run", "runA", "train.algorithm.learning_rate=3e-4", "env.sim.dt=0.0025",
    ])
    assert args.teachers == ["logs/a", "logs/b"] and args.resume and args.load_run == "runA"
    assert args.overrides == ["train.runner.save_interval=25", "train.algorithm.learning_rate=3e-4",
                              "env.sim.dt=0.0025"]
    env_cfg, train_cfg = Go2FlatCfg(), Go2FlatCfgPPO()
    apply_args(env_cfg, train_cfg, args)
    assert train_cfg.runner.save_interval == 25 and train_cfg.algorithm.learning_rate == 3e-4
    assert env_cfg.sim.dt == 0.0025


def test_without_flags_the_task_defaults_stay():
    args = get_args("t", argv=[])
    env_cfg, train_cfg = Go2FlatCfg(), Go2FlatCfgPPO()
    before = (class_to_dict(env_cfg), class_to_dict(train_cfg))
    apply_args(env_cfg, train_cfg, args)
    assert (class_to_dict(env_cfg), class_to_dict(train_cfg)) == before
    assert args.task == "go2_flat" and train_cfg.runner.resume is False


@pytest.mark.parametrize("override, key", [("env.env.num_env=4", "env.num_env"),
                                           ("train.runner.max_iteration=4", "runner.max_iteration"),
                                           ("env.sim.solver.iterations=3", "sim.solver.iterations")])
def test_unknown_override_keys_raise_keyerror_naming_the_key(override, key):
    args = get_args("t", argv=[override])
    with pytest.raises(KeyError, match=key.replace(".", r"\.")):
        apply_args(Go2FlatCfg(), Go2FlatCfgPPO(), args)


def test_overrides_without_env_or_train_prefix_are_rejected():
    args = get_args("t", argv=["sim.dt=0.01"])
    with pytest.raises(ValueError, match="sim.dt=0.01"):
        apply_args(Go2FlatCfg(), Go2FlatCfgPPO(), args)


@pytest.mark.parametrize("argv, message", [
    (["--task=go2_flat", "--num_envs", "0"], r"env.env.num_envs \(--num_envs\) must be an integer >= 1, got 0"),
    (["--task=go2_flat", "--num_envs", "-3"], "got -3"),
    (["--task=go2_flat", "train.runner.save_interval=0"], "train.runner.save_interval must be an integer >= 1"),
    (["--task=squid_circle", "env.tunnel.num_rows=abc"], "'tunnel.num_rows' takes an integer"),
])
def test_bad_counts_and_values_fail_before_anything_is_built(argv, message):
    from squid.envs import task_registry

    args = get_args("test", argv=argv)
    env_cfg, train_cfg = task_registry.get_cfgs(args.task)
    with pytest.raises(ValueError, match=message):
        apply_args(env_cfg, train_cfg, args)


def test_max_time_counts_from_the_command_start():
    """args.started is stamped at parsing; a Deadline from it is spent once max_time has passed since then,
    however recently learning began (a lease's env build comes out of the budget)."""
    import time

    from squid.rl.base import Deadline

    before = time.time()
    args = get_args("t", argv=["--max_time", "30"])
    assert before <= args.started <= time.time()
    assert Deadline(30, "cpu", since=args.started - 31).passed()
    assert not Deadline(30, "cpu", since=args.started).passed()
    assert not Deadline(30, "cpu").passed() and not Deadline(None, "cpu", since=0.0).passed()
