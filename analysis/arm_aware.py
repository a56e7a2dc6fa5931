"""The arm-aware 1-DoF model: orbits, multipliers and decay with the hand as
the arm's effective vertical mass behind its impedance (``--robot lwr`` on
``dribble fixed-point``).

The model is the 1-DoF engine's own (:class:`sim.VerticalModel` with
``hand_model="arm"``): the same contact laws, closed-form flights and Taylor
contacts, with the hand's deflection from its command, e = z_H − z_c, and its
rate as two more states. At the set-point's pose the arm's hand obeys
``Λ_z·ë + D_z·ė + K_z·e = F`` (the commanded motion fed forward, F the finger
force on it; :class:`sim.robot.lwr.VerticalImpedance` gives Λ_z, K_z, D_z and
what the reduction leaves out), so the return maps are 4-dimensional, with
four multipliers: the ball's two, moved by the hand's yield, and the hand's
own pair, which its damping makes small within one period.

Orbits are found from the ideal hand's (:mod:`analysis.orbit_search`, the
complete search in two dimensions): each is the start of Newton's method in
four, with the hand on its command (e = ė = 0). An orbit of the arm-aware
model with no counterpart on the ideal hand is not found this way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.fixed_points import FixedPointSolver, Orbit, same_orbit
from analysis.orbit_search import best_orbit, search_orbits
from analysis.validation import fitted_rate
from sim import ParameterSet, model_of

__all__ = ["ArmAwareResult", "arm_aware_solver", "arm_aware_orbits", "arm_aware_decay",
           "lifted_point", "arm_aware_search"]


def arm_aware_solver(params: ParameterSet, section: str = "strobe",
                     period_multiple: int = 1) -> FixedPointSolver:
    """The fixed-point solver of the arm-aware model at a parameter set.

    Parameters
    ----------
    params : ParameterSet
        The parameter set; the arm's Λ_z, K_z, D_z come from its task pose.
    section : {"strobe", "floor"}
        Poincaré section: hand phase 0, coordinates (z, v, e, ė), or the floor
        touchdown, coordinates (phase, v, e, ė).
    period_multiple : int
        k >= 1.

    Raises
    ------
    sim.ParameterError
        Naming ``trajectory.offset`` when the arm does not reach the set-point.
    """
    return FixedPointSolver(params, section, period_multiple,
                            model=model_of(params, hand_model="arm"))


def lifted_point(point) -> np.ndarray:
    """A point of the ideal hand's section, (z, v) or (phase, v), with the arm's
    hand on its command (e = ė = 0); a 4-vector is returned as it is.

    Parameters
    ----------
    point : array_like, shape (2,) or (4,)
        Section coordinates.

    Raises
    ------
    ValueError
        For any other length.
    """
    point = np.asarray(point, dtype=float).ravel()
    if point.size == 2:
        return np.r_[point, 0.0, 0.0]
    if point.size == 4:
        return point
    raise ValueError(f"a section point of the arm-aware model has 4 coordinates (or the ideal "
                     f"hand's 2); got {point.size}")


@dataclass
class ArmAwareResult:
    """The arm-aware orbits of a parameter point, or why there are none."""

    orbits: list[Orbit]
    """Dribbling orbits of the arm-aware model, smallest spectral radius first."""
    explanation: Orbit | None
    """Without orbits: the ``no-orbit``/``failed`` result with its reason."""
    ideal_orbits: list[Orbit]
    """The ideal hand's orbits they were continued from."""


def arm_aware_orbits(params: ParameterSet, section: str = "strobe", period_multiple: int = 1,
                     guess=None, every: bool = False) -> ArmAwareResult:
    """The arm-aware model's dribbling orbits, from the ideal hand's.

    Parameters
    ----------
    params : ParameterSet
        The parameter set.
    section, period_multiple : the section and k, as :func:`arm_aware_solver`.
    guess : array_like, optional
        A start in section coordinates: 4 values start Newton's method on the
        arm-aware model directly; 2 are a guess for the ideal hand's orbit.
    every : bool
        Continue every orbit of the ideal hand's complete search
        (:func:`~analysis.orbit_search.search_orbits`), not only its least
        unstable one.

    Returns
    -------
    ArmAwareResult
    """
    arm = arm_aware_solver(params, section, period_multiple)
    ideal = FixedPointSolver(params, section, period_multiple)
    orbits: list[Orbit] = []
    if guess is not None and np.size(guess) == 4:
        direct = arm.refine(lifted_point(guess))
        if direct.is_orbit:
            orbits.append(direct)
    ideal_guess = None if guess is None else np.asarray(guess, dtype=float).ravel()[:2]
    if every:
        search = search_orbits(ideal, guess=ideal_guess)
        ideal_orbits, explanation = search.orbits, search.explanation
    else:
        best = best_orbit(ideal, ideal_guess)
        ideal_orbits, explanation = ([best], None) if best.is_orbit else ([], best)
    orbits, failure = _continued(arm, ideal_orbits, orbits)
    if orbits:
        return ArmAwareResult(orbits, None, ideal_orbits)
    return ArmAwareResult([], explanation or failure, ideal_orbits)


def _continued(solver: FixedPointSolver, ideal_orbits, known=()) -> tuple[list, Orbit | None]:
    """The ideal hand's orbits continued to the arm's hand (Newton from e = ė = 0),
    new ones only, smallest spectral radius first; and, when none continues,
    the first failure as a ``no-orbit``/``failed`` Orbit with its reason."""
    orbits, failures = list(known), []
    for orbit in ideal_orbits:
        lifted = solver.refine(lifted_point(orbit.state))
        if not lifted.is_orbit:
            failures.append(lifted)
        elif not any(same_orbit(o, lifted.state, solver) for o in orbits):
            orbits.append(lifted)
    orbits.sort(key=lambda o: o.spectral_radius)
    failure = None if orbits or not failures else Orbit(
        failures[0].status, f"the ideal hand's orbit does not continue to the arm's hand: "
                            f"{failures[0].reason}", solver.section, solver.k)
    return orbits, failure


def arm_aware_search(solver: FixedPointSolver):
    """The complete search for an arm-aware solver: the ideal hand's complete
    search (:func:`~analysis.orbit_search.search_orbits`) at the same
    parameters, section and k, each orbit continued to the arm's hand by
    Newton's method in four dimensions (see the module's text).

    Parameters
    ----------
    solver : FixedPointSolver
        A solver of the arm-aware model (:func:`arm_aware_solver`).

    Returns
    -------
    analysis.orbit_search.SearchResult
        The arm-aware orbits, smallest spectral radius first (the ideal
        search's box and counts), or the explanation.
    """
    import dataclasses

    result = search_orbits(FixedPointSolver(solver.params, solver.section, solver.k))
    orbits, failure = _continued(solver, result.orbits)
    explanation = None if orbits else result.explanation or failure
    return dataclasses.replace(result, orbits=orbits, explanation=explanation)


def arm_aware_decay(params: ParameterSet, orbit: Orbit, perturbation: float,
                    periods: int) -> tuple[float, np.ndarray]:
    """The decay per period of a δz perturbation of the arm-aware orbit's strobe
    state (the hand on its orbit): δ_k the height of the iterates less z*, and
    exp of the least-squares slope of log|δ_k| (as
    :func:`analysis.full_robot.decay_rate` measures it on the 6-DoF runs).

    Parameters
    ----------
    params : ParameterSet
        The parameter set of the orbit.
    orbit : Orbit
        Its period-1 arm-aware orbit (``strobe_state`` (z, v, e, ė)).
    perturbation : float
        δz [m].
    periods : int
        K, periods fitted [-].
    """
    solver = arm_aware_solver(params)
    x_star = np.asarray(orbit.strobe_state, dtype=float)
    x = x_star + np.r_[perturbation, 0.0, 0.0, 0.0]
    delta = [perturbation]
    for _ in range(periods):
        x = np.asarray(solver.model.integrate(x, 0.0, solver.p, periods=1).x_end, dtype=float)
        delta.append(x[0] - x_star[0])
    delta = np.array(delta)
    return fitted_rate(delta), delta
