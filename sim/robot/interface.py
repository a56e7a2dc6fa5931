"""The robot in the closed loop: what every robot model offers the loop.

A robot stands between the controllers and the ball. Each control tick the
closed loop (:mod:`sim.closed_loop`) composes, without knowing which robot
it holds::

    sensor sample ─► robot.measure ─► observer ─► lateral laws ─► robot.advance ─► ball
                                                                        │
    sensor sample ◄──────────── robot.sensor_load ◄── the ball's tick ◄─┘

* :meth:`Robot.measure` — the wrench the observer gets from the wrist
  sensor's sample: the sample and its noise for the ideal robot; for an arm,
  after its load compensation (the sensor also carries the hand's own weight
  and inertia). It depends on the robot's state and the sample only, not on
  the coming command (no direct feed-through), so the loop can evaluate it
  first;
* :meth:`Robot.advance` — the robot over the tick under the lateral laws'
  command: the hand's pose and rates at the tick's end, the robot's next
  state and its log;
* :meth:`Robot.sensor_load` — what the wrist sensor feels over the tick
  besides the ball's wrench (the hand's own load).

A robot declares its share of the loop state (:attr:`Robot.state`), its
constant inputs (:attr:`Robot.config`) and the log fields it adds
(:attr:`Robot.log`) as :class:`~controllers.ports.Layout` objects, gives its
start (:meth:`Robot.start`) and the numbers of its configuration
(:meth:`Robot.config_vector`). A new robot (a rigid arm, a variable-stiffness
one) is a new subclass; the loop does not change. The shipped robots by
name are :func:`sim.robot.catalogue.robots`; :func:`sim.robot.catalogue.robot_named` is the one
check of a ``--robot`` value.

The same three methods also give the robot alone, without the ball
(:meth:`Robot.alone_function`): the one wiring of its controllers that the
linearised poles and the stroke study of :mod:`analysis.robot_control` use.
"""

from __future__ import annotations

import sys
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

import sim.hand
import sim.sensor
from controllers.ports import Layout
from sim.compiled import compile_functions, source_digest
from sim.hand import HandPose
from sim.parameters import ParameterSet

__all__ = ["Robot", "HandStart", "RobotStart", "TickSignals", "RobotMotion", "ALONE_INPUTS"]


@dataclass(frozen=True)
class HandStart:
    """Where the hand is when a run starts (numbers)."""

    coordinates: np.ndarray
    """(12,) the six hand coordinates (x, y, z [m], ψ, θ1, θ2 [rad]) and their rates."""
    acceleration: np.ndarray
    """(6,) the {EE} origin's linear and the hand's angular acceleration,
    world frame [m/s², rad/s²]."""
    stroke_height: float
    """z_H, the vertical trajectory's height at the start [m]."""
    contact_distance: float
    """The ball's nominal contact distance along the fingers from the {EE}
    origin [m] (l without lateral control, Δ with it)."""
    contact_wrench: np.ndarray
    """(6,) the ball's wrench on the hand at the start, at the {EE} origin in
    {H} [N, N·m]."""


@dataclass(frozen=True)
class RobotStart:
    """A robot at the start of a run."""

    state: np.ndarray
    """(:attr:`Robot.state` size,) its share of the loop state [its fields' units]."""
    setup: object
    """What :meth:`Robot.config_vector` needs besides the parameter set (None
    for a robot that needs nothing)."""
    load: np.ndarray
    """(6,) what the wrist sensor feels at the start besides the ball's wrench,
    at the {EE} origin in {H} [N, N·m]."""


@dataclass
class TickSignals:
    """What the loop hands a robot in one tick (CasADi expressions)."""

    state: dict
    """The robot's state fields by name (:attr:`Robot.state`)."""
    config: dict
    """The robot's constant inputs by name (:attr:`Robot.config`)."""
    hand: object
    """(6,) the hand coordinates at the tick's start [m, rad]."""
    hand_rate: object
    """(6,) their rates [m/s, rad/s]."""
    sample: object
    """(6,) the wrist sensor's sample of the last tick, {H} [N, N·m]."""
    contact_wrench: object
    """(6,) the ball's mean wrench on the hand over the last tick, {H} [N, N·m]."""
    noise: object
    """(6,) the sensor noise of this sample [N, N·m]."""
    stroke: object
    """(5,) z_H and its first four time derivatives at the tick's end, of the
    stroke's piece that holds the tick [m, m/s, m/s², m/s³, m/s⁴]."""
    gravity: object
    """g [m/s²]."""
    dt: object
    """Δt, the control period [s]."""


@dataclass
class RobotMotion:
    """What :meth:`Robot.advance` returns (CasADi expressions)."""

    hand: object
    """(6,) the hand coordinates at the tick's end [m, rad]."""
    hand_rate: object
    """(6,) their rates [m/s, rad/s]."""
    state: dict
    """The robot's next state fields by name (all of :attr:`Robot.state`)."""
    commanded: object
    """(6,) the hand coordinates the robot was commanded to reach [m, rad]
    (the arm's: after its command shaper)."""
    log: dict = field(default_factory=dict)
    """The robot's log fields known before the ball's tick, by name."""


#: The robot alone (:meth:`Robot.alone_function`): its per-tick inputs.
ALONE_INPUTS = Layout("robot alone input", [
    ("command", 6), ("command_rate", 6), ("stroke", 5), ("contact_wrench", 6), ("noise", 6)])


class Robot(ABC):
    """A robot model of the closed loop (see the module's text).

    Subclasses set :attr:`name`, :attr:`description`, :attr:`state`,
    :attr:`config` and :attr:`log` and implement the abstract methods; the
    symbolic ones are written with CasADi operations (SX).
    """

    name: str = "base"
    """The robot's name (``--robot``)."""
    description: str = ""
    """One line on what it is."""
    state: Layout = Layout("robot state", [])
    """Its share of the loop state."""
    config: Layout = Layout("robot config", [])
    """Its constant inputs."""
    log: Layout = Layout("robot log", [])
    """The fields it adds to the per-tick log."""

    def __repr__(self) -> str:
        return f"<robot {self.name}>"

    def __eq__(self, other) -> bool:
        return type(self) is type(other)

    def __hash__(self) -> int:
        return hash(type(self))

    # --- numbers, once per run ------------------------------------------------

    @abstractmethod
    def start(self, params: ParameterSet, hand: HandStart) -> RobotStart:
        """The robot holding the hand where a run starts.

        Parameters
        ----------
        params : the parameter set.
        hand : the hand's start.

        Raises
        ------
        ParameterError
            When the robot cannot put the hand there (key ``--robot``).
        """

    def config_vector(self, params: ParameterSet, setup) -> np.ndarray:
        """The numbers of :attr:`config` for a run.

        Parameters
        ----------
        params : the parameter set.
        setup : :attr:`RobotStart.setup` of the run's start.
        """
        return self.config.zeros()

    def wrench_noise(self, params: ParameterSet) -> tuple[float, float]:
        """(σ_F [N], σ_M [N·m]) of the wrench the observer gets: the sensor's noise.

        Parameters
        ----------
        params : the parameter set (``sensor.*``).
        """
        return params.sensor.force_noise, params.sensor.torque_noise

    def graph_sources(self) -> str:
        """What shapes this robot's share of the traced graph (module sources,
        data files), for the compiled loop's cache key: here its name and its
        class's module."""
        return f"{self.name}|{source_digest(sys.modules[type(self).__module__])}"

    def metrics(self, log) -> dict:
        """The robot's own metrics of a run (none here).

        Parameters
        ----------
        log : the run's :class:`sim.closed_loop.LoopLog`.
        """
        return {}

    def dataset_variables(self, log) -> dict:
        """The robot's own time series for :meth:`sim.results.SimulationResult.to_dataset`:
        name → (dims, values, attributes) (none here).

        Parameters
        ----------
        log : the run's :class:`sim.closed_loop.LoopLog`.
        """
        return {}

    def initial_log(self, start: RobotStart) -> dict:
        """The robot's log fields at the start of a run (the first log row),
        by name; fields left out are zero.

        Parameters
        ----------
        start : the run's start.
        """
        return {}

    # --- the tick, symbolic -----------------------------------------------------

    def measure(self, signals: TickSignals):
        """The wrench the observer gets, and what the tick carries to :meth:`advance`.

        Parameters
        ----------
        signals : the tick's signals.

        Returns
        -------
        (6,) the measured wrench at the {EE} origin in {H} [N, N·m], and a
        dict for :meth:`advance`.
        """
        return signals.sample + signals.noise, {}

    @abstractmethod
    def advance(self, signals: TickSignals, command, command_rate, carried: dict) -> RobotMotion:
        """The robot over the tick under the lateral laws' command.

        Parameters
        ----------
        signals : the tick's signals.
        command : (6,) the hand coordinates commanded for the tick's end [m, rad].
        command_rate : (6,) their rates [m/s, rad/s] (the lateral laws' own
            finite differences, the vertical one the stroke's).
        carried : what :meth:`measure` returned beside the wrench.
        """

    def sensor_load(self, signals: TickSignals, start: HandPose, end: HandPose):
        """What the wrist sensor feels over the tick besides the ball's
        wrench, and the robot's log fields known after the ball's tick.

        Parameters
        ----------
        signals : the tick's signals.
        start, end : the hand's pose and twist at the tick's start and end.

        Returns
        -------
        (6,) the load at the {EE} origin in {H} [N, N·m], and a dict of log fields.
        """
        return ca.SX.zeros(6), {}

    # --- the robot alone ---------------------------------------------------------

    def alone_function(self, compiled: bool = True) -> ca.Function:
        """The robot alone over one tick, without the ball and its observer:
        the same :meth:`measure`, :meth:`advance` and :meth:`sensor_load` as in
        the closed loop, the ball's wrench an input.

        Parameters
        ----------
        compiled : compiled to C and cached (:mod:`sim.compiled`) when
            possible, for stepping; False gives the symbolic function (SX),
            which can be differentiated.

        ``(state, hand, sample, u, config, g, Δt) → (state⁺, hand⁺, sample⁺, wrench, log)``
        with ``state`` the robot's state (:attr:`state`), ``hand`` the hand
        coordinates and rates (12), ``sample`` the wrist sensor's last sample (6),
        ``u`` the inputs of :data:`ALONE_INPUTS`, ``config`` the numbers of
        :attr:`config`; ``wrench`` is the measured wrench and ``log`` the
        fields of :attr:`log`.
        """
        name = f"{self.name}_alone"
        if compiled:
            recipe = "|".join([source_digest(sys.modules[__name__], sim.hand, sim.sensor),
                               self.graph_sources()])
            out = compile_functions([name], lambda: [self.alone_function(False)],
                                    f"robot-alone-{self.name}", recipe)
            if out is not None:
                return out[name]
        state, hand, sample = self.state.symbol(), ca.SX.sym("hand", 12), ca.SX.sym("sample", 6)
        u, config = ALONE_INPUTS.symbol(), self.config.symbol()
        gravity, dt = ca.SX.sym("g"), ca.SX.sym("dt")
        inputs = ALONE_INPUTS.split(u)
        signals = TickSignals(self.state.split(state), self.config.split(config), hand[0:6],
                              hand[6:12], sample, inputs["contact_wrench"], inputs["noise"],
                              inputs["stroke"], gravity, dt)
        measured, carried = self.measure(signals)
        motion = self.advance(signals, inputs["command"], inputs["command_rate"], carried)
        start = HandPose.from_coordinates(hand[0:6], hand[6:12])
        end = HandPose.from_coordinates(motion.hand, motion.hand_rate)
        load, late_log = self.sensor_load(signals, start, end)
        log = self.log.pack({**motion.log, **late_log})
        return ca.Function(name,
                           [state, hand, sample, u, config, gravity, dt],
                           [self.state.pack(motion.state), ca.vertcat(motion.hand, motion.hand_rate),
                            inputs["contact_wrench"] + load, measured, log],
                           ["state", "hand", "sample", "u", "config", "g", "dt"],
                           ["state_next", "hand_next", "sample_next", "wrench", "log"])
