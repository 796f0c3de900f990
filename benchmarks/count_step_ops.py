"""Count the torch operations one env step launches (each is a GPU kernel launch); print the busiest ops.

    python benchmarks/count_step_ops.py --task go2_flat --num_envs 8
"""

import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# metadata-only ops: no kernel is launched for them
VIEW_OPS = {"aten::slice", "aten::select", "aten::view", "aten::as_strided", "aten::unsqueeze", "aten::expand",
            "aten::alias", "aten::t", "aten::transpose", "aten::reshape", "aten::squeeze", "aten::empty",
            "aten::empty_strided", "aten::lift_fresh", "aten::detach", "aten::_unsafe_view", "aten::resolve_conj",
            "aten::resolve_neg", "aten::item", "aten::_local_scalar_dense", "aten::is_nonzero", "aten::result_type",
            "aten::unbind"}


def main() -> None:
    """Build a small CPU env, profile ``--steps`` steps, print compute ops per step and the top ops."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="go2_flat")
    p.add_argument("--num_envs", type=int, default=8)
    p.add_argument("--steps", type=int, default=10)
    a = p.parse_args()
    from squid.envs import task_registry
    from squid.rl.training import make_env

    cfg, tc = task_registry.get_cfgs(a.task)
    cfg.env.num_envs, cfg.sim.device = a.num_envs, "cpu"
    if a.task.startswith("squid_"):
        cfg.tunnel.num_rows, cfg.tunnel.num_cols, cfg.tunnel.num_blocks = 2, 1, 2
    env, _, _ = make_env(a.task, env_cfg=cfg, train_cfg=tc)
    actions = torch.zeros(a.num_envs, env.num_actions)
    with torch.inference_mode():
        for _ in range(5):
            env.step(actions)
        with torch.profiler.profile() as prof:
            for _ in range(a.steps):
                env.step(actions)
    events = [e for e in prof.key_averages() if e.key.startswith("aten::") and e.key not in VIEW_OPS]
    print(f"{a.task}: {sum(e.count for e in events) / a.steps:.0f} compute aten ops per step (nested calls included)")
    for e in sorted(events, key=lambda e: -e.count)[:15]:
        print(f"  {e.key:<28} {e.count / a.steps:6.1f}")


if __name__ == "__main__":
    main()
