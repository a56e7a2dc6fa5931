"""Orbit metrics (docs/model.rst, "The 1-DoF hybrid system") of a periodic orbit over one orbit period kT.

Every step of a dense trajectory reports its own extremes and integrals
(:data:`sim.vertical.SUMMARY`): the integrator computes them on the step's
exact polynomial (peaks by Newton's method on the derivative, the work and
the dissipation by Gauss-Legendre rules that integrate the product
polynomials exactly), in the same compiled function that advances the step.
The metrics of an orbit are their maxima and sums, as accurate as the
integration itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim import HybridTrajectory
from sim.vertical import FLOOR, HAND, SUMMARY

__all__ = ["OrbitMetrics", "MetricLabel", "METRIC_LABELS", "orbit_metrics", "polynomial_maximum",
           "period_apexes"]

_MAX_HEIGHT, _HAND_FORCE, _HAND_POWER, _HAND_WORK, _FLOOR_FORCE, _FLOOR_DISSIPATION = (
    SUMMARY.index(k) for k in SUMMARY)


@dataclass(frozen=True)
class OrbitMetrics:
    """Metrics of one period kT of an orbit (totals over the k hand periods)."""

    apex_height: float
    """Highest position of the ball centre [m]."""
    peak_hand_force: float
    """max |F_H|, peak finger force on the ball [N]."""
    peak_floor_force: float
    """max F_F, peak floor force [N]."""
    hand_contact_time: float
    """Total duration of hand contact [s]."""
    floor_contact_time: float
    """Total duration of floor contact [s]."""
    hand_work: float
    """W_H = ∫ (−F_H)(−dz_H/dt) dt, energy the hand injects [J]."""
    floor_dissipation: float
    """−∫ F_F·v dt, energy dissipated in the floor [J]."""
    peak_hand_power: float
    """max |F_H·dz_H/dt| [W]."""
    hand_contacts: int
    """Number of hand contacts."""
    floor_contacts: int
    """Number of floor contacts."""

    def to_dict(self) -> dict:
        """The metrics by field name, in field order (SI units as documented)."""
        return {name: getattr(self, name) for name in _METRIC_FIELDS}


_METRIC_FIELDS = tuple(OrbitMetrics.__dataclass_fields__)


@dataclass(frozen=True)
class MetricLabel:
    """What a metric is called, and its unit."""

    unit: str
    """The SI unit of its value (``-`` for a count)."""
    description: str
    """What it is, with the paper's symbol (the report's metrics table)."""
    label: str
    """Its short name (the rows of :func:`analysis.full_robot.three_columns`)."""


#: The one declaration of every metric's unit and names: the fields of
#: :class:`OrbitMetrics`, in field order, and ``period``, the cycle's period
#: that the 6-DoF runs measure (:meth:`sim.results.SimulationResult.metrics`).
METRIC_LABELS: dict[str, MetricLabel] = {
    "apex_height": MetricLabel("m", "highest ball-centre height z_B", "apex height"),
    "peak_hand_force": MetricLabel("N", "peak finger force max |F_H|", "peak finger force"),
    "peak_floor_force": MetricLabel("N", "peak floor force max F_F", "peak floor force"),
    "hand_contact_time": MetricLabel("s", "total duration of hand contact",
                                     "finger contact time"),
    "floor_contact_time": MetricLabel("s", "total duration of floor contact",
                                      "floor contact time"),
    "hand_work": MetricLabel("J", "energy injected by the hand W_H", "hand work per cycle"),
    "floor_dissipation": MetricLabel("J", "energy dissipated in the floor E_F",
                                     "floor dissipation per cycle"),
    "peak_hand_power": MetricLabel("W", "peak hand power max |F_H dz_H/dt|", "peak hand power"),
    "hand_contacts": MetricLabel("-", "number of hand contacts", "hand contacts"),
    "floor_contacts": MetricLabel("-", "number of floor contacts", "floor contacts"),
    "period": MetricLabel("s", "period of the cycle, floor touchdown to floor touchdown "
                               "(of an orbit: kT)", "period"),
}


def orbit_metrics(traj: HybridTrajectory) -> OrbitMetrics:
    """Metrics of a dense trajectory that spans exactly one period of an orbit
    (every step's summary already holds its extremes and integrals).

    Parameters
    ----------
    traj : sim.HybridTrajectory
        The trajectory over one orbit period kT, integrated with ``dense=True``.
        A contact that lasts through the whole trajectory without a switch
        counts as one contact.

    Returns
    -------
    OrbitMetrics

    Raises
    ------
    ValueError
        If ``traj`` has no dense steps.
    """
    if traj.segments is None:
        raise ValueError("orbit_metrics needs a trajectory integrated with dense=True")
    steps = np.array([seg.summary for seg in traj.segments])
    return OrbitMetrics(
        apex_height=float(np.max(steps[:, _MAX_HEIGHT])),
        peak_hand_force=float(np.max(steps[:, _HAND_FORCE])),
        peak_floor_force=float(np.max(steps[:, _FLOOR_FORCE])),
        hand_contact_time=traj.contact_time(HAND),
        floor_contact_time=traj.contact_time(FLOOR),
        hand_work=float(np.sum(steps[:, _HAND_WORK])),
        floor_dissipation=float(np.sum(steps[:, _FLOOR_DISSIPATION])),
        peak_hand_power=float(np.max(steps[:, _HAND_POWER])),
        hand_contacts=traj.entries(HAND) + _open_contact(traj, HAND),
        floor_contacts=traj.entries(FLOOR) + _open_contact(traj, FLOOR),
    )


_GRID = np.linspace(0.0, 1.0, 33)


def polynomial_maximum(coeffs: np.ndarray, end: float, start: float = 0.0) -> float:
    """Maximum of Σ c_n s^n over s ∈ [start, end]: the best of a sampled
    grid, refined by Newton's method on the derivative (to machine precision
    for the smooth polynomials of one step).

    Parameters
    ----------
    coeffs : array_like
        The coefficients c_n, constant term first (trailing zeros ignored; none
        at all: the maximum is 0).
    end : float
        Upper end of the interval in the step's local time s [s].
    start : float
        Lower end of the interval in local time [s].
    """
    coeffs = np.trim_zeros(np.asarray(coeffs, dtype=float), "b")
    if coeffs.size == 0:
        return 0.0
    s = start + (end - start) * _GRID
    values = np.polynomial.polynomial.polyval(s, coeffs)
    i = int(np.argmax(values))
    d1 = np.polynomial.polynomial.polyder(coeffs)
    d2 = np.polynomial.polynomial.polyder(d1)
    x = s[i]
    for _ in range(8):
        curvature = np.polynomial.polynomial.polyval(x, d2)
        if curvature >= 0:
            break
        x = min(max(x - np.polynomial.polynomial.polyval(x, d1) / curvature, start), end)
    return float(max(values[i], np.polynomial.polynomial.polyval(x, coeffs)))


def period_apexes(traj: HybridTrajectory, period: float, periods: int) -> np.ndarray:
    """Highest ball-centre height [m] in each hand period [nT, (n+1)T) of a
    dense trajectory that starts at t = 0 (steps straddling nT are split).

    Parameters
    ----------
    traj : sim.HybridTrajectory
        A trajectory integrated with ``dense=True`` from t = 0.
    period : float
        The hand period T [s].
    periods : int
        Number of hand periods n = 0, …, periods − 1 to report [-]; a period
        that no step reaches stays −inf.
    """
    apex = np.full(periods, -np.inf)
    for seg in traj.segments:
        t_end = seg.t0 + seg.duration
        first = int(np.floor(seg.t0 / period + 1e-12))
        for n in range(max(first, 0), min(int(np.ceil(t_end / period - 1e-12)), periods)):
            lo = max(n * period, seg.t0) - seg.t0
            hi = min((n + 1) * period, t_end) - seg.t0
            if hi > lo:
                apex[n] = max(apex[n], polynomial_maximum(seg.coefficients, hi, lo))
    return apex


def _open_contact(traj: HybridTrajectory, contact: int) -> int:
    """1 if the contact lasts through the whole trajectory without a switch
    (e.g. a ball resting on the floor), else 0."""
    switched = any(c == contact for _, c, _ in traj.events)
    return int(not switched and traj.start_mode[contact])
