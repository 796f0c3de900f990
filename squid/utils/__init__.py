"""Helpers shared by scripts and envs: config dicts, CLI arguments, the task registry, math."""
