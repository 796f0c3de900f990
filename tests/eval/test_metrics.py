"""Each evaluation metric against hand-made trajectories (success, the 80 % rule, collisions/m, Eq. 2 energy)."""

import numpy as np
import pytest

from squid.eval import metrics as M

DT = 0.02  # [s] policy step


def _traj(progress, tau=2.0, coll=None, failed_step=None, length=5.0, start=0.4):
    """Return a trial record of a hand-made trajectory: |tau| = ``tau`` on each of 12 joints every step."""
    p = np.asarray(progress, float)
    abs_tau = np.full((len(p), 12), tau)
    coll = np.zeros(len(p)) if coll is None else np.asarray(coll, float)
    return M.trial_from_trajectory(abs_tau, DT, coll, p, length, failed_step, start=start, num_blocks=2)


def test_exit_reached_is_a_success_and_ends_the_trial():
    rec = _traj(np.linspace(0.4, 5.0, 100))  # exit at length - 0.3 = 4.7 m
    first = int(np.argmax(np.linspace(0.4, 5.0, 100) >= 4.7))
    assert rec["success"] and not rec["failed"]
    assert rec["time"] == pytest.approx((first + 1) * DT)
    m = M.trial_metrics({k: np.array([v]) for k, v in rec.items()})
    assert m["success"][0] and m["realworld_success"][0]
    assert m["time_per_segment"][0] == pytest.approx(rec["time"] / 2)


def test_a_failure_is_no_success_even_at_the_exit_step():
    p = np.linspace(0.4, 5.0, 100)
    first = int(np.argmax(p >= 4.7))
    rec = _traj(p, failed_step=first)  # collision-caused reset on the step the exit is reached
    m = M.trial_metrics({k: np.array([v]) for k, v in rec.items()})
    assert rec["failed"] and not m["success"][0]
    assert np.isnan(m["time_per_segment"][0])  # completion time counts successes only


def test_80_percent_rule():
    length = 5.0
    for reached, expected in ((3.9, False), (4.0, True), (4.5, True)):
        p = np.linspace(0.4, reached, 50)
        rec = _traj(p, failed_step=49, length=length)  # a failure ends the trial at ``reached``
        m = M.trial_metrics({k: np.array([v]) for k, v in rec.items()})
        assert not m["success"][0]
        assert m["realworld_success"][0] == expected, reached
    assert M.realworld_success([4.0], [5.0], fraction=0.9)[0] == np.False_


def test_collisions_per_metre_counts_until_the_episode_ends():
    p = np.concatenate([np.linspace(0.4, 2.4, 50), np.full(50, 2.4)])
    coll = np.zeros(100)
    coll[[3, 10, 11, 60]] = [1, 2, 1, 5]  # the last one happens after the failure at step 49
    rec = _traj(p, coll=coll, failed_step=49)
    m = M.trial_metrics({k: np.array([v]) for k, v in rec.items()})
    assert rec["collisions"] == 4
    assert m["distance"][0] == pytest.approx(2.0)  # travelled from the spawn at 0.4 m
    assert m["collisions_per_m"][0] == pytest.approx(2.0)


def test_energy_is_eq_2():
    # E = (1/d) sum_t sum_j |tau_j,t| dt: 50 steps x 12 joints x 2 N m x 0.02 s = 24 J over 2 m = 12 J/m
    p = np.linspace(0.4, 2.4, 50)
    tau = np.full((50, 12), 2.0)
    tau[:, 0] = -2.0  # the absolute value counts
    rec = M.trial_from_trajectory(tau, DT, np.zeros(50), p, 5.0, None, start=0.4, num_blocks=2)
    assert rec["energy"] == pytest.approx(24.0)
    m = M.trial_metrics({k: np.array([v]) for k, v in rec.items()})
    assert m["energy_per_m"][0] == pytest.approx(12.0)
    assert not rec["success"] and not rec["failed"]  # ran out of steps: neither


def test_distance_floor_keeps_a_spawn_failure_finite():
    assert M.travelled([0.4], [0.4])[0] == M.MIN_DISTANCE
    assert np.isfinite(M.energy_per_m([3.0], M.travelled([0.4], [0.4]))[0])
