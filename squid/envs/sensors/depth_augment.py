"""Depth-image augmentation for sim-to-real: noise, pixel/patch dropout, clipping, normalisation (torch).

All functions are pure (they return a new tensor), work on any tensor shaped (..., height, width) in metres,
run on the tensor's device without host synchronisation, and draw randomness only from the given
``torch.Generator`` so that a seed reproduces the result. ``DepthAugmentation`` chains them from a config with
one switch per effect, in this order: Gaussian noise -> pixel dropout -> patch dropout -> clip -> normalise.

Dropout fill: dropped pixels are set to 0 m by default ("zero"), what RealSense cameras and LiDAR depth
drivers report for a missing return; with clipping on they then read ``min_range`` (0 after normalisation).
``dropout_fill="max"`` sets them to ``max_range`` instead (a missing return looks like free space).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import torch


@dataclass
class DepthAugmentationCfg:
    """Switches and parameters of the depth augmentation chain (lengths in m, sizes in pixels)."""

    min_range: float = 0.1  # m, nearest valid depth (clip and normalisation lower bound)
    max_range: float = 3.0  # m, farthest depth (clip and normalisation upper bound); match DepthCamera
    noise: bool = True
    noise_std: float = 0.01  # m, range-independent part of the noise std
    noise_std_quadratic: float = 0.0  # 1/m, std grows as noise_std + noise_std_quadratic * depth^2 (stereo-like)
    noise_std_linear: float = 0.0  # m/m, plus noise_std_linear * depth (time-of-flight / LiDAR-like)
    pixel_dropout: bool = True
    pixel_dropout_prob: float = 0.01  # probability that one pixel is dropped
    pixel_dropout_per_m: float = 0.0  # 1/m, dropout probability grows as prob + per_m * depth (weak far returns)
    patch_dropout: bool = False
    patch_dropout_prob: float = 0.1  # probability that an image gets one dropped rectangle
    patch_size_min: tuple[int, int] = (2, 2)  # pixels (rows, cols)
    patch_size_max: tuple[int, int] = (12, 16)  # pixels (rows, cols), clamped to the image
    dropout_fill: str = "zero"  # "zero" (0 m) or "max" (max_range)
    clip: bool = True
    normalize: bool = True  # map [min_range, max_range] to [0, 1]


def add_gaussian_noise(
    depth: torch.Tensor, std: float, std_quadratic: float = 0.0, generator: torch.Generator | None = None,
    std_linear: float = 0.0,
) -> torch.Tensor:
    """Return depth (m) plus zero-mean Gaussian noise of std ``std + std_linear * depth + std_quadratic * depth**2``."""
    _check_depth(depth)
    _check_nonnegative("std", std)
    _check_nonnegative("std_quadratic", std_quadratic)
    _check_nonnegative("std_linear", std_linear)
    noise = torch.randn(depth.shape, generator=generator, device=depth.device, dtype=depth.dtype)
    sigma = std
    if std_linear > 0.0:
        sigma = sigma + std_linear * depth.abs()
    if std_quadratic > 0.0:
        sigma = sigma + std_quadratic * depth * depth
    return depth + noise * sigma


def drop_pixels(
    depth: torch.Tensor, prob: float, fill_value: float = 0.0, generator: torch.Generator | None = None,
    prob_per_m: float = 0.0,
) -> torch.Tensor:
    """Return depth with each pixel independently set to ``fill_value`` (m) with probability ``prob``.

    ``prob_per_m`` (1/m) makes missing returns range-dependent: probability ``min(prob + prob_per_m * depth, 1)``.
    """
    _check_depth(depth)
    _check_probability("prob", prob)
    _check_nonnegative("prob_per_m", prob_per_m)
    u = torch.rand(depth.shape, generator=generator, device=depth.device)
    drop = u < (prob + prob_per_m * depth.clamp(min=0.0)) if prob_per_m > 0.0 else u < prob
    return torch.where(drop, torch.full_like(depth, fill_value), depth)


def drop_patches(
    depth: torch.Tensor,
    prob: float,
    size_min: tuple[int, int] = (2, 2),
    size_max: tuple[int, int] = (12, 16),
    fill_value: float = 0.0,
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """Return depth where, with probability ``prob`` per image, one random rectangle is set to ``fill_value``."""
    _check_depth(depth)
    _check_probability("prob", prob)
    height, width = depth.shape[-2:]
    hmin, wmin = _check_size("size_min", size_min)
    hmax, wmax = _check_size("size_max", size_max)
    if hmin > hmax or wmin > wmax:
        raise ValueError(f"size_min={tuple(size_min)!r} must not exceed size_max={tuple(size_max)!r}")
    hmin, hmax = min(hmin, height), min(hmax, height)
    wmin, wmax = min(wmin, width), min(wmax, width)
    images = depth.reshape(-1, height, width)
    n, dev = images.shape[0], depth.device
    u = torch.rand((n, 5), generator=generator, device=dev)  # apply, rows, cols, top, left
    apply = u[:, 0] < prob
    # floor(u * count) draws uniform integers without host syncs (torch.randint takes only scalar bounds).
    rows = hmin + torch.floor(u[:, 1] * (hmax - hmin + 1)).clamp(max=hmax - hmin)
    cols = wmin + torch.floor(u[:, 2] * (wmax - wmin + 1)).clamp(max=wmax - wmin)
    top = torch.floor(u[:, 3] * (height - rows + 1)).clamp(max=height - rows)
    left = torch.floor(u[:, 4] * (width - cols + 1)).clamp(max=width - cols)
    r = torch.arange(height, device=dev, dtype=u.dtype)[None, :, None]
    c = torch.arange(width, device=dev, dtype=u.dtype)[None, None, :]
    inside_r = (r >= top[:, None, None]) & (r < (top + rows)[:, None, None])
    inside_c = (c >= left[:, None, None]) & (c < (left + cols)[:, None, None])
    mask = inside_r & inside_c & apply[:, None, None]
    out = torch.where(mask, torch.full_like(images, fill_value), images)
    return out.reshape(depth.shape)


def clip_depth(depth: torch.Tensor, min_range: float, max_range: float) -> torch.Tensor:
    """Return depth clamped to [min_range, max_range] (m)."""
    _check_depth(depth)
    _check_range(min_range, max_range)
    return depth.clamp(min_range, max_range)


def normalize_depth(depth: torch.Tensor, min_range: float, max_range: float) -> torch.Tensor:
    """Return depth clamped to [min_range, max_range] (m) and mapped linearly to [0, 1]."""
    _check_depth(depth)
    _check_range(min_range, max_range)
    return (depth.clamp(min_range, max_range) - min_range) / (max_range - min_range)


class DepthAugmentation:
    """Apply the configured augmentation chain to depth batches (..., height, width) in metres.

    Args:
        cfg: a ``DepthAugmentationCfg``, a dict of its fields, a plain config class/object with some of its
            fields as attributes, or None for the defaults.
        device: torch device of the depth tensors (the generator lives there).
        seed: seed of the generator; the same seed and inputs give the same outputs.
    """

    def __init__(self, cfg=None, device: str | torch.device = "cpu", seed: int = 0):
        self.cfg = _resolve_cfg(cfg)
        c = self.cfg
        _check_range(c.min_range, c.max_range)
        _check_nonnegative("noise_std", c.noise_std)
        _check_nonnegative("noise_std_quadratic", c.noise_std_quadratic)
        _check_nonnegative("noise_std_linear", c.noise_std_linear)
        _check_probability("pixel_dropout_prob", c.pixel_dropout_prob)
        _check_nonnegative("pixel_dropout_per_m", c.pixel_dropout_per_m)
        _check_probability("patch_dropout_prob", c.patch_dropout_prob)
        _check_size("patch_size_min", c.patch_size_min)
        _check_size("patch_size_max", c.patch_size_max)
        if c.dropout_fill not in ("zero", "max"):
            raise ValueError(f"dropout_fill must be 'zero' or 'max', got dropout_fill={c.dropout_fill!r}")
        self.fill_value = 0.0 if c.dropout_fill == "zero" else float(c.max_range)
        self.device = torch.device(device)
        if self.device.type == "cuda" and self.device.index is None:
            # Tensors report "cuda:0", never "cuda": pin the index so the device check compares equal.
            self.device = torch.device("cuda", torch.cuda.current_device())
        self.generator = torch.Generator(device=self.device)
        self.seed(seed)

    def seed(self, seed: int) -> None:
        """Reseed the augmentation generator."""
        self.generator.manual_seed(int(seed))

    def __call__(self, depth: torch.Tensor) -> torch.Tensor:
        """Return the augmented (and, if configured, clipped and normalised) copy of ``depth`` (m)."""
        _check_depth(depth)
        if depth.device != self.device:
            raise ValueError(f"depth lives on {depth.device}, but the augmentation generator on {self.device}")
        c, g = self.cfg, self.generator
        out = depth
        if c.noise and (c.noise_std > 0.0 or c.noise_std_quadratic > 0.0 or c.noise_std_linear > 0.0):
            out = add_gaussian_noise(out, c.noise_std, c.noise_std_quadratic, generator=g, std_linear=c.noise_std_linear)
        if c.pixel_dropout and (c.pixel_dropout_prob > 0.0 or c.pixel_dropout_per_m > 0.0):
            out = drop_pixels(out, c.pixel_dropout_prob, self.fill_value, generator=g, prob_per_m=c.pixel_dropout_per_m)
        if c.patch_dropout and c.patch_dropout_prob > 0.0:
            out = drop_patches(out, c.patch_dropout_prob, c.patch_size_min, c.patch_size_max, self.fill_value, g)
        if c.normalize:  # normalising clamps to [min_range, max_range] first, so it implies clipping
            out = normalize_depth(out, c.min_range, c.max_range)
        elif c.clip:
            out = clip_depth(out, c.min_range, c.max_range)
        return out if out is not depth else depth.clone()


NOISE_MODELS = ("default", "lidar")


def noise_model_cfg(name: str = "default", max_range: float = 3.0) -> DepthAugmentationCfg:
    """Return the augmentation of a named depth noise model (``depth.noise_model`` of the tunnel config).

    "default": the training augmentation (DepthAugmentationCfg's defaults: 1 cm noise, 1 % pixel dropout).
    "lidar": a depth image projected from a 4D LiDAR (the paper's real robot) as simulated here: range noise
    1 cm + 0.5 cm per metre (2.5 cm at 3 m; ToF ranging error grows about linearly, unlike stereo's
    quadratic growth), missing returns 2 % + 3 % per metre of range (11 % at 3 m: weak far and grazing returns),
    and with probability 0.3 per image one dropped rectangle of up to 12 x 16 pixels (absorbent or occluded
    regions), missing returns read 0 m like the driver's. The numbers are plausible choices, not measurements.
    """
    if name not in NOISE_MODELS:
        raise ValueError(f"depth noise_model={name!r} is unknown; allowed: {', '.join(NOISE_MODELS)}")
    if name == "default":
        return DepthAugmentationCfg(max_range=float(max_range))
    return DepthAugmentationCfg(
        max_range=float(max_range), noise=True, noise_std=0.01, noise_std_linear=0.005,
        pixel_dropout=True, pixel_dropout_prob=0.02, pixel_dropout_per_m=0.03,
        patch_dropout=True, patch_dropout_prob=0.3, dropout_fill="zero",
    )


def _resolve_cfg(cfg) -> DepthAugmentationCfg:
    """Return a DepthAugmentationCfg from None, a cfg, a dict or a plain config class/object."""
    names = {f.name for f in dataclasses.fields(DepthAugmentationCfg)}
    if cfg is None:
        return DepthAugmentationCfg()
    if isinstance(cfg, DepthAugmentationCfg):
        return dataclasses.replace(cfg)
    if isinstance(cfg, dict):
        unknown = sorted(set(cfg) - names)
        if unknown:
            raise ValueError(f"unknown depth augmentation keys {unknown}; known: {sorted(names)}")
        return DepthAugmentationCfg(**cfg)
    return DepthAugmentationCfg(**{n: getattr(cfg, n) for n in names if hasattr(cfg, n)})


def _check_depth(depth) -> None:
    """Raise ValueError unless ``depth`` is a floating torch tensor with at least 2 dims (..., H, W)."""
    if not isinstance(depth, torch.Tensor):
        raise ValueError(f"depth must be a torch.Tensor, got depth={type(depth).__name__}")
    if not depth.is_floating_point():
        raise ValueError(f"depth must be a floating-point tensor (m), got depth.dtype={depth.dtype}")
    if depth.ndim < 2:
        raise ValueError(f"depth must be shaped (..., height, width), got depth.shape={tuple(depth.shape)}")


def _check_probability(name: str, p) -> None:
    """Raise ValueError naming ``name`` unless 0 <= p <= 1."""
    if not 0.0 <= float(p) <= 1.0:
        raise ValueError(f"{name} must lie in [0, 1], got {name}={p!r}")


def _check_nonnegative(name: str, v) -> None:
    """Raise ValueError naming ``name`` unless v >= 0."""
    if not float(v) >= 0.0:
        raise ValueError(f"{name} must be >= 0, got {name}={v!r}")


def _check_range(min_range, max_range) -> None:
    """Raise ValueError unless 0 <= min_range < max_range (m)."""
    if not 0.0 <= float(min_range) < float(max_range):
        raise ValueError(f"need 0 <= min_range < max_range (m), got min_range={min_range!r}, max_range={max_range!r}")


def _check_size(name: str, size) -> tuple[int, int]:
    """Return (rows, cols) after checking ``size`` is two positive integers (pixels)."""
    try:
        rows, cols = (int(v) for v in size)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be two positive integers (rows, cols), got {name}={size!r}") from exc
    if rows <= 0 or cols <= 0 or rows != size[0] or cols != size[1]:
        raise ValueError(f"{name} must be two positive integers (rows, cols), got {name}={size!r}")
    return rows, cols
