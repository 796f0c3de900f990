"""Per-class, per-band episode metrics of the tunnel tasks, kept on the device without host copies.

Each env keeps the figures of its last finished episode; every step the mean over the envs of each
(class, band) group that has finished at least one episode is returned, under keys that rsl-rl logs
verbatim (``tunnel/<class>/<band>/<metric>`` and ``tunnel/<class>/<metric>``).
"""

from __future__ import annotations

import torch

from squid.tunnels.difficulty import BANDS

METRICS = ("success", "completion_time", "collisions_per_m", "energy_per_m", "distance")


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
        self.last = {k: torch.zeros(num_envs, device=device) for k in METRICS}
        self.last_class = torch.zeros(num_envs, dtype=torch.long, device=device)
        self.last_band = torch.zeros(num_envs, dtype=torch.long, device=device)
        self.finished = torch.zeros(num_envs, dtype=torch.bool, device=device)
        self.seen_classes: set[int] = set()

    def record(self, done, success, time, distance, collisions, energy, tunnel_class, band, level) -> dict:
        """Store the figures of envs that finished now; return the grouped means (tensors, no host sync)."""
        figures = episode_figures(success, time, distance, collisions, energy)
        for k, v in figures.items():
            self.last[k] = torch.where(done, v, self.last[k])
        self.last_class = torch.where(done, tunnel_class, self.last_class)
        self.last_band = torch.where(done, band, self.last_band)
        self.finished |= done
        out = {"tunnel/mean_level": level.mean()}
        for c, name in enumerate(self.class_names):
            if not self.seen_classes or c in self.seen_classes:
                in_class = self.finished & (self.last_class == c)
                self._group(out, f"tunnel/{name}", in_class)
                for b, band_name in enumerate(BANDS):
                    self._group(out, f"tunnel/{name}/{band_name}", in_class & (self.last_band == b), ("success",))
        return out

    def restrict_to(self, class_indices) -> None:
        """Log only these classes (an expert's env holds one class; skip empty groups of the others)."""
        self.seen_classes = {int(c) for c in class_indices}

    def _group(self, out: dict, prefix: str, mask: torch.Tensor, keys=METRICS) -> None:
        """Write the masked means of ``keys`` into ``out``; completion time averages successes only."""
        count = torch.clamp(mask.sum(), min=1)
        for k in keys:
            m = mask & (self.last["success"] > 0) if k == "completion_time" else mask
            out[f"{prefix}/{k}"] = (self.last[k] * m).sum() / torch.clamp(m.sum(), min=1) if k == "completion_time" \
                else (self.last[k] * m).sum() / count
