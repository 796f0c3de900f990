"""What the PPO runner and the DAgger runner share: torchrun set-up, the wall-time budget, the iteration loop,
and checkpoints that carry the env's state.

``RunnerBase.learn`` runs ``learning_iteration(it)`` (the subclass's rollout, update and log) for each
iteration, saves ``model_<it>.pt`` every ``save_interval`` iterations, after the last one and after the first
iteration that ends past the time budget, and stops there. ``current_learning_iteration`` is always the next
iteration to run: a checkpoint ``model_<N>.pt`` holds iteration N done, and a resume from it starts at N + 1.

Every checkpoint holds the generators' states (torch CPU and CUDA, numpy, python, the env's and the
algorithm's own). The last checkpoint of a ``learn`` call (the last iteration, or the one that used up the time
budget: what ``--resume`` picks up) also holds the env's exact state when ``exact_resume`` is on
(``train.runner.exact_resume=True``), so that a resume continues bit for bit (docs/TRAINING.md, "What a resume
restores"); the interval checkpoints leave it out to stay small.
"""

from __future__ import annotations

import math
import os
import time

import torch

from squid.utils.checkpoint import atomic_torch_save, rng_states, set_rng_states, states_on_cpu


class NonFiniteLoss(RuntimeError):
    """Raised when an update gave a NaN/inf loss or weights; the weights before it have been restored and saved."""


def all_finite(tensors) -> bool:
    """Return whether every tensor is finite everywhere (one host read)."""
    flags = [torch.isfinite(t).all() for t in tensors]
    return bool(torch.stack(flags).all()) if flags else True


def non_finite_keys(losses: dict) -> list[str]:
    """Return the names of the losses that are NaN or infinite, sorted."""
    return sorted(k for k, v in losses.items() if not math.isfinite(float(v)))


def distributed() -> bool:
    """Return whether this process is one of several torch.distributed ranks."""
    return torch.distributed.is_initialized() and torch.distributed.get_world_size() > 1


def init_distributed(device) -> tuple[int, int, int]:
    """Join torchrun's process group (NCCL on CUDA, gloo on the CPU) once; return (world size, rank, local rank).

    torchrun's WORLD_SIZE/RANK/LOCAL_RANK say whether and as which rank to join; without them (or with a group
    that a test set up itself) nothing is initialised here. The gloo backend lets the distributed path be tested
    without GPUs. On CUDA each process drives the GPU of its local rank, as rsl-rl expects.
    """
    device = torch.device(device)
    world, local = int(os.getenv("WORLD_SIZE", "1")), int(os.getenv("LOCAL_RANK", "0"))
    if world > 1 and not torch.distributed.is_initialized():
        if device.type == "cuda":
            if device != torch.device(f"cuda:{local}"):
                raise ValueError(f"device '{device}' does not match the GPU of local rank {local} (cuda:{local})")
            torch.cuda.set_device(local)
        backend = "nccl" if device.type == "cuda" else "gloo"
        torch.distributed.init_process_group(backend=backend, rank=int(os.environ["RANK"]), world_size=world)
    if torch.distributed.is_initialized():
        return torch.distributed.get_world_size(), torch.distributed.get_rank(), local
    return 1, 0, 0


class Deadline:
    """A wall-time budget (``--max_time`` [s], for fixed-length machine leases); None or 0 means none.

    ``passed()`` is all-reduced under torch.distributed, so that every rank stops after the same iteration.
    """

    def __init__(self, seconds: float | None, device, since: float | None = None) -> None:
        """``since``: the wall time (``time.time()``) the budget counts from, e.g. the command's start, so that the
        env build comes out of it (default: now)."""
        self.seconds = float(seconds) if seconds else None
        start = time.time() if since is None else float(since)
        self.at = start + self.seconds if self.seconds else None
        self.device = device

    def passed(self) -> bool:
        """Return whether the budget is used up (on every rank alike)."""
        if self.at is None:
            return False
        late = torch.tensor([float(time.time() > self.at)], device=self.device)
        if distributed():
            torch.distributed.all_reduce(late, op=torch.distributed.ReduceOp.MAX)
        return bool(late.item() > 0)


class RunnerBase:
    """The loop, time budget and checkpoints of a runner; subclasses bring the algorithm.

    A subclass sets ``env``, ``device``, ``logger`` (rsl-rl's ``Logger``), ``save_interval`` and
    ``current_learning_iteration`` and implements ``start_learning``, ``learning_iteration``,
    ``checkpoint_state`` (the algorithm's dict for ``model_<it>.pt``) and ``load``.
    """

    tag = "train"  # the prefix of the runner's console lines
    exact_resume = False  # the last checkpoint of a learn call carries the env's exact state (from the config)
    resumed_exactly = False  # set by resume_from: the env and generators continue where the checkpoint left

    def learn(self, num_learning_iterations: int, max_time: float | None = None, started: float | None = None,
              **start) -> None:
        """Run ``num_learning_iterations`` iterations from ``current_learning_iteration``; ``start`` goes to
        ``start_learning``. ``max_time`` [s]: stop after the first iteration that ends past it, with its checkpoint,
        counted from ``started`` (the command's start: ``args.started``) or from now."""
        deadline = Deadline(max_time, self.device, since=started)
        self.start_learning(**start)
        if not getattr(self, "_writer_ready", False):  # one events file per runner, also over several learn calls
            self.logger.init_logging_writer()
            self._writer_ready = True
        first = self.current_learning_iteration
        total = first + int(num_learning_iterations)
        for it in range(first, total):
            self.learning_iteration(it, first, total)
            self.current_learning_iteration = it + 1
            late = deadline.passed()
            last = it == total - 1 or late
            if self.writes and (it % int(self.save_interval) == 0 or last):
                self.save(self.checkpoint_path(it), exact=last and self.exact_resume)
            if late:
                saved = f": saved {self.checkpoint_path(it)}" if self.writes else ""
                print(f"[{self.tag}] time budget of {deadline.seconds:.0f} s used up after iteration {it}{saved}")
                break
        self.finish_learning()

    def start_learning(self, **kwargs) -> None:
        """Prepare the first iteration of a ``learn`` call (train mode, observations)."""

    def learning_iteration(self, it: int, first: int, total: int) -> None:
        """Run iteration ``it``: rollout, update (through ``checked_update``), log."""
        raise NotImplementedError

    def finish_learning(self) -> None:
        """Wrap up after the last iteration of a ``learn`` call."""

    # ------------------------------------------------------------------------------------------ updates
    def checked_update(self, it: int, update):
        """Return ``update()``; when it raises ``NonFiniteLoss`` (its weights before are restored), save them as
        ``model_<it - 1>.pt`` and stop the run naming the iteration and the file.

        The alternative, training on (and saving) diverged weights until the next NaN observation stops the run,
        loses everything since the last save.
        """
        try:
            return update()
        except NonFiniteLoss as err:
            where = ""
            if self.writes and it > 0:
                self.current_learning_iteration = it  # the checkpoint holds iteration it - 1 done
                where = f"; the weights before it are saved in {self.checkpoint_path(it - 1)}"
                self.save(self.checkpoint_path(it - 1))
            raise NonFiniteLoss(f"iteration {it}: {err}{where}") from None

    # ------------------------------------------------------------------------------------------ checkpoints
    @property
    def writes(self) -> bool:
        """Return whether this runner writes checkpoints (a log folder is set, and this is rank 0)."""
        return self.logger.log_dir is not None and not self.logger.disable_logs

    def checkpoint_path(self, it: int) -> str:
        """Return the path of ``model_<it>.pt`` in the log folder."""
        return os.path.join(self.logger.log_dir, f"model_{it}.pt")

    def checkpoint_state(self) -> dict:
        """Return the algorithm's state for a checkpoint (models, optimizer, ...)."""
        raise NotImplementedError

    def checkpoint_infos(self, exact: bool = False) -> dict:
        """Return the ``infos`` entries a checkpoint adds to the algorithm's state: the env's curriculum state,
        the generators' states and, if ``exact``, the env's exact state."""
        env = self.env
        infos = {"env_state": env.get_state() if hasattr(env, "get_state") else None,
                 "rng": {"global": rng_states(), "env": env.get_rng_state() if hasattr(env, "get_rng_state") else None,
                         "alg": self.alg_rng_state()}}
        if exact and hasattr(env, "get_exact_state"):
            infos["exact_env_state"] = env.get_exact_state()
        return infos

    def alg_rng_state(self):
        """Return the algorithm's own generators' states (None: it draws from torch's global generator)."""
        return None

    def set_alg_rng_state(self, state) -> None:
        """Restore ``alg_rng_state``."""

    def save(self, path: str, infos: dict | None = None, exact: bool = False) -> None:
        """Write the algorithm's state, the last completed iteration and ``infos`` + env state atomically."""
        saved = self.checkpoint_state()
        saved["iter"] = self.current_learning_iteration - 1
        saved["infos"] = {**(infos or {}), **self.checkpoint_infos(exact)}
        atomic_torch_save(saved, path)
        self.logger.save_model(path, saved["iter"])

    def read_checkpoint(self, path: str, map_location=None) -> dict:
        """Return a checkpoint's dict (tensors only: ``weights_only``)."""
        return torch.load(path, weights_only=True, map_location=map_location or self.device)

    def resume_from(self, saved: dict) -> dict:
        """Continue after the checkpoint's iteration: the env's curriculum state, its exact state when the
        checkpoint holds one that fits this env, then the generators; return the infos.

        Under torch.distributed only rank 0's state is saved: the other ranks keep their own (seed + rank)
        generators and envs, so that the ranks stay decorrelated.
        """
        self.current_learning_iteration = int(saved["iter"]) + 1
        infos, env = saved.get("infos") or {}, self.env
        if infos.get("env_state") is not None and hasattr(env, "set_state"):
            env.set_state(infos["env_state"])  # respawns every robot (and draws from the generators)
        if distributed() and torch.distributed.get_rank() > 0:
            return infos
        exact = infos.get("exact_env_state")
        self.resumed_exactly = exact is not None and hasattr(env, "fits_exact_state") and env.fits_exact_state(exact)
        if self.resumed_exactly:
            env.set_exact_state(exact)
        elif exact is not None:
            print(f"[{self.tag}] the checkpoint's env state is of another env config or env count: envs start fresh")
        rng = states_on_cpu(infos.get("rng"))  # the checkpoint may have been read onto the GPU
        if rng:
            set_rng_states(rng["global"])
            if rng.get("env") is not None and hasattr(env, "set_rng_state"):
                env.set_rng_state(rng["env"])
            if rng.get("alg") is not None:
                self.set_alg_rng_state(rng["alg"])
        return infos
