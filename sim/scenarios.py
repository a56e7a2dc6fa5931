"""Closed-loop scenarios and `dribble simulate`: a run in stages.

==============  ==============================================================
``vertical``    the 6-DoF ball started on the hand's axis (at the contact
                distance l of the 1-DoF model) in the 1-DoF fixed point, no
                spin, lateral control off: must reproduce the 1-DoF orbit
``planar``      a 3-DoF ball in the vertical plane of the set-point's azimuth
                (x along the radius, z, rotation about the plane's normal):
                started 4 cm off the set-point, the distance law brings it
                back (paper Sec. IV-B, Fig. 12)
``regulation``  the 6-DoF ball started 4 cm and 3° off the set-point, with
                spin, both tilt laws acting
``tracking``    the set-point turns by 45° in φ_B and moves 7 cm in d_B at
                the same time, along 4 s ramps, while the ball is dribbled
                (paper Fig. 15)
==============  ==============================================================

The ball starts at hand phase 0 in a given vertical state (z, v); the caller
passes the state of the 1-DoF fixed point (:func:`analysis.validation.orbit_start`),
so that only the lateral offsets are transients. The simulation layer does
not solve for it: it knows the models, not the analysis.
The observer starts from a guess 1 cm and 0.05 m/s off the true ball (none in
``vertical``, where it only watches). The planar ball stays in its plane by
symmetry: in ``planar`` the azimuth law is off and the yaw is held, so every
force lies in the plane.

A run ends early when the ball is lost (:func:`sim.verdict.lost_reason`):
it stops bouncing, rests on the floor, leaves the hand's reach or the
workspace, or strikes the hand at the clamp instead of the fingers; or when
the integration fails (status ``failed``). A run that reaches its end is
judged (:mod:`sim.verdict`): ``kept`` or ``degraded``.

:func:`simulate` is four stages, each a function of its own:

1. :func:`loop_inputs` — the per-tick input rows: the stroke with its exact
   derivatives, the set-points, the sensor noise;
2. :func:`loop_start` — the ball, the hand, the robot and the observer at
   t = 0, and the loop's constant inputs;
3. :func:`run_loop` — the compiled loop over the inputs, with the lost-ball
   test after every chunk and an optional push;
4. :func:`judge_run` — the log, the events and the verdict, as a
   :class:`~sim.results.SimulationResult`.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from controllers.lateral import polar_position, radial_direction
from sim.ball import OMEGA, POSITION, QUATERNION, STATE_SIZE, VELOCITY, ball_parameter_vector
from sim.closed_loop import INPUTS, STROKE_ORDER, ClosedLoop, LoopConfig, LoopLog
from sim.integrator import FULL_STATE
from sim.parameters import ParameterError, ParameterSet
from sim.results import SimulationResult, contact_events
from sim.robot.catalogue import robot_named
from sim.robot.interface import HandStart, Robot, RobotStart
from sim.sensor import sensor_noise
from sim.verdict import Check, judge, lost_reason

__all__ = ["SCENARIOS", "Scenario", "simulate", "scenario", "SetpointSchedule",
           "closed_loop_for", "stroke_samples", "LoopInputs", "loop_inputs", "LoopStart",
           "loop_start", "LoopRun", "run_loop", "judge_run"]


@dataclass(frozen=True)
class SetpointSchedule:
    """Set-point (d_B,des, φ_B,des) over time: a start value and smooth
    (cubic smoothstep) ramps ``(t_start, t_end, Δd [m], Δφ [rad])``."""

    distance: float
    """d_B,des before the first ramp [m]."""
    azimuth: float
    """φ_B,des before the first ramp [rad]."""
    ramps: tuple[tuple[float, float, float, float], ...] = ()
    """Per ramp (t_start [s], t_end [s], Δd [m], Δφ [rad]): the change is added
    along the smoothstep 3σ² − 2σ³ of σ = (t − t_start)/(t_end − t_start)
    clipped to [0, 1]; the changes of several ramps add."""

    def at(self, times: np.ndarray) -> np.ndarray:
        """(n, 2) set-points at the given times."""
        d = np.full(times.shape, self.distance)
        phi = np.full(times.shape, self.azimuth)
        for t0, t1, dd, dphi in self.ramps:
            s = np.clip((times - t0) / (t1 - t0), 0.0, 1.0)
            smooth = s * s * (3 - 2 * s)
            d = d + dd * smooth
            phi = phi + dphi * smooth
        return np.column_stack([d, phi])

    def position(self, times: np.ndarray) -> np.ndarray:
        """(n, 2) horizontal positions (x, y) of the set-points at the given
        ``times`` [s], in m (eq. 2)."""
        sp = self.at(times)
        return polar_position(sp[:, 0], sp[:, 1])

    def mean_velocity(self, times: np.ndarray, horizon: float) -> np.ndarray:
        """(n, 2) mean horizontal velocity (v_x, v_y) of the set-point over
        ``[t, t + horizon]`` [m/s]: the chord of its path.

        Parameters
        ----------
        times : numpy.ndarray
            The start times t [s].
        horizon : float
            The averaging horizon [s], > 0 (the hand period: the ball flies
            straight from one contact to the next).
        """
        return (self.position(times + horizon) - self.position(times)) / horizon

    def rate(self, times: np.ndarray) -> np.ndarray:
        """(n, 2) rates of the set-points [m/s, rad/s] at the given times."""
        rate = np.zeros((times.size, 2))
        for t0, t1, dd, dphi in self.ramps:
            s = np.clip((times - t0) / (t1 - t0), 0.0, 1.0)
            slope = 6 * s * (1 - s) / (t1 - t0)
            rate[:, 0] += dd * slope
            rate[:, 1] += dphi * slope
        return rate


@dataclass(frozen=True)
class Scenario:
    """A closed-loop experiment.

    Attributes
    ----------
    name, description : what it is.
    duration : default simulated time [s].
    lateral : whether the lateral laws act.
    planar : 3-DoF ball in a plane.
    offset : initial offset of the ball from the set-point (Δd [m], Δφ [rad]).
    spin : initial angular velocity of the ball [rad/s] (world frame).
    observer_error : initial error of the observer's guess (position [m], velocity [m/s]).
    ramps : set-point ramps of :class:`SetpointSchedule`.
    """

    name: str
    description: str
    duration: float
    lateral: bool
    planar: bool = False
    offset: tuple[float, float] = (0.0, 0.0)
    spin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    observer_error: tuple[float, float] = (0.0, 0.0)
    ramps: tuple = ()


SCENARIOS: dict[str, Scenario] = {s.name: s for s in (
    Scenario("vertical", "6-DoF ball on the hand's axis in the 1-DoF fixed point, lateral "
             "control off", 4.0, lateral=False),
    Scenario("planar", "3-DoF ball in a vertical plane, started 4 cm outside the set-point",
             8.0, lateral=True, planar=True, offset=(0.04, 0.0), observer_error=(0.01, 0.05)),
    Scenario("regulation", "6-DoF ball with spin, started 4 cm and 3 degrees off the set-point",
             10.0, lateral=True, offset=(0.04, math.radians(3.0)), spin=(0.3, -0.3, 3.0),
             observer_error=(0.01, 0.05)),
    Scenario("tracking", "set-point turned by 45 degrees in phi_B and moved 7 cm in d_B at "
             "the same time (4 s ramps) while dribbling", 12.0, lateral=True,
             observer_error=(0.01, 0.05), ramps=((3.0, 7.0, 0.07, math.radians(45.0)),)),
)}


def scenario(name: str) -> Scenario:
    """The scenario of a name.

    Parameters
    ----------
    name : str
        One of :data:`SCENARIOS` (``"vertical"``, ``"planar"``, ``"regulation"``,
        ``"tracking"``).

    Raises
    ------
    ParameterError
        For an unknown name (key ``--scenario``).
    """
    if name not in SCENARIOS:
        raise ParameterError("--scenario", f"got {name!r}; allowed: {', '.join(SCENARIOS)}")
    return SCENARIOS[name]




_LOOPS: dict[tuple, ClosedLoop] = {}


def closed_loop_for(params: ParameterSet, robot: str | Robot = "ideal") -> ClosedLoop:
    """The (cached) closed loop for a parameter set's observer structure and robot.

    Parameters
    ----------
    params : ParameterSet
        The parameter set. One compiled loop is kept per robot and observer
        centre direction; other values (the control rate included) reuse it
        through :meth:`ClosedLoop.with_parameters`.
    robot : str or Robot, optional
        The robot (:func:`sim.robot.catalogue.robot_named`).
    """
    robot = robot_named(robot)
    key = (params.observer.centre_direction, type(robot))
    if key not in _LOOPS:
        _LOOPS[key] = ClosedLoop(params, robot=robot)
    loop = _LOOPS[key]
    # Same graph for other values: they are inputs.
    return loop if loop.params == params else loop.with_parameters(params)


def stroke_samples(params: ParameterSet, times, side: str = "before") -> np.ndarray:
    """z_H and its first :data:`~sim.closed_loop.STROKE_ORDER` time
    derivatives at given times, exact from the trajectory's own
    representation (the paper's stroke, the sine, a trajectory file's
    Fourier series): :meth:`controllers.trajectories.HandTrajectory.derivatives`.

    Parameters
    ----------
    params : the parameter set (``trajectory.*``).
    times : the times [s].
    side : at a join of the stroke's pieces, where it is not smooth, the
        piece that ends there (``"before"``: the motion of a tick that ends
        at the time) or the one that starts there (``"after"``).

    Returns
    -------
    numpy.ndarray
        (STROKE_ORDER + 1, n): z_H [m], dz_H/dt [m/s], … d⁴z_H/dt⁴ [m/s⁴].
    """
    tr = params.trajectory
    return tr.hand_trajectory().derivatives(times, tr.amplitude, tr.period, tr.offset,
                                            STROKE_ORDER, side)


@dataclass
class LoopInputs:
    """The per-tick inputs of a run (stage 1 of :func:`simulate`)."""

    scenario: Scenario
    """The scenario."""
    times: np.ndarray
    """(ticks + 1,) the tick boundaries [s], from 0."""
    stroke: np.ndarray
    """(STROKE_ORDER + 1, ticks + 1) z_H and its derivatives at :attr:`times`
    [m, m/s … m/s⁴]: at t = 0 of the motion from there on, at a tick's end of
    the motion over that tick (:func:`stroke_samples`)."""
    schedule: SetpointSchedule
    """The set-point schedule (the scenario's ramps, stretched to ``ramp_time``)."""
    setpoints: np.ndarray
    """(ticks + 1, 2) the set-points (d_B,des [m], φ_B,des [rad]) at :attr:`times`."""
    noise: np.ndarray
    """(ticks, 6) the sensor noise of the samples [N, N·m] (without its bias)."""
    rows: np.ndarray
    """(ticks, :data:`sim.closed_loop.INPUTS` size) the loop's input rows."""

    @property
    def ticks(self) -> int:
        """The number of control ticks [-]."""
        return self.rows.shape[0]


def loop_inputs(params: ParameterSet, name: str, duration: float | None = None,
                ramp_time: float | None = None) -> LoopInputs:
    """Stage 1: the input rows of a run of a scenario.

    Parameters
    ----------
    params : the parameter set (trajectory, sensor, lateral set-point).
    name : one of :data:`SCENARIOS`.
    duration : simulated time [s] (default: the scenario's).
    ramp_time : the duration of each set-point ramp [s] (default: the
        scenario's); only for a scenario with ramps.

    Raises
    ------
    ParameterError
        For an unknown scenario, a duration or ramp time that is not a
        positive number, or a ramp time for a scenario without ramps.
    """
    sc = scenario(name)
    duration = sc.duration if duration is None else float(duration)
    if not duration > 0 or not math.isfinite(duration):
        raise ParameterError("--duration", f"got {duration!r} s; allowed: > 0")
    if ramp_time is not None:
        if not sc.ramps:
            raise ParameterError("--ramp-time", f"scenario {name!r} has no set-point ramp; "
                                                f"allowed only with: "
                                                f"{', '.join(n for n, s in SCENARIOS.items() if s.ramps)}")
        if not (ramp_time > 0 and math.isfinite(ramp_time)):
            raise ParameterError("--ramp-time", f"got {ramp_time!r} s; allowed: > 0")
    dt = 1.0 / params.sensor.rate
    ticks = int(round(duration / dt))
    times = np.arange(ticks + 1) * dt
    stroke = np.empty((STROKE_ORDER + 1, ticks + 1))
    stroke[:, :1] = stroke_samples(params, times[:1], side="after")
    stroke[:, 1:] = stroke_samples(params, times[1:], side="before")
    lat = params.lateral
    ramps = sc.ramps if ramp_time is None else \
        tuple((t0, t0 + ramp_time, dd, dphi) for t0, _, dd, dphi in sc.ramps)
    schedule = SetpointSchedule(lat.distance, lat.azimuth, ramps)
    setpoints = schedule.at(times)
    s = params.sensor
    noise = sensor_noise(ticks, s.force_noise, s.torque_noise, s.seed)
    rows = INPUTS.zeros(ticks)
    view = INPUTS.split(rows)
    view["noise"][:] = noise + np.concatenate([np.broadcast_to(s.force_bias, 3),
                                               np.broadcast_to(s.torque_bias, 3)])
    view["setpoint"][:] = setpoints[:-1]
    view["setpoint_rate"][:] = schedule.rate(times[:-1])
    view["setpoint_velocity"][:] = schedule.mean_velocity(times[:-1], params.trajectory.period)
    view["height_now"][:, 0] = stroke[0, :-1]
    view["stroke"][:] = stroke[:, 1:].T
    return LoopInputs(sc, times, stroke, schedule, setpoints, noise, rows)


@dataclass
class LoopStart:
    """Everything at t = 0 (stage 2 of :func:`simulate`)."""

    loop: ClosedLoop
    """The compiled loop of the run's robot."""
    config: LoopConfig
    """The run's flags, fixed pose and robot setup."""
    config_vector: np.ndarray
    """The loop's constant inputs (:meth:`ClosedLoop.config_vector`)."""
    state: np.ndarray
    """The initial loop state (:attr:`ClosedLoop.state_layout`)."""
    robot: RobotStart
    """The robot's start."""
    log_row: np.ndarray
    """The log row of the initial state (:meth:`ClosedLoop.initial_log_row`)."""


def loop_start(params: ParameterSet, inputs: LoopInputs, initial_state: tuple[float, float],
               robot: str | Robot = "ideal", oracle: bool = False) -> LoopStart:
    """Stage 2: the ball, the hand, the robot and the observer at t = 0.

    The ball starts at the scenario's offset from the set-point in the given
    vertical state, with the scenario's spin; the hand's finger plane at the
    stroke's height, the ball at the contact distance l (``vertical``) or
    below the finger middle Δ (with lateral control), the fingers radially
    outward; the observer's guess off by the scenario's error, radially
    outward and up.

    Parameters
    ----------
    params : the parameter set.
    inputs : the run's inputs (:func:`loop_inputs`).
    initial_state : (z [m], v [m/s]) of the ball at hand phase 0, e.g. the
        1-DoF fixed point (:func:`analysis.validation.orbit_start`).
    robot : the robot (:func:`sim.robot.catalogue.robot_named`).
    oracle : the controllers see the true ball state instead of the estimate.

    Raises
    ------
    ParameterError
        For an unknown robot, or one that cannot reach the start (``--robot``).
    """
    sc = inputs.scenario
    lat, h = params.lateral, params.hand
    d_ball, phi_ball = lat.distance + sc.offset[0], lat.azimuth + sc.offset[1]
    z, v = initial_state
    ball = np.zeros(FULL_STATE)
    ball[POSITION] = [*polar_position(d_ball, phi_ball), z]
    ball[VELOCITY] = [0.0, 0.0, v]
    ball[QUATERNION] = [1.0, 0.0, 0.0, 0.0]
    ball[OMEGA] = sc.spin
    along = h.contact_distance if not sc.lateral else h.finger_middle_offset
    stroke = inputs.stroke[:, 0]
    hand = np.zeros(12)
    hand[0:2] = polar_position(d_ball - along, phi_ball)
    hand[2] = stroke[0] + h.plane_offset
    hand[3] = phi_ball
    hand[8] = stroke[1]
    loop = closed_loop_for(params, robot)
    mode = 0.0
    contact, _, _ = loop.initial_wrench(ball[0:STATE_SIZE], mode, hand,
                                        ball_parameter_vector(params))
    robot_start = loop.robot.start(params, HandStart(
        hand, np.array([0.0, 0.0, stroke[2], 0.0, 0.0, 0.0]), float(stroke[0]), along, contact))
    config = LoopConfig(lateral=sc.lateral, oracle=oracle,
                        fixed_pose=(hand[0], hand[1], hand[3]), planar=sc.planar,
                        robot_setup=robot_start.setup)
    err_p, err_v = sc.observer_error
    radial = np.array([*radial_direction(phi_ball), 0.0])
    guess = (ball[POSITION] + err_p * (radial + np.array([0, 0, 1.0])) / math.sqrt(2),
             ball[VELOCITY] + err_v * radial)
    state = loop.initial_state(ball, mode, hand, contact, guess, robot_start)
    return LoopStart(loop, config, loop.config_vector(config), state, robot_start,
                     loop.initial_log_row(state, robot_start))


@dataclass
class LoopRun:
    """The loop's run (stage 3 of :func:`simulate`)."""

    rows: np.ndarray
    """(ticks done, log size) the log rows of the ticks run."""
    wall_seconds: float
    """Wall-clock time of the run, without building or loading the loop [s]."""
    status: str | None
    """``"lost"`` or ``"failed"`` when the run ended early, else None."""
    reason: str | None
    """Why it ended early (None when it did not)."""
    push: tuple | None
    """(t [s], Δv (3,) [m/s]) of the push when it acted, else None."""


def run_loop(params: ParameterSet, inputs: LoopInputs, start: LoopStart, push=None,
             progress: bool | None = None) -> LoopRun:
    """Stage 3: the compiled loop over the inputs, the lost-ball test
    (:func:`sim.verdict.lost_reason`) after every chunk.

    Parameters
    ----------
    params : the parameter set.
    inputs : the run's inputs (:func:`loop_inputs`).
    start : the run's start (:func:`loop_start`).
    push : (t [s], Δv (3,) [m/s]): a push on the ball, its velocity changed
        by Δv (world frame) at the first control chunk boundary (every
        :attr:`ClosedLoop.chunk` ticks) at or after t.
    progress : show a progress bar (default: when stderr is a terminal).

    Raises
    ------
    ParameterError
        For a push outside the run or not of three velocity changes (key ``push``).
    """
    loop, times = start.loop, inputs.times
    duration = float(times[-1])
    period = params.trajectory.period
    check = lost_reason(params, period, loop.log_layout)
    outcome: dict = {}

    def stop(rows, tick0):
        res = check(rows, times[1 + tick0:1 + tick0 + rows.shape[0]])
        if res is None:
            return None
        outcome["status"], outcome["reason"] = res[1], res[2]
        return tick0 + res[0], res[2]

    kicks, push_done = {}, None
    if push is not None:
        push_time, push_dv = float(push[0]), np.asarray(push[1], dtype=float)
        if not (0 < push_time < duration) or push_dv.shape != (3,):
            raise ParameterError("push", f"got {push!r}; allowed: (t in (0, {duration:g}) s, "
                                         f"three velocity changes [m/s])")
        dt = 1.0 / params.sensor.rate
        tick = -(-int(round(push_time / dt)) // loop.chunk) * loop.chunk
        kick = loop.state_layout.zeros()
        kick[loop.state_layout.slice("ball")][VELOCITY] = push_dv
        kicks[tick] = kick
        push_done = (tick * dt, tuple(push_dv))
    show = sys.stderr.isatty() if progress is None else progress
    bar = None
    if show:
        from tqdm import tqdm
        bar = tqdm(total=inputs.ticks, unit="tick", desc=f"simulate {inputs.scenario.name}",
                   file=sys.stderr, leave=False)

    def advance(done):
        if bar is not None:
            bar.update(done - bar.n)

    loop.functions  # build or load before the clock starts
    clock = time.perf_counter()
    _, rows, _ = loop.run(start.state, inputs.rows, start.config_vector, stop, advance, kicks)
    wall = time.perf_counter() - clock
    if bar is not None:
        bar.close()
    return LoopRun(rows, wall, outcome.get("status"), outcome.get("reason"), push_done)


def judge_run(params: ParameterSet, inputs: LoopInputs, start: LoopStart, run: LoopRun,
              task_apex: float | None = None) -> SimulationResult:
    """Stage 4: the run's log and events, and its verdict (:func:`sim.verdict.judge`).

    Parameters
    ----------
    params : the parameter set.
    inputs : the run's inputs (:func:`loop_inputs`).
    start : the run's start (:func:`loop_start`).
    run : the loop's run (:func:`run_loop`).
    task_apex : the apex of the commanded cycle [m], which the verdict's
        ``apex_error`` compares with; None leaves that check out.
    """
    rows = np.vstack([start.log_row, run.rows])
    log = LoopLog(inputs.times[:rows.shape[0]], rows, start.loop.log_layout)
    result = SimulationResult(inputs.scenario, params, start.loop.robot, log,
                              inputs.setpoints[:rows.shape[0]], run.status or "kept", run.reason,
                              run.wall_seconds, contact_events(log), params.trajectory.period,
                              inputs.noise, inputs.schedule, task_apex, push=run.push)
    result.checks, failing = judge(result, task_apex)
    if result.status == "kept" and failing:
        result.status = "degraded"
        result.reason = "; ".join(_failure_text(name, result.checks[name]) for name in failing)
    return result


def simulate(params: ParameterSet, name: str, initial_state: tuple[float, float], *,
             duration: float | None = None, robot: str | Robot = "ideal", oracle: bool = False,
             progress: bool | None = None, task_apex: float | None = None,
             ramp_time: float | None = None, push=None) -> SimulationResult:
    """Run a scenario and judge it: :func:`loop_inputs`, :func:`loop_start`,
    :func:`run_loop`, :func:`judge_run`.

    Parameters
    ----------
    params : the parameter set (trajectory, ball, hand, sensor, observer,
        lateral, verdict).
    name : one of :data:`SCENARIOS`.
    initial_state : (z [m], v [m/s]) of the ball at hand phase 0, e.g. the
        1-DoF fixed point (:func:`analysis.validation.orbit_start`).
    duration : simulated time [s] (default: the scenario's).
    robot : ``"ideal"`` (the hand follows the command exactly), ``"lwr"``
        (the flexible-joint LWR 4 under Cartesian impedance control moves the
        hand; :mod:`sim.robot`), or a :class:`~sim.robot.interface.Robot`.
    oracle : the controllers see the true ball state instead of the estimate.
    progress : show a progress bar (default: when stderr is a terminal).
    task_apex : the apex of the commanded cycle [m] (the 1-DoF orbit's,
        :func:`analysis.validation.task_apex`), which the verdict's
        ``apex_error`` compares with; None leaves that check out.
    ramp_time : the duration of each set-point ramp [s] (default: the
        scenario's, 4 s for ``tracking``); only for a scenario with ramps.
    push : (t [s], Δv (3,) [m/s]): a push on the ball (:func:`run_loop`); the
        time it acted is :attr:`SimulationResult.push`.
    """
    inputs = loop_inputs(params, name, duration, ramp_time)
    start = loop_start(params, inputs, initial_state, robot, oracle)
    run = run_loop(params, inputs, start, push, progress)
    return judge_run(params, inputs, start, run, task_apex)


def _failure_text(name: str, check: Check) -> str:
    relation = "<" if name == "judged_cycles" else ">"
    return f"{name} {check.value:.4g} {relation} {check.tolerance:.4g}"
