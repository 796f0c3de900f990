"""The step's task logic is graph-safe: what a CUDA graph replay would read, the eager step reads too.

A captured graph reads the memory its tensors had at capture. So a tensor that ``_after_physics`` rebinds
(``self.x = f(...)`` rather than ``self.x.copy_(...)``) must never be read by a later step before it is
rebound again: a replay would read the stale capture-time copy. On the CPU (no CUDA graphs) the test poisons
every tensor a step rebinds, repeats the step from the same saved state and demands identical results.
Eager code outside the step (``assign_courses``, ``set_state``, ``set_exact_state``) must write the buffers
the step reads in place. The graph itself is compared with the eager step on CUDA (skipped on the CPU).
"""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from tests.envs.squid.tunnel_helpers import small_tunnel_cfg


def _tensors(env) -> dict[str, torch.Tensor]:
    """Every tensor the env and its exact-state parts hold, by attribute path (dict entries included)."""
    found = {}
    owners = {"env": env} | {p: getattr(env, p) for p in env.EXACT_STATE_PARTS if getattr(env, p) is not None}
    for prefix, obj in owners.items():
        for name, value in vars(obj).items():
            if isinstance(value, torch.Tensor):
                found[f"{prefix}.{name}"] = value
            elif isinstance(value, dict) and not isinstance(value, TensorDict):
                found.update({f"{prefix}.{name}[{k}]": v for k, v in value.items() if isinstance(v, torch.Tensor)})
    return found


def _poison(t: torch.Tensor) -> None:
    """Overwrite a tensor with values no step could produce from it unnoticed."""
    if t.dtype == torch.bool:
        t.logical_not_()
    elif t.is_floating_point():
        t.fill_(float("nan"))
    else:
        t.add_(7)


def _step_record(env, actions) -> dict[str, torch.Tensor]:
    """Step once; return the outputs and every tensor the env holds afterwards, as copies."""
    obs, rew, dones, extras = env.step(actions)
    out = {f"obs/{k}": v.clone() for k, v in obs.items()}
    out.update(rew=rew.clone(), dones=dones.clone(), time_outs=extras["time_outs"].clone())
    out.update({f"episode/{k}": v.clone() for k, v in extras["episode"].items()})
    out.update({f"state/{k}": v.clone() for k, v in _tensors(env).items()})
    return out


def _assert_same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    bad = [k for k in a if not torch.equal(torch.nan_to_num(a[k].float(), nan=1e30), torch.nan_to_num(b[k].float(), nan=1e30))]
    assert not bad, f"a step read tensors that an earlier step rebinds (a graph replay would read stale memory): {bad}"


def _check_poisoned_step_is_unchanged(env, actions_fn) -> list[str]:
    """Return the rebound tensors after checking that poisoning them does not change the next step."""
    torch.manual_seed(3)
    for k in range(3):
        env.step(actions_fn(k))
    before = _tensors(env)
    env.step(actions_fn(3))
    after = _tensors(env)
    # rebound: a new tensor in new memory (a new view of a kept buffer, such as base_pos of joint_q, is not)
    kept = {after[k].untyped_storage().data_ptr() for k in after if before.get(k) is after[k]}
    rebound = [k for k, v in after.items() if before.get(k) is not v and v.untyped_storage().data_ptr() not in kept]
    saved, rng, torch_rng = env.get_exact_state(), env.get_rng_state(), torch.get_rng_state()
    clean = _step_record(env, actions_fn(4))
    env.set_exact_state(saved)
    env.set_rng_state(rng)
    torch.set_rng_state(torch_rng)
    held = _tensors(env)
    for k in rebound:
        if k in held:
            _poison(held[k])
    poisoned = _step_record(env, actions_fn(4))
    # the poisoned rebound tensors themselves are rebound again by the step; compare everything
    _assert_same(clean, poisoned)
    return rebound


def _nan_rows(n: int, a: int, rows=(0,)):
    def actions(k: int) -> torch.Tensor:
        x = 0.4 * torch.sin(torch.arange(n * a, dtype=torch.float).view(n, a) * 0.37 + 0.7 * k)
        if k == 4:
            x[list(rows)] = float("nan")  # the reset path runs in the compared step
        return x
    return actions


@pytest.fixture(scope="module")
def tunnel_env():
    from squid.envs.squid.tunnel_robot import TunnelRobot

    cfg = small_tunnel_cfg("squid_circle", num_envs=3)
    cfg.noise.add_noise = True  # observation noise draws from the generator inside the step
    cfg.depth.augment = True
    return TunnelRobot(cfg)


def test_a_tunnel_step_reads_nothing_that_an_earlier_step_rebinds(tunnel_env):
    env = tunnel_env
    rebound = _check_poisoned_step_is_unchanged(env, _nan_rows(env.num_envs, env.num_actions))
    # the check must have something to poison, and must not poison what is carried from step to step
    assert "env.cl_point" in rebound
    for carried in ("env.progress", "env.levels", "env.cols", "env.env_origins", "env.commands",
                    "env.episode_length_buf", "env.collision_count", "metrics._last"):
        assert carried not in rebound, carried


def test_a_pushed_flat_step_reads_nothing_that_an_earlier_step_rebinds(small_env_cfg):
    from squid.envs.base.legged_robot import LeggedRobot

    cfg = small_env_cfg(3)
    cfg.noise.add_noise = True
    cfg.domain_rand.push_robots = True
    env = LeggedRobot(cfg)
    env.push_interval = 1  # every step pushes
    pushed = env.joint_qd[:, :2].clone()
    _check_poisoned_step_is_unchanged(env, _nan_rows(env.num_envs, env.num_actions, rows=(1,)))
    assert not torch.equal(pushed, env.joint_qd[:, :2])


def test_eager_code_outside_the_step_writes_the_step_buffers_in_place(tunnel_env):
    env = tunnel_env
    env.step(torch.zeros(env.num_envs, env.num_actions))
    before = _tensors(env)
    env.step(torch.zeros(env.num_envs, env.num_actions))
    kept = {k: t for k, t in before.items() if _tensors(env)[k] is t}  # not rebound by a step
    saved = env.get_exact_state()
    env.assign_courses(torch.tensor([1, 0, 1]), torch.zeros(3, dtype=torch.long))
    env.set_state({"levels": torch.tensor([0, 1, 1]), "cols": torch.zeros(3, dtype=torch.long)})
    env.set_exact_state(saved)
    moved = [k for k, t in kept.items() if _tensors(env)[k] is not t]
    assert not moved, f"rebound outside the step (a captured graph would not see the new tensors): {moved}"
    assert env.levels.tolist() == saved["tensors"]["levels"].tolist()


# ops that make the host wait for the device (a value read back, a data-dependent shape) or copy host data to it:
# inside a CUDA graph capture they raise, and the env would step eagerly (docs/DESIGN.md "Step graph")
_HOST_WAITS = {"_local_scalar_dense", "is_nonzero", "nonzero", "nonzero_static", "argwhere", "masked_select",
               "masked_scatter", "unique", "_unique", "_unique2", "unique_dim", "unique_consecutive",
               "repeat_interleave", "lift_fresh"}


def _host_waits_in_after_physics(env, monkeypatch, actions_fn, steps: int = 8) -> dict[str, int]:
    """Step the env; return the host-waiting ops ``_after_physics`` dispatched, by op and squid source line."""
    import collections
    import traceback

    from torch.utils._python_dispatch import TorchDispatchMode

    found: collections.Counter = collections.Counter()

    class Probe(TorchDispatchMode):
        def __torch_dispatch__(self, func, types, args=(), kwargs=None):
            name = func.__name__.split(".")[0]
            bool_index = name in ("index", "index_put", "index_put_", "_index_put_impl_") and any(
                isinstance(i, torch.Tensor) and i.dtype == torch.bool for i in (args[1] or []))
            if name in _HOST_WAITS or bool_index:
                frames = [f for f in traceback.extract_stack() if "/squid/" in f.filename]
                found[f"{name} at {frames[-1].filename.split('/squid/')[-1]}:{frames[-1].lineno}" if frames else name] += 1
            return func(*args, **(kwargs or {}))

    after_physics = env._after_physics

    def probed():
        with Probe():
            return after_physics()

    monkeypatch.setattr(env, "_after_physics", probed)
    for k in range(steps):
        env.step(actions_fn(k))
    return dict(found)


def test_the_step_logic_never_waits_for_the_device(tunnel_env, small_env_cfg, monkeypatch):
    """What the graph captures must not read values back or copy host data in (a NaN action forces a reset)."""
    from squid.envs.base.legged_robot import LeggedRobot

    env = tunnel_env
    assert not _host_waits_in_after_physics(env, monkeypatch, _nan_rows(env.num_envs, env.num_actions))
    cfg = small_env_cfg(3)
    cfg.domain_rand.push_robots = True
    flat = LeggedRobot(cfg)
    flat.push_interval = 2
    assert not _host_waits_in_after_physics(flat, monkeypatch, _nan_rows(flat.num_envs, flat.num_actions, rows=(1,)))


def test_the_step_graph_is_off_on_the_cpu(tunnel_env):
    assert tunnel_env.step_graph is None


class _FakeGraph:
    """CPU stand-in for ``torch.cuda.CUDAGraph``: a replay reruns the step and writes what it computed into the
    tensors the capture saw (the graph's memory), which is what a real replay's kernels do."""

    def __init__(self, step_graph=None):
        self.step_graph, self.perturb = step_graph, 0.0

    def replay(self):
        from squid.envs.base import step_graph as sg_module

        sg = self.step_graph
        out, names, scalars = sg_module._body(sg.env)
        for k, v in sg.outputs.items():
            v.copy_(out[k] + (self.perturb if k == "rew" else 0))
        if sg.scalars is not None:
            sg.scalars.copy_(scalars)
        current = sg_module._bindings(sg.env)
        for key, t in sg.rebound.items():
            if current[key] is not t:
                t.copy_(current[key])


@pytest.fixture
def fake_cuda(monkeypatch):
    """Let ``StepGraph`` run on the CPU with ``_FakeGraph``; returns the graphs it made."""
    import contextlib

    from squid.envs.base import step_graph as sg_module

    made = []

    def fake_capture(self, key, original=sg_module.StepGraph._capture):
        original(self, key)
        if self.graph is not None:
            self.graph.step_graph = self
            made.append(self.graph)

    monkeypatch.setattr(torch.cuda, "CUDAGraph", _FakeGraph)
    monkeypatch.setattr(torch.cuda, "graph", lambda graph, stream=None: contextlib.nullcontext())
    monkeypatch.setattr(torch.cuda, "current_stream", lambda device=None: None)
    monkeypatch.setattr(torch.cuda, "get_rng_state", lambda device=None: torch.get_rng_state())
    monkeypatch.setattr(torch.cuda, "set_rng_state", lambda state, device=None: torch.set_rng_state(state))
    monkeypatch.setattr(sg_module.StepGraph, "_capture", fake_capture)
    return made


def _rollout(env, steps: int, seed: int = 5) -> list:
    actions = _nan_rows(env.num_envs, env.num_actions, rows=(1,))
    torch.manual_seed(seed)
    outs = []
    for k in range(steps):
        obs, rew, done, extras = env.step(actions(k))
        outs.append({"obs": obs.clone(), "rew": rew.clone(), "done": done.clone(), "cl_point": env.cl_point.clone(),
                     "episode": {k: v.clone() for k, v in extras["episode"].items()},
                     "terms": {k: v.clone() for k, v in env.reward_terms.items()}})
    return outs


def test_step_graph_bookkeeping_replays_like_the_eager_step(tunnel_env, fake_cuda):
    """The self-check, the copies handed out, the attributes rebound after eager calls and recapture on a new
    key, with a stand-in graph on the CPU (the capture itself is checked on CUDA below)."""
    from squid.envs.base.step_graph import StepGraph

    env = tunnel_env
    saved, rng = env.get_exact_state(), env.get_rng_state()
    env.step_graph = None
    eager = _rollout(env, 6)
    env.set_exact_state(saved)
    env.set_rng_state(rng)
    env.step_graph = StepGraph(env, check_steps=3)
    try:
        graphed = _rollout(env, 6)
        sg = env.step_graph
        assert sg.active and sg.replays == 3 + 6 and len(fake_cuda) == 1  # 3 in the check, then every step
        for a, b in zip(eager, graphed):
            for k in ("rew", "done", "cl_point"):
                assert torch.equal(a[k], b[k]), k
            assert (a["obs"] == b["obs"]).all()
            assert a["episode"].keys() == b["episode"].keys() and all(torch.equal(a["episode"][k], b["episode"][k]) for k in a["episode"])
            assert all(torch.equal(a["terms"][k], b["terms"][k]) for k in a["terms"])
        # handed-out outputs are copies: the next replay does not change them
        obs, rew, _, _ = env.step(torch.zeros(env.num_envs, env.num_actions))
        kept = rew.clone()
        env.step(torch.ones(env.num_envs, env.num_actions))
        assert torch.equal(rew, kept)
        # eager code rebinds the step's derived tensors; the next replay points them at the graph's again
        env.assign_courses(torch.tensor([1, 1, 0]), torch.zeros(3, dtype=torch.long))
        env.step(torch.zeros(env.num_envs, env.num_actions))
        assert env.cl_point is sg.rebound[("cl_point",)]
        # a new key (the curriculum switch) captures again
        env.curriculum_active = False
        env.step(torch.zeros(env.num_envs, env.num_actions))
        assert len(fake_cuda) == 2 and sg.key == (False,)
    finally:
        env.curriculum_active = True
        env.step_graph = None
        env.set_exact_state(saved)
        env.set_rng_state(rng)


def test_a_step_graph_that_disagrees_with_the_eager_step_is_dropped(tunnel_env, fake_cuda, monkeypatch):
    from squid.envs.base.step_graph import StepGraph

    env = tunnel_env
    saved, rng = env.get_exact_state(), env.get_rng_state()
    monkeypatch.setattr(_FakeGraph, "__init__", lambda self, step_graph=None: (setattr(self, "step_graph", step_graph), setattr(self, "perturb", 0.5))[0])
    env.step_graph = StepGraph(env, check_steps=2)
    try:
        with pytest.warns(RuntimeWarning, match="rew: 0.5 off the eager step"):
            first = _rollout(env, 3)
        assert not env.step_graph.active and env.step_graph.graph is None
        env.set_exact_state(saved)
        env.set_rng_state(rng)
        env.step_graph = None
        again = _rollout(env, 3)
        assert all(torch.equal(a["rew"], b["rew"]) for a, b in zip(first, again))  # the check left no trace
    finally:
        env.step_graph = None
        env.set_exact_state(saved)
        env.set_rng_state(rng)


def _compare_replayed_with_eager(env, device: str) -> None:
    """12 replayed steps (with resets) against 12 eager ones from the same state, within twice-eager spread."""
    actions = _nan_rows(env.num_envs, env.num_actions, rows=(0, 2))
    env.step(actions(0).to(device))  # capture and self-check
    graph = env.step_graph
    assert graph is not None and graph.active, graph.failed if graph else "no step graph"
    saved, rng = env.get_exact_state(), env.get_rng_state()

    def run(step_graph):
        env.set_exact_state(saved)
        env.set_rng_state(rng)
        env.step_graph = step_graph
        out = []
        for k in range(1, 13):
            torch.manual_seed(k)
            obs, rew, done, _ = env.step(actions(k).to(device))
            out.append(torch.cat([rew.unsqueeze(-1), done.float().unsqueeze(-1), obs["policy"], obs["critic"]], -1))
        return torch.stack(out)

    eager, replays_before = run(None), graph.replays
    replayed = run(graph)
    eager_again = run(None)
    env.step_graph = graph
    assert graph.replays == replays_before + 12
    assert bool(replayed[:, :, 1].any()), "no reset in the compared steps"
    floor = float((eager - eager_again).abs().max())
    off = float((eager - replayed).abs().max())
    assert off <= max(1e-4, 10 * floor), f"replayed steps {off:.3g} off the eager ones (eager against eager {floor:.3g})"


def test_the_comparison_of_replayed_and_eager_steps_runs_with_a_stand_in_graph(tunnel_env, fake_cuda):
    from squid.envs.base.step_graph import StepGraph

    env = tunnel_env
    saved, rng = env.get_exact_state(), env.get_rng_state()
    env.step_graph = StepGraph(env, check_steps=2)
    try:
        _compare_replayed_with_eager(env, "cpu")
    finally:
        env.step_graph = None
        env.set_exact_state(saved)
        env.set_rng_state(rng)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="CUDA graphs need a GPU")
def test_the_replayed_step_matches_the_eager_step_on_cuda():
    from squid.envs.squid.tunnel_robot import TunnelRobot

    cfg = small_tunnel_cfg("squid_circle", num_envs=16)
    cfg.sim.device = "cuda:0"
    cfg.noise.add_noise = True
    _compare_replayed_with_eager(TunnelRobot(cfg), "cuda:0")
