"""DAgger's monitor envs: a fixed share runs the student alone and as many the teacher alone; their success per
class over the iterations is what the runner logs (the student against its teacher on the same courses)."""

import os

import pytest
import torch
from distill_helpers import NUM_ACTIONS, DummyTunnelEnv, DummyEnvCfg, small_cfg

from squid.distill import DAgger, build_multi_teacher, make_student, resolve_teachers
from squid.distill.dagger import MONITOR_STUDENT, MONITOR_TEACHER, monitor_groups
from squid.distill.runner import DAggerRunner
from squid.tunnels import TUNNEL_CLASSES

ENVS = 32


def env_cfg() -> DummyEnvCfg:
    cfg = DummyEnvCfg()
    cfg.env.num_envs = ENVS
    return cfg


def test_groups_are_disjoint_fixed_by_the_seed_and_sized_by_the_fraction():
    g = monitor_groups(64, 0.125, seed=5, device="cpu")
    assert int((g == MONITOR_STUDENT).sum()) == 8 and int((g == MONITOR_TEACHER).sum()) == 8
    assert int((g == -1).sum()) == 48
    torch.testing.assert_close(g, monitor_groups(64, 0.125, seed=5, device="cpu"))
    assert not torch.equal(g, monitor_groups(64, 0.125, seed=6, device="cpu"))
    assert int((monitor_groups(64, 0.0, seed=5, device="cpu") >= 0).sum()) == 0
    with pytest.raises(ValueError, match=r"monitor_fraction.*0\.5"):
        monitor_groups(64, 0.5, seed=5, device="cpu")


def make_alg(logs, fraction, beta):
    cfg = small_cfg()
    cfg.runner.monitor_fraction = fraction
    cfg.beta.schedule, cfg.beta.initial = "constant", beta
    env = DummyTunnelEnv(env_cfg())
    obs = env.get_observations()
    teacher = build_multi_teacher(resolve_teachers([os.path.join(logs, "*")], verbose=False), obs, NUM_ACTIONS, "cpu")
    student = make_student(cfg.student, obs["student"].shape[-1], tuple(obs["depth"].shape[1:]), NUM_ACTIONS)
    return DAgger(student, teacher, ENVS, cfg, "cpu", seed=0), env


@pytest.mark.parametrize("beta", [0.0, 0.5, 1.0])
def test_monitor_envs_ignore_beta_and_the_others_draw_the_same_coins(logs, beta):
    with_monitors, env = make_alg(logs, 0.125, beta)
    without, _ = make_alg(logs, 0.0, beta)
    without.student.load_state_dict(with_monitors.student.state_dict())
    obs = env.get_observations()
    with torch.inference_mode():
        executed, plain = with_monitors.act(obs), without.act(obs)
    r = with_monitors.rollout
    label, student = r["label"][0], r["student_action"][0]
    group = with_monitors.monitor_group
    torch.testing.assert_close(executed[group == MONITOR_TEACHER], label[group == MONITOR_TEACHER])
    torch.testing.assert_close(executed[group == MONITOR_STUDENT], student[group == MONITOR_STUDENT])
    # every other env executed what it executes without monitors (the monitors draw no coin of their own)
    torch.testing.assert_close(executed[group < 0], plain[group < 0])


class FakeMetrics:
    """What TunnelRobot.metrics holds after a step: each env's last finished episode (here: success on even
    envs, band = env index mod 3)."""

    def __init__(self, n):
        self.last = {"success": (torch.arange(n) % 2 == 0).float()}
        self.last_band = torch.arange(n) % 3


class MetricsEnv(DummyTunnelEnv):
    """The dummy env with tunnel metrics, recording every step's dones for the hand count."""

    def __init__(self):
        super().__init__(env_cfg())
        self.metrics = FakeMetrics(self.num_envs)
        self.done_steps = []

    def step(self, actions):
        out = super().step(actions)
        self.done_steps.append(out[2].bool().clone())
        return out


def test_runner_counts_the_monitor_envs_episodes_per_class_by_hand(logs, tmp_path):
    cfg = small_cfg()
    cfg.runner.monitor_fraction = 0.125
    env = MetricsEnv()
    specs = resolve_teachers([os.path.join(logs, "*")], verbose=False)
    runner = DAggerRunner(env, cfg, specs, log_dir=str(tmp_path / "run"))
    runner.learn(2)
    got = runner.monitor_success()
    # the hand count over both iterations (the window holds 10)
    dones = torch.stack(env.done_steps).sum(0).float()  # finished episodes per env
    group, cls = runner.alg.monitor_group, env.tunnel_class[:, 0]
    success, band = env.metrics.last["success"], env.metrics.last_band.float()
    expected_keys = set()
    for g, who in ((MONITOR_STUDENT, "student"), (MONITOR_TEACHER, "teacher")):
        for k, name in enumerate(TUNNEL_CLASSES):
            sel = (group == g) & (cls == k)
            episodes = float(dones[sel].sum())
            if episodes == 0:
                continue
            expected_keys |= {f"{name}/{who}_success", f"{name}/{who}_band", f"{name}/{who}_episodes"}
            assert got[f"{name}/{who}_episodes"] == episodes
            assert got[f"{name}/{who}_success"] == pytest.approx(float((dones[sel] * success[sel]).sum()) / episodes)
            assert got[f"{name}/{who}_band"] == pytest.approx(float((dones[sel] * band[sel]).sum()) / episodes)
    assert expected_keys and set(got) == expected_keys
    runner.logger.writer.flush()
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(tmp_path / "run"))
    events.Reload()
    assert {f"DAgger/{k}" for k in expected_keys} <= set(events.Tags()["scalars"])


def test_an_env_without_tunnel_metrics_logs_no_monitors(logs, tmp_path):
    cfg = small_cfg()
    cfg.runner.monitor_fraction = 0.125
    specs = resolve_teachers([os.path.join(logs, "*")], verbose=False)
    runner = DAggerRunner(DummyTunnelEnv(env_cfg()), cfg, specs, log_dir=None)
    runner.learn(1)
    assert runner.monitor_success() == {}
