"""Every expert in one process: each PPO learner acts on and learns from its own class's envs, and writes a run
that a single-class ``train.py --task=squid_<class>`` would (checkpoint, curriculum state in its own columns)."""

import os

import pytest
import torch

from squid.tunnels import TUNNEL_CLASSES

CLASSES = ["triangle", "circle", "half_circle", "gap"]


@pytest.fixture(scope="module")
def shared():
    """An 8-env squid_experts env on the CPU (2 envs per class, one course column each)."""
    from squid.envs import task_registry
    from squid.envs.squid.tunnel_robot import TunnelRobot
    from squid.rl.multi_expert import class_configs
    from squid.rl.config import ppo_runner_dict

    cfg, train = task_registry.get_cfgs("squid_experts")
    cfg.env.num_envs, cfg.sim.device = 8, "cpu"
    cfg.tunnel.num_rows, cfg.tunnel.num_cols, cfg.tunnel.num_blocks = 2, 4, 2
    cfg.tunnel.max_init_level = 1
    train.runner.num_steps_per_env = 4
    train.algorithm.num_learning_epochs, train.algorithm.num_mini_batches = 1, 1
    env = TunnelRobot(cfg)
    runner_cfg = ppo_runner_dict(train)
    return env, {c: runner_cfg for c in CLASSES}, {c: class_configs(cfg, c) for c in CLASSES}


def _runner(shared, log_root=None):
    from squid.rl.multi_expert import MultiExpertRunner

    env, runner_cfgs, env_cfgs = shared
    dirs = {c: str(log_root / c) for c in CLASSES} if log_root else {}
    for d in dirs.values():
        os.makedirs(d, exist_ok=True)
    return MultiExpertRunner(env, CLASSES, runner_cfgs, env_cfgs, dirs, device="cpu")


def test_views_split_the_envs_by_class(shared):
    env = shared[0]
    runner = _runner(shared)
    seen = torch.cat([v.idx for v in runner.views.values()])
    assert sorted(seen.tolist()) == list(range(env.num_envs)), "every env belongs to exactly one learner"
    for c, view in runner.views.items():
        assert view.num_envs == 2 and (env.tunnel_class[view.idx] == TUNNEL_CLASSES.index(c)).all()
        assert shared[2][c].tunnel.tunnel_classes == [c] and shared[2][c].env.num_envs == 2


def test_each_learner_acts_on_its_own_class_and_writes_its_run(shared, tmp_path):
    runner = _runner(shared, tmp_path)
    seen = {c: set() for c in CLASSES}
    for c, r in runner.learners.items():
        act = r.alg.act

        def recording_act(obs, c=c, act=act):
            seen[c] |= set(obs["tunnel_class"].reshape(-1).tolist())
            return act(obs)

        r.alg.act = recording_act
    before = {c: [p.clone() for p in r.alg.actor.parameters()] for c, r in runner.learners.items()}
    runner.learn(1)
    for c, r in runner.learners.items():
        assert seen[c] == {TUNNEL_CLASSES.index(c)}, f"the {c} learner saw classes {seen[c]}"
        assert any(not torch.equal(a, b) for a, b in zip(before[c], r.alg.actor.parameters())), f"{c} did not learn"
        saved = torch.load(tmp_path / c / "model_0.pt", weights_only=True)
        assert saved["iter"] == 0 and len(saved["infos"]["env_state"]["levels"]) == 2
        assert (saved["infos"]["env_state"]["cols"] == 0).all(), "columns are the class's own (one per class here)"


def test_checkpoints_put_every_env_back_on_its_course(shared, tmp_path):
    env = shared[0]
    runner = _runner(shared, tmp_path)
    runner.learn(1)
    levels, cols = env.levels.clone(), env.cols.clone()
    env.assign_courses(torch.zeros_like(levels), cols)  # move everyone to row 0
    fresh = _runner(shared)
    fresh.load({c: str(tmp_path / c / "model_0.pt") for c in CLASSES})
    torch.testing.assert_close(env.levels, levels)
    torch.testing.assert_close(env.cols, cols)
    assert all(r.current_learning_iteration == 1 for r in fresh.learners.values())


def test_train_py_squid_experts_writes_and_resumes_one_run_per_class(tmp_path):
    """``train.py --task=squid_experts`` writes squid_<class> runs; ``--resume`` continues each at iteration N+1."""
    import json
    import subprocess
    import sys

    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    cmd = [sys.executable, os.path.join(repo, "squid", "scripts", "train.py"), "--task=squid_experts", "--num_envs", "8",
           "--device", "cpu", "--max_iterations", "1", "env.tunnel.num_rows=2", "env.tunnel.num_cols=4",
           "env.tunnel.num_blocks=2", "train.runner.num_steps_per_env=4"]
    env = {**os.environ, "SQUID_LOGS_DIR": str(tmp_path)}
    for extra in ([], ["--resume"]):
        out = subprocess.run(cmd + extra, cwd=repo, env=env, capture_output=True, text=True, timeout=900)
        assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    for c in CLASSES:
        first, second = sorted(os.listdir(tmp_path / f"squid_{c}"))
        assert os.listdir(tmp_path / f"squid_{c}" / first).count("model_0.pt") == 1
        assert "model_1.pt" in os.listdir(tmp_path / f"squid_{c}" / second)
        cfg = json.load(open(tmp_path / f"squid_{c}" / second / "config.json"))
        assert cfg["task"] == f"squid_{c}" and cfg["env_cfg"]["tunnel"]["tunnel_classes"] == [c]
        assert cfg["train_cfg"]["runner"]["resumed_from"].endswith(f"{first}/model_0.pt")


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_cuda_a_checkpoint_loaded_onto_the_card_restores_the_courses(shared, tmp_path):
    """On a card rsl-rl loads a checkpoint's curriculum state onto the GPU while the restore gathers the rows on the
    host (2026-12-24: every squid_experts resume on the H200 stopped here with a cuda:0 / cpu device mismatch)."""
    env = shared[0]
    runner = _runner(shared, tmp_path)
    runner.learn(1)
    levels = env.levels.clone()
    env.assign_courses(torch.zeros_like(levels), env.cols.clone())
    fresh = _runner(shared)
    for c, view in fresh.views.items():  # what MultiExpertRunner.load hands each view after a load on cuda:0
        saved = torch.load(tmp_path / c / "model_0.pt", weights_only=True, map_location="cuda:0")
        view.set_state(saved["infos"]["env_state"])
    for r in fresh.learners.values():
        r.load = lambda path: None  # the learners' own loads are tested above; this checks the course restore
    fresh.load({c: str(tmp_path / c / "model_0.pt") for c in CLASSES})
    torch.testing.assert_close(env.levels, levels)
