"""Thin DAgger runner: owns the rollout loop, logging, checkpoints and export; the algorithm does the rest."""

from __future__ import annotations

import os
import time

import torch
from rsl_rl.utils.logger import Logger

import squid
from squid.distill.dagger import DAgger
from squid.distill.export import export_student
from squid.distill.student import make_student
from squid.distill.teacher_runs import TeacherSpec
from squid.distill.teachers import MultiTeacher, build_multi_teacher
from squid.tunnels import TUNNEL_CLASSES
from squid.utils.runner import NonFiniteLoss, atomic_torch_save


class DAggerRunner:
    """Distill the tunnel-class teachers into the depth student with DAgger on a VecEnv.

    Args:
        env: rsl-rl VecEnv giving the ``student``, depth, ``tunnel_class`` and teacher observation groups.
        cfg: a ``SquidStudentCfg`` instance.
        teachers: the teachers' specs (loaded and checked against ``env``) or a ready ``MultiTeacher``.
        log_dir: run folder for tensorboard, checkpoints and exports; None disables all writing.
        device: learner device.
    """

    def __init__(self, env, cfg, teachers: list[TeacherSpec] | MultiTeacher, log_dir: str | None = None,
                 device: str = "cpu") -> None:
        self.env, self.cfg, self.device = env, cfg, torch.device(device)
        self.world_size, self.rank = self._configure_distributed()
        self.log_dir = log_dir if self.rank == 0 else None  # only rank 0 logs, saves and exports
        # under torchrun the CLI (--distributed) has already added the rank to the seed: ranks draw other data
        seed = int(cfg.seed)
        torch.manual_seed(seed)
        obs = env.get_observations().to(self.device)
        proprio_dim, depth_shape = self._check_obs(obs)
        self.teacher_specs = teachers if isinstance(teachers, list) else []
        teacher = teachers if isinstance(teachers, MultiTeacher) else build_multi_teacher(
            teachers, obs, env.num_actions, self.device)
        student = make_student(cfg.student, proprio_dim, depth_shape, env.num_actions)
        self.alg = DAgger(student, teacher, env.num_envs, cfg, self.device, seed)
        self.alg.broadcast_parameters()
        self.current_learning_iteration = 0  # the next iteration to run
        logger_cfg = {"num_steps_per_env": int(cfg.runner.num_steps_per_env), "algorithm": {},
                      "logger": cfg.runner.logger, "run_name": cfg.runner.run_name}
        self.logger = Logger(self.log_dir, logger_cfg, env.cfg, env.num_envs, self.world_size > 1, self.world_size,
                             self.rank, str(self.device))
        self.logger.git_status_repos.append(squid.__file__)
        self._writer_ready = False
        self._episode_length = torch.zeros(env.num_envs, device=self.device)
        self._class_episodes = torch.zeros(2, len(TUNNEL_CLASSES), device=self.device)  # length sums, counts

    def _configure_distributed(self) -> tuple[int, int]:
        """Join torchrun's process group (NCCL on CUDA, gloo on the CPU) and return (world size, rank)."""
        world_size = int(os.getenv("WORLD_SIZE", "1"))
        if world_size > 1 and not torch.distributed.is_initialized():
            backend = "nccl" if self.device.type == "cuda" else "gloo"
            torch.distributed.init_process_group(backend=backend, rank=int(os.environ["RANK"]), world_size=world_size)
        if torch.distributed.is_initialized():
            return torch.distributed.get_world_size(), torch.distributed.get_rank()
        return 1, 0

    def _check_obs(self, obs) -> tuple[int, tuple[int, int, int]]:
        """Return (proprio dim, depth (C, H, W)) after checking the env gives the student's groups."""
        o = self.cfg.obs
        for group in [*o.student_groups, o.class_group]:
            if group not in obs.keys():
                raise ValueError(f"the env gives no '{group}' observation group (it gives {sorted(obs.keys())})")
        if o.depth_group not in obs.keys():
            raise ValueError(f"the env gives no '{o.depth_group}' group: enable the depth camera in its env cfg")
        depth = obs[o.depth_group]
        if depth.ndim != 4:
            raise ValueError(f"'{o.depth_group}' must be (N, C, H, W), got {tuple(depth.shape)}")
        return sum(obs[g].shape[-1] for g in o.student_groups), tuple(depth.shape[1:])

    def learn(self, num_learning_iterations: int, max_time: float | None = None) -> None:
        """Run ``num_learning_iterations`` DAgger iterations: collect, aggregate, update, log, save.

        ``max_time`` [s]: stop after the first iteration that ends past it, saving that iteration's checkpoint.
        """
        deadline = time.time() + float(max_time) if max_time else None
        if not self._writer_ready:
            self.logger.init_logging_writer()
            self._writer_ready = True
        obs = self.env.get_observations().to(self.device)
        self.alg.train_mode()
        start = self.current_learning_iteration
        total = start + int(num_learning_iterations)
        r, class_group = self.cfg.runner, self.cfg.obs.class_group
        for it in range(start, total):
            t0 = time.time()
            self.alg.set_iteration(it)
            with torch.inference_mode():
                for _ in range(int(r.num_steps_per_env)):
                    tunnel_class = obs[class_group].reshape(-1).long()  # the class the episode ran in
                    actions = self.alg.act(obs)
                    obs, rewards, dones, extras = self.env.step(actions.to(self.env.device))
                    obs, rewards, dones = obs.to(self.device), rewards.to(self.device), dones.to(self.device)
                    self.alg.process_env_step(obs, rewards, dones, extras)
                    self.logger.process_env_step(rewards, dones, extras)
                    self._track_episodes(dones, tunnel_class)
            t1 = time.time()
            try:
                stats = self.alg.update()
            except NonFiniteLoss as err:  # the student before the update is restored: save it as the last good one
                where = ""
                if self.log_dir is not None and it > 0:
                    where = os.path.join(self.log_dir, f"model_{it - 1}.pt")
                    self.save(where)
                raise NonFiniteLoss(f"iteration {it}: {err}" + (f", saved in {where}" if where else "")) from None
            t2 = time.time()
            self.current_learning_iteration = it + 1
            self._log(it, start, total, t1 - t0, t2 - t1, stats)
            late = deadline is not None and self._past(deadline)
            if self.log_dir is not None and (it % int(r.save_interval) == 0 or it == total - 1 or late):
                self.save(os.path.join(self.log_dir, f"model_{it}.pt"))
            if late:
                print(f"[distill] time budget of {max_time:.0f} s used up after iteration {it}")
                break
        if self.log_dir is not None and r.export_on_finish:
            report = self.export(os.path.join(self.log_dir, "exported"))
            print(f"[distill] exported student, max error over {report['check_steps']} steps: {report['max_error']}")

    def _past(self, deadline: float) -> bool:
        """Return whether ``deadline`` has passed, on every rank alike (the flag is all-reduced)."""
        late = torch.tensor([float(time.time() > deadline)], device=self.device)
        if self.world_size > 1:
            torch.distributed.all_reduce(late, op=torch.distributed.ReduceOp.MAX)
        return bool(late.item() > 0)

    def _track_episodes(self, dones: torch.Tensor, tunnel_class: torch.Tensor) -> None:
        """Accumulate finished episodes' lengths per tunnel class (no host sync)."""
        self._episode_length += 1
        done = dones.reshape(-1).bool()
        self._class_episodes[0].index_add_(0, tunnel_class, self._episode_length * done)
        self._class_episodes[1].index_add_(0, tunnel_class, done.float())
        self._episode_length.masked_fill_(done, 0.0)

    def _log(self, it: int, start: int, total: int, collect_time: float, learn_time: float, stats: dict) -> None:
        """Write DAgger's scalars next to rsl-rl's (loss and action error per class, beta, buffer, episodes)."""
        writer = self.logger.writer
        lengths, counts = self._class_episodes.cpu()
        if writer is not None:
            writer.add_scalar("DAgger/beta", self.alg.beta, it)
            for k, name in enumerate(TUNNEL_CLASSES):
                writer.add_scalar(f"DAgger/buffer_chunks/{name}", self.alg.buffer.class_size[k], it)
                if counts[k] > 0:
                    writer.add_scalar(f"Tunnel/{name}/episode_length", float(lengths[k] / counts[k]), it)
                    writer.add_scalar(f"Tunnel/{name}/episodes", float(counts[k]), it)
        self._class_episodes.zero_()
        lr = self.alg.optimizer.param_groups[0]["lr"]
        # the student is deterministic: its action std is 0 (rsl-rl's logger expects one)
        self.logger.log(it, start, total, collect_time, learn_time, stats, lr, torch.zeros(1), None)
        if writer is not None:
            sizes = ", ".join(f"{n} {s}" for n, s in zip(TUNNEL_CLASSES, self.alg.buffer.class_size))
            print(f"{'DAgger beta:':>40} {self.alg.beta:.3f}\n{'Buffer chunks:':>40} {sizes}")

    def save(self, path: str, infos: dict | None = None) -> None:
        """Write the student, optimiser, iteration, env state and teacher list to ``path`` atomically."""
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration - 1  # the last completed iteration, as in model_<it>.pt
        env_state = self.env.get_state() if hasattr(self.env, "get_state") else None
        teachers = [{"tunnel_class": s.tunnel_class, "checkpoint": s.checkpoint, "task": s.task}
                    for s in self.teacher_specs]
        saved["infos"] = {**(infos or {}), "env_state": env_state, "teachers": teachers}
        atomic_torch_save(saved, path)
        self.logger.save_model(path, saved["iter"])

    def load(self, path: str, load_optimizer: bool = True) -> dict:
        """Restore a checkpoint written by ``save`` and continue after its iteration; return its infos."""
        saved = torch.load(path, map_location=self.device, weights_only=True)
        self.alg.load(saved, load_optimizer=load_optimizer)
        self.alg.broadcast_parameters()
        self.current_learning_iteration = int(saved["iter"]) + 1
        env_state = (saved.get("infos") or {}).get("env_state")
        if env_state is not None and hasattr(self.env, "set_state"):
            self.env.set_state(env_state)
        return saved.get("infos") or {}

    def export(self, path: str) -> dict:
        """Export the student (TorchScript + ONNX with explicit GRU state) to ``path`` and check it over 50 steps."""
        return export_student(self.alg.student, path)
