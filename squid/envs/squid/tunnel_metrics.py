"""Per-class, per-band episode metrics of the tunnel tasks, kept on the device without host copies.

Each env keeps the figures of its last finished episode; every step the mean over the envs of each
(class, band) group that has finished at least one episode is returned, under keys that rsl-rl logs
verbatim (``tunnel/<class>/<band>/<metric>`` and ``tunnel/<class>/<metric>``).
"""

from __future__ import annotations

import torch

from squid.tunnels.difficulty import BANDS

METRICS = ("success", "completion_time", "collisions_per_m", "energy_per_m", "distance")


def collision_onsets(touching: torch.Tensor, was_touching: torch.Tensor) -> torch.Tensor:
    """Return per env the number of shapes whose wall contact began this step (True now, False before).

    The paper's collision frequency counts body collisions, i.e. events: a thigh resting on the wall for a
    second is one collision, not fifty (counting contact steps gave hundreds per metre in a circle tunnel).
    """
    return torch.sum(touching & ~was_touching, dim=-1).float()


def episode_figures(success, time, distance, collisions, energy) -> dict[str, torch.Tensor]:
    """Return one episode's metrics per env: paper Eq. 2 energy E = (1/d) sum |tau| dt [J/m], collisions/m."""
    d = torch.clamp(distance, min=1e-3)
    return {
        "success": success.float(),
        "completion_time": time,  # [s], only meaningful where success (masked when grouped)
        "collisions_per_m": collisions / d,
        "energy_per_m": energy / d,
        "distance": distance,  # [m] along the centreline
    }


class TunnelMetrics:
    """Hold the last finished episode's figures of every env and group them by tunnel class and band."""

    def __init__(self, class_names: tuple[str, ...], num_envs: int, device: torch.device):
        self.class_names = class_names
        self._last = torch.zeros(num_envs, len(METRICS), device=device)
        self.last = {k: self._last[:, i] for i, k in enumerate(METRICS)}  # column views
        self.last_class = torch.zeros(num_envs, dtype=torch.long, device=device)
        self.last_band = torch.zeros(num_envs, dtype=torch.long, device=device)
        self.finished = torch.zeros(num_envs, dtype=torch.bool, device=device)
        self.restrict_to(range(len(class_names)))

    def restrict_to(self, class_indices) -> None:
        """Log only these classes (an expert's env holds one class; skip empty groups of the others)."""
        self.classes = sorted({int(c) for c in class_indices})
        # group g = (class, band or all bands): rows of a one-hot matrix, so all means are one matmul
        self.groups = [(c, None) for c in self.classes] + [(c, b) for c in self.classes for b in range(len(BANDS))]
        dev = self._last.device
        self._group_class = torch.tensor([c for c, _ in self.groups], device=dev)
        self._group_band = torch.tensor([-1 if b is None else b for _, b in self.groups], device=dev)

    def record(self, done, success, time, distance, collisions, energy, tunnel_class, band, level) -> dict:
        """Store the figures of envs that finished now; return the grouped means (tensors, no host sync)."""
        figures = torch.stack(list(episode_figures(success, time, distance, collisions, energy).values()), dim=-1)
        self._last.copy_(torch.where(done.unsqueeze(-1), figures, self._last))
        self.last_class.copy_(torch.where(done, tunnel_class, self.last_class))
        self.last_band.copy_(torch.where(done, band, self.last_band))
        self.finished |= done
        cls, bnd = self._group_class, self._group_band
        member = (self.last_class.unsqueeze(-1) == cls) & ((bnd < 0) | (self.last_band.unsqueeze(-1) == bnd))
        member = (member & self.finished.unsqueeze(-1)).float()  # (N, G)
        sums = member.t() @ self._last  # (G, M)
        counts = torch.clamp(member.sum(dim=0), min=1.0).unsqueeze(-1)
        means = sums / counts
        ok = member * self.last["success"].unsqueeze(-1)  # completion time averages successes only
        t = METRICS.index("completion_time")
        means[:, t] = (ok.t() @ self.last["completion_time"]) / torch.clamp(ok.sum(dim=0), min=1.0)
        out = {"tunnel/mean_level": level.mean()}
        for g, (c, b) in enumerate(self.groups):
            prefix = f"tunnel/{self.class_names[c]}" + ("" if b is None else f"/{BANDS[b]}")
            for k, name in enumerate(METRICS):
                if b is None or name == "success":
                    out[f"{prefix}/{name}"] = means[g, k]
        return out
