"""``StepGraph``: the task logic of an env step (``LeggedRobot._after_physics``) replayed as one CUDA graph.

On the GPU the step was launch-bound: after the physics graph, rewards, terminations, resets and observations
launch several hundred small torch kernels per step from Python (docs/PERFORMANCE.md). Captured once, they
replay as one graph launch. Torch runs on Warp's stream, so the Warp kernels inside (height scan, depth
camera, the reset's forward kinematics) are captured with them, and the default CUDA generator is replayed
graph-safely (a replay draws what the same eager ops would draw from the same generator state).

Before the first replay the graph proves itself against the eager step: from one saved exact state (tensors,
physics, generators), ``check_steps`` steps run eagerly twice (the spread between those two is the physics'
own non-determinism) and once replayed; if the replayed outputs stray further, the env keeps stepping
eagerly and says why. The saved state is restored afterwards, so the check leaves no trace in the run.
"""

from __future__ import annotations

import warnings

import torch

class StepGraph:
    """Capture ``env._after_physics`` as a CUDA graph and replay it; hand out copies of its outputs.

    Args:
        env: a ``LeggedRobot`` on a CUDA device whose ``_after_physics`` is graph-safe.
        check_steps: env steps of the eager-against-graph check before the first replay (0: no check).
    """

    def __init__(self, env, check_steps: int = 4):
        self.env = env
        self.check_steps = int(check_steps)
        self.graph: torch.cuda.CUDAGraph | None = None
        self.key = None
        self.outputs: dict[str, torch.Tensor] = {}
        self.scalar_names: list[str] = []
        self.scalars: torch.Tensor | None = None
        self.failed: str | None = None  # why the env steps eagerly, once the check or a capture failed
        self.checked = self.check_steps == 0
        self.replays = 0
        # the attributes the capture bound to graph memory (state derived each step: ``cl_point``,
        # ``reward_terms``...); eager code between steps (``assign_courses``) rebinds them, each replay undoes it
        self.rebound: dict[tuple, torch.Tensor] = {}

    @classmethod
    def for_env(cls, env) -> "StepGraph | None":
        """Return a ``StepGraph`` when ``sim.step_graph`` is on and the env runs on CUDA, else None (eager)."""
        sim = env.cfg.sim
        if env.device.type != "cuda" or not bool(getattr(sim, "step_graph", True)):
            return None
        return cls(env, check_steps=int(getattr(sim, "step_graph_check_steps", 4)))

    @property
    def active(self) -> bool:
        """Whether steps replay the graph (False after a failed check or capture)."""
        return self.failed is None

    # ------------------------------------------------------------------------------------------ stepping
    def prepare(self, key: tuple) -> None:
        """Capture (and on the first capture, check) the graph for ``key``; call before the step's actions."""
        if self.failed is not None or (self.graph is not None and key == self.key):
            return
        if not self.checked:
            self.checked = True
            self._check(key)
            return
        self._capture(key)

    def run(self) -> tuple[dict[str, torch.Tensor], bool]:
        """Return this step's ``_after_physics`` outputs and whether they are copies (graph) or eager tensors."""
        if self.failed is not None or self.graph is None:
            return self.env._after_physics(), False
        self.graph.replay()
        self.replays += 1
        _rebind(self.env, self.rebound)
        return self._copies(), True

    def _copies(self) -> dict[str, torch.Tensor]:
        """Copy the graph's outputs out of its memory (the scalars as one tensor, handed out as views)."""
        out = {k: v.clone() for k, v in self.outputs.items()}
        if self.scalars is not None:
            out.update(zip(self.scalar_names, self.scalars.clone().unbind()))
        return out

    def _capture(self, key: tuple) -> None:
        """Capture ``_after_physics`` on the current (Warp's) stream; on failure fall back to eager steps."""
        stream = torch.cuda.current_stream(self.env.device)
        graph = torch.cuda.CUDAGraph()
        before = _bindings(self.env)
        try:
            with torch.cuda.graph(graph, stream=stream):
                out, names, scalars = _body(self.env)
        except Exception as err:  # noqa: BLE001 - any capture error means: step eagerly, and say so
            self._fail(f"capture failed: {type(err).__name__}: {err}")
            return
        self.graph, self.key = graph, key
        self.outputs = {k: v for k, v in out.items() if v.dim() > 0}
        self.scalar_names, self.scalars = names, scalars
        self.rebound = {k: v for k, v in _bindings(self.env).items() if before.get(k) is not v}

    def _fail(self, why: str) -> None:
        """Give up on the graph for this env: it steps eagerly from now on."""
        self.failed = why
        self.graph = None
        warnings.warn(f"sim.step_graph: the env steps eagerly ({why})", RuntimeWarning, stacklevel=3)

    # ------------------------------------------------------------------------------------------ check
    def _check(self, key: tuple) -> None:
        """Capture, then compare ``check_steps`` replayed steps with eager ones from the same saved state."""
        env = self.env
        saved = _save(env)
        eager_a = self._rollout(replay=False)
        _restore(env, saved)
        eager_b = self._rollout(replay=False)
        _restore(env, saved)
        self._capture(key)
        _restore(env, saved)
        if self.graph is None:
            return
        graphed = self._rollout(replay=True)
        _restore(env, saved)
        worst = []
        for name in eager_a:
            floor = _difference(eager_a[name], eager_b[name])
            off = _difference(eager_a[name], graphed[name])
            if off > max(1e-4, 10.0 * floor):
                worst.append(f"{name}: {off:.3g} off the eager step (eager against eager: {floor:.3g})")
        if worst:
            self._fail("it disagreed with the eager step over " + f"{self.check_steps} steps: " + "; ".join(worst))
        else:
            print(f"[squid] step graph: {self.check_steps} replayed steps match the eager step; replaying from now on")

    def _rollout(self, replay: bool) -> dict[str, torch.Tensor]:
        """Step the env ``check_steps`` times with fixed actions (one non-finite action forces a reset), replaying
        this graph or eagerly; return the rewards, dones and every observation group of each step."""
        env = self.env
        n, a = env.num_envs, env.num_actions
        phase = torch.arange(n * a, device=env.device, dtype=torch.float).view(n, a) * 0.37
        record: dict[str, list[torch.Tensor]] = {}
        env.step_graph = self if replay else None  # the graph is captured: prepare() leaves it as it is
        try:
            for k in range(self.check_steps):
                actions = 0.5 * torch.sin(phase + 0.7 * k)
                if k == 1:
                    actions[0] = float("nan")  # the reset path runs inside the graph too
                obs, rew, done, _ = env.step(actions)
                for name, v in [("rew", rew), ("reset", done)] + [(f"obs/{g}", obs[g]) for g in obs.keys()]:
                    record.setdefault(name, []).append(v.detach().float().clone())
        finally:
            env.step_graph = self
        return {k: torch.stack(v) for k, v in record.items()}


def _body(env) -> tuple[dict[str, torch.Tensor], list[str], torch.Tensor | None]:
    """Run ``_after_physics`` once; return its outputs, the names of its 0-d outputs and those stacked."""
    out = env._after_physics()
    names = [k for k, v in out.items() if v.dim() == 0]
    return out, names, (torch.stack([out[k].float() for k in names]) if names else None)


def _bindings(env) -> dict[tuple, torch.Tensor]:
    """Return the env's tensor attributes and the tensors of its dict attributes, keyed (name,) or (name, key)."""
    out = {}
    for name, value in vars(env).items():
        if isinstance(value, torch.Tensor):
            out[(name,)] = value
        elif type(value) is dict:
            out.update({(name, k): v for k, v in value.items() if isinstance(v, torch.Tensor)})
    return out


def _rebind(env, bindings: dict[tuple, torch.Tensor]) -> None:
    """Point the env's attributes (and dict entries) back at the given tensors."""
    for key, value in bindings.items():
        if len(key) == 1:
            setattr(env, key[0], value)
        else:
            getattr(env, key[0])[key[1]] = value


def _difference(a: torch.Tensor, b: torch.Tensor) -> float:
    """Largest absolute difference (NaN where only one side is NaN counts as infinite)."""
    nan_a, nan_b = torch.isnan(a), torch.isnan(b)
    if bool((nan_a != nan_b).any()):
        return float("inf")
    return float(torch.nan_to_num(a - b, nan=0.0).abs().max()) if a.numel() else 0.0


def _save(env) -> dict:
    """Return the env's exact state and every generator's state (the check must leave no trace)."""
    return {"exact": env.get_exact_state(), "env_rng": env.get_rng_state(),
            "cuda_rng": torch.cuda.get_rng_state(env.device), "cpu_rng": torch.get_rng_state()}


def _restore(env, saved: dict) -> None:
    """Undo everything since ``_save``."""
    env.set_exact_state(saved["exact"])
    env.set_rng_state(saved["env_rng"])
    torch.cuda.set_rng_state(saved["cuda_rng"], env.device)
    torch.set_rng_state(saved["cpu_rng"])
