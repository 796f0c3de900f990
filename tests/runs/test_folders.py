"""Run folders under the logs root, checkpoint lookup, config.json round trip and the configs of a resume."""

from __future__ import annotations

import os

import pytest

from legged_gym_style_configs.go2.go2_config import Go2FlatCfg, Go2FlatCfgPPO
from squid.runs.config import load_run_config, restore_run_config, save_run_config
from squid.runs.folders import find_checkpoint, find_run, new_run_dir, removed_if_no_checkpoint
from squid.utils.config import class_to_dict
from squid.utils.helpers import apply_args, get_args


@pytest.fixture
def logs(tmp_path, monkeypatch):
    monkeypatch.setenv("SQUID_LOGS_DIR", str(tmp_path))
    return tmp_path


def test_logs_root_follows_the_environment_variable(logs):
    run = new_run_dir("exp", "tag")
    assert os.path.isdir(run)
    assert os.path.dirname(run) == os.path.join(str(logs), "exp")
    assert os.path.basename(run).endswith("_tag")


def test_new_run_dir_is_fresh_even_within_the_same_second(logs):
    first = new_run_dir("exp")
    second = new_run_dir("exp")
    assert first != second, f"two runs started in the same second share the folder {first}"


def test_find_run_latest_by_name_and_errors_that_name_what_exists(logs):
    with pytest.raises(FileNotFoundError, match="no runs of experiment 'exp'"):
        find_run("exp")
    for name in ("2026-01-01_00-00-00", "2026-01-02_00-00-00_b"):
        os.makedirs(logs / "exp" / name)
    (logs / "exp" / "notes.txt").write_text("not a run")
    with pytest.raises(FileNotFoundError, match="holds a model_<it>.pt"):
        find_run("exp")  # folders without a checkpoint are no runs to resume
    for name in ("2026-01-01_00-00-00", "2026-01-02_00-00-00_b"):
        (logs / "exp" / name / "model_0.pt").write_bytes(b"")
    assert find_run("exp") == str(logs / "exp" / "2026-01-02_00-00-00_b")
    assert find_run("exp", "-1") == str(logs / "exp" / "2026-01-02_00-00-00_b")
    assert find_run("exp", "2026-01-01_00-00-00") == str(logs / "exp" / "2026-01-01_00-00-00")
    assert find_run("exp", str(logs / "exp" / "2026-01-01_00-00-00")) == str(logs / "exp" / "2026-01-01_00-00-00")
    with pytest.raises(FileNotFoundError) as err:
        find_run("exp", "2025-12-31")
    msg = str(err.value)
    assert "2025-12-31" in msg and "2026-01-01_00-00-00" in msg and "2026-01-02_00-00-00_b" in msg
    assert "notes.txt" not in msg
    os.makedirs(logs / "exp" / "2026-01-03_00-00-00")  # a start that failed before its first checkpoint
    (logs / "exp" / "2026-01-03_00-00-00" / "config.json").write_text("{}")
    assert find_run("exp") == str(logs / "exp" / "2026-01-02_00-00-00_b"), "latest must skip a config-only folder"


def test_find_checkpoint_takes_the_highest_iteration_numerically(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    with pytest.raises(FileNotFoundError, match="no model_<it>.pt"):
        find_checkpoint(str(run))
    for it in (0, 50, 100, 9):  # '9' sorts after '100' as text
        (run / f"model_{it}.pt").write_bytes(b"x")
    (run / "model_best.pt").write_bytes(b"x")
    (run / "model_200.pt.tmp123").write_bytes(b"x")  # an unfinished atomic save is not a checkpoint
    assert find_checkpoint(str(run)) == str(run / "model_100.pt")
    assert find_checkpoint(str(run), 9) == str(run / "model_9.pt")
    with pytest.raises(FileNotFoundError) as err:
        find_checkpoint(str(run), 75)
    assert "model_75.pt" in str(err.value) and "[0, 9, 50, 100]" in str(err.value)


def test_run_config_round_trip(tmp_path):
    env_cfg, train_cfg = Go2FlatCfg(), Go2FlatCfgPPO()
    env_cfg.env.num_envs = 5
    path = save_run_config(str(tmp_path), "go2_flat", env_cfg, train_cfg)
    assert path == str(tmp_path / "config.json")
    assert sorted(os.listdir(tmp_path)) == ["config.json"]  # no temporary file left
    saved = load_run_config(str(tmp_path))
    assert saved["task"] == "go2_flat"
    assert saved["env_cfg"]["env"]["num_envs"] == 5
    assert saved["env_cfg"] == class_to_dict(env_cfg) and saved["train_cfg"] == class_to_dict(train_cfg)
    with pytest.raises(FileNotFoundError, match="config.json"):
        load_run_config(str(tmp_path / "elsewhere"))


def test_resume_restores_the_saved_configs_with_the_cli_on_top(logs):
    """A run saved with other rewards, lr and seed resumes with them; CLI flags and overrides still win."""
    env_cfg, train_cfg = Go2FlatCfg(), Go2FlatCfgPPO()
    apply_args(env_cfg, train_cfg, get_args("t", argv=["--seed", "3", "env.rewards.scales.torques=-0.5",
                                                       "train.algorithm.learning_rate=0.005"]))
    run = logs / "go2_flat" / "2026-01-01_00-00-00"
    os.makedirs(run)
    save_run_config(str(run), "go2_flat", env_cfg, train_cfg)
    env2, train2 = Go2FlatCfg(), Go2FlatCfgPPO()
    restore_run_config(env2, train2, str(run), "go2_flat")
    apply_args(env2, train2, get_args("t", argv=["--resume", "train.runner.save_interval=7"]))
    assert env2.rewards.scales.torques == -0.5 and train2.algorithm.learning_rate == 0.005
    assert env2.seed == 3 and train2.runner.save_interval == 7 and train2.runner.resume
    assert env2.rewards.scales.tracking_lin_vel == Go2FlatCfg().rewards.scales.tracking_lin_vel
    env3, train3 = Go2FlatCfg(), Go2FlatCfgPPO()
    restore_run_config(env3, train3, str(run), "go2_flat")
    apply_args(env3, train3, get_args("t", argv=["--resume", "--seed", "5", "env.rewards.scales.torques=-0.1"]))
    assert env3.seed == 5 and env3.rewards.scales.torques == -0.1  # the CLI wins over the saved run
    with pytest.raises(ValueError, match="trained on task 'go2_flat', not 'squid_circle'"):
        restore_run_config(Go2FlatCfg(), Go2FlatCfgPPO(), str(run), "squid_circle")


def test_a_run_that_fails_before_its_first_checkpoint_leaves_no_folder(logs):
    failed, kept = logs / "exp" / "failed", logs / "exp" / "kept"
    for d in (failed, kept):
        os.makedirs(d)
        (d / "config.json").write_text("{}")
    (kept / "model_3.pt").write_bytes(b"")
    for d in (failed, kept):
        with pytest.raises(RuntimeError, match="corrupt"):
            with removed_if_no_checkpoint(str(d)):
                raise RuntimeError("corrupt checkpoint")
    assert not failed.exists() and (kept / "model_3.pt").exists()
    with removed_if_no_checkpoint(str(logs / "exp" / "kept")):
        pass
    assert kept.exists()


@pytest.mark.parametrize("experiment, run_name", [("../escape", ""), ("/tmp/abs", ""), ("exp", "../x"), ("a/b", "")])
def test_run_folders_stay_under_the_logs_root(logs, experiment, run_name):
    with pytest.raises(ValueError, match="plain folder name"):
        new_run_dir(experiment, run_name)
    assert not list(logs.parent.glob("escape")) and not os.path.exists("/tmp/abs")
