"""Install the ``squid`` package: procedural tunnels, Go2 tasks in Newton, PPO experts, DAgger student."""

from setuptools import find_packages, setup

setup(
    name="squid",
    version="0.1.0",
    description="SQUID: quadrupedal locomotion through narrow tunnels, on Newton (Warp) and rsl-rl",
    python_requires=">=3.10",
    packages=find_packages(include=["squid", "squid.*", "legged_gym_style_configs", "legged_gym_style_configs.*"]),
    install_requires=[
        # torch is not pinned here: CPU CI installs torch==2.13.0 first (README); the GPU machine brings 2.11.
        "torch>=2.6",
        "warp-lang==1.19.0",
        "newton==1.8.0",
        "mujoco~=3.17.0",
        "mujoco-warp~=3.17.0",
        "rsl-rl-lib==5.5.1",
        "tensordict>=0.7",
        "numpy",
        "scipy",
        # tested ranges (2026-12-17, the full test suite): these packages change APIs between minor releases
        # (rerun-sdk 0.41 -> 0.46 changed the recording-reading API), so a fresh install gets what was tested
        "trimesh>=5.2,<6",
        "rtree>=1.4,<2",
        "shapely>=2.2,<3",
        "coacd>=1.0.14,<1.1",
        "usd-core>=26.11,<27",
        "rerun-sdk>=0.46,<0.47",
        "matplotlib>=3.11,<4",
        "tensorboard>=2.22,<3",
    ],
    extras_require={"dev": ["pytest"]},
)
