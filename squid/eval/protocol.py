"""The evaluation protocol: the trial layout, the evaluation env config, and running one policy on one class.

Trial layout (per class): grid rows are the requested Table II bands, columns are K = min(trials, max_variants)
course variants generated with the fixed tunnel seed; trial t of band b runs as env b * trials + t on column
t % K. Every trial is the first episode of its env, from the course entry. Before the first step the torch RNG
is re-seeded and each trial gets its forward-speed command from (seed, t), so reset noise, commands, per-env
friction/mass and courses are identical across policies (for the same --seed, --trials, --bands and
--num_envs_max: the env index of a trial depends on them).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from squid.eval.metrics import FAILURE_REASONS
from squid.eval.sections import trial_sections
from squid.tunnels import BANDS

# sections the protocol owns; the rest (observations, control, init pose, sim) comes from the policy's own run
PROTOCOL_SECTIONS = ("tunnel", "commands", "termination", "domain_rand")
EVAL_NCONMAX, EVAL_NJMAX = 256, 1024  # contact / constraint buffers per world of evaluation envs


@dataclass
class Protocol:
    """What to evaluate each policy on, and how."""

    classes: list[str]
    bands: list[str] = field(default_factory=lambda: list(BANDS))
    trials: int = 50
    seed: int = 0
    max_variants: int = 10  # course variants (grid columns) per band
    num_blocks: int = 3  # blocks per course (a segment is a block)
    max_steps: int | None = None  # default: the episode length + 1 (every trial ends)
    num_envs_max: int | None = None  # split a class's trials over several env builds beyond this
    device: str = "cpu"
    overrides: list[str] = field(default_factory=list)  # env.<path>=value, applied to every evaluation env
    scenario: str = ""  # a real-world scenario (squid.tunnels.SCENARIOS): its fixed course, bands = [scenario]
    depth_noise_model: str = "lidar"  # depth.noise_model of scenario envs (students see the LiDAR-like depth)


@dataclass
class TrialLayout:
    """Per trial (env of the full layout): row (band index in ``bands``), column, trial number and speed."""

    bands: list[str]
    trials: int
    num_cols: int
    row: np.ndarray
    col: np.ndarray
    trial: np.ndarray
    speed: np.ndarray


def trial_speeds(trials: int, seed: int, lo: float, hi: float) -> np.ndarray:
    """Return the forward-speed command [m/s] of trials 0..trials-1 (a function of the seed only)."""
    return np.random.default_rng([int(seed), 8]).uniform(lo, hi, size=int(trials))


def make_layout(trials: int, bands: list[str], seed: int, max_variants: int = 10, speed_range=(0.3, 0.8)) -> TrialLayout:
    """Return the layout of ``trials`` trials in each band (see the module docstring)."""
    if trials < 1 or not bands:
        raise ValueError(f"need trials >= 1 and at least one band, got trials={trials}, bands={bands}")
    cols = max(1, min(int(trials), int(max_variants)))
    t = np.tile(np.arange(trials), len(bands))
    speeds = trial_speeds(trials, seed, *speed_range)
    return TrialLayout(list(bands), int(trials), cols, np.repeat(np.arange(len(bands)), trials), t % cols, t, speeds[t])


def eval_env_cfg(policy, kind, tunnel_class: str, layout: TrialLayout, protocol: Protocol, num_envs: int):
    """Return the env config of one evaluation env: the policy's own config with the protocol's sections."""
    from legged_gym_style_configs.squid.tunnel_config import TunnelRobotCfg
    from squid.envs import task_registry
    from squid.utils.config import apply_overrides, update_class_from_dict

    task = kind.eval_task()
    env_cfg, _ = task_registry.get_cfgs(task)
    if task == policy.task:
        update_class_from_dict(env_cfg, policy.config["env_cfg"])
    canon = TunnelRobotCfg()
    for name in PROTOCOL_SECTIONS:
        setattr(env_cfg, name, getattr(canon, name))
    env_cfg.env.episode_length_s = canon.env.episode_length_s
    env_cfg.noise.add_noise = False  # noise draws would depend on each policy's observation sizes
    env_cfg.domain_rand.push_robots = False
    kind.env_changes(env_cfg)
    if protocol.scenario:  # before the overrides, which win (env.depth.noise_model=default, env.sim.nconmax=...)
        if hasattr(env_cfg, "depth"):
            env_cfg.depth.noise_model, env_cfg.depth.augment = protocol.depth_noise_model, True
    # a Go2 jammed in a tunnel it was not trained for (the 0.20 m circle scenario; the circle expert in a
    # triangle: 3188 contacts over 24 worlds) touches many wall panels: 96/384 overflows, so size the buffers up
    env_cfg.sim.nconmax = max(int(env_cfg.sim.nconmax), EVAL_NCONMAX)
    env_cfg.sim.njmax = max(int(env_cfg.sim.njmax), EVAL_NJMAX)
    apply_overrides(env_cfg, [o[len("env."):] for o in protocol.overrides if o.startswith("env.")], "env")
    t = env_cfg.tunnel  # layout-critical fields last: overrides cannot break the trial layout
    t.tunnel_classes, t.bands, t.num_cols, t.curriculum = [tunnel_class], list(layout.bands), layout.num_cols, False
    t.seed, t.num_blocks = int(protocol.seed), int(protocol.num_blocks)
    t.max_init_level = 0  # the env draws start rows up to this before assign_courses; one band has one row
    t.scenario = protocol.scenario
    if protocol.scenario:  # one row: the scenario's fixed course, its label is the layout's only "band"
        t.bands, t.num_rows = [], 1
    env_cfg.seed = int(protocol.seed)
    env_cfg.env.num_envs = int(num_envs)
    env_cfg.sim.device = protocol.device
    return env_cfg


def build_env(task: str, env_cfg):
    """Build the evaluation env; it must be a tunnel env (``assign_courses``)."""
    from squid.envs import task_registry

    env = task_registry.get(task).env_class(env_cfg)
    if not hasattr(env, "assign_courses"):
        raise ValueError(f"task '{task}' does not build a tunnel env; evaluation needs TunnelRobot")
    return env


def start_trials(env, rows: np.ndarray, cols: np.ndarray, speeds: np.ndarray, seed: int) -> None:
    """Put every env on its trial's course with its trial's command, from the same RNG state for any policy."""
    dev = env.device
    torch.manual_seed(int(seed))
    env.assign_courses(torch.as_tensor(rows, device=dev), torch.as_tensor(cols, device=dev))
    env.commands[:, 0] = torch.as_tensor(speeds, dtype=torch.float, device=dev)
    env.commands[:, 1] = 0.0
    env.obs_buf = env.compute_observations()


def run_episodes(env, actor, max_steps: int | None = None, check_every: int = 10) -> dict[str, np.ndarray]:
    """Step ``actor`` until every env finished its first episode (or ``max_steps``); return per-env records.

    The figures of a finished episode are read from ``env.metrics.last``, which ``step`` fills for the envs that
    are done before it resets them; the flags (success, failure reasons, time-out) are not touched by the reset.
    """
    n, dev = env.num_envs, env.device
    max_steps = int(max_steps or env.max_episode_length + 1)
    start, length = env.progress.clone(), env.course_length.clone()
    keys = ("success", "failed", "timeout", "time", "progress", "collisions", "energy", "reason")
    rec = {k: torch.zeros(n, device=dev) for k in keys}
    done_once = torch.zeros(n, dtype=torch.bool, device=dev)
    obs = env.get_observations()
    with torch.inference_mode():
        for step in range(max_steps):
            obs, _, dones, extras = env.step(actor(obs))
            new = dones.bool() & ~done_once
            last = env.metrics.last
            d = torch.clamp(last["distance"], min=1e-3)  # the env's own clamp in episode_figures
            reasons = [env.termination_reasons[r].bool() for r in FAILURE_REASONS]
            failed = torch.stack(reasons).any(dim=0)
            code = torch.zeros(n, device=dev)
            for k, r in reversed(list(enumerate(reasons))):  # the first reason in FAILURE_REASONS wins
                code = torch.where(r, torch.full_like(code, k + 1), code)
            values = {"success": last["success"], "failed": failed.float(),
                      "timeout": (extras["time_outs"].bool() & ~env.success_buf).float(),
                      "time": last["completion_time"], "progress": last["distance"],
                      "collisions": last["collisions_per_m"] * d, "energy": last["energy_per_m"] * d, "reason": code}
            for k, v in values.items():
                rec[k] = torch.where(new, v.float(), rec[k])
            done_once |= new
            actor.reset(dones)
            if (step + 1) % check_every == 0 and bool(done_once.all()):
                break
    left = ~done_once  # trials cut by max_steps: their live figures, neither success nor failure
    live = {"time": env.episode_length_buf * env.step_dt, "progress": env.progress, "collisions": env.collision_count,
            "energy": env.energy_buf}
    for k, v in live.items():
        rec[k] = torch.where(left, v.float(), rec[k])
    out = {k: v.cpu().numpy() for k, v in rec.items()}
    out.update(start=start.cpu().numpy(), course_length=length.cpu().numpy(), truncated=left.cpu().numpy(),
               steps=np.full(n, step + 1))
    for k in ("success", "failed", "timeout"):
        out[k] = out[k] > 0.5
    return out


def course_marks(env, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Return, per trial, whether its course admits a static Go2 posture in every block (articulated study).

    Impassable courses stay in the evaluation and score 0 (paper-spec.md); the mark says which they are.
    """
    from squid.tunnels.articulated import course_passable

    courses = env.terrain.grid.courses  # repeated courses are cheap: course_passable caches its sections
    return np.array([course_passable(courses[r][c]) for r, c in zip(rows.tolist(), cols.tolist())], dtype=bool)


def run_class(policy, tunnel_class: str, protocol: Protocol, on_env=None) -> dict[str, np.ndarray]:
    """Evaluate one policy on one class over all bands; return per-trial arrays (one entry per trial)."""
    from squid.eval.policies import make_kind

    kind = make_kind(policy)
    layout = make_layout(protocol.trials, protocol.bands, protocol.seed, protocol.max_variants)
    total = len(layout.row)
    chunk = int(protocol.num_envs_max or total)
    parts = []
    for lo in range(0, total, chunk):
        sl = slice(lo, min(lo + chunk, total))
        env_cfg = eval_env_cfg(policy, kind, tunnel_class, layout, protocol, sl.stop - sl.start)
        env = build_env(kind.eval_task(), env_cfg)
        start_trials(env, layout.row[sl], layout.col[sl], layout.speed[sl], protocol.seed)
        actor = kind.build(env)
        if on_env is not None:
            on_env(env, actor)
        rec = run_episodes(env, actor, protocol.max_steps)
        rows, cols = layout.row[sl], layout.col[sl]
        rec.update(section=trial_sections(env.terrain.grid.courses, rows, cols, rec["progress"]))
        rec.update(band=np.array([layout.bands[r] for r in layout.row[sl]]), trial=layout.trial[sl],
                   col=layout.col[sl], speed=layout.speed[sl], num_blocks=np.full(sl.stop - sl.start, protocol.num_blocks),
                   passable=course_marks(env, layout.row[sl], layout.col[sl]))
        parts.append(rec)
        del env
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    out["policy"] = np.full(total, policy.label, dtype=object)
    out["tunnel_class"] = np.full(total, tunnel_class, dtype=object)
    return out
