"""Time the Warp depth camera and height scan against a tunnel mesh: images/s and scans/s per env count.

Usage: python benchmarks/raycast_throughput.py --num_envs 1024 4096 --device cuda:0
Warm numbers only (kernels compiled and loaded first); every timing ends with wp.synchronize_device. On CUDA
the same step is also timed as a captured CUDA graph (the way the env steps).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import warp as wp

from squid.envs.sensors import GO2_SCAN_POINTS_X, GO2_SCAN_POINTS_Y, DepthCamera, HeightScanner


def tube_mesh(device, radius=0.45, length=20.0, sections=64, rings=20) -> wp.Mesh:
    """Return an open circular tube along +x (2 * sections * rings triangles), axis at z = radius (m)."""
    ang = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    xs = np.linspace(0.0, length, rings + 1)
    pts = np.array([[x, radius * np.cos(a), radius + radius * np.sin(a)] for x in xs for a in ang], np.float32)
    faces = []
    for i in range(rings):
        for j in range(sections):
            a, b = i * sections + j, i * sections + (j + 1) % sections
            faces += [[a, b, a + sections], [b, b + sections, a + sections]]
    return wp.Mesh(
        points=wp.array(pts, dtype=wp.vec3, device=device),
        indices=wp.array(np.asarray(faces, np.int32).ravel(), dtype=wp.int32, device=device),
    )


def random_body_q(num_envs, length, device, seed=0) -> wp.array:
    """Return base poses spread along the tube with small yaw (wp.transform, xyzw)."""
    rng = np.random.default_rng(seed)
    yaw = rng.uniform(-0.3, 0.3, num_envs)
    poses = np.zeros((num_envs, 7), np.float32)
    poses[:, 0] = rng.uniform(1.0, length - 3.0, num_envs)
    poses[:, 1] = rng.uniform(-0.1, 0.1, num_envs)
    poses[:, 2] = rng.uniform(0.25, 0.35, num_envs)
    poses[:, 5], poses[:, 6] = np.sin(yaw / 2), np.cos(yaw / 2)
    return wp.array(poses, dtype=wp.transform, device=device)


def time_call(fn, device, iters) -> float:
    """Return the mean wall time (s) of ``fn`` over ``iters`` calls, synchronised at both ends."""
    fn()
    wp.synchronize_device(device)
    t0 = time.perf_counter()
    for _ in range(iters):
        fn()
    wp.synchronize_device(device)
    return (time.perf_counter() - t0) / iters


def time_graph(sensor, body_q, device, iters) -> float:
    """Return the mean wall time (s) of one captured-graph replay of ``sensor.update``."""
    with wp.ScopedCapture(device=device) as capture:
        sensor.update(body_q)
    return time_call(lambda: wp.capture_launch(capture.graph), device, iters)


def main() -> None:
    """Parse arguments, run the timings and print one table row per env count."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num_envs", type=int, nargs="+", default=[1024, 4096])
    parser.add_argument("--device", default="cuda:0" if wp.is_cuda_available() else "cpu")
    parser.add_argument("--iters", type=int, default=None, help="timed calls per measurement (default: by device)")
    args = parser.parse_args()
    wp.config.log_level = wp.LOG_WARNING  # silence the per-module "load" lines
    device = wp.get_device(args.device)
    iters = args.iters or (50 if device.is_cuda else 3)
    mesh = tube_mesh(device)
    print(f"device {device} ({device.name}); tube mesh 2560 triangles; depth 64x48, height scan 12x9 floor layer")
    head = f"{'num_envs':>8} | {'depth img/s':>12} | {'depth Mray/s':>12} | {'scans/s':>12}"
    if device.is_cuda:
        head += f" | {'graph img/s':>12} | {'graph scans/s':>13}"
    print(head)
    print("-" * len(head))
    for n in args.num_envs:
        body_q = random_body_q(n, 20.0, device)
        cam = DepthCamera(mesh, n, max_range=3.0, device=device, ground_z=0.0)
        scan = HeightScanner(mesh, n, GO2_SCAN_POINTS_X, GO2_SCAN_POINTS_Y, device=device, ground_z=0.0)
        t_cam = time_call(lambda: cam.update(body_q), device, iters)
        t_scan = time_call(lambda: scan.update(body_q), device, iters)
        row = f"{n:>8} | {n / t_cam:>12,.0f} | {n * 64 * 48 / t_cam / 1e6:>12.2f} | {n / t_scan:>12,.0f}"
        if device.is_cuda:
            g_cam, g_scan = time_graph(cam, body_q, device, iters), time_graph(scan, body_q, device, iters)
            row += f" | {n / g_cam:>12,.0f} | {n / g_scan:>13,.0f}"
        print(row, flush=True)


if __name__ == "__main__":
    main()
