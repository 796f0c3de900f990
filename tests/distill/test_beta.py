"""DAgger's beta schedule: teacher-execution probability decaying over iterations."""

import pytest

from squid.distill.beta import BetaSchedule


def test_linear_reaches_final_and_stays():
    beta = BetaSchedule("linear", initial=1.0, final=0.2, decay_iterations=10)
    assert beta(0) == 1.0
    assert beta(5) == pytest.approx(0.6)
    assert beta(10) == pytest.approx(0.2) and beta(1000) == pytest.approx(0.2)


def test_exponential_decays_towards_final():
    beta = BetaSchedule("exponential", initial=1.0, final=0.1, decay_rate=0.5)
    assert [beta(i) for i in range(3)] == pytest.approx([1.0, 0.55, 0.325])
    values = [beta(i) for i in range(50)]
    assert all(a >= b for a, b in zip(values, values[1:])) and values[-1] == pytest.approx(0.1, abs=1e-9)


def test_constant_and_bad_arguments():
    assert BetaSchedule("constant", initial=0.3)(123) == 0.3
    with pytest.raises(ValueError, match="schedule"):
        BetaSchedule("cosine")
    with pytest.raises(ValueError, match="initial"):
        BetaSchedule("linear", initial=1.5)


def test_error_schedule_decays_only_while_the_action_error_is_small():
    beta = BetaSchedule("error", initial=1.0, final=0.1, decay_rate=0.5, error_threshold=0.2, slow_decay_rate=0.9)
    assert beta(0) == 1.0 and beta(500) == 1.0  # the iteration count alone moves nothing
    beta.observe(0.35)  # above the threshold: the slow rate
    assert beta(1) == pytest.approx(0.9)
    beta.observe(0.2)  # at the threshold: the fast rate
    assert beta(2) == pytest.approx(0.45)
    for _ in range(10):
        beta.observe(0.01)
    assert beta(3) == pytest.approx(0.1)  # never below final
    restored = BetaSchedule("error", initial=1.0, final=0.1)
    restored.load_state_dict(beta.state_dict())
    assert restored(0) == pytest.approx(0.1)


def test_error_schedule_bad_arguments():
    with pytest.raises(ValueError, match="slow_decay_rate"):
        BetaSchedule("error", slow_decay_rate=1.5)
    with pytest.raises(ValueError, match="error_threshold"):
        BetaSchedule("error", error_threshold=0.0)
