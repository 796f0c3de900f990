"""Helpers only (nothing here imports the envs, the learners, runs or evaluation): config dicts and overrides,
CLI flags, the task registry, math, atomic checkpoint writes, release checkpoints."""
