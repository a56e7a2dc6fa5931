"""Validation of the 1-DoF analysis on the 6-DoF simulation (docs/model.rst, "The robot").

The ``vertical`` scenario runs the 6-DoF ball on the hand's axis, at the
contact distance of the 1-DoF model, without spin and with the lateral
control off: the 1-DoF model is its exact restriction, so the two must
agree, and they are computed by different integrators (closed-form flights
and Taylor series of order 24-32 in :mod:`sim.vertical`; RK4 substeps in
:mod:`sim.integrator`):

* started in the 1-DoF fixed point, the 6-DoF cycle must reproduce its apex
  height, period, contact times, peak forces and energies
  (:func:`validate_orbit`);
* started off it, the deviation from the fixed point at the strobe times
  n·kT of a period-k orbit must follow the 1-DoF return map ``P^k`` (its
  iterates, and to first order ``M^n·δ`` with the monodromy matrix M), so
  that it decays per period at the rate the multipliers predict
  (:func:`validate_decay`); the 6-DoF state at those times is interpolated
  between the loop's ticks (cubic Hermite in z with its rate v: exact in
  flight).

Tolerances, and why (:data:`TOLERANCES`): both integrators hold the state to
about 1e-10 over a cycle, and the robot's cubic interpolation of the hand
per tick stays within Δt⁴·max|d⁴z_H/dt⁴|/384 of the trajectory (below 1e-8 m); the peak forces of the 6-DoF run are the largest
of its substep samples, which miss the true peak by up to ``(h·ω)²/8``
relative (h the substep, ω the contact frequency): below 1e-5 at the
fingers and 1e-6 at the floor; the contact times come from located events;
the energies are quadratures integrated with the state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.fixed_points import FixedPointSolver, Orbit
from analysis.orbit_search import dribbling_orbit
from sim.parameters import ParameterError, ParameterSet
from sim.scenarios import SimulationResult, simulate

__all__ = ["TOLERANCES", "OrbitComparison", "DecayComparison", "orbit_start", "task_apex",
           "validate_orbit", "validate_decay", "vertical_state_at", "fitted_rate"]

#: metric → (tolerance, "abs" or "rel", why)
TOLERANCES = {
    "apex_height": (1e-7, "abs", "closed-form flights from states agreeing to 1e-10"),
    "period": (1e-8, "abs", "located touchdowns; the hand's cubic per tick is off the "
                            "trajectory by dt^4 max|d4z/dt4|/384 (nm for the optima)"),
    "hand_contact_time": (1e-8, "abs", "located contact events, as the period"),
    "floor_contact_time": (1e-8, "abs", "located contact events, as the period"),
    "peak_hand_force": (1e-5, "rel", "largest substep sample: (h·ω)²/8 ≈ 2e-6 below the peak"),
    "peak_floor_force": (1e-5, "rel", "largest substep sample, as above"),
    "hand_work": (1e-6, "rel", "quadrature with the state; the hand's speed from its cubic "
                               "per tick is off by dt^3 max|d4z/dt4|/96"),
    "floor_dissipation": (1e-6, "rel", "quadrature with the state, as the hand work"),
}


@dataclass
class OrbitComparison:
    """The 6-DoF cycle against the 1-DoF fixed point, metric by metric."""

    params: ParameterSet
    """The parameter set of both models."""
    orbit: Orbit
    """The 1-DoF fixed point, the reference."""
    rows: list[dict]
    """Per metric: ``metric``, ``one_dof``, ``six_dof`` (the worst of the
    cycles), ``difference``, ``tolerance``, ``kind`` (abs/rel), ``why``, ``passed``."""
    simulation: SimulationResult
    """The 6-DoF ``vertical`` run started at the orbit's strobe state."""

    @property
    def passed(self) -> bool:
        """Whether every metric agrees within its tolerance."""
        return all(r["passed"] for r in self.rows)


@dataclass
class DecayComparison:
    """Deviations from a period-k fixed point at the strobe times n·kT."""

    periods: np.ndarray
    """(K + 1,) the return indices n = 0, …, K of the orbit's map P^k, at the
    times n·kT."""
    simulated: np.ndarray
    """(K + 1, 2) 6-DoF deviations (z, v) from the fixed point [m, m/s] at the
    times n·kT, interpolated between the loop's ticks."""
    iterated: np.ndarray
    """(K + 1, 2) deviations of the 1-DoF map's iterates (P^k)^n(x* + δ) [m, m/s]."""
    linear: np.ndarray
    """(K + 1, 2) first-order prediction M^n·δ [m, m/s]."""
    spectral_radius: float
    """ρ, the largest multiplier modulus of the 1-DoF orbit [-]: the decay per
    period kT that the analysis predicts."""
    fitted_rate: float
    """exp of the least-squares slope over n of the log of the 6-DoF
    deviation's amplitude along the slowest eigenvector of M: the decay per
    period kT that the simulation shows, to compare with ρ [-]."""
    map_error: float
    """max |6-DoF − 1-DoF iterates| [m or m/s]."""
    modal_amplitude: np.ndarray
    """(K + 1,) the 6-DoF deviation's amplitude along M's slowest eigenvector."""
    simulation: SimulationResult
    """The 6-DoF ``vertical`` run from the perturbed state x* + δ."""


def orbit_start(params: ParameterSet, orbit: Orbit | None = None) -> tuple[float, float]:
    """The ball's state (z [m], v [m/s]) at hand phase 0 on the 1-DoF orbit
    (:func:`analysis.orbit_search.dribbling_orbit`, unless given): where the
    scenarios of :mod:`sim.scenarios` start.

    Parameters
    ----------
    params : ParameterSet
        The parameter set whose period-1 strobe orbit is searched.
    orbit : Orbit, optional
        That orbit, if already solved.

    Raises
    ------
    analysis.orbit_search.NoOrbitError
        A :class:`sim.ParameterError` naming ``trajectory`` when there is no
        orbit to start from.
    """
    return tuple(float(c) for c in dribbling_orbit(params, orbit).strobe_state)


def task_apex(params: ParameterSet, orbit: Orbit | None = None) -> float:
    """The apex height [m] of the commanded cycle: the 1-DoF orbit's (as in
    :func:`orbit_start`), which a 6-DoF run's verdict compares with.

    Parameters
    ----------
    params : ParameterSet
        The parameter set whose period-1 strobe orbit is searched.
    orbit : Orbit, optional
        That orbit, if already solved.

    Raises
    ------
    sim.ParameterError
        Naming ``trajectory`` when there is no orbit
        (:class:`~analysis.orbit_search.NoOrbitError`) or it has no metrics.
    """
    orbit = dribbling_orbit(params, orbit)
    if orbit.metrics is None:
        raise ParameterError("trajectory", "the 1-DoF orbit has no metrics")
    return float(orbit.metrics.apex_height)


def validate_orbit(params: ParameterSet, cycles: int = 5,
                   orbit: Orbit | None = None) -> OrbitComparison:
    """The ``vertical`` scenario from the 1-DoF fixed point against that orbit
    (:func:`analysis.orbit_search.dribbling_orbit`: the least unstable one, unless given).

    Parameters
    ----------
    params : ParameterSet
        The parameter set of both models.
    cycles : int
        Cycles compared [-]: the run lasts cycles + 1 hand periods, its last
        ``cycles`` touchdown-to-touchdown cycles are compared, and each
        metric's worst cycle is reported against its tolerance
        (:data:`TOLERANCES`).
    orbit : Orbit, optional
        The period-1 strobe orbit of ``params``, if already solved.

    Raises
    ------
    analysis.orbit_search.NoOrbitError
        If there is no 1-DoF orbit (a :class:`sim.ParameterError`, hence a
        ``ValueError``).
    """
    orbit = dribbling_orbit(params, orbit)
    period = FixedPointSolver(params).period
    result = simulate(params, "vertical", orbit_start(params, orbit),
                      duration=(cycles + 1) * period, progress=False)
    sim_cycles = result.cycle_metrics()[-cycles:]
    ref = orbit.metrics.to_dict()
    ref["period"] = period
    rows = []
    for key, (tol, kind, why) in TOLERANCES.items():
        values = np.array([c[key] for c in sim_cycles])
        worst = values[np.argmax(np.abs(values - ref[key]))]
        diff = float(worst - ref[key])
        scale = abs(ref[key]) if kind == "rel" else 1.0
        rows.append({"metric": key, "one_dof": float(ref[key]), "six_dof": float(worst),
                     "difference": diff, "tolerance": tol, "kind": kind, "why": why,
                     "passed": abs(diff) <= tol * scale})
    return OrbitComparison(params, orbit, rows, result)


def validate_decay(params: ParameterSet, perturbation=(0.005, 0.0), periods: int = 8,
                   orbit: Orbit | None = None) -> DecayComparison:
    """A vertical perturbation δ = (δz [m], δv [m/s]) of a period-k fixed
    point, followed for ``periods`` periods kT in the 6-DoF ``vertical``
    scenario and by the 1-DoF return map P^k.

    Parameters
    ----------
    params : ParameterSet
        The parameter set of both models.
    perturbation : (float, float)
        δ = (δz [m], δv [m/s]), added to the fixed point's strobe state.
    periods : int
        Periods K of the orbit followed [-]: K returns of P^k, K·k·T of
        simulated time.
    orbit : Orbit, optional
        A strobe orbit of ``params`` of any period multiple k (default: the
        period-1 one, :func:`analysis.orbit_search.dribbling_orbit`); its
        Jacobian is the monodromy matrix M of P^k.

    Raises
    ------
    analysis.orbit_search.NoOrbitError
        If there is no 1-DoF orbit (a :class:`sim.ParameterError`, hence a
        ``ValueError``).
    ValueError
        For an orbit on another section than the strobe one, or a 6-DoF run
        that ended before K·k·T.
    """
    orbit = dribbling_orbit(params, orbit)
    if orbit.section != "strobe":
        raise ValueError(f"orbit: on the {orbit.section!r} section; allowed: an orbit on the "
                         f"'strobe' section (its Jacobian is the monodromy matrix in (z, v))")
    k = orbit.period_multiple
    solver = FixedPointSolver(params, "strobe", k)
    period = k * solver.period
    x_star = np.asarray(orbit.strobe_state)
    delta = np.asarray(perturbation, dtype=float)
    start = x_star + delta
    # Whole ticks that reach the last strobe time (the loop runs whole ticks).
    dt = 1.0 / params.sensor.rate
    ticks = math.ceil(periods * period / dt - 1e-9)
    result = simulate(params, "vertical", tuple(start), duration=ticks * dt, progress=False)
    ns = np.arange(periods + 1)
    simulated = vertical_state_at(result, ns * period) - x_star
    iterated = [start - x_star]
    x = start.copy()
    for _ in range(periods):
        x = solver.model.integrate(x, 0.0, solver.p, periods=k).x_end
        iterated.append(x - x_star)
    iterated = np.array(iterated)
    jac = np.asarray(orbit.jacobian)
    linear = np.array([np.linalg.matrix_power(jac, n) @ delta for n in ns])
    # In the eigen-coordinates of M a deviation's modal amplitudes decay
    # exactly like |λ|^n (to first order): fit the slowest one.
    values, vectors = np.linalg.eig(jac)
    modal = np.abs(np.linalg.solve(vectors, simulated.T.astype(complex))).T
    slowest = int(np.argmax(np.abs(values)))
    slope = np.polyfit(ns, np.log(modal[:, slowest]), 1)[0]
    return DecayComparison(ns, simulated, iterated, linear, orbit.spectral_radius,
                           float(np.exp(slope)), float(np.max(np.abs(simulated - iterated))),
                           modal[:, slowest], result)


def vertical_state_at(result: SimulationResult, times) -> np.ndarray:
    """The ball's height and vertical velocity (z [m], v [m/s]) of a 6-DoF run
    at given times, between its logged ticks.

    Cubic Hermite interpolation of z from z and its rate v at the two ticks
    around each time, and v its derivative: exact in flight (z quadratic in
    t), within Δt⁴·max|d⁴z/dt⁴|/384 in z in a contact (Δt the tick); at a
    tick's own time it is that tick's state.

    Parameters
    ----------
    result : SimulationResult
        The run (its log's ``ball_state`` at the times ``log.time``).
    times : array_like
        The times [s], within the run.

    Returns
    -------
    numpy.ndarray
        (len(times), 2) the states (z, v) at ``times``.

    Raises
    ------
    ValueError
        For a time outside the run (one that ended early, say).
    """
    t = result.log.time
    ball = result.log["ball_state"]
    times = np.asarray(times, dtype=float)
    slack = 1e-9 * (t[-1] - t[0]) / max(len(t) - 1, 1)
    if np.any(times < t[0] - slack) or np.any(times > t[-1] + slack):
        raise ValueError(f"times: {times.min():.6g} to {times.max():.6g} s; allowed: within "
                         f"the run, {t[0]:.6g} to {t[-1]:.6g} s")
    i = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 2)
    h = t[i + 1] - t[i]
    s = (times - t[i]) / h
    z0, v0, z1, v1 = ball[i, 2], ball[i, 5], ball[i + 1, 2], ball[i + 1, 5]
    z = ((2 * s**3 - 3 * s**2 + 1) * z0 + (s**3 - 2 * s**2 + s) * h * v0
         + (3 * s**2 - 2 * s**3) * z1 + (s**3 - s**2) * h * v1)
    v = ((6 * s**2 - 6 * s) * z0 / h + (3 * s**2 - 4 * s + 1) * v0
         + (6 * s - 6 * s**2) * z1 / h + (3 * s**2 - 2 * s) * v1)
    return np.column_stack([z, v])


def fitted_rate(delta: np.ndarray) -> float:
    """exp of the least-squares slope of log|δ_k| over k; NaN with fewer than
    three entries above 1e-7 m.

    Parameters
    ----------
    delta : (K + 1,) δ_k, a perturbation's size at the strobe times [m].
    """
    keep = np.abs(delta) > 1e-7
    if keep.sum() < 3:
        return math.nan
    return float(np.exp(np.polyfit(np.flatnonzero(keep), np.log(np.abs(delta[keep])), 1)[0]))
