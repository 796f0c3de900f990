"""Class-balanced ring buffer of trajectory chunks: the aggregated DAgger dataset with a fixed share per class."""

from __future__ import annotations

import torch


def apportion(total: int, shares: list[float]) -> list[int]:
    """Split ``total`` into integers proportional to ``shares``, each within 1 of its exact share."""
    weight = sum(shares)
    if total < 0 or weight <= 0:
        raise ValueError(f"need total >= 0 and a positive share, got total={total}, shares={shares}")
    exact = [total * s / weight for s in shares]
    counts = [int(e) for e in exact]
    by_remainder = sorted(range(len(shares)), key=lambda k: exact[k] - counts[k], reverse=True)
    for k in by_remainder[: total - sum(counts)]:
        counts[k] += 1
    return counts


class ClassBalancedChunkBuffer:
    """Keep the newest chunks of each tunnel class in that class's fixed slice of one preallocated ring.

    A chunk is one env's trajectory of ``chunk_length`` steps. ``step_fields`` name per-step tensors (stored as
    (capacity, chunk_length, *shape)), ``chunk_fields`` per-chunk ones (for example the student's GRU state at the
    chunk start). Class k owns ``capacity * shares[k]`` slots, so a class that streams in more data only replaces its
    own oldest chunks, and ``sample`` draws each class's share of a mini-batch: the classes stay balanced whatever
    the inflow.

    Args:
        capacity: total number of chunks.
        shares: fixed share of each class (index = tunnel class), normalised; a zero share stores nothing.
        chunk_length: steps per chunk.
        step_fields / chunk_fields: ``{name: (shape, dtype)}``.
        device: where the tensors live.
    """

    def __init__(self, capacity: int, shares: list[float], chunk_length: int, step_fields: dict, chunk_fields: dict,
                 device: str | torch.device = "cpu") -> None:
        if any(s < 0 for s in shares) or sum(shares) <= 0:
            raise ValueError(f"class shares must be >= 0 with a positive sum, got {shares}")
        self.shares = [s / sum(shares) for s in shares]
        self.class_capacity = apportion(int(capacity), self.shares)
        if any(c == 0 for c, s in zip(self.class_capacity, self.shares) if s > 0):
            raise ValueError(f"capacity {capacity} leaves a class with a positive share no slot: {self.class_capacity}")
        self.class_start = [sum(self.class_capacity[:k]) for k in range(len(shares))]
        self.num_classes, self.chunk_length, self.device = len(shares), int(chunk_length), torch.device(device)
        self.class_size = [0] * self.num_classes  # chunks stored per class
        self.class_next = [0] * self.num_classes  # next ring position inside the class's slice
        self.data: dict[str, torch.Tensor] = {}
        for name, (shape, dtype) in step_fields.items():
            self.data[name] = torch.zeros(capacity, self.chunk_length, *shape, dtype=dtype, device=self.device)
        for name, (shape, dtype) in chunk_fields.items():
            self.data[name] = torch.zeros(capacity, *shape, dtype=dtype, device=self.device)

    def __len__(self) -> int:
        """Return the number of stored chunks."""
        return sum(self.class_size)

    def add(self, chunk_class: torch.Tensor, **fields: torch.Tensor) -> None:
        """Append chunks (leading dim M) of class ``chunk_class`` (M,), overwriting each class's oldest chunks."""
        counts = torch.bincount(chunk_class.long().cpu(), minlength=self.num_classes).tolist()
        if len(counts) > self.num_classes:
            raise ValueError(f"chunk class {len(counts) - 1} outside 0..{self.num_classes - 1}")
        missing = set(self.data) - set(fields)
        if missing:
            raise ValueError(f"chunk fields missing: {sorted(missing)}")
        order = torch.argsort(chunk_class.long(), stable=True)
        first = 0
        for k, n in enumerate(counts):
            idx, first = order[first : first + n], first + n
            cap = self.class_capacity[k]
            if n == 0 or cap == 0:
                continue
            idx = idx[-cap:]  # more chunks than slots: only the newest fit
            n = idx.numel()
            slots = self.class_start[k] + (self.class_next[k] + torch.arange(n)) % cap
            slots = slots.to(self.device)
            for name, tensor in self.data.items():
                tensor[slots] = fields[name][idx.to(fields[name].device)].to(self.device, tensor.dtype)
            self.class_next[k] = (self.class_next[k] + n) % cap
            self.class_size[k] = min(self.class_size[k] + n, cap)

    def sample_counts(self, batch_size: int) -> list[int]:
        """Return chunks per class in a mini-batch: the fixed shares, renormalised over classes holding data."""
        shares = [s if n > 0 else 0.0 for s, n in zip(self.shares, self.class_size)]
        if sum(shares) == 0:
            raise RuntimeError("the DAgger buffer is empty: add chunks before sampling")
        return apportion(int(batch_size), shares)

    def sample(self, batch_size: int, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        """Return a class-balanced mini-batch ``{name: (batch_size, ...)}`` (replacement only for short classes)."""
        slots = []
        for k, n in enumerate(self.sample_counts(batch_size)):
            size = self.class_size[k]
            if n == 0:
                continue
            if size >= n:
                pick = torch.randperm(size, generator=generator)[:n]
            else:  # a class with fewer chunks than its share is oversampled to keep the batch balanced
                pick = torch.randint(size, (n,), generator=generator)
            slots.append(self.class_start[k] + pick)
        slots = torch.cat(slots).to(self.device)
        return {name: tensor[slots] for name, tensor in self.data.items()}
