"""The studies of the report, one function each: parameters in, results out.

``dribble report`` (:mod:`reports.builder`) calls these functions and renders
what they return; a user gets the same objects from Python in one call::

    from analysis import QUICK_PRESET, studies
    from sim import default_parameters

    params = default_parameters()
    maps = studies.region_maps(params, QUICK_PRESET)   # list of RegionMap
    maps[0].dataset                                    # the region.nc dataset

==========================  ===================================================
:func:`nominal_orbit`       the nominal orbit and its time series (report §1-3)
:func:`region_maps`         the (A, z_0) and (A, T) maps with exact boundaries
:func:`bifurcation`         the bifurcation diagram along the amplitude
:func:`stiffness`           the hand-stiffness study
:func:`comparison`          the optima against the sinusoids (report §5)
:func:`validation`          the 1-DoF orbit and its decay on the 6-DoF layer (§6)
:func:`scenarios`           the closed-loop scenarios, started on the 1-DoF orbit
:func:`closed_loop`         the verdict against the sensor noise and the model
                            error, and the tracking with and without feed-forward
:func:`observer_filters`    the frequency responses of the observer's filters
:func:`full_robot`          the analysis on the LWR 4: three columns, the poles,
                            the stroke it follows, the trajectories, disturbances
==========================  ===================================================

Every grid and setting in which one report differs from another is a field
of a :class:`~analysis.report_preset.ReportPreset`, passed to the studies
that use it (:mod:`analysis.report_preset`: the full preset, the default,
the quick one and a user's own).
"""

from __future__ import annotations

import contextlib
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.bifurcation import bifurcation_diagram, flip_values
from analysis.closed_loop_robustness import (MismatchCase, TrackingRun, mismatch_cases,
                                             mismatch_sweep, noise_sweep, tracking_comparison)
from analysis.boundaries import BoundaryPoint, boundary_segments
from analysis.fixed_points import FixedPointSolver, Orbit
from analysis.optimal.comparison import Comparison, compare
from analysis.orbit_search import best_orbit, dribbling_orbit
from analysis.regions import Axis, RegionSpec
from analysis.report_preset import FULL_PRESET, ReportPreset
from analysis.stiffness_study import run_stiffness_study
from analysis.sweep import boundary_points, run_region, status_counts
from analysis.trajectory_measures import BasinSettings, RobustnessSettings
from analysis.validation import (DecayComparison, OrbitComparison, orbit_start, task_apex,
                                 validate_decay, validate_orbit)
from controllers.trajectory_file import read_trajectory_file
from sim import IntegrationFailure, ParameterSet
from sim.results import SimulationResult
from sim.scenarios import SCENARIOS, closed_loop_for, simulate

__all__ = ["REGION_MAPS", "BIFURCATION", "NominalOrbit", "RegionMap", "BifurcationDiagram",
           "Validation", "FilterResponse", "nominal_orbit", "region_maps", "bifurcation",
           "stiffness", "comparison", "basin_settings", "robustness_settings", "validation",
           "scenarios", "observer_filters", "MISMATCH_CASES", "ClosedLoopStudy", "closed_loop",
           "FullRobotStudy", "full_robot"]


# --- the nominal orbit -----------------------------------------------------------

@dataclass
class NominalOrbit:
    """The nominal orbit of a parameter set and its time series.

    Attributes
    ----------
    params : the resolved parameter set.
    orbit : the least unstable period-1 orbit on the stroboscopic section (or
        the no-orbit/failed result with its reason).
    series : time series of the orbit over two orbit periods: ``times`` [s],
        ``z`` [m], ``hand_height`` [m], ``floor_force`` [N], ``hand_force``
        [N]; None when there is no orbit or its integration failed.
    series_note : why ``series`` is None.
    """

    params: ParameterSet
    orbit: Orbit
    series: dict | None
    series_note: str | None


def nominal_orbit(params: ParameterSet) -> NominalOrbit:
    """Solve for the nominal orbit and sample it over two orbit periods.

    Parameters
    ----------
    params : ParameterSet
        The resolved parameter set; its orbit is the complete search's least
        unstable period-1 orbit on the stroboscopic section
        (:func:`analysis.orbit_search.best_orbit`).
    """
    solver = FixedPointSolver(params)
    orbit = best_orbit(solver)
    if not orbit.is_orbit:
        return NominalOrbit(params, orbit, None, f"no orbit ({orbit.status}): {orbit.reason}")
    # Two orbit periods show one full cycle between two phase-0 sections plus
    # the repetition, which makes the periodicity visible.
    t_end = 2 * orbit.period_multiple * params.trajectory.period
    try:
        traj = solver.model.integrate(orbit.strobe_state, 0.0, solver.p, t_end=t_end, dense=True)
    except IntegrationFailure as exc:
        return NominalOrbit(params, orbit, None, f"integration of the orbit failed: {exc}")
    times, states = traj.dense()
    sig = solver.model.signals(times, states, solver.p)
    series = {"times": times, "z": states[0], "hand_height": sig["hand_height"],
              "floor_force": sig["floor_force"], "hand_force": sig["hand_force"]}
    return NominalOrbit(params, orbit, series, None)


# --- region maps -------------------------------------------------------------------

#: The region maps of the report: (name, x key, x range, y key, y range).
REGION_MAPS = (
    ("region_A_z0", "trajectory.amplitude", (0.05, 0.35), "trajectory.offset", (0.3, 0.7)),
    ("region_A_T", "trajectory.amplitude", (0.05, 0.35), "trajectory.period", (0.25, 0.6)),
)


@dataclass
class RegionMap:
    """One region map: its sweep, dataset and located boundaries.

    Attributes
    ----------
    name : the file stem (``region_A_z0``, ``region_A_T``).
    spec : the sweep (axes, base parameters).
    dataset : the region dataset (:func:`analysis.sweep.records_to_dataset`).
    points : the located boundary points.
    segments : the boundary curves per type, joined cell by cell
        (:func:`analysis.boundaries.boundary_segments`).
    """

    name: str
    spec: RegionSpec
    dataset: xr.Dataset
    points: list[BoundaryPoint]
    segments: dict

    @property
    def counts(self) -> dict[str, int]:
        """Grid points of every status."""
        return status_counts(self.dataset)

    @property
    def kinds(self) -> list[str]:
        """The boundary types located, sorted."""
        return sorted({p.kind for p in self.points})

    @property
    def worst_residual(self) -> float:
        """Largest |residual| of a boundary condition at its located point (NaN: none)."""
        return max((abs(p.condition) for p in self.points), default=float("nan"))


def region_maps(params: ParameterSet, preset: ReportPreset = FULL_PRESET, work_dir=None,
                workers: int = 2) -> list[RegionMap]:
    """The report's region maps (:data:`REGION_MAPS`) with their exact boundaries.

    Parameters
    ----------
    params : base parameters.
    preset : its ``region_grid``.
    work_dir : where the sweeps keep their row logs and datasets (one
        subdirectory per map; default: a temporary directory).
    workers : local processes per sweep.
    """
    nx, ny = preset.region_grid
    where = contextlib.nullcontext(work_dir) if work_dir is not None else \
        tempfile.TemporaryDirectory(prefix="dribble-regions-")
    with where as directory:
        base = Path(directory)
        maps = []
        for name, xkey, (x0, x1), ykey, (y0, y1) in REGION_MAPS:
            spec = RegionSpec(params, Axis(xkey, x0, x1, nx), Axis(ykey, y0, y1, ny))
            ds = run_region(spec, base / name, workers=workers, progress=False)
            points = boundary_points(ds)
            maps.append(RegionMap(name, spec, ds, points, boundary_segments(points)))
    return maps


# --- bifurcation diagram -------------------------------------------------------------

#: The bifurcation diagram of the report: key, range (its number of values:
#: ``bifurcation_values``).
BIFURCATION = ("trajectory.amplitude", (0.08, 0.40))


@dataclass
class BifurcationDiagram:
    """The bifurcation diagram and its flips.

    Attributes
    ----------
    key : the parameter swept.
    values : its values [the unit of ``key``].
    dataset : :func:`analysis.bifurcation.bifurcation_diagram` (k = 1, 2).
    flips : parameter values where a period-1 branch flips (a real multiplier
        through −1), increasing [the unit of ``key``].
    """

    key: str
    values: np.ndarray
    dataset: xr.Dataset
    flips: list[float]


def bifurcation(params: ParameterSet, preset: ReportPreset = FULL_PRESET) -> BifurcationDiagram:
    """The bifurcation diagram along the amplitude (:data:`BIFURCATION`),
    period-1 and period-2 orbits.

    Parameters
    ----------
    params : ParameterSet
        The base parameters; only the amplitude A varies.
    preset : ReportPreset
        Its ``bifurcation_values`` values over the range (60 full, 14 quick).
    """
    key, (lo, hi) = BIFURCATION
    values = np.linspace(lo, hi, preset.bifurcation_values)
    ds = bifurcation_diagram(params, key, values, period_multiples=(1, 2))
    return BifurcationDiagram(key, values, ds, flip_values(ds, 1))


# --- hand stiffness ------------------------------------------------------------------

def stiffness(params: ParameterSet, preset: ReportPreset = FULL_PRESET,
              workers: int = 2) -> xr.Dataset:
    """The hand-stiffness study (:func:`analysis.stiffness_study.run_stiffness_study`)
    with the report's settings.

    Parameters
    ----------
    params : ParameterSet
        The base parameters of the study.
    preset : ReportPreset
        Its ``stiffness`` settings.
    workers : int
        Local processes for the study's region sweeps [-].
    """
    return run_stiffness_study(params, preset.stiffness, workers=workers)


# --- optimal trajectories --------------------------------------------------------------

def basin_settings(preset: ReportPreset = FULL_PRESET) -> BasinSettings:
    """The basin grid of the comparison, the preset's (21 × 21 full, 9 × 9 quick).

    Parameters
    ----------
    preset : ReportPreset
        Its ``basin``.
    """
    return preset.basin


def robustness_settings(preset: ReportPreset = FULL_PRESET) -> RobustnessSettings:
    """The parameter samples of the comparison, the preset's (200 full, 40 quick).

    Parameters
    ----------
    preset : ReportPreset
        Its ``robustness``.
    """
    return preset.robustness


def comparison(params: ParameterSet, out_dir, preset: ReportPreset = FULL_PRESET,
               workers: int = 2, progress=None, robot: str = "ideal",
               joint_speeds: bool = True) -> Comparison:
    """Every optimum against the sinusoids (:func:`analysis.optimal.comparison.compare`);
    the trajectory files are written into ``out_dir``.

    Parameters
    ----------
    params : ParameterSet
        The parameter point; its ``paper`` orbit sets the task.
    out_dir : path-like
        Folder of the trajectory files (created).
    preset : ReportPreset
        The settings of :func:`basin_settings` and :func:`robustness_settings`.
    workers : int
        Local processes for the comparison's rows [-].
    progress : callable, optional
        Called with a one-line message per row (as :func:`~analysis.optimal.comparison.compare`).
    robot : {"ideal", "lwr"}
        The robot the optima are solved for and, for ``"lwr"``, played on.
    joint_speeds : bool
        With ``"lwr"``: bound the joint speeds in the optima too (the default).
    """
    return compare(params, out_dir, basin=basin_settings(preset),
                   robust=robustness_settings(preset), workers=workers, progress=progress,
                   robot=robot, joint_speeds=joint_speeds)


# --- the 6-DoF simulation ---------------------------------------------------------------

@dataclass
class Validation:
    """The validation of the 1-DoF analysis on the 6-DoF ``vertical`` scenario.

    Attributes
    ----------
    checks : (trajectory name, comparison of the 6-DoF cycle with the 1-DoF
        orbit) for the paper trajectory and, if given, an optimum's file.
    decay : a 5 mm height perturbation against the 1-DoF return map.
    """

    checks: list[tuple[str, OrbitComparison]]
    decay: DecayComparison


def validation(params: ParameterSet, optimum_file=None, orbit: Orbit | None = None) -> Validation:
    """The orbit and decay checks of the report (:mod:`analysis.validation`).

    Parameters
    ----------
    params : the parameter set of the paper trajectory.
    optimum_file : a trajectory file whose playback is checked too (3 cycles),
        with ``params`` and the file's co-designed fingers, if any.
    orbit : the nominal orbit of ``params``, if already solved.
    """
    checks = [("paper", validate_orbit(params, orbit=orbit))]
    if optimum_file is not None:
        loaded = read_trajectory_file(optimum_file)
        file_params = params.replace(**{"trajectory.shape": "file", "trajectory.file": loaded.path,
                                        **{f"hand.{k}": v for k, v in (loaded.hand or {}).items()}})
        checks.append((f"{Path(optimum_file).stem} optimum", validate_orbit(file_params, cycles=3)))
    return Validation(checks, validate_decay(params, orbit=orbit))


def scenarios(params: ParameterSet, orbit: Orbit | None = None) -> list[SimulationResult]:
    """Every scenario of :data:`sim.scenarios.SCENARIOS` with its default
    duration, started on the 1-DoF orbit (:func:`analysis.validation.orbit_start`).

    Parameters
    ----------
    params : ParameterSet
        The parameter set of every scenario.
    orbit : Orbit, optional
        The nominal orbit of ``params``, if already solved (else the complete
        search finds it).

    Raises
    ------
    analysis.orbit_search.NoOrbitError
        When ``params`` has no dribbling orbit.
    """
    orbit = dribbling_orbit(params, orbit)
    start, apex = orbit_start(params, orbit), task_apex(params, orbit)
    return [simulate(params, name, start, progress=False, task_apex=apex) for name in SCENARIOS]


@dataclass
class FilterResponse:
    """Frequency response of one observer filter.

    Attributes
    ----------
    name : ``PT2`` or ``PT3``.
    sample_time : Δt of its discretisation, the control period [s].
    frequencies : f [Hz].
    continuous : G(j·2πf) of the continuous filter, complex [-].
    discrete : the response of its discretisation at the same f, complex [-].
    """

    name: str
    sample_time: float
    frequencies: np.ndarray
    continuous: np.ndarray
    discrete: np.ndarray


def observer_filters(params: ParameterSet, points: int = 400) -> list[FilterResponse]:
    """The PT2 on the wrench and the PT3 on the estimate, continuous and as
    discretised at the control rate, from 1 rad/s to the Nyquist frequency.

    Parameters
    ----------
    params : ParameterSet
        The parameter set whose closed loop designs the observer's filters.
    points : int
        Frequencies per filter, logarithmically spaced from ω = 1 rad/s to π/Δt [-].
    """
    out = []
    for filt in closed_loop_for(params).observer.designed_filters:
        omega = np.logspace(0, math.log10(math.pi / filt.dt), points)
        continuous, discrete = filt.frequency_response(omega)
        out.append(FilterResponse(filt.name, filt.dt, omega / (2 * math.pi), continuous,
                                  discrete))
    return out


# --- the closed loop: sensing, model errors, tracking ----------------------------------

#: The named cases of model error: (label, {plant key: factor}). The restitution
#: case is the lowest the trajectory still dribbles: D_F ×1.9 leaves no orbit.
MISMATCH_CASES = (("ball 20 % heavier", {"ball.mass": 1.2}),
                  ("floor damping +30 %", {"floor.damping": 1.3}),
                  ("floor damping −30 %", {"floor.damping": 0.7}),
                  ("floor restitution 0.08 lower (D_F ×1.75)", {"floor.damping": 1.75}))


@dataclass
class ClosedLoopStudy:
    """How far the closed loop forgives (:mod:`analysis.closed_loop_robustness`)."""

    noise: xr.Dataset
    """:func:`~analysis.closed_loop_robustness.noise_sweep` of ``regulation``."""
    mismatch: dict[str, xr.Dataset]
    """Plant key → its :func:`~analysis.closed_loop_robustness.mismatch_sweep`."""
    cases: list[MismatchCase]
    """The named cases of :data:`MISMATCH_CASES`."""
    tracking: list[TrackingRun]
    """The paper's tracking, PID alone and with the feed-forward, 4 s and 2 s ramps."""


def closed_loop(params: ParameterSet, preset: ReportPreset = FULL_PRESET) -> ClosedLoopStudy:
    """The verdict of ``regulation`` against the sensor noise (both observer
    methods) and against the plant's ball mass and floor damping differing
    from the observer's model (the preset's factors and
    :data:`MISMATCH_CASES`), and the tracking comparison.

    Parameters
    ----------
    params : ParameterSet
        The nominal parameter set.
    preset : ReportPreset
        The sweeps: ``noise_levels``, ``noise_seeds``, ``mismatch_factors``.
    """
    noise = noise_sweep(params, preset.noise_levels, seeds=preset.noise_seeds)
    mismatch = {key: mismatch_sweep(params, key, preset.mismatch_factors)
                for key in ("ball.mass", "floor.damping")}
    return ClosedLoopStudy(noise, mismatch, mismatch_cases(params, MISMATCH_CASES),
                           tracking_comparison(params))


# --- the full robot ------------------------------------------------------------------

@dataclass
class FullRobotStudy:
    """The analysis on the LWR 4 (:mod:`analysis.full_robot`,
    :mod:`analysis.robot_control`)."""

    params: ParameterSet
    """The arm's task: the report's parameters with :data:`sim.robot.lwr.TASK_FILE` over them."""
    columns: dict
    """:func:`analysis.full_robot.three_columns` of ``params``."""
    poles: list[dict]
    """:func:`analysis.robot_control.closed_loop_poles` at the ``regulation`` pose."""
    joint_modes: np.ndarray
    """:func:`analysis.robot_control.joint_modes` there [rad/s]."""
    stroke: list[dict]
    """:func:`analysis.robot_control.stroke_tracking` at the preset's
    ``stroke_accelerations``."""
    trajectories: list
    """:func:`analysis.full_robot.trajectories_on_arm` of the comparison's rows."""
    robustness: list
    """:func:`analysis.full_robot.arm_robustness` of ``params``."""
    scenarios: list[SimulationResult]
    """``regulation`` (the arm's column) and ``tracking`` on the arm, for their figures."""
    paper_runs: list[SimulationResult]
    """``regulation`` and ``tracking`` on the arm at the report's own parameters
    (the paper's stroke and gains, no task file): the paper's Fig. 13-14."""
    cartesian_mass: float
    """Λ_z, the hand's effective mass along z at the ``regulation`` pose, the
    arm-aware model's (:func:`sim.robot.lwr.vertical_impedance`) [kg]."""
    postures: list
    """:func:`analysis.full_robot.posture_sweep` at the report's own
    parameters: the paper's stroke against the joints' ratings, and the
    scenarios on the arm, at each base height of the assumed range."""


def full_robot(params: ParameterSet, comparison_rows=(),
               preset: ReportPreset = FULL_PRESET) -> FullRobotStudy:
    """The full robot's study of the report.

    Parameters
    ----------
    params : the report's parameter set (the arm's task file goes over it).
    comparison_rows : the rows of :func:`comparison` (their trajectories are
        commanded to the arm).
    preset : its stroke sweep, ``stroke_accelerations``.
    """
    from analysis.full_robot import (arm_robustness, posture_sweep, three_columns,
                                     trajectories_on_arm)
    from analysis.robot_control import (closed_loop_poles, joint_modes,
                                        linearised_arm, stroke_tracking)
    from sim.robot.lwr import task_parameters, vertical_impedance

    task = task_parameters(params)
    columns = three_columns(task)
    paper_orbit = dribbling_orbit(params)
    paper_runs = [simulate(params, name, orbit_start(params, paper_orbit), robot="lwr",
                           progress=False, task_apex=task_apex(params, paper_orbit))
                  for name in ("regulation", "tracking")]
    orbit = columns["orbit"]
    tracking = simulate(task, "tracking", orbit_start(task, orbit), robot="lwr", progress=False,
                        task_apex=task_apex(task, orbit))
    effective = vertical_impedance(task).effective_mass
    return FullRobotStudy(
        task, columns, closed_loop_poles(linearised_arm(task)), joint_modes(task),
        stroke_tracking(task, preset.stroke_accelerations),
        trajectories_on_arm(list(comparison_rows)), arm_robustness(task, orbit=orbit),
        [columns["runs"]["lwr"], tracking], paper_runs, float(effective),
        posture_sweep(params, orbit=paper_orbit))
