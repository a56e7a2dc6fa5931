"""The analysis on the robot it is for: the 1-DoF prediction against the
6-DoF runs with the ideal robot and with the full LWR 4 (docs/model.rst, "The robot"
and 8), the trajectories of the comparison commanded to the arm, and the
arm's runs under disturbances.

================================  ==========================================
:func:`three_columns`             apex, period, contact times, peak forces
                                  and the decay of a perturbation: 1-DoF,
                                  ideal robot, arm (``regulation``)
:func:`trajectories_on_arm`       each trajectory commanded to the arm: the
                                  hand's tracking, the torques, the verdict
:func:`arm_robustness`            a push, a heavier ball, more noise, a
                                  wrong joint stiffness: recovery or loss
:func:`posture_sweep`             the stroke's joint torques and speeds
                                  against the ratings at each base height,
                                  and the scenarios' verdicts there
================================  ==========================================

The three columns use ``regulation``, not ``vertical``: on the arm the ball
needs the lateral laws (without them the stroke's own tilt of the hand,
some 10 mrad, throws it off the fingers within 2.2 s), and its contact
point is the finger middle Δ, which the parameters put at the 1-DoF contact
distance l, so the three columns describe the same finger.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.arm_aware import arm_aware_decay, arm_aware_orbits
from analysis.closed_loop_robustness import MODEL_SCALE_KEYS, mismatched_plant
from analysis.fixed_points import FixedPointSolver, Orbit
from analysis.metrics import METRIC_LABELS
from analysis.orbit_search import dribbling_orbit
from analysis.validation import fitted_rate, orbit_start, task_apex, vertical_state_at
from sim.parameters import ParameterError, ParameterSet, field_metadata
from sim.results import SimulationResult
from sim.scenarios import simulate

__all__ = ["COLUMN_METRICS", "DECAY_PERTURBATION", "DECAY_CYCLES", "ROBUSTNESS_CASES", "PUSH",
           "CHANGE_KINDS", "decay_rate", "one_dof_decay", "three_columns", "ArmTrajectoryRun",
           "trajectories_on_arm", "ArmCase", "disturbed_parameters", "arm_robustness",
           "POSTURE_HEIGHTS", "POSTURE_SCENARIOS", "PostureCase", "posture_sweep"]

#: The metrics of the three columns, in their order (their units and labels:
#: :data:`analysis.metrics.METRIC_LABELS`).
COLUMN_METRICS = ("apex_height", "period", "hand_contact_time", "floor_contact_time",
                  "peak_hand_force", "peak_floor_force", "hand_work")
#: δz added to the start height for the decay of a perturbation [m].
DECAY_PERTURBATION = 0.005
#: Periods over which the decay rate is fitted [-].
DECAY_CYCLES = 6
#: The push of :data:`ROBUSTNESS_CASES`: at t [s], Δv [m/s] radially outward
#: (along +y at the set-point's azimuth 0), at hand phase 0, the ball in flight.
PUSH = (5.0, (0.0, 0.1, 0.0))
#: How a robustness case changes a key (:func:`disturbed_parameters`):
#: ``"scale"`` multiplies the parameter by the value (where the observer's
#: model is relative to the parameter, it follows), ``"set"`` sets the
#: parameter to the value, ``"plant"`` multiplies the plant's value only and
#: keeps the observer's model nominal
#: (:func:`analysis.closed_loop_robustness.mismatched_plant`).
CHANGE_KINDS = ("scale", "set", "plant")
#: The robustness cases: (label, {key: (kind of :data:`CHANGE_KINDS`, value)}, push or None).
ROBUSTNESS_CASES = (
    ("nominal", {}, None),
    ("push in flight: 0.1 m/s outward at 5 s", {}, PUSH),
    ("ball 20 % heavier than the observer assumes", {"ball.mass": ("plant", 1.2)}, None),
    ("sensor noise ×3", {"sensor.force_noise": ("scale", 3.0),
                         "sensor.torque_noise": ("scale", 3.0)}, None),
    ("controller's joint stiffness −30 %", {"robot.joint_stiffness_model_scale": ("set", 0.7)},
     None),
    ("controller's joint stiffness −15 %", {"robot.joint_stiffness_model_scale": ("set", 0.85)},
     None),
    ("controller's joint stiffness +15 %", {"robot.joint_stiffness_model_scale": ("set", 1.15)},
     None),
    ("controller's joint stiffness +30 %", {"robot.joint_stiffness_model_scale": ("set", 1.3)},
     None),
)


def decay_rate(nominal: SimulationResult, perturbed: SimulationResult,
               periods: int = DECAY_CYCLES) -> tuple[float, np.ndarray]:
    """The decay per period of a perturbation: the difference δ_k of the
    ball's height at the strobe times kT between a perturbed and a nominal
    run (same noise, same transient, so that only the perturbation
    remains), exp of the least-squares slope of log|δ_k| over k = 0 … K.

    Parameters
    ----------
    nominal, perturbed : two runs of one scenario, from starts that differ.
    periods : K, periods fitted [-].

    Returns
    -------
    (rate [-], δ_k [m]); NaN rate when fewer than three δ_k exceed 1e-7 m or
    either run ended before K·T.
    """
    period = nominal.period
    strobe = period * np.arange(periods + 1)
    out = []
    for run in (nominal, perturbed):
        if run.log.time[-1] < strobe[-1] - 1e-9:
            return math.nan, np.array([])
        # At the strobe times themselves, between ticks when T is not a
        # multiple of the control period.
        out.append(vertical_state_at(run, np.minimum(strobe, run.log.time[-1]))[:, 0])
    delta = out[1] - out[0]
    return fitted_rate(delta), delta


def one_dof_decay(params: ParameterSet, orbit: Orbit, perturbation: float = DECAY_PERTURBATION,
                  periods: int = DECAY_CYCLES) -> tuple[float, np.ndarray]:
    """:func:`decay_rate`'s measure on the 1-DoF return map: δ_k the height
    of the iterates P^k(x* + δ) less z*, for δ = (δz, 0).

    Parameters
    ----------
    params : the parameter set of the orbit.
    orbit : its period-1 strobe orbit x*.
    perturbation : δz [m].
    periods : K [-].
    """
    solver = FixedPointSolver(params)
    x_star = np.asarray(orbit.strobe_state, dtype=float)
    x = x_star + [perturbation, 0.0]
    delta = [x[0] - x_star[0]]
    for _ in range(periods):
        x = np.asarray(solver.model.integrate(x, 0.0, solver.p, periods=1).x_end, dtype=float)
        delta.append(x[0] - x_star[0])
    delta = np.array(delta)
    return fitted_rate(delta), delta


def three_columns(params: ParameterSet, orbit: Orbit | None = None) -> dict:
    """The 1-DoF orbit, the ideal robot's ``regulation`` and the arm's, metric
    by metric (6-DoF: means over the last five cycles), and the decay of a
    δz = :data:`DECAY_PERTURBATION` perturbation of the start; with a fourth
    column, the arm-aware 1-DoF model's prediction of the arm's
    (:mod:`analysis.arm_aware`: its orbit continued from the 1-DoF one, its ρ
    and the same decay on its return map).

    Parameters
    ----------
    params : a parameter set the arm can dribble (e.g.
        :func:`sim.robot.lwr.task_parameters`).
    orbit : its 1-DoF orbit, if already solved.

    Returns
    -------
    dict: ``rows`` (per metric: ``metric``, ``unit``, ``one_dof``, ``ideal``,
    ``arm``, ``arm_aware``), ``runs`` {robot: SimulationResult}, ``decay``
    {``ideal``, ``lwr``, ``vertical``, ``one_dof``, ``arm_aware``: δ_k},
    ``arm_aware`` the arm-aware :class:`~analysis.fixed_points.Orbit` (or its
    ``no-orbit`` result),
    ``hand_yield`` the arm's largest hand height error [m], ``orbit``,
    ``statuses`` {``ideal``, ``arm``: the verdicts}.
    """
    orbit = dribbling_orbit(params, orbit)
    start, apex = orbit_start(params, orbit), task_apex(params, orbit)
    ref = orbit.metrics.to_dict()
    ref["period"] = FixedPointSolver(params).period
    runs, rates, deltas = {}, {}, {}
    for robot in ("ideal", "lwr"):
        runs[robot] = simulate(params, "regulation", start, robot=robot, progress=False,
                               task_apex=apex)
        pushed = simulate(params, "regulation", (start[0] + DECAY_PERTURBATION, start[1]),
                          robot=robot, progress=False, task_apex=apex)
        rates[robot], deltas[robot] = decay_rate(runs[robot], pushed)
    ideal, arm = runs["ideal"].metrics(), runs["lwr"].metrics()
    aware = arm_aware_orbits(params, guess=orbit.strobe_state)
    aware = aware.orbits[0] if aware.orbits else aware.explanation
    predicted = {}
    if aware.is_orbit:
        predicted = aware.metrics.to_dict()
        predicted["period"] = ref["period"]
    rows = [{"metric": METRIC_LABELS[key].label, "unit": METRIC_LABELS[key].unit,
             "one_dof": float(ref[key]), "ideal": ideal.get(key), "arm": arm.get(key),
             "arm_aware": predicted.get(key)}
            for key in COLUMN_METRICS]
    one_rate, deltas["one_dof"] = one_dof_decay(params, orbit)
    aware_rate = None
    if aware.is_orbit:
        aware_rate, deltas["arm_aware"] = arm_aware_decay(params, aware, DECAY_PERTURBATION,
                                                          DECAY_CYCLES)
    rows.append({"metric": "ρ, the largest multiplier modulus", "unit": "-",
                 "one_dof": float(orbit.spectral_radius), "ideal": None, "arm": None,
                 "arm_aware": aware.spectral_radius})
    rows.append({"metric": f"decay of a {1e3 * DECAY_PERTURBATION:g} mm perturbation per period "
                           f"(fitted over {DECAY_CYCLES})", "unit": "-", "one_dof": one_rate,
                 "ideal": rates["ideal"], "arm": rates["lwr"], "arm_aware": aware_rate})
    # The same decay with the lateral laws off (the 1-DoF model's exact
    # restriction), which the arm cannot run.
    vertical = [simulate(params, "vertical", s0, progress=False, duration=(DECAY_CYCLES + 2)
                         * ref["period"]) for s0 in (start, (start[0] + DECAY_PERTURBATION,
                                                             start[1]))]
    rate, deltas["vertical"] = decay_rate(*vertical)
    rows.append({"metric": "the same in vertical (lateral laws off)", "unit": "-",
                 "one_dof": one_rate, "ideal": rate, "arm": None, "arm_aware": None})
    return {"rows": rows, "runs": runs, "decay": deltas, "orbit": orbit, "arm_aware": aware,
            "hand_yield": runs["lwr"].robot_metrics()["hand_height_error"], "statuses":
            {"ideal": runs["ideal"].status, "arm": runs["lwr"].status}}


@dataclass
class ArmTrajectoryRun:
    """One trajectory of the comparison commanded to the arm."""

    name: str
    """The comparison row's label."""
    peak_hand_acceleration: float
    """max |d²z_H/dt²| of the commanded stroke [m/s²]."""
    status: str
    """The verdict of ``regulation`` on the arm (or ``failed``)."""
    reason: str
    """Why it is not ``kept`` ("" when kept)."""
    metrics: dict
    """:meth:`SimulationResult.metrics` with the arm's (:meth:`SimulationResult.robot_metrics`); empty when failed."""


def trajectories_on_arm(rows, task_keys=None) -> list[ArmTrajectoryRun]:
    """Each comparison row's trajectory commanded to the arm in ``regulation``
    (10 s, from the row's own 1-DoF orbit, judged against its apex).

    Parameters
    ----------
    rows : :class:`analysis.optimal.comparison.ComparisonRow` objects (their
        ``params`` play the row back: trajectory file, co-designed fingers).
    task_keys : callable ParameterSet → ParameterSet adding what the arm
        needs besides the trajectory (default:
        :func:`sim.robot.lwr.task_parameters` without its trajectory: the
        integral lateral gains).
    """
    from sim.robot.lwr import task_parameters

    prepare = task_keys or (lambda p: task_parameters(p, trajectory=False))
    out = []
    for row in rows:
        if not row.orbit.is_orbit:
            out.append(ArmTrajectoryRun(row.label, row.peak_hand_acceleration, "failed",
                                        f"no 1-DoF orbit: {row.orbit.reason}", {}))
            continue
        params = prepare(row.params)
        try:
            result = simulate(params, "regulation", orbit_start(row.params, row.orbit),
                              robot="lwr", progress=False,
                              task_apex=task_apex(row.params, row.orbit))
        except ParameterError as exc:
            out.append(ArmTrajectoryRun(row.label, row.peak_hand_acceleration, "failed",
                                        str(exc), {}))
            continue
        metrics = {**result.metrics(), **result.robot_metrics()}
        out.append(ArmTrajectoryRun(row.label, row.peak_hand_acceleration, result.status,
                                    result.reason or "", metrics))
    return out


@dataclass
class ArmCase:
    """One disturbance of the arm's ``regulation``."""

    label: str
    """What was changed."""
    result: SimulationResult
    """The run."""
    recovery_time: float | None
    """For the push: from the push to the start of the first cycle after
    which every cycle's lateral error is within the verdict's tolerance [s];
    None without a push or when it never recovers."""
    pushed_in_flight: bool | None = None
    """Whether the ball was in flight (touching neither the fingers nor the
    floor) when the push acted; None without a push."""

    @property
    def outcome(self) -> str:
        """``recovered`` for a pushed run judged ``kept`` whose lateral error
        came back within the tolerance (:attr:`recovery_time`), else the
        verdict's status (``kept``, ``degraded``, ``lost``, ``failed``)."""
        if self.result.status == "kept" and self.recovery_time is not None:
            return "recovered"
        return self.result.status


def disturbed_parameters(params: ParameterSet, changes) -> ParameterSet:
    """The parameter set of a robustness case: each key changed as its case says.

    Parameters
    ----------
    params : ParameterSet
        The nominal parameter set.
    changes : mapping of str to (str, value)
        Dotted key → (kind, value), applied in order: kind ``"scale"``
        multiplies the parameter by the value, ``"set"`` sets it to the value,
        ``"plant"`` multiplies the plant's value and keeps the observer's model
        nominal (keys of :data:`analysis.closed_loop_robustness.MODEL_SCALE_KEYS`);
        :data:`CHANGE_KINDS`.

    Raises
    ------
    sim.ParameterError
        Naming the key: for a change that is not a (kind, value) pair, a kind
        not in :data:`CHANGE_KINDS`, a ``"scale"`` or ``"plant"`` change of a
        key it does not apply to or by a value that is not a number, and for a
        value the key does not allow.
    """
    case = params
    for key, change in changes.items():
        if not (isinstance(change, (tuple, list)) and len(change) == 2):
            raise ParameterError(key, f"got {change!r}; allowed: (kind, value) with kind one of "
                                      f"{', '.join(CHANGE_KINDS)}")
        kind, value = change
        if kind not in CHANGE_KINDS:
            raise ParameterError(key, f"change kind {kind!r}; allowed: {', '.join(CHANGE_KINDS)}")
        if kind == "set":
            case = case.replace(**{key: value})
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(key, f"{kind} by {value!r}; allowed: a number")
        if kind == "plant":
            if key not in MODEL_SCALE_KEYS:
                raise ParameterError(key, f"a 'plant' change needs a key the observer models; "
                                          f"allowed: {', '.join(MODEL_SCALE_KEYS)}")
            case = mismatched_plant(case, key, value)
        elif field_metadata(key)["kind"] is str:
            raise ParameterError(key, "a 'scale' change needs a numeric key; use 'set'")
        else:
            case = case.replace(**{key: case.get(key) * value})
    return case


def arm_robustness(params: ParameterSet, cases=ROBUSTNESS_CASES,
                   orbit: Orbit | None = None) -> list[ArmCase]:
    """The arm's ``regulation`` under each case of :data:`ROBUSTNESS_CASES`,
    its keys changed as the case says (:func:`disturbed_parameters`).

    Parameters
    ----------
    params : a parameter set the arm can dribble.
    cases : (label, {key: (kind, value)}, push or None) each.
    orbit : the 1-DoF orbit of ``params``, if already solved.
    """
    orbit = dribbling_orbit(params, orbit)
    start, apex = orbit_start(params, orbit), task_apex(params, orbit)
    tolerance = params.verdict.lateral_tolerance
    out = []
    for label, changes, push in cases:
        case = disturbed_parameters(params, changes)
        result = simulate(case, "regulation", start, robot="lwr", progress=False,
                          task_apex=apex, push=push)
        recovery, in_flight = None, None
        if push is not None and result.push is not None:
            row = int(np.argmin(np.abs(result.log.time - result.push[0])))
            in_flight = bool(result.log["mode"][row, 0] == 0)
            after = [c for c in result.cycle_metrics() if c["start"] >= result.push[0]]
            for i, c in enumerate(after):
                if all(d["lateral_error"] <= tolerance for d in after[i:]):
                    recovery = float(c["start"] - result.push[0])
                    break
        out.append(ArmCase(label, result, recovery, in_flight))
    return out


#: The base heights of :func:`posture_sweep` [m]: the assumed range of
#: ``robot.base_height`` (1.20–1.40 m) in 5 cm steps.
POSTURE_HEIGHTS = (1.20, 1.25, 1.30, 1.35, 1.40)
#: The scenarios run at each base height of :func:`posture_sweep`.
POSTURE_SCENARIOS = ("vertical", "regulation", "tracking")


@dataclass
class PostureCase:
    """The stroke at one base height: what it asks of the joints, and the
    scenarios' verdicts there (:func:`posture_sweep`)."""

    base_height: float
    """h_0 [m]."""
    demand: object | None
    """:class:`analysis.robot_control.StrokeDemand`, None when the stroke is
    out of the arm's reach there."""
    runs: dict[str, SimulationResult]
    """The scenarios' runs on the arm by name (empty when out of reach)."""
    reason: str | None = None
    """Why there is no demand or run (the inverse kinematics' message)."""


def posture_sweep(params: ParameterSet, heights=POSTURE_HEIGHTS,
                  scenarios=POSTURE_SCENARIOS, orbit: Orbit | None = None) -> list[PostureCase]:
    """The commanded stroke against the arm's ratings at each base height, and
    the scenarios on the arm there: whether a posture lets the LWR 4 play the
    stroke within its rated joint torques and speeds
    (:func:`analysis.robot_control.stroke_demand`), and what the closed loop
    makes of it.

    Parameters
    ----------
    params : the parameter set (the report's: the paper's stroke).
    heights : base heights h_0 [m] (``robot.base_height``).
    scenarios : the scenarios run at each (:data:`sim.scenarios.SCENARIOS`).
    orbit : the 1-DoF orbit of ``params``, if already solved (the base
        height does not change it).
    """
    from analysis.robot_control import stroke_demand
    from sim.robot.lwr import IKError

    orbit = dribbling_orbit(params, orbit)
    start, apex = orbit_start(params, orbit), task_apex(params, orbit)
    out = []
    for height in heights:
        case = params.replace(**{"robot.base_height": float(height)})
        try:
            demand = stroke_demand(case)
        except IKError as error:
            out.append(PostureCase(float(height), None, {}, str(error)))
            continue
        runs = {}
        for name in scenarios:
            runs[name] = simulate(case, name, start, robot="lwr", progress=False, task_apex=apex)
        out.append(PostureCase(float(height), demand, runs))
    return out
