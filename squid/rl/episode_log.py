"""rsl-rl's episode bookkeeping without a host read per step: the logger's reward/length buffers and the NaN check.

rsl-rl 5.5.1's ``Logger.process_env_step`` copies the finished episodes' returns to the host every step
(``nonzero`` and ``.cpu()``), and ``check_nan`` reads one flag per observation group every step. Each read
waits for the GPU to finish the step, so the host cannot queue the next one: with the step replayed as one
graph, the policy's and the env's launches would no longer overlap the GPU's work. Here both stay on the
device and are read once per iteration, with the same results: the last 100 episodes in the same order, the
same per-key means of the episode extras, and a NaN still stops the run (at the end of the rollout that met
it, naming the same group).
"""

from __future__ import annotations

from collections import deque

import torch
from rsl_rl.utils.logger import Logger


class EpisodeRing:
    """The returns and lengths of the last ``maxlen`` finished episodes, in rsl-rl's order, on the device."""

    def __init__(self, device, maxlen: int = 100):
        self.maxlen = int(maxlen)
        self.values = torch.zeros(2, self.maxlen + 1, device=device)  # the extra slot takes the envs not done
        self.head = torch.zeros((), dtype=torch.long, device=device)  # slot of the next episode
        self.count = torch.zeros((), dtype=torch.long, device=device)

    def add(self, done: torch.Tensor, returns: torch.Tensor, lengths: torch.Tensor) -> None:
        """Append the episodes of the ``done`` envs in env order (as ``deque.extend`` does; no host sync)."""
        rank = torch.cumsum(done.long(), dim=0)  # 1-based among the done envs
        total = rank[-1]
        keep = done & (rank > total - self.maxlen)  # more than maxlen at once: the deque keeps the last ones
        slot = torch.where(keep, (self.head + rank - 1) % self.maxlen, self.maxlen)
        self.values.scatter_(1, slot.unsqueeze(0).expand(2, -1), torch.stack([returns, lengths.float()]))
        self.head.copy_((self.head + total) % self.maxlen)
        self.count.copy_(torch.clamp(self.count + total, max=self.maxlen))

    def lists(self) -> tuple[list[float], list[float]]:
        """Return (returns, lengths), oldest first (one host read)."""
        count, head = int(self.count), int(self.head)
        order = [(head - count + k) % self.maxlen for k in range(count)]
        values = self.values[:, order].cpu().tolist() if count else [[], []]
        return values[0], values[1]


class SquidLogger(Logger):
    """rsl-rl's ``Logger`` whose per-step work stays on the device (``adopt`` turns a built Logger into one)."""

    @classmethod
    def adopt(cls, logger: Logger) -> "SquidLogger":
        """Switch an rsl-rl ``Logger`` (built by OnPolicyRunner) to this class in place and add its buffers."""
        logger.__class__ = cls
        logger.ring = EpisodeRing(logger.device, logger.rewbuffer.maxlen)
        logger.extras_sums = {}  # keys of a step's episode dict -> [sum over steps (K,), steps]
        return logger

    def process_env_step(self, rewards, dones, extras, intrinsic_rewards=None) -> None:
        """Accumulate the step's episode extras and finished episodes on the device."""
        if self.writer is None:
            return
        if intrinsic_rewards is not None:  # RND keeps rsl-rl's own path (its extra buffers)
            return super().process_env_step(rewards, dones, extras, intrinsic_rewards)
        info = extras.get("episode", extras.get("log"))
        if info:
            keys = tuple(info)
            values = torch.stack([torch.as_tensor(info[k], device=self.device, dtype=torch.float).reshape(())
                                  for k in keys])
            acc = self.extras_sums.setdefault(keys, [torch.zeros_like(values), 0])
            acc[0] += values
            acc[1] += 1
        self.cur_reward_sum += rewards.reshape(-1)
        self.cur_episode_length += 1
        done = dones.reshape(-1) > 0
        self.ring.add(done, self.cur_reward_sum, self.cur_episode_length)
        self.cur_reward_sum.masked_fill_(done, 0.0)
        self.cur_episode_length.masked_fill_(done, 0.0)

    def log(self, *args, **kwargs) -> None:
        """Move the iteration's figures to the host once, then let rsl-rl's ``log`` write and print them."""
        if self.writer is not None and self.extras_sums:
            # one entry per key set, weighted as rsl-rl's per-step mean: sum over steps / steps
            self.ep_extras = []
            for keys, (total, steps) in self.extras_sums.items():
                means = (total / steps).cpu().tolist()
                self.ep_extras += [dict(zip(keys, (torch.tensor(m) for m in means)))]
            self.extras_sums = {}
        if self.writer is not None and int(self.ring.count):
            returns, lengths = self.ring.lists()
            self.rewbuffer, self.lenbuffer = deque(returns, maxlen=self.ring.maxlen), deque(lengths, maxlen=self.ring.maxlen)
        device, self.device = self.device, "cpu"  # rsl-rl concatenates the extras on self.device: keep it here
        try:
            super().log(*args, **kwargs)
        finally:
            self.device = device


class NanWatch:
    """rsl-rl's ``check_nan`` with one host read per rollout: flags gathered on the device, raised at the end."""

    def __init__(self):
        self.flags: torch.Tensor | None = None
        self.names: list[str] = []

    def add(self, obs, rewards: torch.Tensor, dones: torch.Tensor) -> None:
        """Remember whether any observation group, the rewards or the dones hold a NaN this step."""
        named = [(f"observation group '{k}'", obs[k]) for k in obs.keys()] + [("rewards", rewards), ("dones", dones)]
        named = [(n, t) for n, t in named if t.is_floating_point()]  # integer and bool tensors hold no NaN
        flags = torch.stack([torch.isnan(t).any() for _, t in named])
        if self.flags is None or self.flags.shape != flags.shape:
            self.names = [n for n, _ in named]
            self.flags = flags
        else:
            self.flags |= flags

    def check(self) -> None:
        """Raise ValueError naming the first output that held a NaN since the last check (then start over)."""
        if self.flags is None:
            return
        bad = [n for n, f in zip(self.names, self.flags.cpu().tolist()) if f]
        self.flags = None
        if bad:
            raise ValueError(f"the environment returned NaN values in the {bad[0]} during this rollout "
                             f"(also: {', '.join(bad[1:]) or 'nothing else'}): a bug in its step() or reset()")
