"""A closed-loop run's log, read for its figures: the hand's points and
axes, the ball's polar coordinates, the set-point in the plane, the contact
intervals, and which log rows a figure draws.

Numbers only (no drawing): :mod:`reports.run_plots`, :mod:`reports.animation`
and :func:`reports.robot_plots.arm_figure` draw them. Every function takes a
:class:`sim.results.SimulationResult`.

Symbols follow the paper: d_B and φ_B the ball's distance from the base axis
and its azimuth (φ_B = atan2(−x, y)), the finger middle the {EE} origin − δ1
along the hand's z plus Δ along its y (the fingers). World frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from controllers.lateral import polar_position

__all__ = ["hand_rotations", "HandPoints", "hand_points", "plane_height",
           "setpoint_xy", "FLOOR_CONTACT", "FINGER_CONTACT", "contact_intervals",
           "window_rows", "thinned_rows", "contact_window"]

#: Contact codes of a run's events (a negative code ends the contact).
FLOOR_CONTACT, FINGER_CONTACT = 1, 2
#: Whole-run lines keep every this many log rows (and every contact row).
_THIN_STEP = 10


@lru_cache(maxsize=1)
def _rotation_function():
    """:func:`controllers.hand_pose.euler_rotation` as a CasADi function of
    (ψ, θ1, θ2), R flattened column by column."""
    import casadi as ca

    from controllers.hand_pose import euler_rotation

    psi, th1, th2 = (ca.SX.sym(s) for s in ("psi", "theta1", "theta2"))
    return ca.Function("rotation", [psi, th1, th2],
                       [ca.reshape(euler_rotation(psi, th1, th2), 9, 1)])


def hand_rotations(angles: np.ndarray) -> np.ndarray:
    """(n, 3, 3) hand orientations R = Rz(ψ)·Rx(θ1)·Ry(θ2) of Euler angles.

    The CasADi function mapped over all rows at once: a call per row would
    cost ~0.1 s per 1000 rows.

    Parameters
    ----------
    angles : numpy.ndarray
        (n, 3) Euler angles ψ, θ1, θ2 [rad] (:mod:`controllers.hand_pose`).
    """
    n = angles.shape[0]
    flat = np.asarray(_rotation_function().map(n)(angles[:, 0], angles[:, 1], angles[:, 2]))
    # CasADi reshapes column-major: rows 0:3 are R's first column (hand x).
    return flat.T.reshape(n, 3, 3).transpose(0, 2, 1)


@dataclass
class HandPoints:
    """The hand's points and axes per log row, world frame [m]."""

    axes: np.ndarray
    """(n, 3, 3): R's columns, hand x, y (along the fingers), z (plane normal) [-]."""
    clamp: np.ndarray
    """(n, 3): the finger root, the {EE} origin − δ1 along hand z [m]."""
    middle: np.ndarray
    """(n, 3): the finger middle, the clamp + Δ along hand y [m]."""
    tip: np.ndarray
    """(n, 3): the finger tip, the clamp + the finger length along hand y [m]."""


def hand_points(result, rows=slice(None)) -> HandPoints:
    """The hand's axes, finger root, finger middle and finger tip per log row.

    Parameters
    ----------
    result : SimulationResult
        The run: its log's ``hand_coordinates`` and its hand parameters
        (plane offset δ1, finger middle Δ, finger length).
    rows : slice or array of int
        The log rows (default: all).
    """
    h = result.params.hand
    coords = result.log["hand_coordinates"][rows]
    rot = hand_rotations(coords[:, 3:6])
    clamp = coords[:, 0:3] - h.plane_offset * rot[:, :, 2]
    return HandPoints(rot, clamp, clamp + h.finger_middle_offset * rot[:, :, 1],
                      clamp + h.finger_length * rot[:, :, 1])


def plane_height(hand: HandPoints, xy: np.ndarray) -> np.ndarray:
    """Height [m] of the (undeformed) finger plane above points, row by row.

    Parameters
    ----------
    hand : HandPoints
        The hand per row (:func:`hand_points`).
    xy : numpy.ndarray
        (n, 2) points x, y [m], one per row.
    """
    n = hand.axes[:, :, 2]
    off = xy - hand.clamp[:, 0:2]
    return hand.clamp[:, 2] - (n[:, 0] * off[:, 0] + n[:, 1] * off[:, 1]) / n[:, 2]


def setpoint_xy(result) -> np.ndarray:
    """(n, 2) x, y [m] of the set-point (d_B,des, φ_B,des) in every log row.

    Parameters
    ----------
    result : SimulationResult
        The run (its ``setpoints``).
    """
    sp = result.setpoints
    return polar_position(sp[:, 0], sp[:, 1])


def contact_intervals(result, code: int) -> list[tuple[float, float]]:
    """(start, end) of each contact of a kind [s]; a contact open at either
    end of the log is cut there.

    Parameters
    ----------
    result : SimulationResult
        The run (its events and log times).
    code : int
        :data:`FLOOR_CONTACT` (1) or :data:`FINGER_CONTACT` (2).
    """
    t = result.log.time
    out, start = [], None
    for time, c in result.events:
        if c == code:
            start = time
        elif c == -code:
            out.append((t[0] if start is None else start, time))
            start = None
    if start is not None:
        out.append((start, t[-1]))
    return out


def window_rows(t: np.ndarray, window) -> np.ndarray:
    """Row indices inside a time window, with one row beyond each end so the
    lines reach the axes' edges.

    Parameters
    ----------
    t : numpy.ndarray
        The log's times [s], increasing.
    window : (float, float)
        (start, end) [s].
    """
    lo = max(int(np.searchsorted(t, window[0])) - 1, 0)
    hi = min(int(np.searchsorted(t, window[1], side="right")) + 1, t.size)
    return np.arange(lo, hi)


def thinned_rows(result, step: int = _THIN_STEP) -> np.ndarray:
    """Row indices for whole-run lines: every ``step``-th row, every row in a
    contact and its neighbours (the corners of the bounce), and the last.

    Parameters
    ----------
    result : SimulationResult
        The run (its log's ``mode``).
    step : int
        Keep every this many rows out of contact [-].
    """
    mode = result.log["mode"][:, 0]
    keep = np.zeros(mode.size, dtype=bool)
    keep[::step] = True
    contact = mode != 0
    keep |= contact | np.r_[contact[1:], False] | np.r_[False, contact[:-1]]
    keep[-1] = True
    return np.flatnonzero(keep)


def contact_window(result, cycles: int = 2) -> tuple[float, float]:
    """The time window of the last complete cycles, for the contact figures.

    From a little before the touchdown that starts the first of the last
    ``cycles`` complete cycles to a little after the touchdown that ends the
    last one, so that every floor and finger contact in it is whole.

    Parameters
    ----------
    result : SimulationResult
        The run: its events (floor touchdowns) and period.
    cycles : int
        How many complete cycles (touchdown to touchdown) to span [-].

    Returns
    -------
    (float, float)
        (start, end) [s]; the whole run when it has fewer complete cycles.
    """
    t = result.log.time
    spans = result.cycles()
    if len(spans) < cycles:
        return float(t[0]), float(t[-1])
    margin = 0.1 * result.period
    return (max(float(spans[-cycles][0]) - margin, float(t[0])),
            min(float(spans[-1][1]) + margin, float(t[-1])))
