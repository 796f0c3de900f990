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
