"""rsl-rl's OnPolicyRunner on ``RunnerBase``: our loop (time budget, checkpoints with env state), guarded updates.

The rollout and update of ``learning_iteration`` are rsl-rl 5.5.1's ``OnPolicyRunner.learn`` body, step for step
(same calls in the same order, so a fixed seed gives the same run); the loop around it is ``RunnerBase.learn``.
Two of rsl-rl's per-step host reads are moved to the end of the rollout (``squid.rl.episode_log``): the NaN
check of the env's outputs and the logger's episode returns.
"""

from __future__ import annotations

import copy
import time

import torch
from rsl_rl.runners import OnPolicyRunner

from squid.rl.action_draw import ReadFreeGaussian
from squid.rl.base import NonFiniteLoss, RunnerBase, all_finite, init_distributed, non_finite_keys
from squid.rl.episode_log import NanWatch, SquidLogger
from squid.rl.ppo_update import PPOUpdate, unsupported

# what a resume loads by default; a release checkpoint (no optimizer state) turns "optimizer" off
LOAD_ALL = {"actor": True, "critic": True, "optimizer": True, "iteration": True, "rnd": True}


class SquidOnPolicyRunner(RunnerBase, OnPolicyRunner):
    """PPO runner whose checkpoints are written atomically and carry ``env.get_state()`` for resuming.

    Multi-process training follows torchrun's WORLD_SIZE/RANK/LOCAL_RANK as rsl-rl does (NCCL on CUDA); on the
    CPU it uses the gloo backend instead, so the distributed path can be tested without GPUs.
    """

    def __init__(self, env, train_cfg: dict, log_dir: str | None = None, device: str = "cpu") -> None:
        super().__init__(env, train_cfg, log_dir=log_dir, device=device)
        self.save_interval = int(self.cfg["save_interval"])
        self.exact_resume = bool(self.cfg.get("exact_resume", False))
        self._obs = None
        SquidLogger.adopt(self.logger)
        if self.cfg.get("read_free_draw", True):  # the rollout's action draw without a host read per step
            ReadFreeGaussian.adopt(self.alg.actor)
        self._nan_watch = NanWatch()
        self.fast_update = self._make_fast_update(self.cfg.get("update_graph", False))

    def _make_fast_update(self, wanted: bool) -> PPOUpdate | None:
        """Return the read-free PPO update (``squid.rl.ppo_update``; a CUDA graph on CUDA) when asked for
        (``train.runner.update_graph=True``) and the algorithm uses nothing it does not cover (else rsl-rl's)."""
        if not wanted:
            return None
        why = unsupported(self.alg)
        if why:
            print(f"[train] rsl-rl's own PPO update: the read-free one does not cover {why}")
            return None
        return PPOUpdate(self.alg)

    def _configure_multi_gpu(self) -> None:
        """Set rsl-rl's rank attributes from ``init_distributed`` (which also joins the process group)."""
        self.gpu_world_size, self.gpu_global_rank, self.gpu_local_rank = init_distributed(self.device)
        self.is_distributed = self.gpu_world_size > 1
        self.cfg["multi_gpu"] = {"global_rank": self.gpu_global_rank, "local_rank": self.gpu_local_rank,
                                 "world_size": self.gpu_world_size} if self.is_distributed else None

    # ------------------------------------------------------------------------------------------ loop
    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False,
              max_time: float | None = None, started: float | None = None) -> None:
        """Train ``num_learning_iterations`` PPO iterations (``max_time``, ``started``: see ``RunnerBase.learn``)."""
        super().learn(num_learning_iterations, max_time, started=started, init_at_random_ep_len=init_at_random_ep_len)

    def start_learning(self, init_at_random_ep_len: bool = False) -> None:
        """Randomise episode lengths (exploration) if asked, read the observations, sync the ranks' weights."""
        if init_at_random_ep_len:
            self.env.episode_length_buf = torch.randint_like(
                self.env.episode_length_buf, high=int(self.env.max_episode_length))
        self._obs = self.env.get_observations().to(self.device)
        self.alg.train_mode()  # switch to train mode (for dropout for example)
        if self.is_distributed:
            print(f"Synchronizing parameters for rank {self.gpu_global_rank}...")
            self.alg.broadcast_parameters()

    def learning_iteration(self, it: int, first: int, total: int) -> None:
        """Collect ``num_steps_per_env`` steps, update the actor-critic, log."""
        start, obs = time.time(), self._obs
        rnd = self.cfg["algorithm"].get("rnd_cfg")
        with torch.inference_mode():
            for _ in range(self.cfg["num_steps_per_env"]):
                actions = self.alg.act(obs)
                obs, rewards, dones, extras = self.env.step(actions.to(self.env.device))
                if self.cfg.get("check_for_nan", True):
                    self._nan_watch.add(obs, rewards, dones)
                obs, rewards, dones = (obs.to(self.device), rewards.to(self.device), dones.to(self.device))
                self.alg.process_env_step(obs, rewards, dones, extras)
                intrinsic_rewards = self.alg.intrinsic_rewards if rnd else None  # only for logging
                self.logger.process_env_step(rewards, dones, extras, intrinsic_rewards)
            self._nan_watch.check()  # before the update: a rollout with NaN is never learned from
            stop = time.time()
            collect_time, start = stop - start, stop
            self.alg.compute_returns(obs)
        self._obs = obs
        loss_dict = self.update(it)
        self.log_iteration(it, first, total, collect_time, time.time() - start, loss_dict)

    def log_iteration(self, it: int, first: int, total: int, collect_time: float, learn_time: float,
                      loss_dict: dict) -> None:
        """Write iteration ``it``'s losses, timings, learning rate and action std (rsl-rl's logger).
        ``MultiExpertRunner`` calls this for each learner after the shared rollout."""
        rnd = self.cfg["algorithm"].get("rnd_cfg")
        self.logger.log(it=it, start_it=first, total_it=total, collect_time=collect_time, learn_time=learn_time,
                        loss_dict=loss_dict, learning_rate=self.alg.learning_rate,
                        action_std=self.alg.get_policy().output_std, rnd_weight=self.alg.rnd.weight if rnd else None)

    def finish_learning(self) -> None:
        """Stop an external logging writer (W&B, Neptune), as rsl-rl does after its loop."""
        if self.logger.writer is not None:
            self.logger.stop_logging_writer()

    def update(self, it: int) -> dict:
        """Return the PPO update's losses of iteration ``it``; a non-finite loss or weight stops the run.

        rsl-rl checks the env's outputs for NaN, not the update; ``RunnerBase.checked_update`` saves the weights
        from before the update and names the iteration. ``MultiExpertRunner`` calls this for each learner.
        """

        def update():
            good = copy.deepcopy(self.alg.save())  # weights and optimizer before this update (small MLPs)
            loss = self.fast_update.update() if self.fast_update else self.alg.update()
            bad = non_finite_keys(loss)
            params = [p for m in (self.alg.actor, self.alg.critic) for p in m.parameters()]
            if bad or not all_finite(params):
                self.alg.load(good, None, True)
                raise NonFiniteLoss(f"PPO update gave a non-finite {', '.join(bad) if bad else 'weight'}")
            return loss

        return self.checked_update(it, update)

    # ------------------------------------------------------------------------------------------ checkpoints
    def checkpoint_state(self) -> dict:
        """Return rsl-rl's PPO state: actor, critic, optimizer (as a plain Adam writes it: see ``PPOUpdate.portable``)."""
        saved = self.alg.save()
        saved["optimizer_state_dict"] = PPOUpdate.portable(saved["optimizer_state_dict"])
        return saved

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True, map_location: str | None = None):
        """Load a checkpoint, and restore the env's saved state when the env supports it; return its infos.

        A small release checkpoint (``python -m squid.utils.release``: no optimizer state) resumes too, with a
        fresh Adam and the configured learning rate; rsl-rl's own load would fail on the missing key.
        """
        saved = self.read_checkpoint(path, map_location)
        load_cfg = dict(load_cfg or LOAD_ALL)
        if "optimizer_state_dict" not in saved:
            load_cfg["optimizer"] = False
            print(f"[train] {path} holds no optimizer state (a release checkpoint): Adam starts fresh")
        if not self.alg.load(saved, load_cfg, strict):
            saved = {**saved, "iter": self.current_learning_iteration - 1}  # the iteration count stays
        return self.resume_from(saved)
