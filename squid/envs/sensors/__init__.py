"""Ray-cast sensors in Warp (height scan, depth camera) and torch depth augmentation, batched over envs."""

from squid.envs.sensors.depth_augment import (
    DepthAugmentation,
    DepthAugmentationCfg,
    add_gaussian_noise,
    clip_depth,
    drop_patches,
    drop_pixels,
    normalize_depth,
)
from squid.envs.sensors.depth_camera import GO2_FRONT_CAMERA_POS, DepthCamera, camera_ray_directions
from squid.envs.sensors.height_scan import GO2_SCAN_POINTS_X, GO2_SCAN_POINTS_Y, HeightScanner

__all__ = [
    "GO2_FRONT_CAMERA_POS",
    "GO2_SCAN_POINTS_X",
    "GO2_SCAN_POINTS_Y",
    "DepthAugmentation",
    "DepthAugmentationCfg",
    "DepthCamera",
    "HeightScanner",
    "add_gaussian_noise",
    "camera_ray_directions",
    "clip_depth",
    "drop_patches",
    "drop_pixels",
    "normalize_depth",
]
