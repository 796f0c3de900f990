"""The HP baseline's high-level planner: a two-layer elevation map, free-space waypoints and posture targets.

After Xu et al. 2024 (see docs/HP_BASELINE.md for what differs). Every step, per env:

1. **Map.** ``TwoLayerMap`` casts vertical rays from the base on a yaw-aligned grid (``HeightScanner`` with
   layers ("floor", "ceiling"), against the tunnel mesh): floor heights f(x, y) below and ceiling heights c(x, y)
   above the base [m, relative to the base]. A ray that hits nothing within ``max_dist`` is a *miss*; the tunnels
   are closed, so a cell whose floor or ceiling ray misses lies outside the passage and is blocked.
2. **Waypoints.** Per scan row x (forward), a cell is free when both rays hit and c - f >= min_height +
   top_margin (room for the crouched robot). The free interval of the row that holds the free cell nearest to
   the previous row's waypoint (y = 0 for the first row) is the passage; its middle is the row's waypoint
   y_mid(x). Rows without a free cell are invalid and keep the previous row's reference.
3. **Height.** Per row, the clearance is the smallest c - f over the body's width around y_mid (cells that both
   rays hit); the height target is min(stand_height, min over the rows that span the body and the look-ahead of
   that clearance - top_margin), clipped to [min_height, stand_height].
4. **Roll.** The floor slope across the passage, s = d f / d y, a least-squares fit over the stance width around
   y_mid on the rows just ahead; the roll target atan(s) (+: left side up, the left floor is higher), clipped to
   +-roll_max. A floor tilted across (a rotated triangle) gives its tilt; a symmetric floor (circle, gap) gives 0.
5. **Commands.** Yaw rate k_yaw * atan2(y, x) towards the mean waypoint of the far rows, lateral velocity
   k_vy * y_mid of the near rows, forward speed the trial's speed; height and roll low-pass filtered.

Everything is batched torch over envs; ``plan`` works on any (N, nx, ny) maps, so the tests use synthetic ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch


@dataclass
class HPPlannerCfg:
    """Map grid, robot figures and command gains of the HP planner (lengths in m, angles in rad)."""

    points_x: list = field(default_factory=lambda: np.round(np.arange(-0.3, 1.01, 0.1), 4).tolist())  # forward
    points_y: list = field(default_factory=lambda: np.round(np.arange(-0.6, 0.601, 0.05), 4).tolist())  # left
    max_dist: float = 1.0  # ray length; misses are blocked cells
    stand_height: float = 0.30  # base height when nothing is in the way (go2_posture's nominal height)
    min_height: float = 0.15  # lowest base height the controller was trained for
    top_margin: float = 0.10  # base to body top (0.06 m for the Go2 trunk and head) plus 0.04 m safety
    body_half_width: float = 0.10  # lateral half-width over which the ceiling must clear the body
    stance_half_width: float = 0.20  # lateral half-width of the feet, for the floor slope (roll)
    height_rows: tuple = (-0.3, 0.7)  # rows whose clearance bounds the height: the body and 0.5 m ahead
    roll_rows: tuple = (0.0, 0.5)  # rows of the floor-slope fit
    near_rows: tuple = (0.0, 0.3)  # rows whose waypoint sets the lateral velocity
    far_rows: tuple = (0.4, 0.8)  # rows whose mean waypoint sets the yaw rate
    roll_max: float = 0.4  # go2_posture's roll command range
    k_yaw: float = 1.5  # [1/s] yaw rate per rad of bearing to the far waypoint
    yaw_max: float = 1.0  # [rad/s]
    k_vy: float = 1.0  # [1/s] lateral speed per m of near-waypoint offset
    vy_max: float = 0.3  # [m/s]
    smoothing: float = 0.3  # per step, fraction of the way the height and roll commands move to their targets


@dataclass
class Plan:
    """One planning step's output, per env (N) or per env and row (N, nx)."""

    waypoint_y: torch.Tensor  # (N, nx) middle of the passage per row [m, base yaw frame]
    row_valid: torch.Tensor  # (N, nx) the row has a free cell
    row_clearance: torch.Tensor  # (N, nx) smallest c - f over the body width at the waypoint [m]
    target: torch.Tensor  # (N, 2) far waypoint (x, y) [m]
    lateral: torch.Tensor  # (N,) near-row waypoint offset [m]
    clearance: torch.Tensor  # (N,) smallest row clearance over height_rows [m] (inf if none)
    height: torch.Tensor  # (N,) base-height target [m]
    floor_slope: torch.Tensor  # (N,) d floor / d y [-]
    roll: torch.Tensor  # (N,) roll target [rad]


def _rows(points_x: torch.Tensor, span) -> torch.Tensor:
    return (points_x >= span[0] - 1e-6) & (points_x <= span[1] + 1e-6)


def plan(floor: torch.Tensor, ceiling: torch.Tensor, cfg: HPPlannerCfg, floor_hit: torch.Tensor | None = None,
         ceiling_hit: torch.Tensor | None = None) -> Plan:
    """Plan on (N, nx, ny) floor and ceiling heights relative to the base [m] on ``cfg``'s grid (module docstring).

    ``floor_hit``/``ceiling_hit`` (bool, same shape) default to "the value is inside the ray length".
    """
    dev = floor.device
    px = torch.as_tensor(cfg.points_x, dtype=torch.float, device=dev)
    py = torch.as_tensor(cfg.points_y, dtype=torch.float, device=dev)
    n, nx, ny = floor.shape
    if (nx, ny) != (len(px), len(py)) or ceiling.shape != floor.shape:
        raise ValueError(f"maps must be (N, {len(px)}, {len(py)}) like the grid, got {tuple(floor.shape)}, "
                         f"{tuple(ceiling.shape)}")
    eps = 1e-4
    if floor_hit is None:
        floor_hit = floor > -cfg.max_dist + eps
    if ceiling_hit is None:
        ceiling_hit = ceiling < cfg.max_dist - eps
    hit = floor_hit & ceiling_hit
    room = torch.where(hit, ceiling - floor, torch.full_like(floor, -math.inf))
    free = room >= cfg.min_height + cfg.top_margin

    # free intervals per row: label consecutive free cells 1, 2, ... (0 = not free)
    start = free & ~torch.nn.functional.pad(free[..., :-1], (1, 0), value=False)
    label = torch.cumsum(start.long(), dim=-1) * free.long()
    y = py.view(1, ny)
    big = torch.tensor(1e6, device=dev)
    ref = torch.zeros(n, device=dev)
    mids, valid, clear = [], [], []
    for i in range(nx):
        f_i, lab = free[:, i], label[:, i]
        dist = torch.where(f_i, torch.abs(y - ref.unsqueeze(-1)), big)
        j = torch.argmin(dist, dim=-1, keepdim=True)
        sel = (lab == torch.gather(lab, 1, j)) & f_i
        ok = f_i.any(dim=-1)
        lo = torch.where(sel, y, big).amin(dim=-1)
        hi = torch.where(sel, y, -big).amax(dim=-1)
        mid = torch.where(ok, 0.5 * (lo + hi), ref)
        body = (torch.abs(y - mid.unsqueeze(-1)) <= cfg.body_half_width + 1e-6) & hit[:, i]
        clear.append(torch.where(body, room[:, i], torch.full_like(room[:, i], math.inf)).amin(dim=-1))
        mids.append(mid)
        valid.append(ok)
        ref = mid
    waypoint_y, row_valid, row_clear = torch.stack(mids, 1), torch.stack(valid, 1), torch.stack(clear, 1)

    # height: the lowest clearance over the body and the look-ahead
    hr = _rows(px, cfg.height_rows).view(1, nx)
    clearance = torch.where(hr, row_clear, torch.full_like(row_clear, math.inf)).amin(dim=-1)
    height = torch.clamp(torch.clamp(clearance - cfg.top_margin, max=cfg.stand_height), cfg.min_height, cfg.stand_height)

    # roll: least-squares floor slope across the stance width, pooled over the roll rows (centred per row)
    rr = _rows(px, cfg.roll_rows).view(1, nx, 1)
    w = ((torch.abs(y.view(1, 1, ny) - waypoint_y.unsqueeze(-1)) <= cfg.stance_half_width + 1e-6) & hit & rr).float()
    cnt = w.sum(-1, keepdim=True).clamp(min=1.0)
    yy = y.view(1, 1, ny).expand_as(floor)
    dy = (yy - (w * yy).sum(-1, keepdim=True) / cnt) * w
    df = (floor - (w * torch.where(hit, floor, torch.zeros_like(floor))).sum(-1, keepdim=True) / cnt) * w
    num, den = (dy * df).sum(dim=(1, 2)), (dy * dy).sum(dim=(1, 2))
    slope = torch.where(den > 1e-6, num / den.clamp(min=1e-6), torch.zeros_like(num))
    roll = torch.clamp(torch.atan(slope), -cfg.roll_max, cfg.roll_max)

    # waypoints for steering
    def mean_rows(span, values, default):
        m = (_rows(px, span).view(1, nx) & row_valid).float()
        c = m.sum(-1)
        return torch.where(c > 0, (m * values).sum(-1) / c.clamp(min=1.0), default)

    far_x0 = float(np.mean(cfg.far_rows))
    tx = mean_rows(cfg.far_rows, px.view(1, nx).expand(n, nx), torch.full((n,), far_x0, device=dev))
    ty = mean_rows(cfg.far_rows, waypoint_y, torch.zeros(n, device=dev))
    lateral = mean_rows(cfg.near_rows, waypoint_y, torch.zeros(n, device=dev))
    return Plan(waypoint_y, row_valid, row_clear, torch.stack([tx, ty], -1), lateral, clearance, height, slope, roll)


def plan_commands(p: Plan, speed: torch.Tensor, cfg: HPPlannerCfg) -> torch.Tensor:
    """Return raw (unfiltered) go2_posture commands (N, 5): vx, vy, yaw rate, height, roll of a plan."""
    bearing = torch.atan2(p.target[:, 1], p.target[:, 0].clamp(min=1e-3))
    yaw = torch.clamp(cfg.k_yaw * bearing, -cfg.yaw_max, cfg.yaw_max)
    vy = torch.clamp(cfg.k_vy * p.lateral, -cfg.vy_max, cfg.vy_max)
    return torch.stack([speed.float(), vy, yaw, p.height, p.roll], dim=-1)


class HPPlanner:
    """Stateful planner for ``num_envs`` envs: plans each step and low-pass filters the posture commands."""

    def __init__(self, cfg: HPPlannerCfg, num_envs: int, device):
        self.cfg, self.num_envs, self.device = cfg, int(num_envs), torch.device(device)
        self.commands = torch.zeros(self.num_envs, 5, device=self.device)
        self.commands[:, 3] = cfg.stand_height
        self.fresh = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        self.last_plan: Plan | None = None

    def step(self, floor: torch.Tensor, ceiling: torch.Tensor, speed: torch.Tensor, floor_hit=None,
             ceiling_hit=None) -> torch.Tensor:
        """Return this step's commands (N, 5) from the maps; height and roll move ``smoothing`` of the way."""
        p = plan(floor, ceiling, self.cfg, floor_hit, ceiling_hit)
        raw = plan_commands(p, speed, self.cfg)
        a = torch.where(self.fresh, torch.ones_like(raw[:, 3]), torch.full_like(raw[:, 3], self.cfg.smoothing))
        new = raw.clone()
        new[:, 3:5] = self.commands[:, 3:5] + a.unsqueeze(-1) * (raw[:, 3:5] - self.commands[:, 3:5])
        self.commands.copy_(new)
        self.fresh.zero_()
        self.last_plan = p
        return self.commands

    def reset(self, dones: torch.Tensor) -> None:
        """Forget the filter state of finished envs (their next targets are taken as they are)."""
        self.fresh |= dones.to(self.device).bool().reshape(-1)


class TwoLayerMap:
    """Floor and ceiling heights around each robot of a tunnel env (``HeightScanner`` against its tunnel mesh)."""

    def __init__(self, env, cfg: HPPlannerCfg):
        from squid.envs.sensors import HeightScanner

        s = env.scene
        mesh = getattr(env, "_sensor_mesh", None)
        if mesh is None:
            if not hasattr(env, "terrain"):
                raise ValueError("the HP planner needs a tunnel env (TunnelRobot): it ray-casts the tunnel mesh")
            mesh = env.terrain.warp_mesh(s.device)
        self._mesh = mesh  # the scanner keeps the id only: keep the BVH alive
        self.env, self.nx, self.ny = env, len(cfg.points_x), len(cfg.points_y)
        self.scanner = HeightScanner(mesh, env.num_envs, cfg.points_x, cfg.points_y, device=s.device,
                                     max_dist=cfg.max_dist, layers=("floor", "ceiling"),
                                     bodies_per_world=s.bodies_per_world)

    def update(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Cast the rays for the current base poses; return floor and ceiling (N, nx, ny) [m, relative to base]."""
        self.scanner.update(self.env.scene.state_0.body_q)
        h = self.scanner.heights_torch.view(self.env.num_envs, 2, self.nx, self.ny)
        return h[:, 0], h[:, 1]
