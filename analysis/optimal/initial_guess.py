"""The initial guess of a cold solve: the nominal orbit of the ``paper`` trajectory.

The paper's hand motion is fitted by the Fourier series of the problem (least
squares on a fine grid) with its time origin moved to the orbit's hand exit,
the phase durations are the orbit's, and every node of the transcription
takes the orbit's state at its time (from the engine's dense output).
"""

from __future__ import annotations

import numpy as np

from analysis.fixed_points import FixedPointSolver
from analysis.orbit_search import best_orbit
from analysis.optimal.problem import OptimalControlProblem
from controllers.trajectories import FourierTrajectory
from sim import ParameterError
from sim.vertical import FLOOR, HAND

__all__ = ["baseline_guess"]


def baseline_guess(problem: OptimalControlProblem, disc) -> dict:
    """Values of the transcription's decisions along the paper's nominal orbit.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem: its parameter point (trajectory shape replaced by
        ``"paper"``), its harmonics K, objective and co-design.
    disc : Discretisation
        The step counts of the contacts, which fix the number of nodes.

    Returns
    -------
    dict
        Keyed like
        :meth:`~analysis.optimal.transcription.Transcription.variables`:
        ``c``, ``d`` [s], ``x_exit``, ``x_floor``, ``x_rise``, ``x_fall``
        [m, m/s], the paper orbit's peak or ρ as ``epigraph`` (not for
        ``energy``), and zeros for ``codesign`` (the given fingers).

    Raises
    ------
    sim.ParameterError
        Naming ``trajectory`` when the paper trajectory has no orbit.
    """
    params = problem.params.replace(**{"trajectory.shape": "paper", "trajectory.file": ""})
    solver = FixedPointSolver(params)
    orbit = best_orbit(solver)
    if not orbit.is_orbit:
        raise ParameterError("trajectory", f"no paper orbit to start from: {orbit.reason}")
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
    paper = lambda t: model.signals(t, np.zeros((2, np.size(t))), p)["hand_height"]  # noqa: E731
    fit = FourierTrajectory.fit(lambda t: paper(t + t_exit), period, problem.harmonics)

    def states(t0, duration, steps):
        return np.column_stack([traj.state_at(t0 + duration * j / steps) for j in range(steps + 1)])

    d = np.array([t_touch - t_exit, t_lift - t_touch, t_entry - t_lift, t_apex - t_entry,
                  t_next_exit - t_apex])
    guess = {
        "c": np.array([fit.mean, *fit.cosines, *fit.sines]),
        "d": d,
        "x_exit": traj.state_at(t_exit),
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
