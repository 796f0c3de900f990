"""The PPO stage: rsl-rl's runner on the project's runner base, ``train.py``'s logic, several learners on one env.

- ``base``: ``RunnerBase``, what the PPO and the DAgger runner share: torchrun set-up, the wall-time budget, the
  iteration loop, checkpoints with the env's state (``squid.distill.runner`` builds on it too).
- ``runner``: ``SquidOnPolicyRunner``, rsl-rl's OnPolicyRunner on that base, with guarded updates.
- ``config``: the PPO train config as rsl-rl's runner dict; ``training``: the logic behind ``scripts/train.py``.
- ``multi_expert``: every tunnel expert in one process (``--task=squid_experts``).
"""
