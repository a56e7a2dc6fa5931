"""From a problem to a verified trajectory file.

* :func:`optimize` solves a problem, reusing the built transcription of an
  earlier problem of the same structure (its parameters and task apex are
  NLP parameters), and solves a co-design problem from the fixed-hand optimum
  (a homotopy: the finger parameters join a problem that is already solved);
* :func:`write_optimum` writes the trajectory file of docs/outputs.rst, with the
  optimiser's prediction;
* :func:`verify` plays the file back through the event-located engine, finds
  the fixed point afresh and compares it with the prediction.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.arm_aware import arm_aware_solver
from analysis.fixed_points import FixedPointSolver, Orbit
from analysis.optimal.initial_guess import baseline_guess, sine_for_task
from analysis.optimal.problem import OptimalControlProblem
from analysis.optimal.transcription import Discretisation, OptimalResult, Transcription
from controllers.trajectory_file import write_trajectory_file
from sim import ParameterSet

__all__ = ["optimize", "write_optimum", "verify", "Verification", "playback_parameters",
           "STATE_TOLERANCE", "MONODROMY_TOLERANCE"]

#: Playback agrees with the prediction when the fixed point found afresh lies
#: within this distance of the predicted state [m, m/s] ...
STATE_TOLERANCE = 1e-7
#: ... and its Jacobian differs from the predicted monodromy matrix by at most
#: this, relative to the larger of 1 and the matrix's largest entry. Both the
#: transcription and the engine integrate with the same Taylor scheme; the
#: measured differences are 1e-10 to 1e-9 (state) and 1e-10 to 1e-8 (matrix).
MONODROMY_TOLERANCE = 1e-6

_TRANSCRIPTIONS: dict[tuple, Transcription] = {}


def _structure(problem: OptimalControlProblem, disc: Discretisation) -> tuple:
    """What an NLP fixes; everything else (parameters, apex) is an NLP parameter."""
    return (problem.objective, problem.codesign, problem.harmonics, problem.stability_margin,
            problem.limits, problem.bounds, problem.task.period, disc,
            problem.params.hand.fingers, problem.params.hand.finger_width, problem.robust,
            None if problem.arm is None else problem.arm.identity)


def transcription_for(problem: OptimalControlProblem,
                      discretisation: Discretisation | None = None) -> Transcription:
    """The transcription of a problem: built once per structure and process."""
    disc = discretisation or Discretisation()
    key = _structure(problem, disc)
    if key not in _TRANSCRIPTIONS:
        _TRANSCRIPTIONS[key] = Transcription(problem, disc)
    transcription = _TRANSCRIPTIONS[key]
    transcription.problem = problem
    transcription.set_problem_values(problem.params, problem.task.apex_height)
    return transcription


def optimize(problem: OptimalControlProblem, initial: dict | None = None,
             discretisation: Discretisation | None = None) -> OptimalResult:
    """Solve a problem: warm from ``initial`` (``result.values`` of a neighbouring
    solution), or cold from the paper's orbit (a co-design problem from the
    fixed-hand optimum of the same objective; a robust problem from the
    task-tuned sine, on the arm from the plain optimum of its harmonics and
    limits, its ``stability`` objective from the robust ``peak-power``
    optimum).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem to solve.
    initial : dict, optional
        Values of the decisions (:meth:`Transcription.variables`).
    discretisation : Discretisation, optional
        Step counts and samples (the defaults without it); the transcription
        is built once per structure and process and reused.

    Returns
    -------
    OptimalResult
        The solve; a co-design whose fixed-hand start fails returns that
        failure, its ``reason`` saying so.
    """
    transcription = transcription_for(problem, discretisation)
    if initial is None and problem.codesign:
        fixed = optimize(dataclasses.replace(problem, codesign=False), None, discretisation)
        if not fixed.ok:
            return dataclasses.replace(fixed, problem=problem,
                                       reason=f"the fixed-hand problem it starts from: {fixed.reason}")
        initial = dict(fixed.values, codesign=np.zeros(2))
        result = transcription.solve(initial)
        result.solve_seconds += fixed.solve_seconds
        return result
    if initial is None and problem.robust is not None and problem.objective == "stability":
        # From the sine, the robust ρ-epigraph exceeds IPOPT's iteration limit
        # (1500 iterations, 54 s, measured); from the robust peak-power
        # optimum it converges in some 40.
        start = optimize(dataclasses.replace(problem, objective="peak-power"), None, discretisation)
        if not start.ok:
            return dataclasses.replace(start, problem=problem,
                                       reason=f"the robust peak-power problem it starts from: "
                                              f"{start.reason}")
        initial = {k: v for k, v in start.values.items() if k != "epigraph"}
        initial["epigraph"] = np.array([[start.spectral_radius]])
        result = transcription.solve(initial)
        result.solve_seconds += start.solve_seconds
        return result
    if initial is None and problem.robust is not None and problem.arm is not None:
        # On the arm, from the plain problem of the same harmonics and limits
        # (a homotopy, as co-design's): from the sine, whose stroke is 2.2
        # times joint 4's speed limit, IPOPT's restoration ended infeasible
        # (measured); from the plain optimum the corners and the window join
        # a problem that already meets the arm's limits.
        plain = optimize(dataclasses.replace(problem, robust=None), None, discretisation)
        if not plain.ok:
            return dataclasses.replace(plain, problem=problem,
                                       reason=f"the plain problem it starts from: {plain.reason}")
        result = transcription.solve(dict(plain.values))
        result.solve_seconds += plain.solve_seconds
        if result.status == "infeasible" and problem.arm.settings.joint_speeds:
            result = dataclasses.replace(result, reason=(
                f"{result.reason}; the plain problem it starts from is solved, the robust "
                f"one under the joint speeds is not (--joint-speeds free bounds the torques "
                f"alone)"))
        return result
    if initial is None:
        # The robust problem starts from the plain sine with the task's apex:
        # inside the acceleration limit, decelerating around the contact.
        start = sine_for_task(problem.params, problem.task.apex_height,
                              hand_model="arm" if problem.robot == "lwr" else "ideal") \
            if problem.robust is not None else None
        initial = baseline_guess(problem, transcription.disc, start)
    return transcription.solve(initial)


def playback_parameters(result: OptimalResult, path) -> ParameterSet:
    """The problem's parameters with the trajectory file (and co-designed fingers).

    Parameters
    ----------
    result : OptimalResult
        The optimum (its problem's parameters and period T, its ``hand``).
    path : path
        The trajectory file written by :func:`write_optimum`; the parameters
        refer to it by absolute path (``trajectory.shape = "file"``).
    """
    changes = {"trajectory.shape": "file", "trajectory.file": str(Path(path).resolve()),
               "trajectory.period": result.problem.task.period}
    for key, value in (result.hand or {}).items():
        changes[f"hand.{key}"] = value
    return result.problem.params.replace(**changes)


def write_optimum(result: OptimalResult, path) -> Path:
    """The trajectory file of an optimum (docs/outputs.rst), phase 0 in the middle
    of the flight up (:attr:`OptimalResult.origin_shift` after the hand exit).

    Parameters
    ----------
    result : OptimalResult
        An optimum (``result.ok``): its series, period, predicted state,
        multipliers, metrics and phase durations, and its solver statistics.
    path : path
        The file to write (its folder is created).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        When ``result`` is not an optimum.
    """
    if not result.ok:
        raise ValueError(f"no trajectory to write: {result.status} ({result.reason})")
    prob = result.problem
    predicted = {
        "state": [float(c) for c in result.state],
        "multipliers": [[float(m.real), float(m.imag)] for m in result.multipliers],
        "spectral_radius": result.spectral_radius,
        "metrics": result.predicted,
        "monodromy": result.monodromy.tolist(),
        "phase_durations": {"flight down": float(result.durations[0]),
                            "floor contact": float(result.durations[1]),
                            "flight up": float(result.durations[2]),
                            "hand contact, rising": float(result.durations[3]),
                            "hand contact, falling": float(result.durations[4])},
    }
    params = prob.params.replace(**{f"hand.{k}": v for k, v in (result.hand or {}).items()})
    extra = {
        "phase_origin": "phase 0 lies in the middle of the flight up of the optimal orbit "
                        f"({result.origin_shift:.6g} s after its hand exit)",
        "task": {"period": prob.task.period, "apex_height": prob.task.apex_height},
        "limits": dataclasses.asdict(prob.limits),
        "solver": {"status": result.ipopt_status, "iterations": result.iterations,
                   "seconds": result.solve_seconds, "objective_value": result.objective_value,
                   "limit_violation": result.limit_violation},
        "codesign": prob.codesign,
    }
    return write_trajectory_file(path, result.trajectory, prob.task.period, hand=result.hand,
                                 predicted=predicted, objective=prob.objective,
                                 params=params.to_dict(), extra=extra)


@dataclass
class Verification:
    """The playback of an optimum through the event-located engine.

    Attributes
    ----------
    verified : the orbit found afresh is a stable dribbling orbit that agrees
        with the prediction within :data:`STATE_TOLERANCE` and
        :data:`MONODROMY_TOLERANCE`.
    orbit : the orbit found afresh (its metrics are the engine's).
    state_error, monodromy_error : the differences to the prediction: the
        largest |Δz| [m] or |Δv| [m/s] of the fixed point, and the largest entry
        of the Jacobian's difference over max(1, the largest |entry| of the
        predicted matrix) [-]; None without an orbit.
    reason : why it is not verified (None when it is).
    """

    verified: bool
    orbit: Orbit
    state_error: float | None
    monodromy_error: float | None
    reason: str | None


def verify(result: OptimalResult, path) -> Verification:
    """Play a written optimum back and compare with its prediction.

    The fixed point is refined by Newton's method from the predicted state
    with the event-located engine, on the parameters of
    :func:`playback_parameters`.

    Parameters
    ----------
    result : OptimalResult
        The optimum with its prediction (state, monodromy matrix).
    path : path
        Its trajectory file (:func:`write_optimum`).
    """
    params = playback_parameters(result, path)
    # The model the optimum was computed on: with the arm, the arm's hand.
    solver = arm_aware_solver(params) if result.problem.robot == "lwr" else FixedPointSolver(params)
    solver.step_tolerance = 0.0  # converge the residual: the Jacobian belongs to the point
    orbit = solver.refine(result.state)
    if not orbit.is_orbit:
        return Verification(False, orbit, None, None,
                            f"no orbit at the predicted state in playback: {orbit.reason}")
    state_error = float(np.max(np.abs(orbit.state - result.state)))
    scale = max(1.0, float(np.max(np.abs(result.monodromy))))
    matrix_error = float(np.max(np.abs(orbit.jacobian - result.monodromy))) / scale
    problems = []
    if orbit.status != "stable":
        problems.append(f"the orbit found is {orbit.status}")
    if state_error > STATE_TOLERANCE:
        problems.append(f"its state differs by {state_error:.3g} (tolerance {STATE_TOLERANCE:g})")
    if matrix_error > MONODROMY_TOLERANCE:
        problems.append(f"its Jacobian differs from the predicted monodromy matrix by "
                        f"{matrix_error:.3g} (tolerance {MONODROMY_TOLERANCE:g})")
    return Verification(not problems, orbit, state_error, matrix_error,
                        "; ".join(problems) or None)
