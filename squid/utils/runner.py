"""rsl-rl's OnPolicyRunner with atomic checkpoints and the env's resumable state (curriculum) in ``infos``."""

from __future__ import annotations

import copy
import math
import os
import time

import torch
from rsl_rl.runners import OnPolicyRunner


def atomic_torch_save(obj, path: str) -> None:
    """Write ``obj`` with torch.save to a temporary file, then rename it over ``path`` (never half-written)."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        torch.save(obj, tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


class TimeBudgetReached(Exception):
    """Raised after the iteration that used up ``max_time``; its checkpoint has been saved."""


class NonFiniteLoss(RuntimeError):
    """Raised when an update gave a NaN/inf loss or weights; the weights before it have been restored and saved."""


def all_finite(tensors) -> bool:
    """Return whether every tensor is finite everywhere (one host read)."""
    flags = [torch.isfinite(t).all() for t in tensors]
    return bool(torch.stack(flags).all()) if flags else True


class SquidOnPolicyRunner(OnPolicyRunner):
    """PPO runner whose checkpoints are written atomically and carry ``env.get_state()`` for resuming.

    Multi-process training follows torchrun's WORLD_SIZE/RANK/LOCAL_RANK as rsl-rl does (NCCL on CUDA); on the
    CPU it uses the gloo backend instead, so the distributed path can be tested without GPUs.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._updates_done = 0
        self._guard_updates()

    def _guard_updates(self) -> None:
        """Make a NaN/inf loss or weight stop the run with the last good weights saved, naming the iteration.

        rsl-rl checks the env's outputs for NaN, not the update: a diverged update would otherwise be trained on
        (and saved) until the next NaN observation stopped the run, losing everything since the last save.
        """
        update = self.alg.update

        def guarded_update():
            good = copy.deepcopy(self.alg.save())  # weights and optimizer before this update (small MLPs)
            loss = update()
            it = self.current_learning_iteration + (1 if self._updates_done else 0)
            bad = sorted(k for k, v in loss.items() if not math.isfinite(float(v)))
            params = [p for m in (self.alg.actor, self.alg.critic) for p in m.parameters()]
            if bad or not all_finite(params):
                self.alg.load(good, None, True)
                where = ""
                if self.logger.writer is not None and it > 0:
                    self.current_learning_iteration = it - 1
                    where = os.path.join(self.logger.log_dir, f"model_{it - 1}.pt")
                    self.save(where)
                    where = f"; the weights before it are saved in {where}"
                raise NonFiniteLoss(f"PPO update of iteration {it} gave a non-finite "
                                    f"{', '.join(bad) if bad else 'weight'}{where}")
            self._updates_done += 1
            return loss

        self.alg.update = guarded_update

    def set_time_budget(self, seconds: float | None) -> None:
        """Stop learning after the first iteration that ends past ``seconds`` of wall time, saving a checkpoint.

        For fixed-length machine leases: ``train.py --max_time 540`` always leaves a resumable checkpoint. The
        check wraps the logger's per-iteration call; distributed ranks stop together (the flag is all-reduced).
        """
        if not seconds:
            return
        deadline, log = time.time() + float(seconds), self.logger.log

        def log_and_check(*args, **kwargs):
            log(*args, **kwargs)
            late = torch.tensor([float(time.time() > deadline)], device=self.device)
            if self.is_distributed:
                torch.distributed.all_reduce(late, op=torch.distributed.ReduceOp.MAX)
            if late.item() > 0:
                if self.logger.writer is not None:
                    path = os.path.join(self.logger.log_dir, f"model_{self.current_learning_iteration}.pt")
                    self.save(path)
                    print(f"[train] time budget of {seconds:.0f} s used up: saved {path}")
                raise TimeBudgetReached(self.current_learning_iteration)

        self.logger.log = log_and_check

    def _configure_multi_gpu(self) -> None:
        """Set up torch.distributed: rsl-rl's NCCL path on CUDA, gloo with the same bookkeeping on the CPU."""
        if str(self.device) != "cpu" or int(os.getenv("WORLD_SIZE", "1")) <= 1:
            super()._configure_multi_gpu()
            return
        self.gpu_world_size = int(os.environ["WORLD_SIZE"])
        self.is_distributed = True
        self.gpu_local_rank = int(os.getenv("LOCAL_RANK", "0"))
        self.gpu_global_rank = int(os.getenv("RANK", "0"))
        self.cfg["multi_gpu"] = {"global_rank": self.gpu_global_rank, "local_rank": self.gpu_local_rank,
                                 "world_size": self.gpu_world_size}
        if not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend="gloo", rank=self.gpu_global_rank,
                                                 world_size=self.gpu_world_size)

    def save(self, path: str, infos: dict | None = None) -> None:
        """Save models, optimizer, iteration and env state to ``path`` atomically."""
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration
        env_state = self.env.get_state() if hasattr(self.env, "get_state") else None
        saved["infos"] = {**(infos or {}), "env_state": env_state}
        atomic_torch_save(saved, path)
        self.logger.save_model(path, self.current_learning_iteration)

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True, map_location: str | None = None):
        """Load a checkpoint, and restore the env's saved state when the env supports it.

        A small release checkpoint (``python -m squid.utils.release``: no optimizer state) resumes too, with a
        fresh Adam and the configured learning rate; rsl-rl's own load would fail on the missing key.
        """
        saved = torch.load(path, weights_only=True, map_location=map_location or self.device)
        if "optimizer_state_dict" not in saved:
            load_cfg = {**(load_cfg or {"actor": True, "critic": True, "iteration": True, "rnd": True}), "optimizer": False}
            print(f"[train] {path} holds no optimizer state (a release checkpoint): Adam starts fresh")
        if self.alg.load(saved, load_cfg, strict):
            # model_<N>.pt holds iteration N done: continue at N + 1 (rsl-rl's own load re-runs N), as DAgger does
            self.current_learning_iteration = int(saved["iter"]) + 1
        infos = saved.get("infos") or {}
        env_state = infos.get("env_state")
        if env_state is not None and hasattr(self.env, "set_state"):
            self.env.set_state(env_state)
        return infos
