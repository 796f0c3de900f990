"""Time PPO's update alone: rsl-rl's ``PPO.update`` against ``squid.rl.ppo_update`` (read-free, CUDA graph).

    python benchmarks/ppo_update.py --num_envs 4096 16384 --device cuda:0

The actor and critic have an expert's sizes (read from a committed checkpoint: 164 -> 512-256-128 -> 12 and
165 -> ... -> 1 for the circle expert) and the rollout is random data of the same shapes (``num_steps_per_env``
24, 5 epochs x 4 mini-batches, the adaptive schedule), so no env is built: a row takes seconds. Each mode runs
on its own copy of the same initial weights; the first update (the graph's capture and self-check) is timed
apart from the next ``--updates``.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import glob
import io
import os
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks.env_throughput import sync  # noqa: E402

DEFAULT_RUN = "logs/squid_circle"  # its newest run with a checkpoint


def network_sizes(run: str) -> dict:
    """Return the observation sizes, hidden sizes and action count of a run's (or experiment's newest run's)
    newest checkpoint."""
    paths = glob.glob(os.path.join(run, "model_*.pt")) or sorted(glob.glob(os.path.join(run, "*", "model_*.pt")))
    if not paths:
        raise FileNotFoundError(f"no model_<it>.pt in {run} or its run folders")
    newest_run = max(os.path.dirname(p) for p in paths)
    path = max((p for p in paths if os.path.dirname(p) == newest_run), key=lambda p: int(p.rsplit("_", 1)[1][:-3]))
    saved = torch.load(path, map_location="cpu", weights_only=False)

    def linears(sd):
        return [tuple(v.shape) for k, v in sd.items() if k.startswith("mlp.") and k.endswith(".weight")]

    actor, critic = linears(saved["actor_state_dict"]), linears(saved["critic_state_dict"])
    return {"policy": actor[0][1], "critic": critic[0][1], "actions": actor[-1][0],
            "actor_hidden": [s[0] for s in actor[:-1]], "critic_hidden": [s[0] for s in critic[:-1]]}


def make_ppo(sizes: dict, num_envs: int, steps: int, device: str):
    """Build rsl-rl's PPO with the project's algorithm settings and fill its storage with a random rollout."""
    from rsl_rl.algorithms import PPO
    from tensordict import TensorDict

    from legged_gym_style_configs.base.legged_robot_config import LeggedRobotCfgPPO
    from squid.utils.config import class_to_dict

    class Env:
        pass

    env = Env()
    env.num_envs, env.num_actions = num_envs, sizes["actions"]

    def obs():
        return TensorDict({"policy": torch.randn(num_envs, sizes["policy"], device=device),
                           "critic": torch.randn(num_envs, sizes["critic"], device=device)}, batch_size=[num_envs])

    torch.manual_seed(0)
    dist = {"class_name": "GaussianDistribution", "init_std": 1.0, "std_type": "scalar"}
    cfg = {"num_steps_per_env": steps, "multi_gpu": None, "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
           "algorithm": {"class_name": "PPO", **class_to_dict(LeggedRobotCfgPPO.algorithm)},
           "actor": {"class_name": "MLPModel", "hidden_dims": sizes["actor_hidden"], "activation": "elu",
                     "obs_normalization": True, "distribution_cfg": dist},
           "critic": {"class_name": "MLPModel", "hidden_dims": sizes["critic_hidden"], "activation": "elu",
                      "obs_normalization": True}}
    with contextlib.redirect_stdout(io.StringIO()):  # rsl-rl prints the models and observation sets
        alg = PPO.construct_algorithm(obs(), env, cfg, device)
    with torch.inference_mode():
        o = obs()
        for _ in range(steps):
            alg.act(o)
            o = obs()
            alg.process_env_step(o, torch.randn(num_envs, device=device),
                                 (torch.rand(num_envs, device=device) < 0.02).float(),
                                 {"time_outs": torch.zeros(num_envs, device=device)})
        alg.compute_returns(o)
    return alg


def time_updates(update, updates: int, device: torch.device) -> tuple[float, float]:
    """Return (first update [s], mean of the next ``updates`` [s]); the storage keeps its data after an update."""
    sync(device)
    t0 = time.perf_counter()
    update()
    sync(device)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(updates):
        update()
    sync(device)
    return first, (time.perf_counter() - t0) / updates


def main() -> None:
    """Parse arguments, time each mode per env count, print a markdown table."""
    from squid.rl.ppo_update import PPOUpdate

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num_envs", type=int, nargs="+", default=[256])
    p.add_argument("--device", default="cuda:0" if torch.cuda.is_available() else "cpu")
    p.add_argument("--steps", type=int, default=24, help="num_steps_per_env of the rollout")
    p.add_argument("--updates", type=int, default=5, help="timed updates after the first")
    p.add_argument("--run", default=DEFAULT_RUN, help="run whose newest checkpoint gives the network sizes")
    a = p.parse_args()
    device = torch.device(a.device)
    sizes = network_sizes(a.run)
    card = torch.cuda.get_device_name(device) if device.type == "cuda" else f"CPU ({os.cpu_count()} cores)"
    print(f"\nPPO update on {card}, torch {torch.__version__}; actor {sizes['policy']} -> {sizes['actor_hidden']} -> "
          f"{sizes['actions']}, critic {sizes['critic']} -> {sizes['critic_hidden']} -> 1, {a.steps} steps per env\n\n"
          "| envs | update | first update [s] | update [s] | x rsl-rl |\n|---:|---|---:|---:|---:|", flush=True)
    modes = [("rsl-rl PPO.update", None), ("read-free, eager", False)]
    if device.type == "cuda":
        modes.append(("read-free, CUDA graph", True))
    for n in a.num_envs:
        base = make_ppo(sizes, n, a.steps, a.device)
        ref_s = None
        for label, graph in modes:
            alg = copy.deepcopy(base)
            update = alg.update if graph is None else PPOUpdate(alg, use_graph=graph).update
            first, mean = time_updates(update, a.updates, device)
            ref_s = mean if ref_s is None else ref_s
            print(f"| {n} | {label} | {first:.3f} | {mean:.4f} | {ref_s / mean:.2f} |", flush=True)
        del base


if __name__ == "__main__":
    main()
