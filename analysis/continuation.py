"""Continuation of dribbling orbits from one parameter value to the next.

Region maps (:mod:`analysis.regions`, along each grid row) and bifurcation
diagrams (:mod:`analysis.bifurcation`, along one parameter) follow the
orbits of a parameter value to the next the same way, by
:func:`continue_orbits`:

1. each orbit of the previous value is continued by Newton's method
   (:meth:`analysis.fixed_points.FixedPointSolver.refine`) from a predictor
   (:func:`secant_predictor`), and if that fails from fallback starts (the
   plain previous state, or its other cycle points);
2. the caller may add guesses of its own (the bifurcation diagram adds the
   flips of the half-period branches);
3. the complete search (:func:`analysis.orbit_search.search_orbits`) runs at
   the first value, wherever a continued branch is lost or nothing was
   continued, and every :data:`COLD_SEARCH_SPACING` values while no stable
   orbit is tracked, so that no value is reported without a stable orbit
   while one exists in the search box; its orbits join the continued ones.

An orbit already found at the value (on any of its k returns) is not added
twice.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

import numpy as np

from analysis.fixed_points import FixedPointSolver, Orbit, same_orbit
from analysis.orbit_search import search_orbits

__all__ = ["COLD_SEARCH_SPACING", "PREDICTOR_JUMP", "Start", "ContinuationStep",
           "secant_predictor", "continue_orbits", "no_fallbacks"]

#: Without a stable orbit among the continued ones, the complete search runs
#: again after this many values (1: at every such value).
COLD_SEARCH_SPACING = 1

#: A predictor only extrapolates between states closer than this (max norm of
#: the section coordinates): farther apart they are another cycle point or a
#: jump of the branch, and the previous state itself is the better guess.
PREDICTOR_JUMP = 0.05


def secant_predictor(state, previous, step: float | None = None,
                     previous_step: float | None = None) -> np.ndarray:
    """Secant predictor of a branch's next fixed point.

    On a uniform grid (no steps given) the guess is ``2·y − y_prev``; for steps
    of the parameter Δ (to the next value) and Δ_prev (from the value before),
    ``y + (y − y_prev)·Δ/Δ_prev``.

    Parameters
    ----------
    state : the branch's fixed point y at the last value (section coordinates).
    previous : its fixed point y_prev at the value before, or None.
    step, previous_step : Δ and Δ_prev [the parameter's unit], or None for a
        uniform grid.

    Returns
    -------
    The guess; the last state itself without a previous one or across a jump
    (:data:`PREDICTOR_JUMP`).
    """
    state = np.asarray(state, dtype=float)
    if previous is None:
        return state
    previous = np.asarray(previous, dtype=float)
    if np.max(np.abs(state - previous)) > PREDICTOR_JUMP:
        return state
    if step is None:
        return 2 * state - previous
    return state + (state - previous) * step / previous_step


def no_fallbacks() -> tuple:
    """No fallback starts (the default of :attr:`Start.fallbacks`)."""
    return ()


@dataclass
class Start:
    """Where a continued orbit's Newton iteration starts.

    Attributes
    ----------
    guess : the predictor's guess.
    fallbacks : called when Newton from the guess fails: the starts to try
        next, in order (a start equal to the guess is skipped).
    tag : the caller's identity of the branch, handed back to ``place``.
    """

    guess: np.ndarray
    fallbacks: Callable[[], Sequence[np.ndarray]] = no_fallbacks
    tag: object = None


@dataclass
class ContinuationStep:
    """The orbits at one parameter value.

    Attributes
    ----------
    orbits : the orbits placed, in the order found (continued ones first).
    cold : whether the complete search ran.
    explanation : the search's reason when it found no orbit (else None).
    lost : whether a continued branch was lost.
    """

    orbits: list[Orbit]
    cold: bool
    explanation: Orbit | None
    lost: bool


def continue_orbits(solver: FixedPointSolver, starts: Iterable[Start], index: int,
                    last_cold: int | None, *, first: bool,
                    extra_ladders: Callable[[bool], Iterable[Sequence[np.ndarray]]] | None = None,
                    place: Callable[[Orbit, object], bool] | None = None) -> ContinuationStep:
    """The orbits at one parameter value, continued from the value before.

    Parameters
    ----------
    solver : the solver of this value.
    starts : one :class:`Start` per orbit of the previous value.
    index : this value's index along the sweep.
    last_cold : index of the last value where the complete search ran (None:
        none yet).
    first : this is the first value (nothing to continue: the search runs).
    extra_ladders : called with whether anything was continued; returns
        lists of guesses, each tried in turn until one converges (the first
        orbit of a list is kept).
    place : called for every new orbit with the tag of its start (None for
        an orbit of the extra guesses or the search); returns whether the
        orbit was kept. A continued orbit that cannot be kept counts as lost.
        Default: keep every orbit.

    Returns
    -------
    ContinuationStep
    """
    place = place or (lambda orbit, tag: True)
    orbits: list[Orbit] = []
    lost = False

    def known(state) -> bool:
        return any(same_orbit(o, state, solver) for o in orbits)

    def keep(orbit: Orbit, tag) -> bool:
        if place(orbit, tag):
            orbits.append(orbit)
            return True
        return False

    for start in starts:
        orbit = solver.refine(start.guess)
        if not orbit.is_orbit:
            for fallback in start.fallbacks():
                if not np.array_equal(fallback, start.guess):
                    orbit = solver.refine(fallback)
                    if orbit.is_orbit:
                        break
        if not orbit.is_orbit:
            lost = True
        elif not known(orbit.state) and not keep(orbit, start.tag):
            lost = True

    for ladder in (extra_ladders(bool(orbits)) if extra_ladders is not None else ()):
        for guess in ladder:
            orbit = solver.refine(guess)
            if orbit.is_orbit:
                if not known(orbit.state):
                    keep(orbit, None)
                break

    last_cold = -COLD_SEARCH_SPACING if last_cold is None else last_cold
    stable = any(o.status == "stable" for o in orbits)
    cold = first or lost or not orbits or \
        (not stable and index - last_cold >= COLD_SEARCH_SPACING)
    explanation = None
    if cold:
        # The arm-aware model (four states) searches through the ideal hand's.
        if solver.model.n_x == 4:
            from analysis.arm_aware import arm_aware_search

            result = arm_aware_search(solver)
        else:
            result = search_orbits(solver)
        for orbit in result.orbits:  # smallest spectral radius first: they get room first
            if not known(orbit.state):
                keep(orbit, None)
        explanation = result.explanation
    return ContinuationStep(orbits, cold, explanation, lost)
