"""Optimal hand trajectories and hand/motion co-design.

* :mod:`analysis.optimal.problem` — the periodic optimal-control problem
  (decision, dynamics, task, constraints, objectives), stated apart from
* :mod:`analysis.optimal.transcription` — its transcription into a nonlinear
  program, solved by IPOPT, assembled from
  :mod:`analysis.optimal.shooting` (the cycle: closed-form flights,
  Taylor-series multiple shooting of the contacts, the monodromy matrix from
  the steps' sensitivities), :mod:`analysis.optimal.constraints` (hand limits,
  stability, robust corners, co-design), :mod:`analysis.optimal.arm_limits`
  (the LWR 4's joint torques, motor torques and joint speeds along the
  stroke, ``--robot lwr``) and :mod:`analysis.optimal.objectives`;
* :mod:`analysis.optimal.initial_guess` — the paper's orbit as a cold start;
* :mod:`analysis.optimal.workflow` — solve, write and verify a trajectory file;
* :mod:`analysis.optimal.comparison` — the optima against the sinusoids
  (measured by :mod:`analysis.trajectory_measures`);
  :mod:`analysis.optimal.ablation` — the robust problem's constraints one by one.
"""

from analysis.optimal.problem import (OBJECTIVES, PHASES, CodesignBounds, DribblingTask,
                                      HandLimits, ObjectiveError, OptimalControlProblem)
from analysis.optimal.transcription import Discretisation, OptimalResult, Transcription, solve

__all__ = ["OBJECTIVES", "PHASES", "CodesignBounds", "DribblingTask", "HandLimits",
           "ObjectiveError", "OptimalControlProblem", "Discretisation", "OptimalResult",
           "Transcription", "solve"]
