"""The verdict of a closed-loop run: is the ball still dribbled on the
commanded cycle and under control? (docs/cli.rst, ``dribble simulate``.)

A run that ended early is ``lost`` or ``failed`` (:func:`lost_reason`).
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

from controllers.hand_pose import euler_rotation
from controllers.lateral import polar_coordinates, polar_position
# A finger contact within this share of L_f from the clamp strikes the hand
# itself; the observer refuses a wrench there for the same reason.
from controllers.observer import CLAMP_SHARE
from sim.integrator import TICK_STATUS

__all__ = ["Check", "STATUS_ORDER", "judge", "tracking_metrics", "severity", "lost_reason",
           "CLAMP_SHARE"]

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
        """``{"value": float, "tolerance": float, "passed": bool}`` (docs/cli.rst)."""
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
        The run (:class:`sim.results.SimulationResult`): its cycles, its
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
    d, phi = polar_coordinates(xy)
    return np.column_stack([d, np.unwrap(phi)])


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
    """Lag and error of the ball behind a moving set-point (docs/cli.rst,
    ``tracking``).

    Per ramp and per coordinate that changes (d_B, φ_B), the progress of the
    set-point and of the ball from the value before the ramp towards the one
    after it; the lag is the time between the two reaching 50 % (``tracking_lag``)
    and 98 % (``tracking_settle_time``), the larger over the coordinates and the
    ramps. ``peak_tracking_error`` is the largest horizontal distance between
    the ball and the moving set-point during each ramp (docs/cli.rst: "during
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
    target = polar_position(sp[:, 0], sp[:, 1])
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




def _finger_coordinate(row: np.ndarray, layout, plane_offset: float) -> float:
    """l of the ball centre in a log row: its distance along the fingers from
    the clamp [m]."""
    hand = row[layout.slice("hand_coordinates")]
    psi, theta1, theta2 = hand[3:6]
    rot = np.array(euler_rotation(psi, theta1, theta2), dtype=float)
    clamp = hand[0:3] - plane_offset * rot[:, 2]
    return float((row[layout.slice("ball_state")][0:3] - clamp) @ rot[:, 1])


def lost_reason(params, period: float, layout):
    """The stop test of a run: a function of (log rows, their times)
    returning (row index, status, reason) or None.

    A ball is lost when it stops bouncing (no finger contact for three hand
    periods), rests on the floor, leaves the hand's reach
    (``robot.reach_min``, ``robot.reach_max``) or the workspace, or strikes the
    hand at the clamp instead of the fingers; a tick the integrator could not
    do is ``failed``. The test is vectorised over a chunk of rows and keeps
    what it needs of the rows before.

    Parameters
    ----------
    params : the run's :class:`~sim.parameters.ParameterSet`.
    period : T, the hand period [s].
    layout : the log row's :class:`~controllers.ports.Layout`
        (:attr:`sim.closed_loop.ClosedLoop.log_layout`).
    """
    slices = {name: layout.slice(name) for name in layout}
    reach = (params.robot.reach_min, params.robot.reach_max)
    h = params.hand
    state = {"last_hand": 0.0, "floor_since": None, "last_row": None}

    def check(rows: np.ndarray, times: np.ndarray):
        """Vectorised over the chunk: the first row with a reason, if any."""
        found = []
        status = rows[:, slices["status"]][:, 0]
        bad = np.flatnonzero(status != 0)
        if bad.size:
            i = int(bad[0])
            before = rows[i - 1] if i > 0 else state["last_row"]
            at = None if before is None else _finger_coordinate(before, layout, h.plane_offset)
            if int(status[i]) == 2 and at is not None and at < CLAMP_SHARE * h.finger_length:
                # K_H(l) = c_H/l³: at the clamp the hand is rigid, the model's
                # elastic fingers end there. The ball struck the hand itself.
                found.append((i, "lost", f"the ball struck the hand at its clamp at t = "
                                         f"{times[i]:.4f} s (l = {1e3 * at:.1f} mm from it, "
                                         f"where the fingers are rigid), not the fingers"))
            else:
                found.append((i, "failed", f"integration failed at t = {times[i]:.4f} s: "
                                           f"{TICK_STATUS.get(int(status[i]), 'unknown')}"))
        ball = rows[:, slices["ball_state"]]
        mode = rows[:, slices["mode"]][:, 0]
        d = np.hypot(ball[:, 0], ball[:, 1])
        out = np.flatnonzero((ball[:, 2] > 3.0) | (np.abs(ball[:, 0]) > 2.0) |
                             (np.abs(ball[:, 1]) > 2.0))
        if out.size:
            i = int(out[0])
            found.append((i, "lost", f"the ball left the workspace at t = {times[i]:.3f} s"))
        reach_out = np.flatnonzero((d < reach[0]) | (d > reach[1]))
        if reach_out.size:
            i = int(reach_out[0])
            found.append((i, "lost", f"the ball left the hand's reach at t = {times[i]:.3f} s: "
                                     f"d_B = {d[i]:.3f} m outside [{reach[0]:g}, {reach[1]:g}] m"))
        # Time since the last finger contact and since the floor contact began.
        in_hand = mode >= 2
        on_floor = (mode == 1) | (mode == 3)
        last_hand = np.maximum.accumulate(np.where(in_hand, times, state["last_hand"]))
        gap = np.flatnonzero(times - last_hand > 3 * period)
        if gap.size:
            i = int(gap[0])
            found.append((i, "lost", f"the ball stopped reaching the hand: no finger contact "
                                     f"for {3 * period:g} s before t = {times[i]:.3f} s"))
        start = state["floor_since"]
        begin = np.where(on_floor & ~np.r_[start is not None, on_floor[:-1]], times, np.nan)
        if start is not None and on_floor[0]:
            begin[0] = start
        # Forward-fill the start time of each floor contact.
        filled = np.where(on_floor, begin, np.nan)
        idx = np.where(~np.isnan(filled), np.arange(times.size), 0)
        np.maximum.accumulate(idx, out=idx)
        since = np.where(on_floor, times - filled[idx], 0.0)
        rest = np.flatnonzero(on_floor & (since > 0.1))
        if rest.size:
            i = int(rest[0])
            found.append((i, "lost", f"the ball came to rest on the floor at t = {times[i]:.3f} s"))
        state["last_hand"] = float(last_hand[-1])
        state["last_row"] = rows[-1].copy()
        state["floor_since"] = float(filled[idx][-1]) if on_floor[-1] else None
        return min(found, key=lambda f: f[0]) if found else None

    return check
