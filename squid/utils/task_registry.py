"""Task registry: a name maps to (env class, env config class, train config class), as in legged_gym."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TaskSpec:
    """One registered task."""

    env_class: type
    env_cfg_class: type
    train_cfg_class: type


class TaskRegistry:
    """Hold registered tasks and build fresh config instances for them."""

    def __init__(self) -> None:
        self._tasks: dict[str, TaskSpec] = {}

    def register(self, name: str, env_class: type, env_cfg_class: type, train_cfg_class: type) -> None:
        """Register a task under ``name``; registering a name twice is an error."""
        if name in self._tasks:
            raise ValueError(f"task '{name}' is already registered")
        self._tasks[name] = TaskSpec(env_class, env_cfg_class, train_cfg_class)

    @property
    def names(self) -> list[str]:
        """Return the registered task names, sorted."""
        return sorted(self._tasks)

    def get(self, name: str) -> TaskSpec:
        """Return the task's spec; an unknown name raises ``KeyError`` listing the registered ones."""
        if name not in self._tasks:
            raise KeyError(f"unknown task '{name}'; registered tasks: {', '.join(self.names)}")
        return self._tasks[name]

    def get_cfgs(self, name: str):
        """Return fresh (env_cfg, train_cfg) instances of the task's config classes."""
        spec = self.get(name)
        return spec.env_cfg_class(), spec.train_cfg_class()


task_registry = TaskRegistry()
