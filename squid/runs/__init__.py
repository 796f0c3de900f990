"""Trained runs: a run folder (``config.json`` + ``model_<it>.pt``) from finding it to playing or exporting it.

One home for "a trained run", used by training (resume), distillation (teachers), evaluation, play and
sim-to-sim alike:

- ``folders``: the logs root's run folders: a fresh one, the latest or a named one, its checkpoints.
- ``config``: ``config.json``: write, read, restore for ``--resume``; the run's algorithm and policy kind;
  the run's env and train config rebuilt (a student's env gets its depth camera here).
- ``run``: ``Run``, one run and checkpoint; opened from a path or looked up by task, name and experiment.
- ``policy``: the run's network rebuilt from its config and checkpoint (PPO actor, DAgger student).
- ``export``: TorchScript/ONNX export of a policy and the check of an export against PyTorch.

The submodules are imported one by one (``from squid.runs.folders import find_run``): ``folders`` and
``config`` need neither torch nor the envs, so the CLI and ``--resume`` lookups stay cheap.
"""
