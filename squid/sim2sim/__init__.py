"""Sim-to-sim check: the project's exported policies run in plain MuJoCo (CPU ``mujoco`` package, not Newton).

``robot`` builds the Go2 from its URDF with ``mujoco.MjSpec``, ``scene`` adds a tunnel course (convex panels
for contact, the inner mesh for ray casts), ``course_data`` derives the centreline, walkway and spawn the
Newton env derives, ``sensors`` casts the height scan and the depth image with ``mj_ray``/``mj_multiRay``,
``policy`` exports and loads the committed runs as TorchScript, ``episode`` steps one trial (PD at 200 Hz,
policy at 50 Hz, the env's observations, commands and terminations) and ``evaluate`` runs trials and tabulates
the protocol's metrics. docs/SIM2SIM.md has the command and the Newton vs MuJoCo comparison.
"""
