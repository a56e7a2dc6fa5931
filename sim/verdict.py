"""The verdict of a closed-loop run: is the ball still dribbled on the
commanded cycle and under control? (INTERFACE.md, ``dribble simulate``.)

A run that ended early is ``lost`` or ``failed`` (:func:`sim.scenarios.lost_reason`).
A run that reached its end is judged on checks, each a value against a
tolerance of the ``verdict.*`` parameters:

==================  ==========================================================
``judged_cycles``   complete cycles available for judging; at least N_j
                    (a run too short to show the cycle is not ``kept``)
``apex_error``      max |apex − task apex| over the last N_j cycles [m]
                    (when the task apex is known: the 1-DoF orbit's)
``apex_spread``     max − min apex over the last N_j cycles [m]: a ball on a
                    period-2 or period-4 bounce shows it
``period_error``    max |touchdown interval − T| over the last N_j cycles [s]
``contact_misses``  cycles after the first without exactly one hand and one
                    floor contact [-] (tolerance 0)
``lateral_error``   max horizontal distance ball–set-point at the apex over
                    the last N_j cycles [m] (scenarios with lateral control)
``observer_error``  max |estimate − ball| over every cycle after the first [m]
``tracking_error``  max |ball − moving set-point| during each set-point
                    change, over each ramp [m] (scenarios with ramps)
==================  ==========================================================

All pass: ``kept``. Otherwise ``degraded``: the ball is still dribbled, and
the reason names each failing check with its value and tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Check", "STATUS_ORDER", "judge", "tracking_metrics", "severity"]

#: Statuses from best to worst: a verdict "monotonic in the noise" never
#: moves left as the noise grows.
STATUS_ORDER = ("kept", "degraded", "lost", "failed")


@dataclass(frozen=True)
class Check:
    """One check of a run's verdict."""

    value: float
    """The measured value [m, s or -: the check's unit, see the module table]."""
    tolerance: float
    """Its bound, ``passed`` being value ≤ tolerance (for ``judged_cycles``: ≥)
    [the check's unit]."""
    passed: bool
    """Whether the value is within the tolerance."""

    def to_json(self) -> dict:
        """``{"value": float, "tolerance": float, "passed": bool}`` (INTERFACE.md)."""
        return {"value": float(self.value), "tolerance": float(self.tolerance),
                "passed": bool(self.passed)}


def severity(status: str) -> int:
    """Rank of a status in :data:`STATUS_ORDER` (0 for ``kept``).

    Parameters
    ----------
    status : str
        One of :data:`STATUS_ORDER`.
    """
    return STATUS_ORDER.index(status)


def _at_most(value: float, tolerance: float) -> Check:
    return Check(value, tolerance, bool(value <= tolerance))


def judge(result, task_apex: float | None) -> tuple[dict[str, Check], list[str]]:
    """The checks of a run and the names of those that failed.

    Parameters
    ----------
    result : SimulationResult
        The run (:class:`sim.scenarios.SimulationResult`): its cycles, its
        scenario and its parameters' ``verdict.*`` tolerances.
    task_apex : float or None
        The apex of the commanded cycle [m] (the 1-DoF orbit's); None leaves
        ``apex_error`` out.

    Returns
    -------
    (checks by name, failing names in the order of the module table).
    """
    v = result.params.verdict
    cycles = result.cycle_metrics()
    judged = cycles[-v.judged_cycles:]
    checks: dict[str, Check] = {
        "judged_cycles": Check(len(judged), v.judged_cycles, len(judged) >= v.judged_cycles)}
    apexes = np.array([c["apex_height"] for c in judged]) if judged else np.array([np.inf])
    periods = np.array([c["period"] for c in judged]) if judged else np.array([np.inf])
    if task_apex is not None:
        checks["apex_error"] = _at_most(float(np.max(np.abs(apexes - task_apex))),
                                        v.apex_tolerance)
    checks["apex_spread"] = _at_most(float(np.ptp(apexes)) if judged else math.inf,
                                     v.apex_tolerance)
    checks["period_error"] = _at_most(float(np.max(np.abs(periods - result.period))),
                                      v.period_tolerance)
    misses = sum((c["hand_contacts"], c["floor_contacts"]) != (1, 1) for c in cycles[1:])
    checks["contact_misses"] = _at_most(float(misses), 0.0)
    if result.scenario.lateral:
        lateral = max((c["lateral_error"] for c in judged), default=math.inf)
        checks["lateral_error"] = _at_most(lateral, v.lateral_tolerance)
    observer = max((c["observer_error"] for c in cycles[1:]), default=math.inf)
    checks["observer_error"] = _at_most(observer, v.observer_tolerance)
    if result.schedule.ramps:
        peak = tracking_metrics(result)["peak_tracking_error"]
        checks["tracking_error"] = _at_most(math.inf if peak is None else peak,
                                            v.tracking_tolerance)
    failing = [name for name, c in checks.items() if not c.passed]
    return checks, failing


def _polar(xy: np.ndarray) -> np.ndarray:
    """(n, 2) (d_B, φ_B) of horizontal positions, φ_B unwrapped."""
    d = np.hypot(xy[:, 0], xy[:, 1])
    phi = np.unwrap(np.arctan2(-xy[:, 0], xy[:, 1]))
    return np.column_stack([d, phi])


def _first_crossing(times: np.ndarray, progress: np.ndarray, level: float) -> float | None:
    """The first time a progress signal reaches ``level`` (linear between samples)."""
    above = np.flatnonzero(progress >= level)
    if above.size == 0:
        return None
    k = int(above[0])
    if k == 0:
        return float(times[0])
    p0, p1 = progress[k - 1], progress[k]
    return float(times[k - 1] + (level - p0) / (p1 - p0) * (times[k] - times[k - 1]))


def tracking_metrics(result) -> dict:
    """Lag and error of the ball behind a moving set-point (INTERFACE.md,
    ``tracking``).

    Per ramp and per coordinate that changes (d_B, φ_B), the progress of the
    set-point and of the ball from the value before the ramp towards the one
    after it; the lag is the time between the two reaching 50 % (``tracking_lag``)
    and 98 % (``tracking_settle_time``), the larger over the coordinates and the
    ramps. ``peak_tracking_error`` is the largest horizontal distance between
    the ball and the moving set-point during each ramp (INTERFACE.md: "during
    the change").

    Parameters
    ----------
    result : SimulationResult
        The run, with its set-point schedule.

    Returns
    -------
    dict
        ``tracking_lag`` [s], ``tracking_settle_time`` [s], ``peak_tracking_error``
        [m] (None where the ball never got there), and
        ``tracking_lag_by_coordinate``: {"distance" | "azimuth": {"lag": s,
        "settle_time": s}}.
    """
    t = result.log.time
    ball = result.log["ball_state"][:, 0:2]
    sp = result.setpoints
    target = np.column_stack([-sp[:, 0] * np.sin(sp[:, 1]), sp[:, 0] * np.cos(sp[:, 1])])
    ball_polar = _polar(ball)
    # Put the ball's unwrapped azimuth on the set-point's branch.
    ball_polar[:, 1] += 2 * math.pi * np.round((sp[0, 1] - ball_polar[0, 1]) / (2 * math.pi))
    lags, settles, peaks, by_coordinate = [], [], [], {}
    for t0, t1, dd, dphi in result.schedule.ramps:
        window = (t >= t0) & (t <= t1)
        if not window.any():
            continue
        peaks.append(float(np.max(np.linalg.norm(ball[window] - target[window], axis=1))))
        k0 = int(np.searchsorted(t, t0))
        for j, (name, change) in enumerate((("distance", dd), ("azimuth", dphi))):
            if change == 0:
                continue
            base = sp[k0, j]
            progress_sp = (sp[k0:, j] - base) / change
            progress_ball = (ball_polar[k0:, j] - base) / change
            entry = {}
            for key, level, out in (("lag", 0.5, lags), ("settle_time", 0.98, settles)):
                t_sp = _first_crossing(t[k0:], progress_sp, level)
                t_ball = _first_crossing(t[k0:], progress_ball, level)
                value = None if t_sp is None or t_ball is None else t_ball - t_sp
                entry[key] = value
                out.append(value)
            by_coordinate[name] = entry
    worst = lambda values: None if not values or any(x is None for x in values) \
        else float(max(values))  # noqa: E731
    return {"tracking_lag": worst(lags), "tracking_settle_time": worst(settles),
            "peak_tracking_error": max(peaks) if peaks else None,
            "tracking_lag_by_coordinate": by_coordinate}
