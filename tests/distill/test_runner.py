"""The DAgger runner: iterations, tensorboard scalars per class, atomic checkpoints, round trip and resume."""

import os
import time

import pytest
import torch
from distill_helpers import DummyTunnelEnv, small_cfg
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from squid.distill import resolve_teachers
from squid.distill.runner import DAggerRunner


def make_runner(logs, log_dir, cfg=None):
    """Return a DAggerRunner on the dummy env with the dummy teachers."""
    specs = resolve_teachers([os.path.join(logs, "*")], verbose=False)
    return DAggerRunner(DummyTunnelEnv(), cfg or small_cfg(), specs, log_dir=log_dir)


def test_learn_logs_per_class_and_saves(logs, tmp_path):
    run = str(tmp_path / "run")
    runner = make_runner(logs, run)
    runner.learn(2)
    runner.logger.writer.flush()
    assert {"model_0.pt", "model_1.pt"} <= set(os.listdir(run))
    assert not [f for f in os.listdir(run) if ".tmp" in f]
    events = EventAccumulator(run)
    events.Reload()
    tags = set(events.Tags()["scalars"])
    expected = {"Loss/behavior", "Loss/behavior/circle", "Loss/action_error/gap", "DAgger/beta",
                "DAgger/buffer_chunks/triangle", "Perf/total_fps", "/tunnel/half_circle/success",
                "Tunnel/triangle/episode_length", "Train/mean_reward"}
    assert expected <= tags, expected - tags
    saved = torch.load(os.path.join(run, "model_1.pt"), weights_only=False)
    assert saved["iter"] == 1
    assert [t["tunnel_class"] for t in saved["infos"]["teachers"]] == ["triangle", "circle", "half_circle", "gap"]


def test_checkpoint_round_trip_and_resume(logs, tmp_path):
    first = make_runner(logs, str(tmp_path / "a"))
    first.learn(1)
    ckpt = str(tmp_path / "a" / "model_0.pt")
    second = make_runner(logs, str(tmp_path / "b"))
    second.load(ckpt)
    for key, value in first.alg.student.state_dict().items():
        torch.testing.assert_close(second.alg.student.state_dict()[key], value)
    opt_a, opt_b = first.alg.optimizer.state_dict(), second.alg.optimizer.state_dict()
    assert opt_a["param_groups"] == opt_b["param_groups"]
    torch.testing.assert_close(opt_b["state"][0]["exp_avg"], opt_a["state"][0]["exp_avg"])
    assert second.current_learning_iteration == 1
    second.learn(1)  # continues the iteration count
    assert os.path.isfile(str(tmp_path / "b" / "model_1.pt"))
    # iteration 1 was driven by the beta checkpointed after iteration 0 (the "error" schedule carries a state)
    saved_beta = torch.load(ckpt, weights_only=True)["beta_state"]["value"]
    assert second.alg.beta == pytest.approx(saved_beta) and saved_beta < 1.0


def test_export_on_finish(logs, tmp_path):
    cfg = small_cfg()
    cfg.runner.export_on_finish = True
    runner = make_runner(logs, str(tmp_path / "run"), cfg)
    runner.learn(1)
    assert {"student.pt", "student.onnx", "export.json"} <= set(os.listdir(tmp_path / "run" / "exported"))


def test_max_time_stops_after_the_first_late_iteration_with_its_checkpoint(logs, tmp_path):
    """learn(n, max_time): a budget already spent stops after iteration 0, whose checkpoint is written."""
    cfg = small_cfg()
    cfg.runner.save_interval = 1000
    cfg.runner.export_on_finish = False
    run = str(tmp_path / "run")
    runner = make_runner(logs, run, cfg)
    runner.learn(50, max_time=1e-6)
    assert runner.current_learning_iteration == 1
    assert sorted(f for f in os.listdir(run) if f.startswith("model_")) == ["model_0.pt"]
    runner.learn(2, max_time=1e-6)  # resumable: the next call goes on from iteration 1
    assert "model_1.pt" in os.listdir(run)
    # the budget counts from the command's start (args.started), so the env build comes out of it
    runner.learn(50, max_time=60.0, started=time.time() - 61.0)
    assert runner.current_learning_iteration == 3


@pytest.mark.parametrize("carry_buffer", [False, True])
def test_a_resume_continues_envs_generators_and_gru_state_but_not_the_buffer(logs, tmp_path, carry_buffer):
    """2 iterations + resume + 2 against 4 in one go: the first rollout after the resume is the uninterrupted
    run's (env, generators, GRU state and beta come back); the aggregated buffer is not in checkpoints, so the
    weights then differ (docs/TRAINING.md), and carrying the buffer over by hand makes them equal bit for bit."""
    import copy

    rollouts = {}

    def recording(runner, name):
        update = runner.alg.update

        def record():
            rollouts.setdefault(name, []).append({k: v.clone() for k, v in runner.alg.rollout.items()})
            return update()

        runner.alg.update = record
        return runner

    cfg = small_cfg()
    cfg.runner.exact_resume = True
    straight = recording(make_runner(logs, str(tmp_path / "straight"), cfg), "straight")
    straight.learn(4)
    first = make_runner(logs, str(tmp_path / "first"), cfg)
    first.learn(2)
    resumed = recording(make_runner(logs, str(tmp_path / "resumed"), cfg), "resumed")
    resumed.load(str(tmp_path / "first" / "model_1.pt"))
    assert resumed.resumed_exactly and resumed.current_learning_iteration == 2
    if carry_buffer:
        resumed.alg.buffer = copy.deepcopy(first.alg.buffer)
    resumed.learn(2)
    for key, value in rollouts["straight"][2].items():
        assert torch.equal(value, rollouts["resumed"][0][key]), f"first rollout after the resume: {key}"
    a, b = straight.alg.student.state_dict(), resumed.alg.student.state_dict()
    diff = max(float((a[k] - b[k]).abs().max()) for k in a)
    assert (diff == 0.0) == carry_buffer, f"max |weight difference| after 4 iterations: {diff}"


def test_a_gpu_checkpoint_resumes_on_the_cpu(logs, tmp_path):
    """A checkpoint whose DAgger generators are CUDA's (16-byte Philox states) resumes on the CPU: the student and
    iteration as saved, those generators from their seeds, with a warning naming each (2026-12-22: it stopped)."""
    first = make_runner(logs, str(tmp_path / "a"))
    first.learn(1)
    ckpt = str(tmp_path / "a" / "model_0.pt")
    saved = torch.load(ckpt, weights_only=False)
    cuda_state = torch.zeros(16, dtype=torch.uint8)
    saved["infos"]["rng"]["alg"] = {k: cuda_state.clone() for k in saved["infos"]["rng"]["alg"]}
    torch.save(saved, ckpt)
    second = make_runner(logs, str(tmp_path / "b"))
    with pytest.warns(RuntimeWarning, match="DAgger's beta coin generator's saved state \\(16 bytes\\)"):
        second.load(ckpt)
    assert second.current_learning_iteration == 1
    for key, value in first.alg.student.state_dict().items():
        torch.testing.assert_close(second.alg.student.state_dict()[key], value)
    second.learn(1)
    assert os.path.isfile(str(tmp_path / "b" / "model_1.pt"))
