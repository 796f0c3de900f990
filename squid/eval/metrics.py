"""The paper's evaluation metrics as pure functions on per-trial (or per-step) numpy arrays.

A trial is one course traversal. Per trial the protocol records: ``success`` (the env's exit flag: best
progress reached length - exit_margin), ``failed`` (a reset-causing failure: hard base/head contact, tilt or
leaving the tunnel), ``progress`` [m] (best arc length along the centreline, measured from the course entry),
``start`` [m] (the spawn's arc length), ``course_length`` [m], ``num_blocks``, ``time`` [s], ``collisions``
(non-foot shapes in contact, summed over policy steps) and ``energy`` [J] (sum_t sum_j |tau_j,t| dt).
"""

from __future__ import annotations

import numpy as np

REALWORLD_FRACTION = 0.8  # the paper's real-world criterion: at least 80 % of the length without a reset
MIN_DISTANCE = 0.1  # [m] floor on the travelled distance, so a trial that fails at its spawn stays finite
# the env's termination reasons that make a trial ``failed``, in the order that names a trial's reason (the
# Newton protocol and the MuJoCo sim2sim episode both read this one tuple)
FAILURE_REASONS = ("contact", "orientation", "left_tunnel")


def _f(x) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _b(x) -> np.ndarray:
    return np.asarray(x, dtype=bool)


def exit_success(success, failed) -> np.ndarray:
    """Return the paper's success: the exit was reached and no reset-causing failure happened."""
    return _b(success) & ~_b(failed)


def covered_fraction(progress, course_length) -> np.ndarray:
    """Return the fraction of the course length reached (best progress / length), in [0, 1]."""
    return np.clip(_f(progress) / np.maximum(_f(course_length), 1e-9), 0.0, 1.0)


def realworld_success(progress, course_length, fraction: float = REALWORLD_FRACTION) -> np.ndarray:
    """Return the real-world criterion: at least ``fraction`` of the length covered before the episode ended.

    A failure ends the episode, so the best progress is what was covered without a reset.
    """
    return covered_fraction(progress, course_length) >= fraction - 1e-9


def travelled(progress, start, min_distance: float = MIN_DISTANCE) -> np.ndarray:
    """Return the distance travelled along the centreline [m]: best progress minus the spawn's arc length."""
    return np.maximum(_f(progress) - _f(start), min_distance)


def time_per_segment(time, num_blocks, success) -> np.ndarray:
    """Return the completion time per tunnel segment [s] (episode time / blocks); NaN where not a success."""
    t = _f(time) / np.maximum(_f(num_blocks), 1.0)
    return np.where(_b(success), t, np.nan)


def collisions_per_m(collisions, distance) -> np.ndarray:
    """Return body-wall collisions per metre travelled."""
    return _f(collisions) / _f(distance)


def energy_per_m(energy, distance) -> np.ndarray:
    """Return paper Eq. 2: E = (1/d) sum_t sum_j |tau_j,t| dt [J/m], from the summed effort ``energy`` [J]."""
    return _f(energy) / _f(distance)


def effort(abs_tau, dt: float) -> np.ndarray:
    """Return sum_t sum_j |tau_j,t| dt [J] of per-step torques (..., T, J) (Eq. 2's numerator)."""
    return np.abs(_f(abs_tau)).sum(axis=(-2, -1)) * float(dt)


def trial_from_trajectory(abs_tau, dt: float, collisions, progress, course_length: float, failed_step: int | None,
                          start: float, num_blocks: int, exit_margin: float = 0.3) -> dict:
    """Return a trial record from per-step arrays, ending at the exit, the failure or the last step.

    ``abs_tau`` (T, J) [N m] per policy step (already summed over substeps when dt is the substep), collisions
    (T,) counts, progress (T,) arc length [m]; ``failed_step`` is the step of a reset-causing failure or None.
    """
    p = _f(progress)
    reached = np.nonzero(p >= course_length - exit_margin)[0]
    ends = [len(p) - 1] + ([int(reached[0])] if len(reached) else []) + ([failed_step] if failed_step is not None else [])
    end = min(ends)
    return {
        "success": bool(len(reached) and reached[0] == end), "failed": failed_step is not None and failed_step == end,
        "progress": float(p[: end + 1].max()), "start": float(start), "course_length": float(course_length),
        "num_blocks": int(num_blocks), "time": (end + 1) * float(dt), "collisions": float(_f(collisions)[: end + 1].sum()),
        "energy": float(effort(_f(abs_tau)[: end + 1], dt)),
    }


def trial_metrics(trials: dict) -> dict[str, np.ndarray]:
    """Return every per-trial metric of a dict of per-trial arrays (the fields listed in the module docstring)."""
    ok = exit_success(trials["success"], trials["failed"])
    d = travelled(trials["progress"], trials["start"])
    return {
        "success": ok,
        "realworld_success": realworld_success(trials["progress"], trials["course_length"]),
        "covered_fraction": covered_fraction(trials["progress"], trials["course_length"]),
        "time_per_segment": time_per_segment(trials["time"], trials["num_blocks"], ok),
        "collisions_per_m": collisions_per_m(trials["collisions"], d),
        "energy_per_m": energy_per_m(trials["energy"], d),
        "distance": d,
    }
