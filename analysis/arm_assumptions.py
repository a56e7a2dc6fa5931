"""The arm's assumed values, honestly bounded: each one declared with its
stated range, and the arm's ``regulation`` verdict at each end of it.

The LWR 4's joint stiffness, damping, rotor inertia, gears, friction and
posture are not published for this arm (the ``robot.*`` comments of
``sim/default_params.toml`` say what each default rests on, and state the
range). :data:`ARM_ASSUMPTIONS` declares every one with the range its
comment states; :func:`assumption_sweep` runs the arm at each end, the
others at their defaults, so that the report shows which verdicts hold over
the ranges and which hinge on a guess.

=============================  ==============================================
:data:`ARM_ASSUMPTIONS`        key, low, high and the reasoning of the range
:data:`NOT_ARM_ASSUMPTIONS`    the ``robot.*`` keys that are no assumed value
                               of the arm's run, each with why
:func:`assumption_sweep`       ``regulation`` on the arm at each end
=============================  ==============================================

A new assumed key is one :class:`AssumedValue` line of
:data:`ARM_ASSUMPTIONS` (``tests/test_arm_assumptions.py`` fails for a
``robot.*`` field in neither table).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.fixed_points import Orbit
from analysis.orbit_search import dribbling_orbit
from analysis.validation import orbit_start, task_apex
from sim import IntegrationFailure
from sim.parameters import ParameterError, ParameterSet, field_metadata
from sim.scenarios import simulate

__all__ = ["AssumedValue", "ARM_ASSUMPTIONS", "NOT_ARM_ASSUMPTIONS", "ENDS", "AssumptionRun",
           "assumption_sweep"]


@dataclass(frozen=True)
class AssumedValue:
    """One assumed value of the arm and its stated range.

    Raises
    ------
    sim.ParameterError
        Naming the key, for a range that is empty or not finite.
    """

    key: str
    """The dotted parameter key, e.g. ``robot.joint_stiffness_shoulder``."""
    low: float
    """The low end of the stated range [the key's unit]."""
    high: float
    """The high end [the key's unit]."""
    reason: str
    """Why the range is what it is (the source or the reasoning)."""

    def __post_init__(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low <= self.high):
            raise ParameterError(self.key, f"range {self.low!r}-{self.high!r}; allowed: two "
                                           f"finite numbers, low <= high")

    @property
    def unit(self) -> str:
        """The key's unit (:func:`sim.parameters.field_metadata`)."""
        return field_metadata(self.key)["unit"]


#: Every assumed value of the arm's run with its range (the reasoning is the
#: comment of the key in ``sim/default_params.toml``, in short).
ARM_ASSUMPTIONS = (
    AssumedValue("robot.joint_stiffness_shoulder", 5.0e3, 3.0e4,
                 "harmonic drive plus torque sensor of the LWR-III class: of the order of "
                 "1e4 N·m/rad for the large joints"),
    AssumedValue("robot.joint_stiffness_elbow", 5.0e3, 2.0e4,
                 "the 100 N·m drives, a smaller gear of the same series"),
    AssumedValue("robot.joint_stiffness_wrist", 2.0e3, 1.0e4, "the 38 N·m wrist drives"),
    AssumedValue("robot.joint_damping_time", 3.0e-4, 2.0e-3,
                 "the gear's structural damping, 2-15 % of critical at 150 rad/s"),
    AssumedValue("robot.gear_ratio", 100.0, 160.0,
                 "the ratios of the harmonic-drive series of this size (100, 120, 160); "
                 "enters only through B = N²·I_r"),
    AssumedValue("robot.gear_ratio_joint5", 80.0, 160.0,
                 "the same series; enters only through B = N²·I_r"),
    AssumedValue("robot.rotor_inertia_shoulder", 1.75e-5, 7.0e-5,
                 "public estimates only: half to twice the default"),
    AssumedValue("robot.rotor_inertia_elbow", 1.0e-5, 4.0e-5,
                 "public estimates only: half to twice the default"),
    AssumedValue("robot.rotor_inertia_wrist", 0.25e-5, 1.0e-5,
                 "public estimates only: half to twice the default"),
    AssumedValue("robot.motor_viscous_friction", 0.3, 3.0,
                 "harmonic-drive viscous friction, link side: 1-9 N·m at the stroke's 3 rad/s"),
    AssumedValue("robot.motor_coulomb_friction", 0.0, 1.0,
                 "what the joint-torque loop leaves of the gear's Coulomb friction: none to "
                 "about 1 % of the shoulder's rated torque"),
    AssumedValue("robot.motor_torque_limit_shoulder", 221.0, 356.0,
                 "the rated 176 N·m plus B·α of the rotor for α = 50-200 rad/s² "
                 "(1.25-2 times the rated torque)"),
    AssumedValue("robot.motor_torque_limit_elbow", 126.0, 202.0,
                 "as the shoulder's: 100 N·m + B·α, B = 0.51 kg·m²"),
    AssumedValue("robot.motor_torque_limit_wrist", 45.0, 64.0,
                 "as the shoulder's: 38 N·m + B·α, B = 0.13 kg·m²"),
    # The posture follows from the base height and the set-point through the
    # inverse kinematics (the azimuth turns joint 1 alone: no other posture).
    AssumedValue("robot.base_height", 1.20, 1.40,
                 "the posture: the mounting height ±0.1 m, within which the arm reaches "
                 "the stroke with the hand pointing down"),
    AssumedValue("lateral.distance", 0.45, 0.75,
                 "the posture's other half: the set-point's distance from the base axis, "
                 "mid-reach ±0.15 m, within reach_min-reach_max"),
)

#: The ``robot.*`` keys that are no assumed value of the arm's run, and why
#: (every other ``robot.*`` key is in :data:`ARM_ASSUMPTIONS`).
NOT_ARM_ASSUMPTIONS = {
    "robot.hand_speed_limit": "the optimiser's bound on the hand trajectory, not used by "
                              "the arm's run",
    "robot.hand_acceleration_limit": "the optimiser's bound on the hand trajectory, not "
                                     "used by the arm's run",
    "robot.hand_height_max": "the optimiser's bound on the hand trajectory",
    "robot.hand_clearance": "the optimiser's bound on the hand trajectory",
    "robot.reach_min": "the bound on the set-point's distance, not used by the arm's run",
    "robot.reach_max": "the bound on the set-point's distance, not used by the arm's run",
    "robot.joint_stiffness_model_scale": "the controller's model of the stiffness, not the "
                                         "arm's: the disturbances' ±15 and ±30 % "
                                         "(analysis.full_robot.ROBUSTNESS_CASES)",
}

#: The ends of a range that :func:`assumption_sweep` runs, after the nominal run.
ENDS = ("low", "high")


@dataclass
class AssumptionRun:
    """The arm's ``regulation`` with one assumed value at one end of its range."""

    key: str
    """The changed key ("" for the nominal run)."""
    end: str
    """``"nominal"`` or one of :data:`ENDS`."""
    value: float
    """The key's value in the run (nan for the nominal run) [the key's unit]."""
    status: str
    """The verdict (:data:`sim.verdict.STATUS_ORDER`), ``failed`` when the run
    could not be made."""
    reason: str
    """Why it is not ``kept`` ("" when kept)."""
    failed_checks: tuple[str, ...]
    """The verdict's checks that failed (:mod:`sim.verdict`; empty when kept
    or failed; a lost run fails those its early end leaves unmet)."""
    observer_error: float | None
    """Largest |estimate − ball| after the first cycle [m] (None when failed)."""
    lateral_error: float | None
    """Largest ball–set-point distance at the apex over the judged cycles [m]."""
    peak_finger_force: float | None
    """Largest finger force over the judged cycles [N]."""


def _run(params: ParameterSet, key: str, end: str, value: float, start, apex,
         duration: float | None) -> AssumptionRun:
    """One run of :func:`assumption_sweep`; a run that cannot be made is a
    ``failed`` row with its reason."""
    try:
        case = params if not key else params.replace(**{key: value})
        result = simulate(case, "regulation", start, robot="lwr", progress=False,
                          task_apex=apex, duration=duration)
    except (ParameterError, IntegrationFailure, RuntimeError, ValueError,
            np.linalg.LinAlgError) as exc:
        return AssumptionRun(key, end, value, "failed", f"{type(exc).__name__}: {exc}", (),
                             None, None, None)
    m = result.metrics()
    failed = tuple(name for name, check in (result.checks or {}).items() if not check.passed)
    return AssumptionRun(key, end, value, result.status, result.reason or "", failed,
                         m.get("observer_error_after_first_cycle"), m.get("lateral_error"),
                         m.get("peak_hand_force"))


def assumption_sweep(params: ParameterSet, assumptions=ARM_ASSUMPTIONS,
                     duration: float | None = None,
                     orbit: Orbit | None = None) -> list[AssumptionRun]:
    """The arm's ``regulation`` at the nominal values, then with each assumed
    value at each end of its range, the others at the values of ``params``.

    Parameters
    ----------
    params : a parameter set the arm can dribble (the report's: the arm's
        task, :func:`sim.robot.lwr.task_parameters`).
    assumptions : the :class:`AssumedValue` declarations swept (default
        :data:`ARM_ASSUMPTIONS`).
    duration : each run's simulated time [s] (default: the scenario's, 10 s).
    orbit : the 1-DoF orbit of ``params``, if already solved (every run starts
        on it and is judged against its apex).

    Returns
    -------
    list of AssumptionRun
        The nominal run first, then per declaration its :data:`ENDS`; a run
        that could not be made (e.g. no posture reaches the hand) is a
        ``failed`` row with the error as its reason.
    """
    orbit = dribbling_orbit(params, orbit)
    start, apex = orbit_start(params, orbit), task_apex(params, orbit)
    out = [_run(params, "", "nominal", math.nan, start, apex, duration)]
    for assumed in assumptions:
        for end in ENDS:
            out.append(_run(params, assumed.key, end, float(getattr(assumed, end)), start, apex,
                            duration))
    return out
