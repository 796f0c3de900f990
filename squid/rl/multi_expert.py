"""Every tunnel expert in one process: one simulation whose columns hold the four classes, one PPO learner per class.

On the GPU the env step is launch-bound: four training processes side by side each launch the same few hundred
small kernels per step for their own 2-4 k worlds. One env of 4 x N worlds launches them once. Each learner is an
ordinary ``SquidOnPolicyRunner`` (its own actor-critic, optimizer, logger and run folder, checkpoints and
``config.json`` exactly as ``train.py --task=squid_<class>`` writes them) that sees only its class's envs
through a ``ClassView``; ``MultiExpertRunner`` owns the shared rollout loop.
"""

from __future__ import annotations

import copy
import os
import time

import torch

from squid.rl.base import Deadline
from squid.rl.config import ppo_runner_dict
from squid.rl.runner import SquidOnPolicyRunner
from squid.runs.config import restore_run_config, save_run_config
from squid.runs.folders import discard_run_without_checkpoint, find_checkpoint, find_run, new_run_dir
from squid.tunnels import TUNNEL_CLASSES
from squid.utils.helpers import apply_args


class ClassView:
    """The VecEnv face of one tunnel class's envs inside a shared ``TunnelRobot`` (what a learner needs of an env).

    Args:
        env: the shared env (its columns cycle over ``classes``).
        tunnel_class: this view's class name.
        classes: the shared env's ``tunnel.tunnel_classes`` (column j holds class ``classes[j % len(classes)]``).
        cfg: the class's own env config (what its run folder records).
    """

    def __init__(self, env, tunnel_class: str, classes: list[str], cfg) -> None:
        self.env, self.cfg, self.tunnel_class = env, cfg, tunnel_class
        self.num_classes, self.slot = len(classes), list(classes).index(tunnel_class)
        mask = env.tunnel_class == TUNNEL_CLASSES.index(tunnel_class)  # fixed per env: a column keeps its class
        self.idx = torch.nonzero(mask).squeeze(-1)
        if self.idx.numel() == 0:
            raise ValueError(f"no env of the shared grid holds tunnel class '{tunnel_class}'")
        self.num_envs, self.num_actions = int(self.idx.numel()), env.num_actions
        self.device, self.max_episode_length = env.device, env.max_episode_length
        self.pending_state = None

    def get_observations(self):
        """Return this class's rows of the shared env's observation groups."""
        return self.env.obs_buf[self.idx]

    def get_state(self) -> dict:
        """Return the curriculum state as a single-class env of this class would save it (its own column numbers)."""
        return {"levels": self.env.levels[self.idx].cpu(), "cols": (self.env.cols[self.idx] // self.num_classes).cpu()}

    def set_state(self, state: dict) -> None:
        """Keep a loaded checkpoint's curriculum state; ``MultiExpertRunner`` applies all classes' at once."""
        self.pending_state = state


class MultiExpertRunner:
    """Train one PPO expert per tunnel class on one shared env.

    Args:
        env: a ``TunnelRobot`` whose grid columns cycle over ``classes``.
        classes: the tunnel classes, one learner each.
        runner_cfgs: per class, the rsl-rl runner dict (``squid.rl.config.ppo_runner_dict``).
        env_cfgs: per class, the class's own env config (recorded by its logger).
        log_dirs: per class, its run folder (None: nothing is written).
        device: learner device.
    """

    def __init__(self, env, classes: list[str], runner_cfgs: dict, env_cfgs: dict, log_dirs: dict,
                 device: str = "cpu") -> None:
        self.env, self.classes = env, list(classes)
        self.views = {c: ClassView(env, c, self.classes, env_cfgs[c]) for c in self.classes}
        self.learners = {c: SquidOnPolicyRunner(self.views[c], runner_cfgs[c], log_dir=log_dirs.get(c), device=device)
                         for c in self.classes}
        self.num_steps = int(next(iter(runner_cfgs.values()))["num_steps_per_env"])
        if any(int(cfg["num_steps_per_env"]) != self.num_steps for cfg in runner_cfgs.values()):
            raise ValueError("every class's runner.num_steps_per_env must be the same (one shared rollout)")

    # ------------------------------------------------------------------------------------------ checkpoints
    def load(self, paths: dict) -> None:
        """Load each class's checkpoint, then put every env back on the curriculum row its class's checkpoint saved."""
        for c, path in paths.items():
            self.learners[c].load(path)
        levels, cols = self.env.levels.clone().cpu(), self.env.cols.clone().cpu()
        restored = False
        for c, view in self.views.items():
            state, view.pending_state = view.pending_state, None
            if not state:
                continue
            pick = torch.arange(view.num_envs) % len(state["levels"])  # another env count: env i takes i mod n
            levels[view.idx.cpu()] = torch.as_tensor(state["levels"]).cpu()[pick]
            restored = True
        if restored:  # the env's own restore: rows only, clamped to the grid, each env on its own column
            self.env.set_state({"levels": levels, "cols": cols})

    # ------------------------------------------------------------------------------------------ loop
    def _episode_extras(self, view: ClassView, extras: dict) -> dict:
        """Return this class's share of the step's extras: its time-outs and episode means over its own envs."""
        idx, env = view.idx, self.env
        episode = env.episode_means(idx)
        tag = f"tunnel/{view.tunnel_class}/"
        episode.update({k: v for k, v in extras.get("episode", {}).items() if k.startswith(tag)})
        episode["tunnel/mean_level"] = env.levels[idx].float().mean()
        return {"time_outs": extras["time_outs"][idx], "episode": episode}

    def learn(self, num_learning_iterations: int, max_time: float | None = None,
              init_at_random_ep_len: bool = True, started: float | None = None) -> None:
        """Run the shared rollout and each class's PPO update ``num_learning_iterations`` times.

        ``max_time`` [s]: stop after the first iteration that ends past it (counted from ``started``, the command's
        start, or from now), saving every learner's checkpoint.
        """
        env, learners = self.env, self.learners
        deadline = Deadline(max_time, env.device, since=started)
        if init_at_random_ep_len:
            env.episode_length_buf = torch.randint_like(env.episode_length_buf, high=int(env.max_episode_length))
        for r in learners.values():
            r.alg.train_mode()
            r.logger.init_logging_writer()
        start = {c: r.current_learning_iteration for c, r in learners.items()}
        obs = env.get_observations().to(env.device)
        actions = torch.zeros(env.num_envs, env.num_actions, device=env.device)
        for k in range(int(num_learning_iterations)):
            t0 = time.time()
            with torch.inference_mode():
                for _ in range(self.num_steps):
                    for c, r in learners.items():
                        actions[self.views[c].idx] = r.alg.act(obs[self.views[c].idx])
                    obs, rewards, dones, extras = env.step(actions)
                    for c, r in learners.items():
                        idx = self.views[c].idx
                        part = self._episode_extras(self.views[c], extras)
                        r.alg.process_env_step(obs[idx], rewards[idx], dones[idx], part)
                        r.logger.process_env_step(rewards[idx], dones[idx], part)
                for c, r in learners.items():
                    r.alg.compute_returns(obs[self.views[c].idx])
            collect = time.time() - t0
            late = deadline.passed()
            for c, r in learners.items():
                t1 = time.time()
                it = start[c] + k
                loss = r.update(it)
                r.current_learning_iteration = it + 1  # the next iteration: model_<it>.pt holds it done
                r.log_iteration(it, start[c], start[c] + int(num_learning_iterations), collect, time.time() - t1, loss)
                last = k == int(num_learning_iterations) - 1
                if r.writes and (it % int(r.save_interval) == 0 or last or late):
                    r.save(r.checkpoint_path(it))
            if late:
                print(f"[train] time budget of {deadline.seconds:.0f} s used up after iteration "
                      f"{start[self.classes[0]] + k}")
                break
        for r in learners.values():
            r.finish_learning()


def class_configs(shared_env_cfg, tunnel_class: str):
    """Return the env config a class's run records: the shared one narrowed to that class's envs and columns."""
    cfg = copy.deepcopy(shared_env_cfg)
    k = len(shared_env_cfg.tunnel.tunnel_classes)
    cfg.tunnel.tunnel_classes = [tunnel_class]
    cfg.env.num_envs = int(shared_env_cfg.env.num_envs) // k
    cfg.tunnel.num_cols = max(int(shared_env_cfg.tunnel.num_cols) // k, 1)
    return cfg


def train_experts(args) -> list[str]:
    """``train.py --task=squid_experts``: every class's expert in one process; return the run folders.

    The shared env takes ``squid_experts``' config and the CLI (``--num_envs`` counts all classes' envs). Each
    class trains with the PPO config of ``squid_<class>`` (with ``--resume``: that of its latest run) and the
    CLI's ``train.`` overrides, and writes ``logs/squid_<class>/<date>/`` as its own ``train.py`` run would.
    ``squid_experts_<ablation>`` (Table IV) trains ``squid_<class>_<ablation>`` the same way.
    """
    from squid.envs import task_registry

    if getattr(args, "distributed", False) or getattr(args, "load_run", None) not in (None, -1, "-1"):
        raise ValueError("--task=squid_experts takes neither --distributed nor --load_run (each class resumes its "
                         "latest run)")
    env_cfg, train_cfg = task_registry.get_cfgs(args.task)
    apply_args(env_cfg, train_cfg, args)
    classes = list(env_cfg.tunnel.tunnel_classes)
    if int(env_cfg.env.num_envs) % len(classes) or int(env_cfg.tunnel.num_cols) % len(classes):
        raise ValueError(f"env.num_envs={env_cfg.env.num_envs} and tunnel.num_cols={env_cfg.tunnel.num_cols} must be "
                         f"multiples of the {len(classes)} tunnel classes")
    train_cfgs, resume_paths = {}, {}
    class_args = copy.copy(args)
    class_args.num_envs = int(env_cfg.env.num_envs) // len(classes)
    class_args.overrides = [o for o in args.overrides if o.startswith("train.")]
    suffix = args.task[len("squid_experts"):]  # "" or "_<ablation>"
    for c in classes:
        task = f"squid_{c}{suffix}"
        e_cfg, t_cfg = task_registry.get_cfgs(task)
        if train_cfg.runner.resume:
            run = find_run(t_cfg.runner.experiment_name, -1)
            resume_paths[c] = find_checkpoint(run, -1)
            restore_run_config(e_cfg, t_cfg, run, task)
        apply_args(e_cfg, t_cfg, class_args)
        t_cfg.runner.resumed_from = resume_paths.get(c, "")
        if args.max_iterations is None:
            t_cfg.runner.max_iterations = train_cfg.runner.max_iterations
        train_cfgs[c] = t_cfg
    from squid.envs.squid.tunnel_robot import TunnelRobot

    env = TunnelRobot(env_cfg)
    env_cfgs = {c: class_configs(env_cfg, c) for c in classes}
    log_dirs = {}
    for c in classes:
        log_dirs[c] = new_run_dir(train_cfgs[c].runner.experiment_name, train_cfgs[c].runner.run_name)
        save_run_config(log_dirs[c], f"squid_{c}{suffix}", env_cfgs[c], train_cfgs[c])
    runner_cfgs = {c: ppo_runner_dict(train_cfgs[c]) for c in classes}
    try:
        runner = MultiExpertRunner(env, classes, runner_cfgs, env_cfgs, log_dirs, device=str(env.device))
        if resume_paths:
            runner.load(resume_paths)
            print("[train] resumed " + ", ".join(f"{c} from {p}" for c, p in resume_paths.items()))
        print(f"[train] {len(classes)} experts in one process: {env.num_envs} envs on {env.device}; runs: "
              + ", ".join(log_dirs.values()))
        runner.learn(int(train_cfg.runner.max_iterations), max_time=getattr(args, "max_time", None),
                     started=getattr(args, "started", None))
    except BaseException:
        for d in log_dirs.values():  # a start that failed leaves no config-only run folders behind
            discard_run_without_checkpoint(d)
        raise
    return [os.path.abspath(d) for d in log_dirs.values()]
