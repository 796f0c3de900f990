"""Per-world collision window: the kernel picks exactly the panels near each base, and physics equals the grid's.

References: a numpy closest-point-on-box test over the course's own panel table, and the same rollout with
the whole grid added as shared static boxes (``tunnel.collision="boxes"``).
"""

from types import SimpleNamespace

import numpy as np
import pytest
import torch
import warp as wp
from tunnel_helpers import small_tunnel_cfg

R_WINDOW = 0.65
DEVICES = ["cpu"] + (["cuda:0"] if wp.is_cuda_available() else [])


@pytest.fixture(scope="module")
def terrain():
    """A 2 x 1 circle grid of 2-block courses."""
    from squid.envs.squid.tunnel_terrain import TunnelTerrain

    return TunnelTerrain(small_tunnel_cfg("squid_circle").tunnel, torch.device("cpu"))


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    """Return rotation matrices (P, 3, 3) of xyzw quaternions (P, 4)."""
    x, y, z, w = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], 1)


def _fake_scene(base: np.ndarray, stride: int, device: str = "cpu"):
    """Return the scene fields the window reads: one body per world at ``base`` (N, 3), shape arrays."""
    n = len(base)
    body_q = np.zeros((n, 7), np.float32)
    body_q[:, :3], body_q[:, 6] = base, 1.0
    model = SimpleNamespace(shape_transform=wp.zeros(n * stride, dtype=wp.transform, device=device),
                            shape_scale=wp.zeros(n * stride, dtype=wp.vec3, device=device))
    state = SimpleNamespace(body_q=wp.array(body_q, dtype=wp.transform, device=device))
    return SimpleNamespace(device=wp.get_device(device), num_envs=n, bodies_per_world=1, shape_stride=stride,
                           state_0=state, model=model)


@pytest.mark.parametrize("device", DEVICES)
def test_window_holds_exactly_the_panels_within_reach(terrain, device):
    """Window boxes = the cell's panels whose box is within the radius of the base; the rest are parked."""
    from squid.envs.squid.collision_window import PARK_DEPTH, CollisionWindow

    panels = terrain.window_panels()
    rng = np.random.default_rng(0)
    n, size, offset, stride = 12, 256, 3, 3 + 256
    cells = rng.integers(0, terrain.num_rows * terrain.num_cols, n)
    rows, cols = cells // terrain.num_cols, cells % terrain.num_cols
    k = rng.integers(0, terrain.cl_points.shape[2], n)
    base = terrain.cl_points[rows, cols, k].numpy() + rng.normal(0, 0.1, (n, 3)) + [0, 0, 0.3]
    scene = _fake_scene(base, stride, device)
    window = CollisionWindow(panels, scene, offset, size, R_WINDOW)
    window.set_cells(torch.as_tensor(cells, device=window.world_cell_torch.device))
    window.update()
    xf = scene.model.shape_transform.numpy().reshape(n, stride, 7)[:, offset:]
    half = scene.model.shape_scale.numpy().reshape(n, stride, 3)[:, offset:]
    counts = []
    for w in range(n):
        lo, hi = panels["start"][cells[w]], panels["end"][cells[w]]
        c, q, h = panels["xform"][lo:hi, :3], panels["xform"][lo:hi, 3:], panels["half"][lo:hi]
        local = np.einsum("pji,pj->pi", _quat_matrix(q), base[w] - c)
        dist = np.linalg.norm(local - np.clip(local, -h, h), axis=-1)
        want = np.sort(np.flatnonzero(dist < R_WINDOW))
        assert 0 < len(want) <= size
        counts.append(len(want))
        got_c = xf[w, : len(want), :3]
        # the kernel walks the cell's panels in order, so the filled slots are the wanted panels in order
        np.testing.assert_allclose(got_c, c[want], atol=1e-5)
        np.testing.assert_allclose(half[w, : len(want)], h[want], atol=1e-6)
        parked = xf[w, len(want):, 2]
        assert np.all(parked < base[w, 2] - PARK_DEPTH + 1e-3), "unused slots must be parked far below"
    assert int(window.max_count_torch.item()) == max(counts)


def test_too_small_window_raises_naming_the_setting(terrain):
    """More panels in reach than slots is an error that names tunnel.window_size and the count needed."""
    from squid.envs.squid.collision_window import CollisionWindow

    base = terrain.cl_points[0, 0, 40:41].numpy() + [0, 0, 0.3]
    scene = _fake_scene(base, 4)
    window = CollisionWindow(terrain.window_panels(), scene, 0, 4, R_WINDOW)
    window.set_cells(torch.zeros(1, dtype=torch.long))
    window.update()
    with pytest.raises(RuntimeError, match=r"tunnel.window_size=4 is too small.*at least \d+"):
        window.check()


def _walk(task: str, steps: int, **tunnel):
    """Return (env, base positions (steps, 2, 3)) of 2 envs stepped with seed-0 random actions."""
    from squid.envs.squid.tunnel_robot import TunnelRobot

    env = TunnelRobot(small_tunnel_cfg(task, num_envs=2, num_blocks=1, **tunnel))
    torch.manual_seed(0)
    poses = []
    for a in 0.5 * torch.randn(steps, env.num_envs, env.num_actions):
        env.step(a)
        poses.append(env.base_pos.clone())
    return env, torch.stack(poses)


def test_window_rollout_matches_the_shared_grid():
    """Walking with the same actions, base trajectories with the window equal those with the whole grid."""
    trajectories = []
    for mode in ("window", "boxes"):
        env, poses = _walk("squid_circle", 30, collision=mode)
        trajectories.append(poses)
        if mode == "window":
            assert env.scene.model.shape_count == 2 * env.scene.shape_stride  # no shared shapes at all
    np.testing.assert_allclose(trajectories[0].numpy(), trajectories[1].numpy(), atol=2e-3)


def test_window_boxes_leave_the_robots_friction_draw_in_charge():
    """Window boxes get tunnel.panel_friction (the draw's low end): MuJoCo uses the larger mu of a pair."""
    from squid.envs.squid.tunnel_robot import TunnelRobot

    cfg = small_tunnel_cfg("squid_circle", num_envs=2, num_blocks=1)
    cfg.domain_rand.randomize_friction = True
    env = TunnelRobot(cfg)
    s = env.scene
    mu = s.model.shape_material_mu.numpy().reshape(env.num_envs, s.shape_stride)
    lo = cfg.domain_rand.friction_range[0]
    assert cfg.tunnel.panel_friction == lo
    np.testing.assert_allclose(mu[:, s.shapes_per_world:], lo)
    np.testing.assert_allclose(mu[:, : s.shapes_per_world], env.friction_coeffs.numpy().repeat(s.shapes_per_world, 1))
    assert np.all(mu[:, : s.shapes_per_world] >= lo)


def test_panels_in_reach_counts_what_the_kernel_fills(terrain):
    """The auto size's numpy count at a base position equals the number of boxes the Warp kernel fills there."""
    from squid.envs.squid.collision_window import PARK_DEPTH, CollisionWindow, panels_in_reach

    panels = terrain.window_panels()
    probes = terrain.window_probes()
    rng = np.random.default_rng(1)
    n, size = 16, 512
    cells = rng.integers(0, len(probes), n)
    base = np.stack([probes[c][rng.integers(0, len(probes[c]))] for c in cells]) + rng.normal(0, 0.05, (n, 3))
    scene = _fake_scene(base, size)
    window = CollisionWindow(panels, scene, 0, size, R_WINDOW)
    window.set_cells(torch.as_tensor(cells))
    window.update()
    z = scene.model.shape_transform.numpy().reshape(n, size, 7)[:, :, 2]
    filled = (z > base[:, 2:3] - PARK_DEPTH / 2).sum(axis=1)
    expected = [int(panels_in_reach(panels["xform"][panels["start"][c]:panels["end"][c]],
                                    panels["half"][panels["start"][c]:panels["end"][c]], base[w:w + 1], R_WINDOW)[0])
                for w, c in enumerate(cells)]
    assert min(expected) > 0
    np.testing.assert_array_equal(filled, expected)


def test_window_size_zero_is_sized_from_the_courses():
    """window_size=0: 1.3 x the most panels in reach of a probe + 8, rounded up to 16; a negative size is refused."""
    from squid.envs.squid.collision_window import panels_in_reach
    from squid.envs.squid.tunnel_terrain import TunnelTerrain

    cfg = small_tunnel_cfg("squid_triangle", window_size=0).tunnel
    t = TunnelTerrain(cfg, torch.device("cpu"))
    p = t.window_panels()
    most = max(int(panels_in_reach(p["xform"][p["start"][c]:p["end"][c]], p["half"][p["start"][c]:p["end"][c]],
                                   pts, t.window_radius).max()) for c, pts in enumerate(t.window_probes()))
    assert t.window_most == most > 0
    assert t.window_size % 16 == 0 and 1.3 * most + 8 <= t.window_size < 1.3 * most + 24
    cfg.window_size = 100
    assert TunnelTerrain(cfg, torch.device("cpu")).window_size == 100  # an explicit size is kept
    cfg.window_size = -1
    with pytest.raises(ValueError, match=r"tunnel.window_size=-1.*0 \(sized from the courses\)"):
        TunnelTerrain(cfg, torch.device("cpu"))


def test_auto_window_rollout_matches_a_full_window():
    """The same actions walk the same way with the auto-sized window as with 256 boxes (only parked slots differ)."""
    trajectories, sizes = [], []
    for size in (0, 256):
        env, poses = _walk("squid_triangle", 40, window_size=size)
        sizes.append(env.terrain.window_size)
        env.check_overflow()
        trajectories.append(poses)
    assert sizes[0] < 256
    np.testing.assert_allclose(trajectories[0].numpy(), trajectories[1].numpy(), atol=2e-3)
