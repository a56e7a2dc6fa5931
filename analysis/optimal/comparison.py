"""The sinusoidal feed-forward against the optimal trajectories, metric by metric.

Every row is a trajectory as it would be played back, measured by
:func:`analysis.trajectory_measures.measure_trajectory` (the event-located
engine, :mod:`sim.vertical`): the ``paper`` sinusoid at the parameter point;
the ``sine`` sinusoid with the paper's task (the period, and the amplitude and
offset that give the paper's apex height with the smallest spectral radius,
:func:`analysis.optimal.initial_guess.sine_for_task`); each optimum, and each
robust optimum (``"<objective>-robust"``), from its trajectory file. Per row:

* the orbit metrics (docs/model.rst, "The 1-DoF hybrid system"), the peak hand acceleration, the
  spectral radius and multipliers;
* the measures of how far the cycle forgives (:mod:`analysis.trajectory_measures`):
  the basin of attraction and its curve, the robustness under parameter
  perturbations, the other attractors and the 6-DoF recovery;
* for an optimum, the optimiser's result and whether its 1-DoF playback
  agrees with the optimiser's prediction
  (:func:`analysis.optimal.workflow.verify`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from analysis.arm_aware import arm_aware_orbits
from analysis.fixed_points import Orbit
from analysis.optimal.initial_guess import sine_for_task
from analysis.optimal.problem import (OBJECTIVES, ROBOTS, DribblingTask, HandLimits,
                                      OptimalControlProblem, RobustSettings)
from analysis.optimal.transcription import OptimalResult
from analysis.optimal.workflow import Verification, optimize, playback_parameters, verify, write_optimum
from analysis.trajectory_measures import (BasinSettings, RobustnessSettings, TrajectoryMeasures,
                                          measure_trajectory)
from sim import ParameterError, ParameterSet

__all__ = ["OptimumRecord", "ComparisonRow", "Comparison", "compare"]


@dataclass
class OptimumRecord:
    """What a row of an optimum holds besides its measures."""

    result: OptimalResult
    """The optimiser's result: its status, objective value, prediction and
    solver statistics."""
    file: str | None = None
    """Path of the trajectory file; None when the solve failed."""
    verification: Verification | None = None
    """The playback check of the file (:func:`~analysis.optimal.workflow.verify`);
    None when the solve failed."""
    arm_demand: object = None
    """For the arm's problem: the dense replay of the played orbit's joint
    torques, motor torques and joint speeds
    (:func:`~analysis.optimal.arm_limits.played_arm_demand`); None otherwise."""


@dataclass(kw_only=True)
class ComparisonRow(TrajectoryMeasures):
    """One trajectory of the comparison: its measures, its name and, for an
    optimum, the solve and its playback check.

    Attributes
    ----------
    params, orbit, basin, robustness, cycle, recovery, attractors
        The measures of the trajectory as played back
        (:class:`~analysis.trajectory_measures.TrajectoryMeasures`); for a
        failed solve the problem's parameters and no orbit, with the solver's
        status and reason, and no measure.
    peak_hand_acceleration, peak_hand_speed
        max |d²z_H/dt²| [m/s²] and max |dz_H/dt| [m/s] over a period (NaN for
        a failed solve).
    arm
        The row played on the arm (``compare --robot lwr``), or None.
    """

    name: str
    """``"paper"``, ``"sine"``, the objective of an optimum (:data:`OBJECTIVES`)
    or ``"<objective>-robust"``."""
    codesign: bool = False
    """The fingers (thickness h, contact distance l) were optimised too."""
    optimum: OptimumRecord | None = None
    """The solve, trajectory file and playback check of an optimum; None for
    the sinusoids."""

    @classmethod
    def from_measures(cls, name: str, measures: TrajectoryMeasures, codesign: bool = False,
                      optimum: OptimumRecord | None = None) -> "ComparisonRow":
        """The row of a measured trajectory.

        Parameters
        ----------
        name : str
            The row's name (``"paper"``, ``"sine"``, an objective, ...).
        measures : TrajectoryMeasures
            The trajectory's measures (:func:`~analysis.trajectory_measures.measure_trajectory`).
        codesign : bool
            The fingers were co-designed.
        optimum : OptimumRecord, optional
            For an optimum: its solve, file and playback check.
        """
        values = {f.name: getattr(measures, f.name)
                  for f in dataclasses.fields(TrajectoryMeasures)}
        return cls(**values, name=name, codesign=codesign, optimum=optimum)

    @property
    def label(self) -> str:
        """The row's name in tables and legends (co-designed hands marked)."""
        return f"{self.name} (co-design)" if self.codesign else self.name

    @property
    def verified(self) -> bool:
        """For an optimum: its playback agrees with the prediction
        (:attr:`Verification.verified`; False for a failed solve); for a
        sinusoid: it has an orbit."""
        if self.optimum is None:
            return self.orbit.is_orbit
        check = self.optimum.verification
        return check is not None and check.verified

    def to_json(self) -> dict:
        """The row of ``dribble compare``: the measures
        (:meth:`TrajectoryMeasures.to_json`) with the row's ``trajectory``
        name, ``verified_in_simulation``, ``file`` and ``codesign``, for an
        optimum its solve and playback, for the ``sine`` its amplitude and
        offset."""
        measures = super().to_json()
        result = None if self.optimum is None else self.optimum.result
        check = None if self.optimum is None else self.optimum.verification
        out = {"trajectory": self.name,
               **{key: measures.pop(key) for key in ("metrics", "spectral_radius", "multipliers")},
               "verified_in_simulation": bool(self.verified),
               "file": None if self.optimum is None else self.optimum.file,
               **measures,
               "codesign": self.codesign}
        if result is not None:
            out.update(objective_value=result.objective_value,
                       solve_seconds=result.solve_seconds,
                       ipopt_status=result.ipopt_status, hand=result.hand,
                       limit_violation=result.limit_violation)
        if check is not None:
            out.update(playback_state_error=check.state_error,
                       playback_monodromy_error=check.monodromy_error,
                       playback_problem=check.reason)
        if self.optimum is not None and self.optimum.arm_demand is not None:
            out["arm_limits_replay"] = self.optimum.arm_demand.to_json()
        if self.name == "sine":
            out["sine"] = {"amplitude": self.params.trajectory.amplitude,
                           "offset": self.params.trajectory.offset}
        return out


@dataclass
class Comparison:
    """Every row, and the task they share."""

    rows: list[ComparisonRow]
    """The ``paper`` sinusoid, the ``sine`` for the task (when one is found),
    the fixed-hand optima in the order of the objectives, then their robust
    variants (``"<objective>-robust"``)."""
    codesign_rows: list[ComparisonRow] = field(default_factory=list)
    """The optima with co-designed fingers."""
    task: DribblingTask | None = None
    """The shared :class:`~analysis.optimal.problem.DribblingTask` (period T,
    apex height); None when no objective was solved."""

    def to_json(self) -> dict:
        """The JSON object of ``dribble compare``: ``rows`` and ``codesign_rows``
        (:meth:`ComparisonRow.to_json` each) and the ``task`` (``period`` [s],
        ``apex_height`` [m]) or None."""
        return {"rows": [r.to_json() for r in self.rows],
                "codesign_rows": [r.to_json() for r in self.codesign_rows],
                "task": None if self.task is None else {"period": self.task.period,
                                                        "apex_height": self.task.apex_height}}


def _arm_of(params: ParameterSet, robot: str, joint_speeds: bool = True):
    if robot not in ROBOTS:
        raise ValueError(f"--robot: unknown robot {robot!r}; allowed: {', '.join(ROBOTS)}")
    if robot == "ideal":
        return None
    from analysis.optimal.arm_limits import ArmLimitSettings, arm_limits_of
    return arm_limits_of(params, settings=ArmLimitSettings(joint_speeds=joint_speeds))


def _optimum_row(params: ParameterSet, task: DribblingTask, objective: str, codesign: bool,
                 out_dir: str, basin: BasinSettings | None,
                 robust: RobustnessSettings | None,
                 robust_variant: bool = False, robot: str = "ideal",
                 joint_speeds: bool = True) -> ComparisonRow:
    """Solve, write, verify and measure one optimum (an independent task)."""
    settings = RobustSettings() if robust_variant else None
    arm = _arm_of(params, robot, joint_speeds)
    problem = OptimalControlProblem(params, objective, task, HandLimits.of(params, arm), codesign,
                                    harmonics=settings.harmonics if settings else 10,
                                    robust=settings, arm=arm)
    result = optimize(problem)
    name = f"{objective}-robust" if robust_variant else objective
    if not result.ok:
        # The row has no orbit: an orbit status (fixed_points.STATUSES), the
        # optimiser's own ("infeasible", "failed") in the reason and the record.
        orbit = Orbit("failed", f"the optimisation ended {result.status}: {result.reason}",
                      "strobe", 1)
        failed = TrajectoryMeasures(params, orbit, float("nan"), float("nan"))
        if arm is not None:
            from analysis.trajectory_measures import ArmReplay
            failed.arm = ArmReplay.failed(orbit.reason)
        return ComparisonRow.from_measures(name, failed, codesign, OptimumRecord(result))
    label = f"{name}{'-codesign' if codesign else ''}"
    path = write_optimum(result, Path(out_dir) / f"{label}.json")
    check = verify(result, path)
    played = playback_parameters(result, path)
    measures = measure_trajectory(played, basin, robust, guess=result.state[:2],
                                  task_apex=task.apex_height, arm=arm is not None)
    demand = None
    if arm is not None and measures.orbit.is_orbit:
        from analysis.optimal.arm_limits import played_arm_demand
        demand = played_arm_demand(arm, played, measures.orbit)
    return ComparisonRow.from_measures(name, measures, codesign,
                                       OptimumRecord(result, str(path), check, demand))


def _sine_row(params: ParameterSet, apex: float, basin, robust,
              robot: str = "ideal") -> ComparisonRow | None:
    """The ``sine`` row: the sinusoid tuned to the task, measured; None without one."""
    sine = sine_for_task(params, apex, hand_model="arm" if robot == "lwr" else "ideal")
    return None if sine is None else \
        ComparisonRow.from_measures("sine", measure_trajectory(sine, basin, robust, task_apex=apex,
                                                               arm=robot == "lwr"))


def compare(params: ParameterSet, out_dir, objectives=OBJECTIVES,
            codesign_objectives=("energy", "stability"), robust_objectives=OBJECTIVES,
            basin: BasinSettings | None = BasinSettings(),
            robust: RobustnessSettings | None = RobustnessSettings(), workers: int = 1,
            progress=None, robot: str = "ideal", joint_speeds: bool = True) -> Comparison:
    """Solve every objective (and the co-design ones), write their trajectory
    files into ``out_dir``, verify them, and tabulate them with the sinusoids.

    The rows are independent tasks; with ``workers`` > 1 they run on that many
    local processes (the result does not depend on it).

    Parameters
    ----------
    params : ParameterSet
        The parameter point; its ``paper`` orbit sets the task (T, apex height).
    out_dir : path
        Folder of the trajectory files ``<objective>[-codesign].json`` (created).
    objectives : sequence of str
        The fixed-hand objectives to solve (:data:`OBJECTIVES`).
    codesign_objectives : sequence of str
        The objectives solved again with co-designed fingers.
    robust_objectives : sequence of str
        The objectives solved again in their robust variant
        (:class:`~analysis.optimal.problem.RobustSettings`), rows
        ``"<objective>-robust"`` after the fixed-hand optima.
    basin : BasinSettings or None
        The basin grid of every row; None skips the basins.
    robust : RobustnessSettings or None
        The parameter perturbations of every row; None skips the robustness.
    workers : int
        Local processes for the rows after the ``paper`` one.
    progress : callable, optional
        Called with a one-line message per row: as it starts, or with
        ``workers`` > 1 as it ends (the ``paper`` row always as it starts).
    robot : {"ideal", "lwr"}
        ``"lwr"``: every optimum solved on the arm-aware model (the hand
        yielding behind the arm's impedance, :mod:`analysis.arm_aware`) under
        the arm's limits (:mod:`analysis.optimal.arm_limits`) instead of the
        hand-acceleration proxy, the task's apex and the tuned sine those of
        the arm-aware model, and every row also played on the arm
        (:func:`~analysis.trajectory_measures.arm_replay`).
    joint_speeds : bool
        With ``robot="lwr"``: the optima bound the joint speeds too (the
        default); False, the torques alone (the speeds reported by each
        row's dense replay).

    Raises
    ------
    sim.ParameterError
        When the ``paper`` trajectory has no orbit at ``params``.
    ValueError
        For an unknown ``robot``.
    """
    import concurrent.futures as cf

    if robot not in ROBOTS:
        raise ValueError(f"--robot: unknown robot {robot!r}; allowed: {', '.join(ROBOTS)}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda message: None)
    paper = params.replace(**{"trajectory.shape": "paper", "trajectory.file": ""})
    say("paper sinusoid")
    paper_row = ComparisonRow.from_measures("paper", measure_trajectory(paper, basin, robust,
                                                                        arm=robot == "lwr"))
    if not paper_row.orbit.is_orbit:
        raise ParameterError("trajectory", f"the paper trajectory has no orbit: "
                                           f"{paper_row.orbit.reason}")
    apex = paper_row.orbit.metrics.apex_height
    if robot == "lwr":
        # The arm's task: the paper's stroke as the arm plays it, the orbit of
        # the arm-aware model (DribblingTask.of_baseline with robot "lwr").
        aware = arm_aware_orbits(paper, guess=paper_row.orbit.strobe_state)
        if not aware.orbits:
            raise ParameterError("trajectory", f"the paper trajectory has no orbit with the "
                                               f"arm's hand: {aware.explanation.reason}")
        apex = aware.orbits[0].metrics.apex_height
    # The paper orbit's period and apex (DribblingTask.of_baseline, solved once).
    task = DribblingTask(paper.trajectory.period, apex)
    # (role, function, arguments, message): the role places the row.
    tasks = [("sine", _sine_row, (params, apex, basin, robust, robot),
              "sine sinusoid for the same task")]
    for codesign, variant, names in ((False, False, objectives), (False, True, robust_objectives),
                                     (True, False, codesign_objectives)):
        for objective in names:
            tasks.append(("codesign" if codesign else "optimum", _optimum_row,
                          (params, task, objective, codesign, str(out_dir), basin, robust,
                           variant, robot, joint_speeds),
                          f"optimum: {objective}{' (robust)' if variant else ''}"
                          f"{' with co-design' if codesign else ''}"))
    if workers > 1:
        with cf.ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(fn, *args) for _, fn, args, _ in tasks]
            results = []
            for future, (_, _, _, message) in zip(futures, tasks):
                results.append(future.result())
                say(message)
    else:
        results = []
        for _, fn, args, message in tasks:
            say(message)
            results.append(fn(*args))
    by_role = {"sine": [], "optimum": [], "codesign": []}
    for (role, _, _, _), row in zip(tasks, results):
        if row is not None:  # no sine reaches the task
            by_role[role].append(row)
    return Comparison([paper_row] + by_role["sine"] + by_role["optimum"], by_role["codesign"],
                      task if objectives else None)
