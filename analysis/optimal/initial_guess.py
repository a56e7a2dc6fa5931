"""The initial guess of a cold solve: the nominal orbit of a baseline
sinusoid, the ``paper`` trajectory (or, for the robust problem, the plain
sine with the task's apex, :func:`sine_for_task`).

The baseline's hand motion is fitted by the Fourier series of the problem
(least squares on a fine grid) with its time origin moved to the orbit's
hand exit, the phase durations are the orbit's, and every node of the
transcription takes the orbit's state at its time (from the engine's dense
output).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from analysis.arm_aware import arm_aware_orbits, arm_aware_solver, lifted_point
from analysis.fixed_points import FixedPointSolver, Orbit
from analysis.orbit_search import best_orbit
from analysis.optimal.problem import OptimalControlProblem
from controllers.trajectories import FourierTrajectory
from sim import ParameterError, ParameterSet
from sim.vertical import FLOOR, HAND

__all__ = ["baseline_guess", "sine_for_task"]

#: The sine's apex meets the task's within this [m].
_APEX_TOLERANCE = 1e-10


def baseline_guess(problem: OptimalControlProblem, disc, start: ParameterSet | None = None) -> dict:
    """Values of the transcription's decisions along a baseline's nominal orbit.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem: its parameter point (trajectory shape replaced by
        ``"paper"``), its harmonics K, objective and co-design.
    disc : Discretisation
        The step counts of the contacts, which fix the number of nodes.
    start : ParameterSet, optional
        The baseline with its own trajectory (e.g. :func:`sine_for_task`'s);
        the ``paper`` trajectory at the problem's point by default.

    Returns
    -------
    dict
        Keyed like
        :meth:`~analysis.optimal.transcription.Transcription.variables`:
        ``c``, ``d`` [s], ``x_exit``, ``x_floor``, ``x_rise``, ``x_fall``
        [m, m/s] (with the arm's hand, ``robot="lwr"``, the states of the
        baseline's arm-aware orbit: also e [m], ė [m/s]), the paper orbit's peak or ρ as ``epigraph`` (not for
        ``energy``), and zeros for ``codesign`` (the given fingers).

    Raises
    ------
    sim.ParameterError
        Naming ``trajectory`` when the paper trajectory has no orbit.
    """
    params = start if start is not None else \
        problem.params.replace(**{"trajectory.shape": "paper", "trajectory.file": ""})
    solver = FixedPointSolver(params)
    orbit = best_orbit(solver)
    if not orbit.is_orbit:
        raise ParameterError("trajectory", f"no paper orbit to start from: {orbit.reason}")
    if problem.robot == "lwr":
        # The arm's hand: the baseline's orbit continued to the yielding hand.
        solver = arm_aware_solver(params)
        orbit = solver.refine(lifted_point(orbit.strobe_state))
        if not orbit.is_orbit:
            raise ParameterError("trajectory", f"no orbit of the baseline with the arm's hand to "
                                               f"start from: {orbit.reason}")
    period = solver.period
    traj = solver.model.integrate(orbit.strobe_state, 0.0, solver.p, periods=2, dense=True)
    events = traj.events
    t_exit = next(t for t, c, entering in events if c == HAND and not entering)
    after = [(t, c, e) for t, c, e in events if t > t_exit]
    t_touch = next(t for t, c, e in after if c == FLOOR and e)
    t_lift = next(t for t, c, e in after if c == FLOOR and not e and t > t_touch)
    t_entry = next(t for t, c, e in after if c == HAND and e and t > t_lift)
    t_next_exit = next(t for t, c, e in after if c == HAND and not e and t > t_entry)
    t_apex = _apex_time(traj, t_entry, t_next_exit)
    model, p = solver.model, solver.p
    # The command z_c: the hand's height with the arm's hand on it (e = 0).
    paper = lambda t: model.signals(t, np.zeros((model.n_x, np.size(t))),  # noqa: E731
                                    p)["hand_height"]
    fit = FourierTrajectory.fit(lambda t: paper(t + t_exit), period, problem.harmonics)

    def state_at(t):
        if model.n_x == 2:
            return traj.state_at(t)
        # The dense output holds the ball's polynomials; the arm's hand is
        # integrated to t.
        return model.integrate(orbit.strobe_state, 0.0, p, t_end=t).x_end if t > 0 \
            else np.asarray(orbit.strobe_state, dtype=float)

    def states(t0, duration, steps):
        return np.column_stack([state_at(t0 + duration * j / steps) for j in range(steps + 1)])

    d = np.array([t_touch - t_exit, t_lift - t_touch, t_entry - t_lift, t_apex - t_entry,
                  t_next_exit - t_apex])
    guess = {
        "c": np.array([fit.mean, *fit.cosines, *fit.sines]),
        "d": d,
        "x_exit": state_at(t_exit),
        "x_floor": states(t_touch, d[1], disc.floor_steps),
        "x_rise": states(t_entry, d[3], disc.rise_steps),
        "x_fall": states(t_apex, d[4], disc.fall_steps)[:, 1:-1],
    }
    metrics = orbit.metrics
    guess["epigraph"] = {"energy": None, "peak-power": metrics.peak_hand_power,
                         "peak-force": metrics.peak_hand_force,
                         "stability": orbit.spectral_radius}[problem.objective]
    if guess["epigraph"] is None:
        del guess["epigraph"]
    if problem.codesign:
        guess["codesign"] = np.zeros(2)  # the given fingers (logarithmic decisions)
    return guess


def _apex_time(traj, t_entry: float, t_exit: float) -> float:
    """Time of v = 0 during the hand contact (bisection on the dense output)."""
    lo, hi = t_entry, t_exit
    if traj.state_at(lo)[1] <= 0:
        return lo
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if traj.state_at(mid)[1] > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def sine_for_task(params: ParameterSet, apex_height: float,
                  offsets=np.linspace(0.40, 0.80, 9), amplitudes: int = 10,
                  hand_model: str = "ideal") -> ParameterSet | None:
    """The plain sinusoid with the task's period whose orbit reaches the task's
    apex height, with the smallest spectral radius over the offset z0.

    At each offset the amplitude is continued over a grid (Newton's method from
    the previous amplitude's orbit, the complete search at the first), the
    first crossing of the task apex is located by the secant method (an
    amplitude of the grid already on the task is taken as it is; a bracket in
    which the search fails, the apex jumping between two orbit branches, is
    passed over), and the offset is then refined by Brent's bounded
    minimisation of ρ.

    Parameters
    ----------
    params : ParameterSet
        The parameter point; its period T is kept, its shape set to ``"sine"``.
    apex_height : float
        The task's apex height of the ball centre [m].
    offsets : array of float
        The grid of offsets z0 scanned before the refinement [m], increasing.
    amplitudes : int
        Number of amplitudes A of the grid at each offset, from 0.02 m to
        min(0.3 m, z0 − 2r − c_H − 1 mm).
    hand_model : {"ideal", "arm"}
        The hand the sine is tuned on: the ideal one, or the arm's behind its
        impedance (the arm-aware model, :mod:`analysis.arm_aware`; the orbits
        continued from the ideal hand's).

    Returns
    -------
    ParameterSet or None
        ``params`` with the sine's amplitude and offset; None when no offset
        of the grid reaches the task apex.
    """
    base = params.replace(**{"trajectory.shape": "sine", "trajectory.file": ""})
    r = params.ball.radius

    def solve(a: float, z0: float, guess=None) -> Orbit | None:
        try:
            point = base.replace(**{"trajectory.amplitude": a, "trajectory.offset": z0})
            solver = arm_aware_solver(point) if hand_model == "arm" else FixedPointSolver(point)
        except ParameterError:
            return None
        orbit = solver.refine(guess) if guess is not None else None
        if orbit is None or not orbit.is_orbit:
            if hand_model == "arm":
                found = arm_aware_orbits(point)
                orbit = found.orbits[0] if found.orbits else found.explanation
            else:
                orbit = best_orbit(solver)
        return orbit if orbit.is_orbit else None

    def crossing(z0: float, lower, upper):
        """(spectral radius, amplitude) where the apex crosses the task's
        between two amplitudes of the grid, (amplitude, orbit, apex gap) each
        with gaps of opposite signs; None when the secant search fails (no
        orbit inside, or the apex jumps across the task between two orbit
        branches instead of crossing it)."""
        (a0, _, g0), (a1, o1, g1) = lower, upper
        for _ in range(30):  # secant, kept inside the bracket
            am = a1 - g1 * (a1 - a0) / (g1 - g0) if g1 != g0 else 0.5 * (a0 + a1)
            if not min(a0, a1) < am < max(a0, a1):
                am = 0.5 * (a0 + a1)
            om = solve(am, z0, o1.state)
            if om is None:
                return None
            gm = om.metrics.apex_height - apex_height
            if abs(gm) < _APEX_TOLERANCE:
                return om.spectral_radius, am
            if g0 * gm < 0:
                a1, o1, g1 = am, om, gm
            else:
                a0, g0 = am, gm
        return None

    def at(z0: float):
        """(spectral radius, amplitude) of the sine at z0 with the task's apex."""
        a_max = min(0.3, z0 - 2 * r - params.robot.hand_clearance - 1e-3)
        if a_max <= 0.02:
            return np.inf, None
        previous = None
        for a in np.linspace(0.02, a_max, amplitudes):
            orbit = solve(a, z0, None if previous is None else previous[1].state)
            if orbit is None:
                previous = None
                continue
            gap = orbit.metrics.apex_height - apex_height
            # An amplitude of the grid on the task is the answer (a bracket
            # with it as an end would lose the sign change it rests on).
            if abs(gap) < _APEX_TOLERANCE:
                return orbit.spectral_radius, a
            if previous is not None and previous[2] * gap < 0:
                found = crossing(z0, previous, (a, orbit, gap))
                if found is not None:
                    return found
                # A failed search does not drop the offset: the task's apex
                # may still be crossed at a larger amplitude.
            previous = (a, orbit, gap)
        return np.inf, None

    scan = [(z0, *at(z0)) for z0 in offsets]
    best = min(scan, key=lambda entry: entry[1])
    if best[2] is None:
        return None
    i = [entry[0] for entry in scan].index(best[0])
    lo, hi = offsets[max(i - 1, 0)], offsets[min(i + 1, len(offsets) - 1)]
    refined = minimize_scalar(lambda z0: at(z0)[0], bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-4})
    rho, amplitude = at(float(refined.x))
    z0 = float(refined.x)
    if amplitude is None or rho > best[1]:
        z0, amplitude = best[0], best[2]
    return base.replace(**{"trajectory.amplitude": amplitude, "trajectory.offset": z0})
