"""Thin DAgger runner on ``RunnerBase`` (loop, time budget, checkpoints with env state, torchrun set-up): it owns
the rollout, the DAgger scalars and the export; the algorithm does the rest."""

from __future__ import annotations

import os
import time

import torch
from rsl_rl.utils.logger import Logger

import squid
from squid.distill.dagger import MONITOR_NAMES, DAgger
from squid.distill.export import export_student
from squid.distill.student import make_student
from squid.distill.teacher_runs import TeacherSpec
from squid.distill.teachers import MultiTeacher, build_multi_teacher
from squid.rl.base import RunnerBase, init_distributed
from squid.rl.episode_log import SquidLogger
from squid.tunnels import TUNNEL_CLASSES


MONITOR_WINDOW = 10  # [iterations] the monitor envs' success rates are logged over this many iterations


class DAggerRunner(RunnerBase):
    """Distill the tunnel-class teachers into the depth student with DAgger on a VecEnv.

    Args:
        env: rsl-rl VecEnv giving the ``student``, depth, ``tunnel_class`` and teacher observation groups.
        cfg: a ``SquidStudentCfg`` instance.
        teachers: the teachers' specs (loaded and checked against ``env``) or a ready ``MultiTeacher``.
        log_dir: run folder for tensorboard, checkpoints and exports; None disables all writing.
        device: learner device.
    """

    tag = "distill"

    def __init__(self, env, cfg, teachers: list[TeacherSpec] | MultiTeacher, log_dir: str | None = None,
                 device: str = "cpu") -> None:
        self.env, self.cfg, self.device = env, cfg, torch.device(device)
        self.world_size, self.rank, _ = init_distributed(self.device)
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
        self.save_interval = int(cfg.runner.save_interval)
        self.exact_resume = bool(getattr(cfg.runner, "exact_resume", False))
        logger_cfg = {"num_steps_per_env": int(cfg.runner.num_steps_per_env), "algorithm": {},
                      "logger": cfg.runner.logger, "run_name": cfg.runner.run_name}
        self.logger = SquidLogger.adopt(Logger(self.log_dir, logger_cfg, env.cfg, env.num_envs, self.world_size > 1,
                                               self.world_size, self.rank, str(self.device)))
        self.logger.git_status_repos.append(squid.__file__)
        self._episode_length = torch.zeros(env.num_envs, device=self.device)
        self._class_episodes = torch.zeros(2, len(TUNNEL_CLASSES), device=self.device)  # length sums, counts
        # monitor envs (student alone, teacher alone): episodes, successes and band sums per class over the last
        # MONITOR_WINDOW iterations (a few episodes end per iteration and group)
        self._monitor = torch.zeros(MONITOR_WINDOW, len(MONITOR_NAMES), len(TUNNEL_CLASSES), 3, device=self.device)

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

    def learn(self, num_learning_iterations: int, max_time: float | None = None, started: float | None = None) -> None:
        """Run ``num_learning_iterations`` DAgger iterations: collect, aggregate, update, log, save.

        ``max_time`` [s]: stop after the first iteration that ends past it (counted from ``started``, the command's
        start, or from now), saving that iteration's checkpoint.
        """
        super().learn(num_learning_iterations, max_time, started=started)

    def start_learning(self) -> None:
        """Read the observations and put the student in training mode."""
        self._obs = self.env.get_observations().to(self.device)
        self.alg.train_mode()

    def learning_iteration(self, it: int, first: int, total: int) -> None:
        """Collect ``num_steps_per_env`` steps with the student (beta-mixed with the teachers), update, log."""
        t0, obs = time.time(), self._obs
        class_group = self.cfg.obs.class_group
        self.alg.set_iteration(it)
        with torch.inference_mode():
            for _ in range(int(self.cfg.runner.num_steps_per_env)):
                tunnel_class = obs[class_group].reshape(-1).long()  # the class the episode ran in
                actions = self.alg.act(obs)
                obs, rewards, dones, extras = self.env.step(actions.to(self.env.device))
                obs, rewards, dones = obs.to(self.device), rewards.to(self.device), dones.to(self.device)
                self.alg.process_env_step(obs, rewards, dones, extras)
                self.logger.process_env_step(rewards, dones, extras)
                self._track_episodes(dones, tunnel_class)
                self._track_monitors(it, dones, tunnel_class)
        self._obs = obs
        t1 = time.time()
        stats = self.checked_update(it, self.alg.update)  # the student before a diverged update is restored
        self._log(it, first, total, t1 - t0, time.time() - t1, stats)

    def finish_learning(self) -> None:
        """Export the student when the config asks for it (``runner.export_on_finish``)."""
        if self.log_dir is not None and self.cfg.runner.export_on_finish:
            report = self.export(os.path.join(self.log_dir, "exported"))
            print(f"[distill] exported student, max error over {report['check_steps']} steps: {report['max_error']}")

    def _track_episodes(self, dones: torch.Tensor, tunnel_class: torch.Tensor) -> None:
        """Accumulate finished episodes' lengths per tunnel class (no host sync)."""
        self._episode_length += 1
        done = dones.reshape(-1).bool()
        self._class_episodes[0].index_add_(0, tunnel_class, self._episode_length * done)
        self._class_episodes[1].index_add_(0, tunnel_class, done.float())
        self._episode_length.masked_fill_(done, 0.0)

    def _track_monitors(self, it: int, dones: torch.Tensor, tunnel_class: torch.Tensor) -> None:
        """Count the finished episodes of the monitor envs and their successes per class (no host sync).

        Needs a tunnel env (its ``metrics`` hold each env's last finished episode); other envs log no monitors.
        """
        metrics, group = getattr(self.env, "metrics", None), self.alg.monitor_group
        if metrics is None:
            return
        done = dones.reshape(-1).bool().to(self.device) & (group >= 0)
        slot = self._monitor[it % MONITOR_WINDOW].view(-1, 3)  # (group x class, [episodes, successes, bands])
        index = group.clamp(min=0) * len(TUNNEL_CLASSES) + tunnel_class
        figures = torch.stack([torch.ones_like(done, dtype=torch.float32),
                               metrics.last["success"].to(self.device).float(),
                               metrics.last_band.to(self.device).float()], dim=-1)
        slot.index_add_(0, index, figures * done.unsqueeze(-1))

    def monitor_success(self) -> dict[str, float]:
        """Return the monitor envs' success rate and mean band index per class over the last MONITOR_WINDOW
        iterations, e.g. ``circle/student_success`` (classes and groups without a finished episode left out)."""
        total = self._monitor.sum(dim=0).cpu()  # (2, C, 3)
        out = {}
        for g, who in enumerate(MONITOR_NAMES):
            for k, name in enumerate(TUNNEL_CLASSES):
                episodes, successes, bands = total[g, k].tolist()
                if episodes > 0:
                    out[f"{name}/{who}_success"] = successes / episodes
                    out[f"{name}/{who}_band"] = bands / episodes
                    out[f"{name}/{who}_episodes"] = episodes
        return out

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
        monitors = self.monitor_success()
        self._monitor[(it + 1) % MONITOR_WINDOW].zero_()  # the slot the next iteration fills
        if writer is not None:
            for key, value in monitors.items():
                writer.add_scalar(f"DAgger/{key}", value, it)
        lr = self.alg.optimizer.param_groups[0]["lr"]
        # the student is deterministic: its action std is 0 (rsl-rl's logger expects one)
        self.logger.log(it, start, total, collect_time, learn_time, stats, lr, torch.zeros(1), None)
        if writer is not None:
            sizes = ", ".join(f"{n} {s}" for n, s in zip(TUNNEL_CLASSES, self.alg.buffer.class_size))
            print(f"{'DAgger beta:':>40} {self.alg.beta:.3f}\n{'Buffer chunks:':>40} {sizes}")
            pairs = [f"{n} {monitors[f'{n}/student_success']:.2f}/{monitors[f'{n}/teacher_success']:.2f}"
                     for n in TUNNEL_CLASSES if f"{n}/student_success" in monitors and f"{n}/teacher_success" in monitors]
            if pairs:
                print(f"{'Success student/teacher:':>40} {', '.join(pairs)} (last {MONITOR_WINDOW} iterations)")

    def checkpoint_state(self) -> dict:
        """Return the student's, the optimiser's and beta's state."""
        return self.alg.save()

    def checkpoint_infos(self, exact: bool = False) -> dict:
        """Add the teacher list (a checkpoint says which experts labelled it) and, with the env's exact state,
        the student's per-env GRU state."""
        teachers = [{"tunnel_class": s.tunnel_class, "checkpoint": s.checkpoint, "task": s.task}
                    for s in self.teacher_specs]
        infos = {**super().checkpoint_infos(exact), "teachers": teachers}
        if exact:
            infos["exact_alg_state"] = {"hidden": self.alg.hidden.detach().cpu()}
        return infos

    def alg_rng_state(self) -> dict:
        """Return DAgger's generators (beta coin flips, buffer sampling, depth augmentation)."""
        return self.alg.rng_state()

    def set_alg_rng_state(self, state: dict) -> None:
        """Restore ``alg_rng_state``."""
        self.alg.set_rng_state(state)

    def load(self, path: str, load_optimizer: bool = True) -> dict:
        """Restore a checkpoint written by ``save`` and continue after its iteration; return its infos.

        The aggregated buffer is not in checkpoints (~5 GB at the default capacity): it refills over the next
        iterations, so a resume is not bit for bit even when the env's state is (docs/TRAINING.md).
        """
        saved = self.read_checkpoint(path)
        self.alg.load(saved, load_optimizer=load_optimizer)
        self.alg.broadcast_parameters()
        infos = self.resume_from(saved)
        hidden = (infos.get("exact_alg_state") or {}).get("hidden")
        if self.resumed_exactly and hidden is not None and hidden.shape == self.alg.hidden.shape:
            self.alg.hidden = hidden.to(self.device)  # the envs continue their episodes: so does the GRU
        return infos

    def export(self, path: str) -> dict:
        """Export the student (TorchScript + ONNX with explicit GRU state) to ``path`` and check it over 50 steps."""
        return export_student(self.alg.student, path)
