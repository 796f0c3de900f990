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
        "trimesh",
        "rtree",
        "shapely",
        "coacd",
        "usd-core",
        "rerun-sdk",
        "matplotlib",
        "tensorboard",
    ],
    extras_require={"dev": ["pytest"]},
)
