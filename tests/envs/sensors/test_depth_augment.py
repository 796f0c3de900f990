"""Check the depth augmentation functions: noise statistics, dropout fractions, seeding, bounds, errors."""

import pytest
import torch

from squid.envs.sensors import (
    DepthAugmentation,
    DepthAugmentationCfg,
    add_gaussian_noise,
    clip_depth,
    drop_patches,
    drop_pixels,
    normalize_depth,
)

SHAPE = (256, 1, 48, 64)  # 786k pixels: fractions are known to about 0.1 %
DEVICES = ["cpu"] + (["cuda:0"] if torch.cuda.is_available() else [])


def _gen(seed=0, device="cpu"):
    """Return a seeded torch generator."""
    return torch.Generator(device=device).manual_seed(seed)


@pytest.mark.parametrize("device", DEVICES)
def test_noise_statistics_constant_and_range_dependent(device):
    """Noise is zero-mean with std = std + std_quadratic * depth^2 (m)."""
    depth = torch.full(SHAPE, 2.0, device=device)
    noisy = add_gaussian_noise(depth, 0.05, generator=_gen(device=device)) - depth
    assert abs(noisy.mean().item()) < 1e-3 and noisy.std().item() == pytest.approx(0.05, rel=0.01)
    noisy = add_gaussian_noise(depth, 0.01, 0.02, generator=_gen(device=device)) - depth
    assert noisy.std().item() == pytest.approx(0.01 + 0.02 * 4.0, rel=0.01)


@pytest.mark.parametrize("device", DEVICES)
def test_pixel_dropout_fraction_and_fill(device):
    """About prob of the pixels are set to the fill value, the rest untouched."""
    depth = torch.full(SHAPE, 1.5, device=device)
    for prob, fill in ((0.1, 0.0), (0.3, 3.0)):
        out = drop_pixels(depth, prob, fill, generator=_gen(device=device))
        dropped = out == fill
        assert dropped.float().mean().item() == pytest.approx(prob, abs=0.003)
        assert torch.all(out[~dropped] == 1.5)


@pytest.mark.parametrize("device", DEVICES)
def test_patch_dropout_rectangles(device):
    """About prob of the images get one filled rectangle whose size lies within the bounds."""
    depth = torch.full(SHAPE, 1.0, device=device)
    out = drop_patches(depth, 0.5, (3, 4), (10, 12), fill_value=0.0, generator=_gen(device=device))
    mask = (out == 0.0).reshape(SHAPE[0], 48, 64)
    has = mask.any(dim=(1, 2))
    assert has.float().mean().item() == pytest.approx(0.5, abs=0.1)
    for m in mask[has]:
        rows, cols = m.any(dim=1), m.any(dim=0)
        h, w = int(rows.sum()), int(cols.sum())
        assert 3 <= h <= 10 and 4 <= w <= 12 and int(m.sum()) == h * w  # one solid rectangle
    full = drop_patches(torch.ones(2, 5, 6, device=device), 1.0, (8, 8), (9, 9), generator=_gen(device=device))
    assert torch.all(full == 0.0)  # patches larger than the image are clamped to it


def test_clip_and_normalize_bounds():
    """Clipping keeps [min_range, max_range] and normalisation maps it to [0, 1]."""
    depth = torch.linspace(-1.0, 5.0, 601).reshape(1, 601, 1).expand(2, 601, 3)
    clipped = clip_depth(depth, 0.2, 3.0)
    assert clipped.min().item() == pytest.approx(0.2) and clipped.max().item() == pytest.approx(3.0)
    norm = normalize_depth(depth, 0.2, 3.0)
    assert norm.min().item() == 0.0 and norm.max().item() == 1.0
    assert normalize_depth(torch.full((1, 1), 1.6), 0.2, 3.0).item() == pytest.approx(0.5)


def test_augmentation_determinism_and_switches():
    """The same seed gives the same output, another seed another; switches off give a plain copy."""
    depth = torch.rand(SHAPE, generator=_gen(9)) * 3.0
    cfg = DepthAugmentationCfg(patch_dropout=True, pixel_dropout_prob=0.05, max_range=3.0)
    a, b, c = (DepthAugmentation(cfg, seed=s)(depth) for s in (1, 1, 2))
    assert torch.equal(a, b) and not torch.equal(a, c)
    assert a.min().item() >= 0.0 and a.max().item() <= 1.0
    aug = DepthAugmentation(cfg, seed=1)
    first = aug(depth)
    aug.seed(1)
    assert torch.equal(first, aug(depth))
    off = dict(noise=False, pixel_dropout=False, patch_dropout=False, clip=False, normalize=False)
    out = DepthAugmentation(off)(depth)
    assert torch.equal(out, depth) and out.data_ptr() != depth.data_ptr()
    clipped = DepthAugmentation({**off, "clip": True, "min_range": 0.5, "max_range": 2.0})(depth)
    assert clipped.min().item() == 0.5 and clipped.max().item() == 2.0


def test_augmentation_dropout_fill_ends_at_bounds():
    """Zero-filled pixels read 0 after normalisation; max-filled pixels read 1."""
    depth = torch.full((4, 48, 64), 1.0)
    for fill, value in (("zero", 0.0), ("max", 1.0)):
        cfg = dict(noise=False, pixel_dropout_prob=0.2, dropout_fill=fill)
        out = DepthAugmentation(cfg, seed=0)(depth)
        frac = (out == value).float().mean().item()
        assert frac == pytest.approx(0.2, abs=0.02)


class _PlainCfg:
    """Stand-in for a legged_gym-style nested config class."""

    noise = False
    pixel_dropout_prob = 0.5
    max_range = 2.0


def test_augmentation_reads_plain_config_classes():
    """A plain config class supplies the fields it has; the rest keep their defaults."""
    aug = DepthAugmentation(_PlainCfg)
    assert aug.cfg.noise is False and aug.cfg.pixel_dropout_prob == 0.5 and aug.cfg.max_range == 2.0
    assert aug.cfg.min_range == DepthAugmentationCfg().min_range


@pytest.mark.parametrize(
    "cfg, name",
    [
        (dict(pixel_dropout_prob=1.5), "pixel_dropout_prob"),
        (dict(patch_dropout_prob=-0.1), "patch_dropout_prob"),
        (dict(noise_std=-0.01), "noise_std"),
        (dict(min_range=3.0, max_range=1.0), "min_range"),
        (dict(patch_size_min=(0, 3)), "patch_size_min"),
        (dict(dropout_fill="nan"), "dropout_fill"),
        (dict(noise_sigma=0.1), "noise_sigma"),
    ],
)
def test_augmentation_rejects_bad_config(cfg, name):
    """Bad config values raise ValueError naming the value."""
    with pytest.raises(ValueError, match=name):
        DepthAugmentation(cfg)


def test_functions_reject_bad_inputs():
    """Non-tensors, integer tensors, 1-D tensors and bad sizes raise ValueError naming the value."""
    with pytest.raises(ValueError, match="depth"):
        drop_pixels([[1.0]], 0.1)
    with pytest.raises(ValueError, match="dtype"):
        clip_depth(torch.ones(2, 2, dtype=torch.int32), 0.1, 1.0)
    with pytest.raises(ValueError, match="shape"):
        normalize_depth(torch.ones(4), 0.1, 1.0)
    with pytest.raises(ValueError, match="size_min"):
        drop_patches(torch.ones(1, 4, 4), 0.5, (5, 5), (2, 2))
    with pytest.raises(ValueError, match="prob"):
        drop_pixels(torch.ones(1, 4, 4), 2.0)


def test_linear_range_noise_and_range_dependent_dropout():
    depth = torch.cat([torch.full((256, 1, 48, 32), 1.0), torch.full((256, 1, 48, 32), 3.0)], dim=-1)
    out = add_gaussian_noise(depth, 0.01, generator=_gen(1), std_linear=0.02)
    near, far = (out - depth)[..., :32].std().item(), (out - depth)[..., 32:].std().item()
    assert near == pytest.approx(0.01 + 0.02 * 1.0, rel=0.02) and far == pytest.approx(0.01 + 0.02 * 3.0, rel=0.02)
    dropped = drop_pixels(depth, 0.02, 0.0, generator=_gen(2), prob_per_m=0.03) == 0.0
    assert dropped[..., :32].float().mean().item() == pytest.approx(0.05, abs=0.002)
    assert dropped[..., 32:].float().mean().item() == pytest.approx(0.11, abs=0.003)
    capped = drop_pixels(depth, 0.5, 0.0, generator=_gen(3), prob_per_m=1.0) == 0.0  # probability capped at 1
    assert bool(capped[..., 32:].all())
    with pytest.raises(ValueError, match="prob_per_m"):
        drop_pixels(depth, 0.1, prob_per_m=-1.0)
    with pytest.raises(ValueError, match="std_linear"):
        add_gaussian_noise(depth, 0.01, std_linear=-0.1)


def test_noise_models_default_and_lidar():
    from squid.envs.sensors.depth_augment import noise_model_cfg

    assert noise_model_cfg("default", 2.5) == DepthAugmentationCfg(max_range=2.5)
    lidar = noise_model_cfg("lidar", 3.0)
    assert lidar.max_range == 3.0 and lidar.noise_std_linear > 0 and lidar.pixel_dropout_per_m > 0
    assert lidar.patch_dropout and lidar.dropout_fill == "zero"
    depth = torch.cat([torch.full((64, 1, 48, 32), 0.5), torch.full((64, 1, 48, 32), 2.9)], dim=-1)
    cfg = DepthAugmentationCfg(**{**lidar.__dict__, "patch_dropout": False, "normalize": False, "clip": False})
    out = DepthAugmentation(cfg, seed=0)(depth)
    missing = out == 0.0
    near, far = missing[..., :32].float().mean().item(), missing[..., 32:].float().mean().item()
    assert near == pytest.approx(0.02 + 0.03 * 0.5, abs=0.004) and far == pytest.approx(0.02 + 0.03 * 2.9, abs=0.006)
    kept = ~missing
    err_near = (out - depth)[..., :32][kept[..., :32]].std().item()
    err_far = (out - depth)[..., 32:][kept[..., 32:]].std().item()
    assert err_far > 1.5 * err_near  # range-dependent noise
    a = DepthAugmentation(lidar, seed=4)(depth)
    assert torch.equal(a, DepthAugmentation(lidar, seed=4)(depth)) and a.min() >= 0.0 and a.max() <= 1.0
    with pytest.raises(ValueError, match="noise_model"):
        noise_model_cfg("sonar")
    with pytest.raises(ValueError, match="pixel_dropout_per_m"):
        DepthAugmentation({"pixel_dropout_per_m": -0.1})
