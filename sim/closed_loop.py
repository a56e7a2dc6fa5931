"""The closed loop at the control rate: sensor → observer → controllers → robot → ball.

Plant and control laws meet only through signals. Every tick k (period Δt,
1 kHz by default):

1. the sensor's sample of the last tick (the mean contact wrench, and on an
   arm the hand's own load) reaches the robot, which hands the observer the
   wrench it measures (:meth:`sim.robot.interface.Robot.measure`: the sample
   and its noise, after the arm's load compensation);
2. the observer (:class:`controllers.observer.BallObserver`) turns the
   wrench and the hand's pose into a ball estimate;
3. the lateral laws (:mod:`controllers.lateral`) take the filtered estimate
   (or, only if asked for, the true ball state: the *oracle*) and the
   set-point and give the hand's target pose for the tick's end: the finger
   middle above the ball at the vertical trajectory's height, the yaw on
   the ball's azimuth, the two tilts;
4. the robot (:mod:`sim.robot`) moves the hand over the tick
   (:meth:`~sim.robot.interface.Robot.advance`); the hand's pose and rates
   at the tick's ends are joined by a cubic per coordinate;
5. the ball is integrated over the tick with every contact switch located
   (:mod:`sim.integrator`), and the sensor samples its mean wrench, with
   what else the robot puts on it (:meth:`~sim.robot.interface.Robot.sensor_load`).

The loop holds its robot as an object and never asks which one it is. Every
vector that crosses a block is a named :class:`~controllers.ports.Layout`:
the per-tick input row (:data:`INPUTS`), the loop state
(:attr:`ClosedLoop.state_layout`), the constant inputs
(:attr:`ClosedLoop.config_layout`) and the log row
(:attr:`ClosedLoop.log_layout`, :func:`log_layout`).

The control laws are written with CasADi operations and are traced once into
one graph with the plant. The graph of ``chunk`` ticks is compiled to C and
cached (:mod:`sim.compiled`); its parameters (ball, observer tuning and
filters, gains, the control period, flags) are inputs, so one library
serves every parameter set of an observer structure. Python runs once per
chunk: it feeds the noise, the set-points and the trajectory samples,
stores the log and checks whether the ball is lost.
"""

from __future__ import annotations

import copy
import sys
from dataclasses import dataclass, fields
from functools import cached_property
from typing import Callable

import casadi as ca
import numpy as np

import controllers.filters
import controllers.hand_pose
import controllers.lateral
import controllers.observer
import controllers.ports
import sim.ball
import sim.contact
import sim.events
import sim.hand
import sim.integrator
import sim.sensor
from controllers.lateral import LateralGains, TiltController
from controllers.observer import OBSERVER_OUTPUTS, BallObserver, ObserverModel, ObserverSettings
from controllers.ports import Layout
from sim.ball import BALL_KEYS, STATE_SIZE, ball_parameter_vector, ball_symbols
from sim.compiled import compile_functions, source_digest
from sim.contact import finger_stiffness, hunt_crossley_force
from sim.fastcall import BufferedFunction
from sim.hand import HandPose
from sim.integrator import FULL_STATE, WRENCH_IMPULSE, BallIntegrator, IntegratorSettings
from sim.lateral_command import hand_command
from sim.parameters import ParameterSet
from sim.robot.catalogue import robot_named
from sim.robot.interface import Robot, RobotStart, TickSignals
from sim.sensor import contact_wrench

__all__ = ["ClosedLoop", "LoopConfig", "LoopLog", "INPUTS", "STROKE_ORDER", "LOG_FIELDS",
           "log_layout"]

#: The highest derivative of the vertical stroke each tick feeds the robot
#: (the arm's flexible-joint feed-forward takes the snap).
STROKE_ORDER = 4
#: The per-tick input row: the sensor ``noise`` (6) [N, N·m], the
#: ``setpoint`` (d_B,des [m], φ_B,des [rad]), its rate (ḋ [m/s], φ̇ [rad/s])
#: and its mean horizontal velocity over the coming hand period
#: (v_x, v_y [m/s]), z_H at the tick's start [m], and the ``stroke`` at the
#: tick's end: z_H and its first four time derivatives [m, m/s … m/s⁴], of
#: the trajectory's piece that holds the tick.
INPUTS = Layout("loop input", [
    ("noise", 6), ("setpoint", 2), ("setpoint_rate", 2), ("setpoint_velocity", 2),
    ("height_now", 1), ("stroke", STROKE_ORDER + 1)])

#: The per-tick log fields every robot has, name and size, in order (at the
#: tick's end time); :func:`log_layout` adds the integrator's event slots and
#: the robot's own fields.
LOG_FIELDS = (
    ("ball_state", STATE_SIZE), ("energy", 2), ("mode", 1), ("status", 1),
    ("hand_coordinates", 6), ("hand_rates", 6),
    *OBSERVER_OUTPUTS,
    ("wrench", 6), ("measured_wrench", 6), ("hand_force", 3), ("floor_force", 3),
    ("tilt", 2), ("setpoint_error", 2),
)
_PEAKS = (("peak_floor_force", 1), ("peak_hand_force", 1), ("max_height", 1),
          ("commanded_hand", 6))


def log_layout(robot: Robot, segments: int = IntegratorSettings().segments) -> Layout:
    """The log row of a loop: :data:`LOG_FIELDS`, the event slots of the
    integrator's ``segments`` (``event_times`` [s from the tick's start],
    ``event_codes``), the tick's peaks (``peak_floor_force``,
    ``peak_hand_force`` [N], ``max_height`` [m]), the ``commanded_hand``
    coordinates [m, rad], then the robot's own fields (:attr:`Robot.log`).

    Parameters
    ----------
    robot : the loop's robot.
    segments : S, the integrator's segments per tick.
    """
    return Layout("loop log", LOG_FIELDS + (("event_times", segments), ("event_codes", segments))
                  + _PEAKS + robot.log.fields)


@dataclass
class LoopConfig:
    """What one run of the loop uses besides the parameter set.

    Attributes
    ----------
    lateral : whether the lateral following and tilt laws act (else the hand
        keeps its horizontal pose ``fixed_pose`` = (x, y, ψ) and stays level).
    oracle : feed the controllers the true ball state instead of the estimate.
    fixed_pose : (x_E [m], y_E [m], ψ [rad]) of the hand when ``lateral`` is
        off; its ψ is also the plane's azimuth with ``planar``.
    planar : keep the hand in the vertical plane of azimuth ψ (yaw held, no
        θ2 tilt, the estimate projected on the plane), so that a ball started
        in that plane stays there: the 3-DoF planar ball.
    robot_setup : what the robot's configuration takes from the run's start
        (:attr:`sim.robot.interface.RobotStart.setup`; None for the ideal robot).
    """

    lateral: bool = True
    oracle: bool = False
    fixed_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    planar: bool = False
    robot_setup: object = None


@dataclass
class LoopLog:
    """The record of a run: the log rows at the times ``time`` (the first
    row is the initial state). ``log[name]`` is the block of columns of one
    field of :attr:`layout`; ``name in log`` says whether the run logged it."""

    time: np.ndarray
    """(n,) times of the rows [s]: 0 for the initial state, then the end of each tick."""
    rows: np.ndarray
    """(n, layout size) log rows, the fields of :attr:`layout` side by side."""
    layout: Layout
    """The fields of a row (:func:`log_layout` of the run's robot)."""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.rows[:, self.layout.slice(name)]

    def __contains__(self, name: str) -> bool:
        return name in self.layout


def _observer_for(params: ParameterSet, dt: float, robot: Robot) -> BallObserver:
    o, h = params.observer, params.hand
    settings = ObserverSettings(**{f.name: getattr(o, f.name) for f in fields(ObserverSettings)})
    # c_H: K_H(l)·l³, the beam constant of eq. 12-14.
    constant = finger_stiffness(h.fingers, h.youngs_modulus, h.finger_width, h.finger_thickness, 1.0)
    # What the observer believes of the ball and the floor: the plant's values
    # unless a model error is asked for (observer.model_*_scale).
    model = ObserverModel(params.ball.mass * o.model_mass_scale, params.ball.radius,
                          params.ball.inertia_factor, params.gravity, float(constant),
                          h.plane_offset, h.finger_length,
                          params.floor.stiffness * o.model_floor_stiffness_scale,
                          params.floor.damping * o.model_floor_damping_scale,
                          *robot.wrench_noise(params), dt)
    return BallObserver.design(settings, model, hunt_crossley_force)


def _gains(params: ParameterSet) -> LateralGains:
    lat = params.lateral
    return LateralGains(lat.kp_distance, lat.ki_distance, lat.kd_distance, lat.kp_azimuth,
                        lat.ki_azimuth, lat.kd_azimuth, lat.max_tilt, lat.tilt_per_speed)


class ClosedLoop:
    """The compiled closed loop of one robot and observer structure.

    Parameters
    ----------
    params : ParameterSet
        The parameter set (values enter as inputs; only the observer's
        centre direction shapes the graph; ``sensor.rate`` sets Δt, an input).
    chunk : int, optional
        Ticks per call of the compiled function.
    settings : IntegratorSettings, optional
        Numerical settings of the ball's tick integrator.
    robot : str or Robot, optional
        The robot that moves the hand (:func:`sim.robot.catalogue.robot_named`):
        ``"ideal"`` (the hand follows the command exactly) or ``"lwr"`` (the
        flexible-joint LWR 4 under Cartesian impedance control), or a robot object.
    """

    def __init__(self, params: ParameterSet, chunk: int = 50,
                 settings: IntegratorSettings = IntegratorSettings(),
                 robot: str | Robot = "ideal"):
        self.params = params
        self.robot = robot_named(robot)
        self.chunk = chunk
        self.settings = settings
        self.dt = 1.0 / params.sensor.rate
        self.observer = _observer_for(params, self.dt, self.robot)
        self.tilt = TiltController(_gains(params))
        self.integrator = BallIntegrator(settings)
        self.state_layout = Layout("loop state", [
            ("ball", FULL_STATE), ("mode", 1), ("hand", 6), ("hand_rate", 6), ("sample", 6),
            ("contact_wrench", 6), ("command", 6), ("observer", self.observer.state_size),
            ("tilt", TiltController.state_size), ("robot", self.robot.state.size)])
        """The loop state: the ball with its quadratures (:data:`FULL_STATE`), its
        contact ``mode``, the ``hand`` coordinates and their rates, the wrist
        sensor's last ``sample`` and the ball's mean ``contact_wrench`` of the last
        tick (both at the {EE} origin in {H}), the lateral laws' last ``command``,
        the ``observer``'s and the ``tilt`` laws' states and the ``robot``'s
        (:attr:`sim.robot.interface.Robot.state`)."""
        self.config_layout = Layout("loop config", [
            ("ball", len(BALL_KEYS)), ("observer", len(self.observer.parameter_vector())),
            ("tilt", len(self.tilt.parameter_vector())), ("plane_offset", 1),
            ("middle_offset", 1), ("dt", 1), ("lateral", 1), ("oracle", 1), ("planar", 1),
            ("fixed_pose", 3), ("robot", self.robot.config.size)])
        """The constant inputs: the ball parameters (:data:`sim.ball.BALL_KEYS`),
        the observer's and the tilt laws' parameter vectors, δ1 and Δ [m], Δt
        [s], the flags and the fixed pose of :class:`LoopConfig`, and the
        robot's (:attr:`sim.robot.interface.Robot.config`)."""
        self.log_layout = log_layout(self.robot, settings.segments)
        """The log row (:func:`log_layout`)."""

    def with_parameters(self, params: ParameterSet) -> "ClosedLoop":
        """This loop, its compiled functions shared, for other values of a
        parameter set with the same observer structure.

        Parameters
        ----------
        params : ParameterSet
            The new values; the control rate may differ (Δt is an input), the
            observer's centre direction may not (it shapes the graph).

        Raises
        ------
        ValueError
            When ``observer.centre_direction`` differs from this loop's.
        """
        if params.observer.centre_direction != self.params.observer.centre_direction:
            raise ValueError(f"observer.centre_direction: this loop is built for "
                             f"{self.params.observer.centre_direction!r}, got "
                             f"{params.observer.centre_direction!r}; build a ClosedLoop for it")
        self._buffered()  # compile (or load) once, before the copy shares it
        other = copy.copy(self)
        other.params = params
        other.dt = 1.0 / params.sensor.rate
        other.observer = _observer_for(params, other.dt, self.robot)
        other.tilt = TiltController(_gains(params))
        return other

    # --- the numbers of a run ------------------------------------------------

    def config_vector(self, config: LoopConfig) -> np.ndarray:
        """The constant inputs of a run (:attr:`config_layout`).

        Parameters
        ----------
        config : LoopConfig
            The run's flags, fixed hand pose and robot setup.
        """
        h = self.params.hand
        return self.config_layout.pack(
            ball=ball_parameter_vector(self.params), observer=self.observer.parameter_vector(),
            tilt=self.tilt.parameter_vector(), plane_offset=h.plane_offset,
            middle_offset=h.finger_middle_offset, dt=self.dt, lateral=float(config.lateral),
            oracle=float(config.oracle), planar=float(config.planar),
            fixed_pose=np.asarray(config.fixed_pose, dtype=float),
            robot=self.robot.config_vector(self.params, config.robot_setup))

    def initial_state(self, ball: np.ndarray, mode: float, hand: np.ndarray,
                      contact: np.ndarray, guess: tuple, robot: RobotStart) -> np.ndarray:
        """The loop state at the start of a run (:attr:`state_layout`).

        Parameters
        ----------
        ball : (:data:`FULL_STATE`,) the ball's state, its quadratures zero.
        mode : its contact mode (0 flight, 1 floor, 2 fingers, 3 both).
        hand : (12,) the hand coordinates and their rates.
        contact : (6,) the ball's wrench on the hand at the start [N, N·m].
        guess : (position (3,) [m], velocity (3,) [m/s]), the observer's first guess.
        robot : the robot's start.
        """
        return self.state_layout.pack(
            ball=ball, mode=mode, hand=hand[0:6], hand_rate=hand[6:12],
            sample=contact + robot.load, contact_wrench=contact, command=hand[0:6],
            observer=self.observer.initial_state(*guess), tilt=np.zeros(TiltController.state_size),
            robot=robot.state)

    def initial_log_row(self, state: np.ndarray, robot: RobotStart) -> np.ndarray:
        """The log row of the initial state (what the loop knows at t = 0).

        Parameters
        ----------
        state : the initial loop state (:meth:`initial_state`).
        robot : the robot's start.
        """
        s = self.state_layout.split(state)
        row = self.log_layout.zeros()
        view = self.log_layout.split(row)
        view["ball_state"][:] = s["ball"][0:STATE_SIZE]
        view["energy"][:] = s["ball"][STATE_SIZE:STATE_SIZE + 2]
        view["mode"][:] = s["mode"]
        view["hand_coordinates"][:] = s["hand"]
        view["hand_rates"][:] = s["hand_rate"]
        view["wrench"][:] = s["contact_wrench"]
        position, velocity = self.observer.estimate_in(s["observer"])
        for name, value in (("estimated_position", position), ("estimated_velocity", velocity),
                            ("filtered_position", position), ("filtered_velocity", velocity)):
            view[name][:] = value
        view["solidified_position"][:] = np.nan
        view["max_height"][:] = s["ball"][2]
        view["commanded_hand"][:] = s["hand"]
        for name, value in self.robot.initial_log(robot).items():
            view[name][:] = value
        return row

    # --- the graph --------------------------------------------------------

    def _signals(self, state: dict, u: dict, config: dict) -> TickSignals:
        p = ball_symbols(config["ball"])
        return TickSignals(self.robot.state.split(state["robot"]),
                           self.robot.config.split(config["robot"]), state["hand"],
                           state["hand_rate"], state["sample"], state["contact_wrench"],
                           u["noise"], u["stroke"], p["gravity"], config["dt"])

    def _control_function(self) -> tuple[ca.Function, Layout]:
        """Robot's measurement, observer and lateral laws, the robot's tick (SX).

        Returns the function ``(state, u, config) → (plant input of the ball's
        tick, carried)`` and the layout of ``carried``, what the tick after the
        ball's needs of it."""
        state_sym, u_sym = self.state_layout.symbol(), INPUTS.symbol()
        config_sym = self.config_layout.symbol()
        s, u = self.state_layout.split(state_sym), INPUTS.split(u_sym)
        c = self.config_layout.split(config_sym)
        signals = self._signals(s, u, c)
        measured, carried = self.robot.measure(signals)
        command = hand_command(self.observer.symbolic(c["observer"]),
                                  TiltController.symbolic(c["tilt"]), s, u, c, measured)
        motion = self.robot.advance(signals, command["target"], command["target_rate"], carried)
        dt = c["dt"]
        coefficients = []
        for i in range(6):
            p0, p1, d0, d1 = s["hand"][i], motion.hand[i], s["hand_rate"][i], motion.hand_rate[i]
            coefficients += [p0, d0, (3 * (p1 - p0) / dt - 2 * d0 - d1) / dt,
                             (2 * (p0 - p1) / dt + d0 + d1) / (dt * dt)]
        # The wrench's integral starts afresh each tick (the sensor's mean).
        y_in = ca.vertcat(s["ball"][0:WRENCH_IMPULSE.start], ca.DM.zeros(6))
        plant_in = self.integrator.tick_inputs.pack(
            y=y_in, mode=s["mode"], dt=dt, coefficients=ca.vertcat(*coefficients), p=c["ball"])
        early_log = {name: motion.log[name] for name in self.robot.log if name in motion.log}
        carry = Layout("carried", [
            *((name, ca.SX(value).numel()) for name, value in command["log"].items()),
            ("hand_next", 12), ("commanded", 6), ("command", 6),
            ("robot_next", self.robot.state.size),
            *((f"robot_log.{name}", self.robot.log.size_of(name)) for name in early_log)])
        carried_out = carry.pack({**command["log"], "hand_next": ca.vertcat(motion.hand,
                                                                            motion.hand_rate),
                                  "commanded": motion.commanded, "command": command["target"],
                                  "robot_next": self.robot.state.pack(motion.state),
                                  **{f"robot_log.{k}": v for k, v in early_log.items()}})
        return ca.Function("control", [state_sym, u_sym, config_sym], [plant_in, carried_out]), carry

    def _after_tick_function(self, carry: Layout) -> ca.Function:
        """New loop state and the log row after the ball's tick (SX)."""
        state_sym, u_sym = self.state_layout.symbol(), INPUTS.symbol()
        config_sym = self.config_layout.symbol()
        plant_sym = ca.SX.sym("plant", self.integrator.tick_output_size)
        carried_sym = carry.symbol()
        s, u = self.state_layout.split(state_sym), INPUTS.split(u_sym)
        c = self.config_layout.split(config_sym)
        k = carry.split(carried_sym)
        plant = self.integrator.tick_outputs.split(plant_sym)
        y, mode = plant["y"], plant["mode"]
        hand_next = k["hand_next"]
        end = HandPose.from_coordinates(hand_next[0:6], hand_next[6:12])
        _, hand_force, floor_force = contact_wrench(
            y[0:STATE_SIZE], end, ball_symbols(c["ball"]), (mode == 1) + (mode == 3), mode >= 2)
        # The sensor's sample: the mean wrench over the tick just integrated,
        # with what else the robot puts on the sensor.
        wrench = y[WRENCH_IMPULSE] / c["dt"]
        start = HandPose.from_coordinates(s["hand"], s["hand_rate"])
        load, late_log = self.robot.sensor_load(self._signals(s, u, c), start, end)
        new_state = self.state_layout.pack(
            ball=y, mode=mode, hand=hand_next[0:6], hand_rate=hand_next[6:12],
            sample=wrench + load, contact_wrench=wrench, command=k["command"],
            observer=k["observer_state"], tilt=k["tilt_state"], robot=k["robot_next"])
        robot_log = {**{name: k[f"robot_log.{name}"] for name in self.robot.log
                        if f"robot_log.{name}" in carry}, **late_log}
        log = self.log_layout.pack(
            {name: k[name] for name, _ in OBSERVER_OUTPUTS},
            ball_state=y[0:STATE_SIZE], energy=y[STATE_SIZE:STATE_SIZE + 2], mode=mode,
            status=plant["status"], hand_coordinates=hand_next[0:6], hand_rates=hand_next[6:12],
            wrench=wrench, measured_wrench=k["measured_wrench"], hand_force=hand_force,
            floor_force=floor_force, tilt=k["tilt"], setpoint_error=k["setpoint_error"],
            event_times=plant["event_times"], event_codes=plant["event_codes"],
            peak_floor_force=plant["peak_floor_force"], peak_hand_force=plant["peak_hand_force"],
            max_height=plant["max_height"], commanded_hand=k["commanded"], **robot_log)
        return ca.Function("after_tick", [state_sym, u_sym, config_sym, plant_sym, carried_sym],
                           [new_state, log])

    def _tick_function(self) -> ca.Function:
        state = self.state_layout.symbol(ca.MX)
        u = INPUTS.symbol(ca.MX)
        config = self.config_layout.symbol(ca.MX)
        # The control side and the after-tick are traced on SX and embedded.
        control, carry = self._control_function()
        plant_in, carried = control(state, u, config)
        plant_out = self.integrator.tick(plant_in)
        new_state, log = self._after_tick_function(carry)(state, u, config, plant_out, carried)
        return ca.Function("closed_loop_tick", [state, u, config], [new_state, log])

    def _chunk_function(self) -> ca.Function:
        tick = self._tick_function()
        start = self.state_layout.symbol(ca.MX)
        inputs = ca.MX.sym("inputs", INPUTS.size, self.chunk)
        config = self.config_layout.symbol(ca.MX)
        logs = []
        state = start
        for k in range(self.chunk):
            state, log = tick(state, inputs[:, k], config)
            logs.append(log)
        return ca.Function("closed_loop_chunk", [start, inputs, config],
                           [state, ca.horzcat(*logs)])

    def _initial_wrench_function(self) -> ca.Function:
        y = ca.SX.sym("y", STATE_SIZE)
        mode = ca.SX.sym("mode")
        hand = ca.SX.sym("hand", 12)
        p = ca.SX.sym("p", len(BALL_KEYS))
        pose = HandPose.from_coordinates(hand[0:6], hand[6:12])
        wrench, hand_force, floor_force = contact_wrench(y, pose, ball_symbols(p),
                                                         (mode == 1) + (mode == 3), mode >= 2)
        return ca.Function("initial_wrench", [y, mode, hand, p], [wrench, hand_force, floor_force])

    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        """The chunk function, compiled when possible."""
        names = ["closed_loop_chunk"]
        # Everything that shapes the traced graph is part of the recipe.
        sources = source_digest(sim.contact, sim.ball, sim.hand, sim.integrator, sim.events,
                                sim.sensor, sys.modules[__name__], sys.modules["sim.lateral_command"],
                                sys.modules["sim.robot.interface"], controllers.observer,
                                controllers.lateral, controllers.filters, controllers.hand_pose,
                                controllers.ports)
        recipe = "|".join([sources, self.robot.graph_sources(), repr(self.settings),
                           str(self.chunk), self.observer.settings.centre_direction])

        def build():
            return [self._chunk_function()]

        compiled = compile_functions(names, build, f"closed-loop-{self.robot.name}", recipe)
        if compiled is not None:
            return compiled
        return dict(zip(names, build()))

    # --- running ------------------------------------------------------------

    def _buffered(self) -> BufferedFunction:
        if getattr(self, "_buffered_chunk", None) is None:
            self._buffered_chunk = BufferedFunction(self.functions["closed_loop_chunk"])
        return self._buffered_chunk

    def initial_wrench(self, y, mode, hand, p):
        """The contact wrench at the start of a run (before the first tick).

        Parameters
        ----------
        y : array_like
            Ball state (:data:`sim.ball.STATE_SIZE` = 17).
        mode : float
            Contact mode: 0 flight, 1 floor, 2 fingers, 3 both.
        hand : array_like
            The six hand coordinates (x, y, z [m], ψ, θ1, θ2 [rad]) and their rates.
        p : array_like
            Ball parameter vector (:data:`sim.ball.BALL_KEYS`).

        Returns
        -------
        list of numpy.ndarray
            The wrench on the hand at the {EE} origin in the hand frame (6) [N, N·m],
            the finger force on the ball in the hand frame (3) [N] and the floor
            force on the ball (3) [N] (:func:`sim.sensor.contact_wrench`).
        """
        # Traced alone (no compilation): a run's bad start is found before
        # the loop is built.
        if getattr(self, "_initial_wrench", None) is None:
            self._initial_wrench = self._initial_wrench_function()
        out = self._initial_wrench(y, mode, hand, p)
        return [np.array(o).ravel() for o in out]

    def run(self, state0: np.ndarray, inputs: np.ndarray, config: np.ndarray,
            stop: Callable[[np.ndarray, int], tuple[int, str] | None] | None = None,
            progress=None, kicks: dict[int, np.ndarray] | None = None
            ) -> tuple[np.ndarray, np.ndarray, tuple[int, str] | None]:
        """Run the loop over ``inputs`` (ticks × :data:`INPUTS` rows).

        Parameters
        ----------
        state0 : numpy.ndarray
            Initial loop state (:attr:`state_layout`).
        inputs : numpy.ndarray
            (ticks, :data:`INPUTS` size) per-tick inputs. A last partial chunk
            is padded with the last row.
        config : numpy.ndarray
            The constant inputs (:meth:`config_vector`).
        stop : callable, optional
            ``stop(rows, tick0)`` inspects each chunk's log rows (``tick0`` the
            index of the chunk's first tick) and returns (tick index, reason)
            to end the run there, or None.
        progress : callable, optional
            Called after every chunk with the number of ticks done.
        kicks : dict, optional
            Tick index → a change added to the loop state before that tick
            (a push on the ball: its velocity entries); each index a multiple
            of :attr:`chunk`.

        Returns
        -------
        state : numpy.ndarray
            The loop state after the last chunk evaluated (whole chunks: it can lie
            past the last tick of the log).
        rows : numpy.ndarray
            (ticks done, :attr:`log_layout` size) log rows, up to and including a stop.
        ended : tuple of (int, str) or None
            What ``stop`` returned, or None.
        """
        kicks = dict(kicks or {})
        if any(tick % self.chunk for tick in kicks):
            raise ValueError(f"kicks must fall on chunk boundaries (multiples of {self.chunk} "
                             f"ticks); got ticks {sorted(kicks)}")
        fn = self._buffered()
        n = inputs.shape[0]
        chunks = -(-n // self.chunk)
        padded = INPUTS.zeros(chunks * self.chunk)
        padded[:n] = inputs
        if n < padded.shape[0]:
            padded[n:] = inputs[-1]
        width = self.log_layout.size
        rows = np.empty((chunks * self.chunk, width))
        state = np.asarray(state0, dtype=float)
        ended = None
        done = 0
        for c in range(chunks):
            if c * self.chunk in kicks:
                state = state + np.asarray(kicks[c * self.chunk], dtype=float)
            # (chunk, INPUTS) in C order is CasADi's column-major matrix.
            fn.inputs[0][:] = state
            fn.inputs[1][:] = padded[c * self.chunk:(c + 1) * self.chunk].ravel()
            fn.inputs[2][:] = config
            state_out, log = fn()
            state = state_out.copy()
            rows[c * self.chunk:(c + 1) * self.chunk] = log.reshape(self.chunk, width)
            done = min((c + 1) * self.chunk, n)
            if progress is not None:
                progress(done)
            if stop is not None:
                ended = stop(rows[c * self.chunk:done], c * self.chunk)
                if ended is not None:
                    done = ended[0] + 1
                    break
        return state, rows[:done], ended
