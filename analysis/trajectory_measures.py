"""How far the cycle of a hand trajectory forgives, measured on any trajectory:
a sinusoid of the parameter set or a trajectory file played back.

Each measure takes the parameter point with its trajectory (and the cycle's
orbit there), never an optimum; :func:`measure_trajectory` takes them all at
once, and :func:`with_trajectory_file` makes the parameter point that plays
a trajectory file back::

    from analysis.trajectory_measures import measure_trajectory, with_trajectory_file
    from sim import default_parameters

    measures = measure_trajectory(with_trajectory_file(default_parameters(), "opt/trajectory.json"))
    measures.basin.share, measures.robustness.share, measures.recovery.on_task

The measures, computed by the event-located engine (:mod:`sim.vertical`):

* the **basin of attraction**: the share of a grid of perturbed touchdowns
  (:class:`BasinSettings`) that converge to the cycle, every start iterated
  until it has converged or provably left, and the **basin curve**: the share
  against the size of the box (:func:`basin_of_attraction`);
* **robustness**: the share of sampled parameter perturbations (ball mass
  ±20 %, floor stiffness and damping ±30 %, hand stiffness ±30 %, uniform,
  :class:`RobustnessSettings`) under which the complete orbit search finds a
  stable orbit on the task cycle, and the worst spectral radius
  (:func:`robustness`);
* the **other attractors**: stable orbits of period 1, 2 and 4 beside the
  cycle (:func:`other_attractors`);
* the **6-DoF recovery**: the trajectory in the ``regulation`` scenario on a
  robot (the ideal one by default), from its cycle and seven perturbed
  starts (:func:`recovery_6dof`);
* the peak hand speed and acceleration, and one cycle of the orbit as time
  series (:func:`cycle_series`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.fixed_points import FixedPointSolver, Orbit, same_orbit
from analysis.orbit_search import best_orbit, search_orbits
from analysis.return_maps import TouchdownMap
from controllers.trajectory_file import TrajectoryFileError, read_trajectory_file
from sim import ParameterError, ParameterSet
from sim.robot.interface import Robot

__all__ = ["BasinSettings", "RobustnessSettings", "Basin", "Robustness", "Recovery",
           "RECOVERY_STARTS", "TrajectoryMeasures", "basin_of_attraction", "robustness",
           "recovery_6dof", "ArmReplay", "arm_replay", "other_attractors", "cycle_series",
           "measure_trajectory", "with_trajectory_file"]


@dataclass(frozen=True)
class BasinSettings:
    """The grid of perturbed touchdowns and when a start counts as converged.

    The perturbations are taken on the floor-touchdown section, the one point
    of the cycle that every trajectory shares (the ball arrives early or late,
    fast or slow), so that basins of different trajectories compare.
    """

    points: int = 21
    """Points per axis of the (touchdown time, touchdown speed) grid."""
    time_span: float = 0.04
    """Half width of the grid in touchdown time [s] (a tenth of the period)."""
    speed_span: float = 1.0
    """Half width of the grid in touchdown speed [m/s]."""
    max_periods: int = 400
    """Periods a start may take to converge (the horizon)."""
    tolerance: float = 1e-5
    """Converged within this distance of the cycle's strobe state [m, m/s]."""
    linear_radius: float = 1e-3
    """At the horizon, a start this close to the cycle [m, m/s] whose distance
    still shrinks counts as converging (the linearisation holds there)."""
    curve_scales: tuple[float, ...] = (0.025, 0.05, 0.125, 0.25, 0.5, 1.0)
    """Sizes of the boxes of the basin curve, relative to this box (±1 ms and
    ±0.025 m/s up to ±40 ms and ±1 m/s by default) [-]; empty: no curve."""
    curve_points: int = 11
    """Points per axis of each box of the curve."""


@dataclass(frozen=True)
class RobustnessSettings:
    """The sampled parameter perturbations (relative half widths, uniform).

    Each sample multiplies every perturbed value by its own factor
    ``1 + w·u``, u uniform in [−1, 1], w the half width below.
    """

    samples: int = 200
    """Number of sampled parameter points."""
    apex_tolerance: float = 0.01
    """A sample's orbit is on the task cycle with its apex this close to the
    task's [m]."""
    ball_mass: float = 0.2
    """Relative half width of the ball mass m [-]."""
    floor_stiffness: float = 0.3
    """Relative half width of the floor stiffness K_F [-]."""
    floor_damping: float = 0.3
    """Relative half width of the floor damping D_F [-]."""
    hand_stiffness: float = 0.3
    """Relative half width of the hand stiffness K_H [-], applied through Young's
    modulus E (K_H ∝ E, eq. 12-14)."""
    seed: int = 0
    """Seed of the random generator (the same seed draws the same samples)."""


@dataclass
class Basin:
    """The basin of attraction on a grid of touchdowns: ``converged[i, j]`` for
    the touchdown at time offset ``times[i]`` [s] with speed change
    ``speeds[j]`` [m/s]; ``share`` of the grid that converges."""

    times: np.ndarray
    """Offsets of the touchdown time from the cycle's touchdown [s], (points,)."""
    speeds: np.ndarray
    """Changes of the touchdown velocity from the cycle's [m/s], (points,); the
    perturbed velocity is kept at or below −1 mm/s (the ball still falls)."""
    converged: np.ndarray
    """Booleans, (points, points): the start (times[i], speeds[j]) converges to
    the cycle."""
    share: float
    """Share of the grid that converges, in [0, 1] [-]."""
    undecided: int = 0
    """Starts neither converged nor provably gone at the horizon (counted as
    not converging)."""
    curve: list[tuple[float, float]] | None = None
    """The basin curve: (box scale [-], share [-]) per box of
    :attr:`BasinSettings.curve_scales`, 1 = this box (``basin_curve`` in the
    JSON of ``dribble compare``); None when not computed."""


@dataclass
class Robustness:
    """The cycle under parameter perturbations (:func:`robustness`)."""

    share: float
    """Share of the samples with a stable orbit on the task cycle [-]."""
    worst_spectral_radius: float | None
    """The largest, over the samples that have an orbit on the task cycle, of
    the smallest ρ among those orbits [-]; None when no sample has one."""
    missing: int
    """Samples without any dribbling orbit on the task cycle, stable or not."""
    samples: int
    """Number of samples."""


#: Perturbed starts of the 6-DoF recovery: (Δz [m], Δv [m/s]) from the
#: cycle's state at hand phase 0, 5-20 mm and 0.05-0.2 m/s off.
RECOVERY_STARTS = ((0.005, 0.0), (0.01, 0.0), (0.02, 0.0), (-0.01, 0.0),
                   (0.0, 0.05), (0.0, 0.1), (0.0, 0.2))
#: The verdict's checks that say the ball is on the task cycle.
_CYCLE_CHECKS = ("apex_error", "apex_spread", "period_error", "contact_misses")


@dataclass
class Recovery:
    """A trajectory in the 6-DoF ``regulation`` scenario (with the observer in
    the loop and sensor noise), from its cycle and from perturbed starts."""

    starts: int
    """Number of perturbed starts (:data:`RECOVERY_STARTS`)."""
    on_task: int
    """Perturbed starts whose ball is on the task cycle at the end: not lost,
    its last cycles' apex within the verdict's tolerance (1 cm) of the task's,
    one apex, the period, one hand and one floor contact a cycle."""
    nominal_on_task: bool
    """The start on the cycle itself ends on the task cycle."""
    outcomes: list[str]
    """Per start (the nominal one first): the verdict's status, and for a ball
    not on the task cycle the reason."""


def cycle_series(params: ParameterSet, orbit: Orbit, samples: int = 32) -> dict | None:
    """One cycle of an orbit from its floor touchdown (t = 0): ``time`` [s],
    ball ``height`` [m], ``hand_height`` [m], ``hand_velocity`` [m/s],
    ``hand_acceleration`` [m/s²], ``hand_force`` |F_H| [N], ``floor_force``
    [N] and ``hand_power`` |F_H·dz_H/dt| [W], on ``samples`` intervals per
    integration step; None without an orbit.

    Parameters
    ----------
    params : ParameterSet
        The parameter point the orbit belongs to (its trajectory included).
    orbit : Orbit
        A fixed point of the stroboscopic map at ``params``; its
        ``strobe_state`` gives the touchdown the cycle starts from.
    samples : int
        Dense-output samples per integration step.
    """
    if not orbit.is_orbit:
        return None
    solver = FixedPointSolver(params)
    model, p, period = solver.model, solver.p, solver.period
    phase, v_td = TouchdownMap(model, p).from_strobe(orbit.strobe_state)
    traj = model.integrate([params.ball.radius, v_td], phase, p,
                           t_end=phase + period, dense=True)
    times, states = traj.dense(samples)
    sig = model.signals(times, states, p)
    _, _, accel = model.hand_motion(times, p)
    return {"time": times - phase, "height": states[0], "hand_height": sig["hand_height"],
            "hand_velocity": sig["hand_velocity"], "hand_acceleration": accel,
            "hand_force": -sig["hand_force"], "floor_force": sig["floor_force"],
            "hand_power": np.abs(sig["hand_force"] * sig["hand_velocity"])}


def _hand_extremes(solver: FixedPointSolver) -> tuple[float, float]:
    """max |dz_H/dt| and max |d²z_H/dt²| over a period."""
    times = np.linspace(0.0, solver.period, 4001)
    _, dz, ddz = solver.model.hand_motion(times, solver.p)
    return float(np.max(np.abs(dz))), float(np.max(np.abs(ddz)))


def basin_of_attraction(solver: FixedPointSolver, orbit: Orbit,
                        settings: BasinSettings = BasinSettings()) -> Basin:
    """Share of a grid of perturbed touchdowns that converge to the cycle, and
    the basin curve: the share against the size of the box.

    Every start is iterated (the stroboscopic map, twelve periods a batch,
    all starts at once) until it has converged or provably left:

    * converged: within ``settings.tolerance`` of the cycle's strobe state;
    * left: its energy no longer reaches the lowest hand height, its
      integration fails, or it repeats itself after twelve periods farther
      than ``settings.linear_radius`` from this cycle (another attractor of
      period 1, 2, 3, 4, 6 or 12);
    * at the horizon ``settings.max_periods``: a start within
      ``settings.linear_radius`` whose distance still shrinks converges (it is
      in the linear region of the stable cycle, only slow); a start farther
      away has left (after hundreds of periods it wanders elsewhere); one
      within the radius that does not shrink is undecided and does not count.

    A start that repeats itself close to the cycle is not taken for another
    cycle: with ρ¹² ≈ 0.6 a slowly converging start moves little in a batch.

    Parameters
    ----------
    solver : FixedPointSolver
        The stroboscopic solver at the parameter point (its model, trajectory
        and period).
    orbit : Orbit
        The cycle, a fixed point of ``solver``'s map (``strobe_state`` used).
    settings : BasinSettings
        The grid of touchdown time and speed offsets, the convergence test and
        the boxes of the curve.

    Returns
    -------
    Basin
        The grid, which of its starts converge, and the curve.
    """
    times = np.linspace(-settings.time_span, settings.time_span, settings.points)
    speeds = np.linspace(-settings.speed_span, settings.speed_span, settings.points)
    grids = [(times, speeds)]
    for scale in settings.curve_scales:
        grids.append((scale * np.linspace(-settings.time_span, settings.time_span,
                                          settings.curve_points),
                      scale * np.linspace(-settings.speed_span, settings.speed_span,
                                          settings.curve_points)))
    # One batch for the default grid and every box of the curve.
    starts = [np.meshgrid(t, v, indexing="ij") for t, v in grids]
    all_t = np.concatenate([g[0].ravel() for g in starts])
    all_v = np.concatenate([g[1].ravel() for g in starts])
    converged, undecided = _iterate_starts(solver, orbit, all_t, all_v, settings)
    sizes = np.cumsum([0] + [g[0].size for g in starts])
    grid = converged[:sizes[1]].reshape(starts[0][0].shape)
    curve = [(float(scale), float(np.mean(converged[sizes[i + 1]:sizes[i + 2]])))
             for i, scale in enumerate(settings.curve_scales)] or None
    return Basin(times, speeds, grid, float(np.mean(grid)), int(undecided[:sizes[1]].sum()),
                 curve)


def _iterate_starts(solver: FixedPointSolver, orbit: Orbit, offsets: np.ndarray,
                    changes: np.ndarray, settings: BasinSettings):
    """(converged, undecided) of touchdowns offset in time and speed from the
    cycle's (the rules of :func:`basin_of_attraction`)."""
    model, p, period = solver.model, solver.p, solver.period
    r, g = solver.params.ball.radius, solver.params.gravity
    phase, v_td = TouchdownMap(model, p).from_strobe(orbit.strobe_state)
    t0 = phase + period + offsets  # a period later, so that t0 > 0
    v0 = np.minimum(v_td + changes, -1e-3)
    x0 = np.column_stack([np.full(t0.size, r), v0])
    batch_periods = 12
    first = model.integrate_batch(x0, t0, p, periods=np.ceil(t0.max() / period) + batch_periods,
                                  jacobian=None)
    x = first.x_end
    target = np.asarray(orbit.strobe_state)
    converged = np.zeros(x.shape[0], dtype=bool)
    dead = g * (solver.params.trajectory.lowest_height - 2 * r)
    active = first.ok.copy()
    periods = batch_periods
    previous = np.full_like(x, np.inf)
    previous_distance = np.full(x.shape[0], np.inf)
    while True:
        distance = np.max(np.abs(x - target), axis=1)
        energy = 0.5 * x[:, 1] ** 2 + g * (x[:, 0] - r)
        done = active & (distance < settings.tolerance)
        converged |= done
        # Another attractor: a start that repeats itself after a batch (a
        # cycle whose period divides 12) away from this one.
        elsewhere = (np.max(np.abs(x - previous), axis=1) < settings.tolerance) & \
            (distance > settings.linear_radius)
        active &= ~done & (energy >= dead) & ~elsewhere
        if not active.any() or periods >= settings.max_periods:
            break
        idx = np.flatnonzero(active)
        previous = x.copy()
        previous_distance = distance
        batch = model.integrate_batch(x[idx], np.zeros(idx.size), p, periods=batch_periods,
                                      jacobian=None)
        x[idx] = batch.x_end
        active[idx[~batch.ok]] = False
        periods += batch_periods
    near = active & (distance < settings.linear_radius)
    slow = near & (distance < previous_distance)
    converged |= slow
    return converged, near & ~slow


def robustness(params: ParameterSet, orbit: Orbit,
               settings: RobustnessSettings = RobustnessSettings(),
               task_apex: float | None = None) -> Robustness:
    """The cycle under sampled parameter perturbations: the share of the
    samples under which a stable orbit on the task cycle exists, found by the
    complete orbit search (:func:`analysis.orbit_search.search_orbits`, with
    Newton's method from the nominal cycle as well, should it lie outside the
    search box), and the worst spectral radius over the samples.

    An orbit is on the task cycle when it is a period-1 dribbling orbit whose
    apex lies within ``settings.apex_tolerance`` of the task's.

    Parameters
    ----------
    params : ParameterSet
        The nominal parameter point (its trajectory included).
    orbit : Orbit
        The nominal cycle at ``params`` (its strobe state seeds Newton's method).
    settings : RobustnessSettings
        Number of samples, relative half widths of m, K_F, D_F and K_H, seed,
        apex tolerance.
    task_apex : float, optional
        The task's apex height [m]; the nominal cycle's by default.

    Returns
    -------
    Robustness
        Share, worst ρ, samples without any orbit on the task cycle.
    """
    apex = orbit.metrics.apex_height if task_apex is None else task_apex
    rng = np.random.default_rng(settings.seed)
    stable, missing, worst = 0, 0, None
    for _ in range(settings.samples):
        f = 1 + np.array([settings.ball_mass, settings.floor_stiffness, settings.floor_damping,
                          settings.hand_stiffness]) * rng.uniform(-1, 1, 4)
        perturbed = params.replace(**{
            "ball.mass": params.ball.mass * f[0],
            "floor.stiffness": params.floor.stiffness * f[1],
            "floor.damping": params.floor.damping * f[2],
            # K_H is proportional to Young's modulus (eq. 12-14).
            "hand.youngs_modulus": params.hand.youngs_modulus * f[3]})
        found = search_orbits(FixedPointSolver(perturbed), guess=orbit.strobe_state).orbits
        on_task = [o for o in found if o.metrics is not None
                   and abs(o.metrics.apex_height - apex) <= settings.apex_tolerance]
        if not on_task:
            missing += 1
            continue
        best = min(o.spectral_radius for o in on_task)
        worst = best if worst is None else max(worst, best)
        stable += any(o.status == "stable" for o in on_task)
    return Robustness(stable / settings.samples, worst, missing, settings.samples)


def _replays(params: ParameterSet, orbit: Orbit, task_apex: float, starts, robot) -> list:
    """``regulation`` runs from the cycle's state at phase 0 and from each start."""
    from sim.scenarios import simulate

    x = np.asarray(orbit.strobe_state, dtype=float)
    return [simulate(params, "regulation", (float(x[0] + dz), float(x[1] + dv)), robot=robot,
                     progress=False, task_apex=task_apex) for dz, dv in ((0.0, 0.0), *starts)]


def _on_task(result) -> bool:
    """The ball ends on the task cycle: not lost, and every check of the cycle passed."""
    checks = result.checks or {}
    return result.status in ("kept", "degraded") and all(
        checks[name].passed for name in _CYCLE_CHECKS if name in checks)


def _recovery(results) -> Recovery:
    flags = [_on_task(r) for r in results]
    outcomes = [r.status if on else f"{r.status}: {r.reason}" for r, on in zip(results, flags)]
    return Recovery(len(results) - 1, int(sum(flags[1:])), bool(flags[0]), outcomes)


def recovery_6dof(params: ParameterSet, orbit: Orbit, task_apex: float,
                  starts=RECOVERY_STARTS, robot: "str | Robot" = "ideal") -> Recovery:
    """Replay a trajectory in the 6-DoF ``regulation`` scenario
    (:func:`sim.scenarios.simulate`, the observer in the loop, the parameters'
    sensor noise) from its cycle's state at phase 0 and from perturbed starts,
    and count the balls that return to the task cycle.

    Parameters
    ----------
    params : ParameterSet
        The parameter point as played back (trajectory file and fingers).
    orbit : Orbit
        Its period-1 strobe orbit (the start).
    task_apex : float
        The task's apex height [m], which the verdict's ``apex_error`` judges.
    starts : sequence of (Δz [m], Δv [m/s])
        The perturbations of the start.
    robot : str or Robot
        The robot that moves the hand (:func:`sim.robot.catalogue.robot_named`):
        ``"ideal"`` (the hand follows the command exactly), ``"lwr"``, or a robot.
    """
    return _recovery(_replays(params, orbit, task_apex, starts, robot))


@dataclass
class ArmReplay:
    """A trajectory played on the arm (the LWR 4 under impedance control) in
    ``regulation``, from its cycle and from the perturbed starts of
    :data:`RECOVERY_STARTS` (:func:`arm_replay`)."""

    status: str
    """The verdict of the run from the cycle (``kept``, ``degraded``, ``lost``, ``failed``)."""
    reason: str
    """Why it is not ``kept`` ("" when kept)."""
    recovery: Recovery
    """The runs from the cycle and the perturbed starts."""
    peak_torque_share: float | None
    """The largest |τ| / limit over all joints and ticks of the run from the
    cycle, τ_J against the rated torques and τ_m against the motors' bound [-]."""
    metrics: dict
    """The run's :meth:`~sim.results.SimulationResult.metrics` with the arm's
    (:meth:`~sim.results.SimulationResult.robot_metrics`)."""

    @classmethod
    def failed(cls, reason: str, starts: int = len(RECOVERY_STARTS)) -> "ArmReplay":
        """The replay of a row with nothing to play (no orbit, a failed solve).

        Parameters
        ----------
        reason : str
            Why there is nothing to play.
        starts : int
            The perturbed starts that were not played [-].
        """
        return cls("failed", reason, Recovery(starts, 0, False, []), None, {})

    def to_json(self) -> dict:
        """``status``, ``reason``, ``on_task`` (perturbed starts back on the task
        cycle), ``starts``, ``peak_torque_share`` [-], ``peak_hand_force`` [N],
        ``peak_hand_power`` [W] (at the 1 kHz ticks), ``hand_work`` [J],
        ``apex_height`` [m] and ``hand_tracking_error`` [m] of the run from
        the cycle."""
        m = self.metrics
        return {"status": self.status, "reason": self.reason,
                "on_task": self.recovery.on_task, "starts": self.recovery.starts,
                "peak_torque_share": self.peak_torque_share,
                "peak_hand_force": m.get("peak_hand_force"),
                "peak_hand_power": m.get("peak_hand_power"), "hand_work": m.get("hand_work"),
                "apex_height": m.get("apex_height"),
                "hand_tracking_error": m.get("hand_tracking_error")}


def arm_replay(params: ParameterSet, orbit: Orbit, task_apex: float,
               starts=RECOVERY_STARTS) -> ArmReplay:
    """Play a trajectory on the arm in ``regulation`` (:func:`sim.scenarios.simulate`
    with ``robot="lwr"``) from its cycle and from perturbed starts.

    Parameters
    ----------
    params : ParameterSet
        The parameter point as played back (trajectory file and fingers).
    orbit : Orbit
        Its period-1 strobe orbit (the start).
    task_apex : float
        The task's apex height [m], which the verdict judges.
    starts : sequence of (Δz [m], Δv [m/s])
        The perturbations of the start.
    """
    results = _replays(params, orbit, task_apex, starts, "lwr")
    nominal = results[0]
    metrics = {**nominal.metrics(), **nominal.robot_metrics()}
    shares = metrics.get("peak_torque_share")
    return ArmReplay(nominal.status, nominal.reason or "", _recovery(results),
                     None if not shares else float(max(shares)), metrics)


def _arm_replay_from_aware(params: ParameterSet, orbit: Orbit,
                           task_apex: float | None) -> ArmReplay:
    """:func:`arm_replay` from the cycle of the arm-aware model (the 1-DoF
    orbit continued to the arm's yielding hand, :mod:`analysis.arm_aware`),
    judged against ``task_apex`` or that cycle's own apex."""
    from analysis.arm_aware import arm_aware_solver, lifted_point

    aware = arm_aware_solver(params).refine(lifted_point(orbit.strobe_state))
    if not aware.is_orbit:
        return ArmReplay.failed(f"no cycle with the arm's hand: {aware.reason}")
    return arm_replay(params, aware, aware.metrics.apex_height if task_apex is None else task_apex)


def other_attractors(params: ParameterSet, orbit: Orbit, period_multiples=(1, 2, 4)) -> list[dict]:
    """The other stable orbits at the parameter point, from the complete orbit
    search of period 1, 2 and 4 (a ball perturbed off the cycle may settle
    there: the plain optima have a period-4 bounce next to them).

    Parameters
    ----------
    params : ParameterSet
        The parameter point as played back.
    orbit : Orbit
        The trajectory's own period-1 cycle, left out.
    period_multiples : sequence of int
        The periods k searched, in hand periods.

    Returns
    -------
    list of dict
        Per other stable orbit: ``period_multiple``, ``apex_height`` [m] (the
        highest of its k apexes), ``spectral_radius`` [-].
    """
    out = []
    for k in period_multiples:
        solver = FixedPointSolver(params, period_multiple=k)
        for found in search_orbits(solver).orbits:
            if found.status != "stable" or found.metrics is None:
                continue
            # The trajectory's own cycle, found again as a k-fold orbit.
            if orbit.is_orbit and same_orbit(found, orbit.strobe_state, solver):
                continue
            out.append({"period_multiple": k, "apex_height": float(found.metrics.apex_height),
                        "spectral_radius": float(found.spectral_radius)})
    return out


@dataclass
class TrajectoryMeasures:
    """Every measure of one trajectory at one parameter point
    (:func:`measure_trajectory`)."""

    params: ParameterSet
    """The parameter point with the trajectory as played back (a trajectory
    file with its co-designed fingers, or a sinusoid)."""
    orbit: Orbit
    """The cycle found by the engine; without one, the search's status and
    reason (then every measure below is None)."""
    peak_hand_acceleration: float
    """max |d²z_H/dt²| over a period [m/s²] (NaN when not measured)."""
    peak_hand_speed: float
    """max |dz_H/dt| over a period [m/s] (NaN when not measured)."""
    basin: Basin | None = None
    """The basin of attraction and its curve; None without an orbit or when
    not computed."""
    robustness: Robustness | None = None
    """The cycle under parameter perturbations; None without an orbit or when
    not computed."""
    cycle: dict | None = None
    """One cycle of the orbit from its floor touchdown (:func:`cycle_series`)."""
    recovery: Recovery | None = None
    """The 6-DoF replay (:func:`recovery_6dof`); None without an orbit or when
    not run."""
    attractors: list[dict] | None = None
    """Other stable orbits of period 1, 2 and 4 at the point
    (:func:`other_attractors`); None without an orbit or when not searched."""
    arm: ArmReplay | None = None
    """The trajectory played on the arm (:func:`arm_replay`); None when not
    played (``robot="ideal"``) or without an orbit."""

    def to_json(self) -> dict:
        """The measures as JSON values, keyed as in a row of ``dribble compare``:
        ``metrics``, ``spectral_radius``, ``multipliers`` ([re, im] each),
        ``status``, ``peak_hand_acceleration`` [m/s²], ``peak_hand_speed``
        [m/s], ``basin_share``, ``basin_curve``, ``robust_share``,
        ``robust_worst_spectral_radius``, ``other_attractors``,
        ``recovery_6dof`` and ``arm`` (:meth:`ArmReplay.to_json`) (None for a
        measure not taken)."""
        o = self.orbit
        return {
            "metrics": o.metrics.to_dict() if o.metrics is not None else None,
            "spectral_radius": o.spectral_radius,
            "multipliers": [[float(m.real), float(m.imag)] for m in o.multipliers],
            "status": o.status,
            "peak_hand_acceleration": self.peak_hand_acceleration,
            "peak_hand_speed": self.peak_hand_speed,
            "basin_share": None if self.basin is None else self.basin.share,
            "basin_curve": None if self.basin is None or self.basin.curve is None
            else [[float(a), float(b)] for a, b in self.basin.curve],
            "robust_share": None if self.robustness is None else self.robustness.share,
            "robust_worst_spectral_radius": None if self.robustness is None
            else self.robustness.worst_spectral_radius,
            "other_attractors": self.attractors,
            "recovery_6dof": None if self.recovery is None else
            {"starts": self.recovery.starts, "on_task": self.recovery.on_task,
             "nominal_on_task": self.recovery.nominal_on_task,
             "outcomes": self.recovery.outcomes},
            "arm": None if self.arm is None else self.arm.to_json(),
        }


def measure_trajectory(params: ParameterSet, basin: BasinSettings | None = BasinSettings(),
                       robust: RobustnessSettings | None = RobustnessSettings(), guess=None,
                       task_apex: float | None = None, recovery: bool = True,
                       attractors: bool = True,
                       robot: "str | Robot" = "ideal", arm: bool = False) -> TrajectoryMeasures:
    """Find the cycle of a trajectory and take every measure of it.

    Parameters
    ----------
    params : ParameterSet
        The parameter point with the trajectory to play back (a sinusoid, or a
        trajectory file: :func:`with_trajectory_file`).
    basin : BasinSettings or None
        The basin grid; None skips the basin.
    robust : RobustnessSettings or None
        The parameter perturbations; None skips the robustness.
    guess : array of float, optional
        A strobe state (z [m], v [m/s]) to refine the orbit from by Newton's
        method (e.g. an optimiser's prediction); without it, or when the
        refinement finds no orbit, the orbit of the smallest spectral radius
        (:func:`analysis.orbit_search.best_orbit`).
    task_apex : float, optional
        The task's apex height [m] for the robustness and the 6-DoF recovery
        (the cycle's own by default).
    recovery : bool
        Replay the trajectory in the 6-DoF ``regulation`` scenario
        (:func:`recovery_6dof`).
    attractors : bool
        Search the other stable orbits (:func:`other_attractors`).
    robot : str or Robot
        The robot of the 6-DoF recovery (:func:`recovery_6dof`).
    arm : bool
        Also play the trajectory on the arm (:func:`arm_replay`), from its
        cycle on the arm-aware model and, without ``task_apex``, judged
        against that cycle's apex.

    Returns
    -------
    TrajectoryMeasures
        The cycle and its measures; without a cycle, only the hand's peaks.
    """
    solver = FixedPointSolver(params)
    orbit = solver.refine(guess) if guess is not None else best_orbit(solver)
    if guess is not None and not orbit.is_orbit:
        orbit = best_orbit(solver)
    speed, accel = _hand_extremes(solver)
    out = TrajectoryMeasures(params, orbit, accel, speed)
    if not orbit.is_orbit:
        if arm:
            out.arm = ArmReplay.failed(f"no orbit to play: {orbit.reason}")
        return out
    apex = orbit.metrics.apex_height if task_apex is None else task_apex
    if recovery:
        out.recovery = recovery_6dof(params, orbit, apex, robot=robot)
    if arm:
        out.arm = _arm_replay_from_aware(params, orbit, task_apex)
    if attractors:
        out.attractors = other_attractors(params, orbit)
    if basin is not None:
        out.basin = basin_of_attraction(solver, orbit, basin)
    if robust is not None:
        out.robustness = robustness(params, orbit, robust, task_apex)
    out.cycle = cycle_series(params, orbit)
    return out


def with_trajectory_file(params: ParameterSet, path) -> ParameterSet:
    """``params`` playing a trajectory file back: shape ``"file"``, the file's
    period, and the fingers it was co-designed with (its ``hand``), as the
    command line's ``--set trajectory.shape=file`` applies them.

    Parameters
    ----------
    params : ParameterSet
        The parameter point (ball, floor, hand, robot) to play the file at.
    path : path
        The trajectory file (e.g. written by ``dribble optimize``).

    Raises
    ------
    sim.ParameterError
        Naming ``trajectory.file`` when the file is missing or malformed.
    """
    try:
        loaded = read_trajectory_file(path)
    except TrajectoryFileError as exc:
        raise ParameterError("trajectory.file", str(exc)) from None
    changes = {"trajectory.shape": "file", "trajectory.file": loaded.path,
               "trajectory.period": loaded.period}
    changes.update({f"hand.{key}": value for key, value in (loaded.hand or {}).items()})
    return params.replace(**changes)
