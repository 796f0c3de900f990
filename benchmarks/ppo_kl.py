"""How far one PPO update moves a trained expert's policy: the mean KL between the rollout's action
distribution and the updated one, after a full update (all epochs and mini-batches) at fixed learning rates.

rsl-rl's adaptive schedule lowers the learning rate while the KL of a mini-batch exceeds 2 x desired_kl (0.02);
this says at which learning rate an update of a given batch (envs x steps per env) stays there.

    python benchmarks/ppo_kl.py logs/squid_triangle/<run> --num_envs 128 --device cpu --lrs 1e-3 1e-4 1e-5
"""

import argparse
import copy
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

KEEP = {"actor": True, "critic": True, "optimizer": False, "iteration": False, "rnd": False}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", help="run folder of a PPO expert (its config.json and newest checkpoint)")
    p.add_argument("--num_envs", type=int, default=128)
    p.add_argument("--device", default="cpu")
    p.add_argument("--lrs", type=float, nargs="+", default=[1e-3, 1e-4, 1e-5])
    a = p.parse_args()
    from squid.envs import task_registry
    from squid.eval.policies import load_policy_run
    from squid.rl.config import ppo_runner_dict
    from squid.rl.runner import SquidOnPolicyRunner
    from squid.rl.training import make_env
    from squid.runs.config import restore_run_config

    run = load_policy_run(a.run)
    env_cfg, train_cfg = task_registry.get_cfgs(run.task)
    restore_run_config(env_cfg, train_cfg, run.run_dir, run.task)
    env_cfg.env.num_envs, env_cfg.sim.device = a.num_envs, a.device
    env, env_cfg, train_cfg = make_env(run.task, env_cfg=env_cfg, train_cfg=train_cfg)
    runner = SquidOnPolicyRunner(env, ppo_runner_dict(train_cfg), log_dir=None, device=a.device)
    runner.load(run.checkpoint)
    alg, obs = runner.alg, env.get_observations()
    alg.train_mode()
    with torch.inference_mode():  # one rollout, as the runner collects it
        for _ in range(runner.cfg["num_steps_per_env"]):
            obs, rewards, dones, extras = env.step(alg.act(obs))
            alg.process_env_step(obs, rewards, dones, extras)
        alg.compute_returns(obs)
    batches = list(alg.storage.mini_batch_generator(alg.num_mini_batches, alg.num_learning_epochs))
    first = batches[: alg.num_mini_batches]  # one epoch's mini-batches: every sample once
    state = copy.deepcopy(alg.save())
    alg.schedule, alg.desired_kl = "fixed", None  # the learning rate stays what each row sets
    alg.storage.mini_batch_generator = lambda *args, **kwargs: iter(batches)  # the same batches for every row
    samples = a.num_envs * runner.cfg["num_steps_per_env"]
    print(f"{run.checkpoint}: {samples} samples per update, {alg.num_learning_epochs} epochs x "
          f"{alg.num_mini_batches} mini-batches, {a.device}")
    print("| learning rate | mean KL after the update | median | max |")
    print("|---:|---:|---:|---:|")
    for lr in a.lrs:
        alg.load(state, KEEP, True)
        alg.optimizer = type(alg.optimizer)([*alg.actor.parameters(), *alg.critic.parameters()], lr=lr)
        alg.learning_rate = lr
        alg.update()
        with torch.inference_mode():
            kls = []
            for b in first:
                alg.actor(b.observations, masks=b.masks, hidden_state=b.hidden_states[0], stochastic_output=True)
                kls.append(alg.actor.get_kl_divergence(b.old_distribution_params, alg.actor.output_distribution_params))
            kl = torch.cat(kls)
        print(f"| {lr:g} | {float(kl.mean()):.4f} | {float(kl.median()):.4f} | {float(kl.max()):.3f} |", flush=True)


if __name__ == "__main__":
    main()
