"""The class-balanced chunk buffer: fixed share per class under skewed inflow, newest chunks kept, balanced batches."""

import pytest
import torch

from squid.distill.buffer import ClassBalancedChunkBuffer, apportion

CHUNK = 3


def make_buffer(capacity=40, shares=(0.25, 0.25, 0.25, 0.25)):
    """Return a buffer whose chunks carry an id and their class."""
    return ClassBalancedChunkBuffer(capacity, list(shares), CHUNK, {"x": ((2,), torch.float16)},
                                    {"id": ((), torch.long), "cls": ((), torch.long)})


def add(buf, classes, first_id):
    """Add one chunk per entry of ``classes``, with consecutive ids from ``first_id``."""
    cls = torch.tensor(classes)
    ids = torch.arange(first_id, first_id + len(classes))
    buf.add(cls, x=torch.randn(len(classes), CHUNK, 2), id=ids, cls=cls)
    return first_id + len(classes)


def test_apportion_is_within_one_of_exact_shares():
    for total in (0, 1, 7, 16, 101):
        counts = apportion(total, [0.5, 0.2, 0.2, 0.1])
        assert sum(counts) == total
        assert all(abs(c - total * s) < 1 for c, s in zip(counts, [0.5, 0.2, 0.2, 0.1]))


def test_skewed_inflow_keeps_fixed_shares_and_newest_chunks():
    buf = make_buffer()
    gen = torch.Generator().manual_seed(0)
    next_id, added = 0, []
    for _ in range(10):  # 85 % triangle, 10 % circle, 5 % half-circle, gap only twice
        classes = torch.multinomial(torch.tensor([0.85, 0.10, 0.05, 0.0]), 20, replacement=True, generator=gen)
        added += [(next_id + i, c) for i, c in enumerate(classes.tolist())]
        next_id = add(buf, classes.tolist(), next_id)
    next_id = add(buf, [3, 3], next_id)
    assert buf.class_capacity == [10, 10, 10, 10]
    assert buf.class_size[0] == 10 and buf.class_size[3] == 2
    tri = buf.data["id"][:10]
    assert (buf.data["cls"][:10] == 0).all()
    assert sorted(tri.tolist()) == [i for i, c in added if c == 0][-10:]  # only the newest triangle chunks
    for batch_size in (8, 16, 30):
        batch = buf.sample(batch_size, torch.Generator().manual_seed(1))
        counts = torch.bincount(batch["cls"], minlength=4)
        assert counts.sum() == batch_size
        assert all(abs(int(c) - batch_size / 4) <= 1 for c in counts)  # within 1 sample of the target share


def test_unequal_shares_and_empty_classes():
    buf = make_buffer(capacity=20, shares=(0.5, 0.25, 0.25, 0.0))
    assert buf.class_capacity == [10, 5, 5, 0]
    add(buf, [0] * 12 + [1] * 3 + [2] * 6 + [3] * 4, 0)  # class 3 has no share: dropped
    assert buf.class_size == [10, 3, 5, 0]
    counts = torch.bincount(buf.sample(10)["cls"], minlength=4).tolist()
    assert counts == [5, 3, 2, 0] or counts == [5, 2, 3, 0]
    only = make_buffer()
    add(only, [2, 2], 0)
    assert torch.bincount(only.sample(6)["cls"], minlength=4).tolist() == [0, 0, 6, 0]


def test_empty_buffer_and_bad_shares_raise():
    with pytest.raises(RuntimeError, match="empty"):
        make_buffer().sample(4)
    with pytest.raises(ValueError, match="shares"):
        make_buffer(shares=(0, 0, 0, 0))
