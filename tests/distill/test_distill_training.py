"""distill() end to end on a dummy registered task: teachers from a glob, config.json, checkpoints, resume."""

import os

import pytest
from distill_helpers import DummyEnvCfg, DummyTunnelEnv

from legged_gym_style_configs.base.legged_robot_config import LeggedRobotCfgPPO
from squid.distill.training import distill, parse_distill_args
from squid.envs import task_registry
from squid.runs.config import load_run_config

TASK = "distill_test_dummy"
SMALL = ["train.runner.num_steps_per_env=8", "train.buffer.chunk_length=4", "train.buffer.capacity=64",
         "train.algorithm.mini_batch_chunks=8", "train.algorithm.num_mini_batches=1",
         "train.algorithm.gradient_length=4", "train.runner.export_on_finish=False"]


@pytest.fixture
def dummy_task():
    """Register the dummy env as a task for the duration of a test."""
    task_registry.register(TASK, DummyTunnelEnv, DummyEnvCfg, LeggedRobotCfgPPO)
    yield TASK
    task_registry._tasks.pop(TASK)


def test_parse_defaults_to_squid_mixed_and_keeps_overrides():
    args = parse_distill_args(["--teachers", "logs/a", "logs/b", "train.beta.initial=0.5"])
    assert args.task == "squid_mixed"
    assert args.teachers == ["logs/a", "logs/b"] and args.overrides == ["train.beta.initial=0.5"]


def test_distill_then_resume(logs, dummy_task, monkeypatch):
    monkeypatch.setenv("SQUID_LOGS_DIR", logs)
    argv = ["--task", dummy_task, "--num_envs", "8", "--max_iterations", "2", "--device", "cpu",
            "--teachers", os.path.join(logs, "*"), *SMALL]
    run = distill(parse_distill_args(argv))
    assert os.path.dirname(run) == os.path.join(logs, "squid_student")
    config = load_run_config(run)
    teachers = config["train_cfg"]["runner"]["teachers"]
    assert len(teachers) == 4 and all(t.endswith("model_10.pt") for t in teachers)
    assert config["task"] == dummy_task and config["train_cfg"]["buffer"]["capacity"] == 64
    assert config["train_cfg"]["algorithm"]["class_name"] == "DAgger"  # how play/evaluate spot a student run
    assert {"model_0.pt", "model_1.pt"} <= set(os.listdir(run))
    # resume without --teachers: they come from the resumed run's config; iterations continue in a new folder
    resumed = distill(parse_distill_args(["--task", dummy_task, "--max_iterations", "1", "--device", "cpu",
                                          "--resume", "--load_run", os.path.basename(run), *SMALL,
                                          "--run_name", "resumed"]))
    assert resumed != run and os.path.isfile(os.path.join(resumed, "model_2.pt"))


def test_teacher_cfg_warnings_name_differing_sections(logs):
    from squid.distill import resolve_teachers
    from squid.distill.training import teacher_cfg_warnings

    specs = resolve_teachers([os.path.join(logs, "*")], verbose=False)
    specs[2].env_cfg = {"control": {"action_scale": 0.25}, "normalization": {"clip_actions": 100.0}}
    env_cfg = {"control": {"action_scale": 0.5}, "normalization": {"clip_actions": 100.0}}
    assert teacher_cfg_warnings(specs, env_cfg) == [
        "teacher 'half_circle' was trained with another env_cfg.control than this env"]
