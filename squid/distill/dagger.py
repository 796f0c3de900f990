"""Multi-teacher DAgger (paper Eq. 1): the student acts, the teacher of each env's tunnel class labels every step."""

from __future__ import annotations

import copy
import math

import torch
import torch.nn.functional as F
from tensordict import TensorDict

from squid.distill.beta import BetaSchedule
from squid.distill.buffer import ClassBalancedChunkBuffer
from squid.distill.student import StudentPolicy
from squid.distill.teachers import MultiTeacher
from squid.tunnels import TUNNEL_CLASSES
from squid.rl.base import NonFiniteLoss, all_finite
from squid.utils.checkpoint import restore_torch_generator

LOSSES = ("mse", "huber")


def _world_size() -> int:
    """Return the number of torch.distributed ranks (1 when not distributed)."""
    return torch.distributed.get_world_size() if torch.distributed.is_initialized() else 1

MONITOR_STUDENT, MONITOR_TEACHER = 0, 1  # monitor_group values; -1: an ordinary env (beta coin per step)
MONITOR_NAMES = ("student", "teacher")  # indexed by the monitor_group values


def monitor_groups(num_envs: int, fraction: float, seed: int, device) -> torch.Tensor:
    """Return each env's monitor group (N,): ``fraction`` of the envs run only the student, as many only the
    teacher, the rest follow beta. Drawn once from its own generator (seed + 3), so the beta coins, the buffer
    sampling and the augmentation draw exactly what they drew without monitors.

    Why: with beta mixing per step no episode shows what the student or the teacher achieves alone; the two
    fixed groups give both success rates over the iterations, on the same courses (runner ``DAgger/<class>/...``).
    """
    if not 0.0 <= fraction <= 1.0 / 3.0:
        raise ValueError(f"runner.monitor_fraction must lie in [0, 1/3] (a share each for student and teacher), "
                         f"got {fraction}")
    k = int(round(fraction * num_envs))
    group = torch.full((num_envs,), -1, dtype=torch.long)
    perm = torch.randperm(num_envs, generator=torch.Generator().manual_seed(int(seed) + 3))
    group[perm[:k]], group[perm[k:2 * k]] = MONITOR_STUDENT, MONITOR_TEACHER
    return group.to(device)


class DAgger:
    """Collect student rollouts labelled by the class teachers, aggregate them class-balanced, and fit the student.

    Method set as rsl-rl's algorithms: ``act`` and ``process_env_step`` record one step, ``update`` adds the
    rollout's chunks to the aggregated buffer and takes truncated-BPTT gradient steps on balanced mini-batches,
    ``save``/``load`` hold the learnable state. With probability beta (per env and step) the teacher's action is
    executed instead of the student's; the student still runs every step so its GRU state follows the trajectory.
    The envs of ``monitor_group`` (``runner.monitor_fraction``) run the student alone or the teacher alone instead.
    Under torch.distributed each rank keeps its own buffer and the gradients are averaged in ``_gradient_step``.

    Args:
        student: the recurrent depth student.
        teacher: the class-routing labeller.
        num_envs: envs per rollout.
        cfg: a ``SquidStudentCfg`` (sections obs, algorithm, buffer, beta, depth_augmentation, runner).
        device: learner device.
        seed: seed of the beta coin flips, the buffer sampling and the depth augmentation.
    """

    def __init__(self, student: StudentPolicy, teacher: MultiTeacher, num_envs: int, cfg, device="cpu", seed=0):
        a, b = cfg.algorithm, cfg.buffer
        if a.loss_type not in LOSSES:
            raise ValueError(f"algorithm.loss_type must be one of {LOSSES}, got {a.loss_type!r}")
        self.num_steps, self.chunk_length = int(cfg.runner.num_steps_per_env), int(b.chunk_length)
        if self.num_steps % self.chunk_length:
            raise ValueError(f"runner.num_steps_per_env={self.num_steps} is not a multiple of "
                             f"buffer.chunk_length={self.chunk_length}")
        self.device, self.num_envs = torch.device(device), int(num_envs)
        self.student, self.teacher = student.to(self.device), teacher.to(self.device)
        self.obs_cfg, self.alg_cfg = cfg.obs, a
        self.beta_schedule, self.beta = BetaSchedule.from_cfg(cfg.beta), 1.0
        self.set_iteration(0)
        self.optimizer = torch.optim.Adam(self.student.parameters(), lr=float(a.learning_rate))
        self.generator = torch.Generator(device=self.device).manual_seed(int(seed))
        self.sample_generator = torch.Generator().manual_seed(int(seed) + 1)
        aug = cfg.depth_augmentation
        self.depth_augmentation = None
        if aug.enabled:  # imported here: squid.envs.sensors pulls in Warp, which the default path never needs
            from squid.envs.sensors.depth_augment import DepthAugmentation

            self.depth_augmentation = DepthAugmentation(aug, self.device, seed + 2)
        # buffer.class_shares: one share per class in TUNNEL_CLASSES order, or [] for equal shares (a registered fifth
        # class then needs no config edit); classes not distilled get none either way
        given = list(b.class_shares) or [1.0] * len(TUNNEL_CLASSES)
        shares = [s if c in cfg.runner.tunnel_classes else 0.0 for c, s in zip(TUNNEL_CLASSES, given)]
        A, D, S = student.num_actions, student.proprio_dim, student.depth_shape
        hid = (student.rnn_num_layers, student.rnn_hidden_dim)
        step_fields = {"proprio": ((D,), torch.float32), "depth": (S, torch.float16),  # float16 halves the memory
                       "label": ((A,), torch.float32), "done": ((), torch.bool), "tunnel_class": ((), torch.long)}
        self.buffer = ClassBalancedChunkBuffer(int(b.capacity), shares, self.chunk_length, step_fields,
                                               {"hidden": (hid, torch.float32)}, b.device or self.device)
        T, N = self.num_steps, self.num_envs
        self.rollout = {k: torch.zeros(T, N, *shape, dtype=dt, device=self.device)
                        for k, (shape, dt) in step_fields.items()}
        self.rollout["student_action"] = torch.zeros(T, N, A, device=self.device)
        self.rollout_hidden = torch.zeros(T // self.chunk_length, *hid[:1], N, hid[1], device=self.device)
        self.hidden = student.initial_hidden(N, self.device)
        self.step = 0
        self.monitor_group = monitor_groups(N, float(getattr(cfg.runner, "monitor_fraction", 0.0)), seed, self.device)

    # ------------------------------------------------------------------------------------------ rollout
    def set_iteration(self, iteration: int) -> None:
        """Set beta for the DAgger iteration about to be collected."""
        self.beta = self.beta_schedule(iteration)

    def student_inputs(self, obs: TensorDict) -> tuple[torch.Tensor, torch.Tensor]:
        """Return the student's (proprioception (N, D), depth (N, C, H, W), augmented when enabled)."""
        proprio = torch.cat([obs[g] for g in self.obs_cfg.student_groups], dim=-1)
        depth = obs[self.obs_cfg.depth_group]
        return proprio, (self.depth_augmentation(depth) if self.depth_augmentation is not None else depth)

    def act(self, obs: TensorDict) -> torch.Tensor:
        """Return the executed actions (N, A) and record the step's student inputs and teacher labels."""
        t = self.step
        if t >= self.num_steps:
            raise RuntimeError(f"rollout holds {self.num_steps} steps: call update() before acting again")
        proprio, depth = self.student_inputs(obs)
        tunnel_class = obs[self.obs_cfg.class_group].reshape(-1).long()
        if t % self.chunk_length == 0:
            self.rollout_hidden[t // self.chunk_length] = self.hidden  # the stored state a chunk replays from
        student_action, self.hidden_next = self.student(proprio, depth, self.hidden)
        label = self.teacher(obs, tunnel_class)
        teacher_acts = torch.rand(self.num_envs, device=self.device, generator=self.generator) < self.beta
        # monitor envs ignore the coin: group 0 always executes the student, group 1 always the teacher
        teacher_acts = torch.where(self.monitor_group >= 0, self.monitor_group == MONITOR_TEACHER, teacher_acts)
        r = self.rollout
        r["proprio"][t], r["depth"][t], r["label"][t] = proprio, depth, label
        r["tunnel_class"][t], r["student_action"][t] = tunnel_class, student_action
        return torch.where(teacher_acts.unsqueeze(-1), label, student_action)

    def process_env_step(self, obs: TensorDict, rewards: torch.Tensor, dones: torch.Tensor, extras: dict) -> None:
        """Record the step's dones and zero the GRU state of envs whose episode ended."""
        done = dones.reshape(-1).bool()
        self.rollout["done"][self.step] = done
        self.hidden = self.hidden_next.masked_fill(done.view(1, -1, 1), 0.0)
        self.step += 1

    # ------------------------------------------------------------------------------------------ learning
    def update(self) -> dict[str, float]:
        """Aggregate the rollout into the buffer, take the gradient steps, and return loss and error per class."""
        if self.step != self.num_steps:
            raise RuntimeError(f"update() after {self.step} of {self.num_steps} rollout steps")
        self.step = 0
        stats = self._rollout_stats()
        self._aggregate_rollout()
        good = copy.deepcopy(self.save())  # the student before this update: restored if the update diverges
        self.student.update_normalization(self.rollout["proprio"].flatten(0, 1))
        sums, counts = (torch.zeros(len(TUNNEL_CLASSES), device=self.device) for _ in range(2))
        for _ in range(int(self.alg_cfg.num_mini_batches)):
            batch = self.buffer.sample(int(self.alg_cfg.mini_batch_chunks), self.sample_generator)
            s, c = self.update_batch(batch)
            sums, counts = sums + s, counts + c
        sums, counts = sums.tolist(), counts.tolist()  # the update's one read of its losses
        stats["behavior"] = sum(sums) / max(sum(counts), 1.0)
        if not math.isfinite(stats["behavior"]) or not all_finite(list(self.student.parameters())):
            self.load(good)
            what = "loss" if not math.isfinite(stats["behavior"]) else "weight"
            raise NonFiniteLoss(f"DAgger update gave a non-finite {what}; the student before it is restored")
        self.beta_schedule.observe(stats["action_error"])
        for k, name in enumerate(TUNNEL_CLASSES):
            if counts[k] > 0:
                stats[f"behavior/{name}"] = sums[k] / counts[k]
        return stats

    def update_batch(self, batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        """Fit the student on a mini-batch of chunks, one step per BPTT window; return per-class loss sums, counts."""
        return self._replay(batch, train=True)

    @torch.no_grad()
    def evaluate_batch(self, batch: dict[str, torch.Tensor]) -> float:
        """Return the mean action-matching loss of the student on a mini-batch of chunks (no update)."""
        sums, counts = self._replay(batch, train=False)
        return float(sums.sum() / counts.sum().clamp(min=1))

    def _replay(self, batch: dict, train: bool) -> tuple[torch.Tensor, torch.Tensor]:
        """Run the student over chunks from their stored GRU states, window by window."""
        seq = {k: v.to(self.device).transpose(0, 1) for k, v in batch.items() if k != "hidden"}  # time-major
        hidden = batch["hidden"].to(self.device).transpose(0, 1).contiguous()
        steps, window = seq["label"].shape[0], int(self.alg_cfg.gradient_length)
        burn_in = int(self.alg_cfg.burn_in_steps)
        sums = torch.zeros(len(TUNNEL_CLASSES), device=self.device)
        counts = torch.zeros(len(TUNNEL_CLASSES), device=self.device)
        for start in range(0, steps, window):
            sl = slice(start, start + window)
            actions, hidden = self.student.forward_sequence(
                seq["proprio"][sl], seq["depth"][sl], hidden, seq["done"][sl])
            per_step = self.action_loss(actions, seq["label"][sl])  # (window, B)
            first = max(burn_in - start, 0)  # the window's first step past the burn-in (known on the host: no read)
            if first < per_step.shape[0]:
                learned = per_step[first:]
                if train:
                    self._gradient_step(learned.mean())
                cls = seq["tunnel_class"][sl][first:].flatten().long()
                sums.index_add_(0, cls, learned.detach().flatten().float())
                counts.index_add_(0, cls, torch.ones(cls.numel(), device=self.device))
            hidden = hidden.detach()  # truncated BPTT
        return sums, counts

    def action_loss(self, actions: torch.Tensor, labels: torch.Tensor) -> torch.Tensor:
        """Return the action-matching loss per step (mean over joints): MSE or Huber."""
        if self.alg_cfg.loss_type == "huber":
            return F.huber_loss(actions, labels, reduction="none", delta=float(self.alg_cfg.huber_delta)).mean(-1)
        return F.mse_loss(actions, labels, reduction="none").mean(-1)

    def _gradient_step(self, loss: torch.Tensor) -> None:
        """Take one optimiser step on ``loss``, with gradients averaged over the ranks under torch.distributed."""
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if _world_size() > 1:
            self._all_reduce_gradients()
        if self.alg_cfg.max_grad_norm:
            torch.nn.utils.clip_grad_norm_(self.student.parameters(), float(self.alg_cfg.max_grad_norm))
        self.optimizer.step()

    def _all_reduce_gradients(self) -> None:
        """Average the student's gradients over all ranks in one flat all-reduce (each rank fits its own buffer)."""
        grads = [p.grad for p in self.student.parameters() if p.grad is not None]
        flat = torch.cat([g.flatten() for g in grads])
        torch.distributed.all_reduce(flat)
        flat /= _world_size()
        start = 0
        for g in grads:
            g.copy_(flat[start : start + g.numel()].view_as(g))
            start += g.numel()

    def broadcast_parameters(self) -> None:
        """Copy rank 0's student (weights and normaliser) to every rank, so that all ranks start equal."""
        if _world_size() > 1:
            for tensor in self.student.state_dict().values():
                torch.distributed.broadcast(tensor, src=0)

    def _aggregate_rollout(self) -> None:
        """Cut the rollout into chunks of ``chunk_length`` steps per env and add them to the buffer."""
        L, C = self.chunk_length, self.num_steps // self.chunk_length

        def chunks(x: torch.Tensor) -> torch.Tensor:  # (T, N, ...) -> (C * N, L, ...)
            return x.view(C, L, *x.shape[1:]).transpose(1, 2).flatten(0, 1)

        fields = {k: chunks(v) for k, v in self.rollout.items() if k != "student_action"}
        fields["hidden"] = self.rollout_hidden.permute(0, 2, 1, 3).flatten(0, 1)  # (C * N, layers, H)
        self.buffer.add(fields["tunnel_class"][:, 0], **fields)  # a chunk belongs to its first step's class

    def _rollout_stats(self) -> dict[str, float]:
        """Return the on-policy student-vs-teacher mean absolute action error per tunnel class."""
        err = (self.rollout["student_action"] - self.rollout["label"]).abs().mean(-1).flatten()
        cls = self.rollout["tunnel_class"].flatten()
        sums = torch.zeros(len(TUNNEL_CLASSES), device=err.device).index_add_(0, cls, err)
        counts = torch.bincount(cls, minlength=len(TUNNEL_CLASSES)).float()
        stats = {"action_error": float(err.mean())}
        for k, name in enumerate(TUNNEL_CLASSES):
            if counts[k] > 0:
                stats[f"action_error/{name}"] = float(sums[k] / counts[k])
        return stats

    # ------------------------------------------------------------------------------------------ state
    def train_mode(self) -> None:
        """Put the student in training mode (the teachers stay in eval mode)."""
        self.student.train()
        self.teacher.eval()

    def eval_mode(self) -> None:
        """Put the student in eval mode."""
        self.student.eval()

    def reset_hidden(self) -> None:
        """Zero the GRU state of every env (for example after loading a checkpoint)."""
        self.hidden = self.student.initial_hidden(self.num_envs, self.device)

    def rng_state(self) -> dict:
        """Return the states of DAgger's own generators (beta coin flips, buffer sampling, depth augmentation)."""
        state = {"generator": self.generator.get_state(), "sample_generator": self.sample_generator.get_state()}
        if self.depth_augmentation is not None:
            state["depth_augmentation"] = self.depth_augmentation.generator.get_state()
        return state

    def set_rng_state(self, state: dict) -> None:
        """Restore ``rng_state``."""
        restore_torch_generator(self.generator, state["generator"], "DAgger's beta coin")
        restore_torch_generator(self.sample_generator, state["sample_generator"], "DAgger's buffer sampling")
        if self.depth_augmentation is not None and "depth_augmentation" in state:
            restore_torch_generator(self.depth_augmentation.generator, state["depth_augmentation"],
                                    "DAgger's depth augmentation")

    def save(self) -> dict:
        """Return the student's, the optimiser's and beta's state (the buffer is not saved: it refills in iterations)."""
        return {"student_state_dict": self.student.state_dict(), "optimizer_state_dict": self.optimizer.state_dict(),
                "beta_state": self.beta_schedule.state_dict()}

    def load(self, saved: dict, load_optimizer: bool = True) -> None:
        """Restore the student (and optimiser) from ``save()``'s dict."""
        self.student.load_state_dict(saved["student_state_dict"])
        if load_optimizer and "optimizer_state_dict" in saved:
            self.optimizer.load_state_dict(saved["optimizer_state_dict"])
        if "beta_state" in saved:  # checkpoints before the "error" schedule have none: it starts at initial
            self.beta_schedule.load_state_dict(saved["beta_state"])
        self.reset_hidden()
