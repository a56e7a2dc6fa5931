"""The robot's controllers analysed: the loop of one robot alone (no ball),
linearised at a pose, its poles and damping ratios (python-control), the
step response it predicts, and the stroke it follows.

Everything here runs the robot as the closed loop runs it: the robot's own
one-tick function (:meth:`sim.robot.interface.Robot.alone_function`) is the
same wiring of its controllers that :mod:`sim.closed_loop` traces: for the
LWR 4 the load compensation, the command shaper, the impedance controller
and the flexible joints. The map of one tick, x⁺ = f(x, u), is linearised
at the pose where the robot holds the hand at rest: a discrete-time
state-space model at the control rate, its input the commanded hand
position and its output the hand's position. Friction is left out of the
linearisation (its tanh has a slope of f_c/ω_f at rest, a stiction that a
linear model would read as damping).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from controllers.ports import Layout
from controllers.trajectories import SineTrajectory
from sim.parameters import ParameterSet
from sim.robot.catalogue import robot_named
from sim.robot.interface import ALONE_INPUTS, HandStart, Robot, RobotStart
from sim.robot.lwr import regulation_hand

__all__ = ["RobotAlone", "robot_alone", "LinearisedArm", "linearised_arm",
           "closed_loop_poles", "joint_modes", "stroke_tracking", "StrokeDemand",
           "stroke_demand", "LinkDynamicsComparison", "link_dynamics_comparison"]

#: Poles of |z| below this are the loop's one-tick memories (the hand's
#: pose and the sensor's sample carried to the next tick), not modes.
DELAY_POLE = 1e-6


@dataclass
class RobotAlone:
    """A robot alone over ticks, without the ball: its one-tick function, its
    configuration and where it starts."""

    robot: Robot
    """The robot."""
    params: ParameterSet
    """The parameter set."""
    start: RobotStart
    """Its start (the hand where :func:`robot_alone` put it)."""
    config: np.ndarray
    """The numbers of its configuration (:attr:`sim.robot.interface.Robot.config`)."""
    function: ca.Function
    """:meth:`sim.robot.interface.Robot.alone_function`, compiled when possible."""
    state: np.ndarray
    """(robot state + 12 + 6,) the state of the robot alone: its own, the
    hand coordinates and rates, the wrist sensor's sample."""

    @property
    def layout(self) -> Layout:
        """The fields of :attr:`state`: ``robot``, ``hand`` (12), ``sample`` (6)."""
        return Layout("robot alone state", [("robot", self.robot.state.size), ("hand", 12),
                                            ("sample", 6)])

    def step(self, state: np.ndarray, command, command_rate, stroke,
             contact_wrench=None, noise=None) -> tuple[np.ndarray, dict]:
        """One tick.

        Parameters
        ----------
        state : the state (:attr:`layout`).
        command : (6,) the hand coordinates commanded for the tick's end [m, rad].
        command_rate : (6,) their rates [m/s, rad/s].
        stroke : (5,) z_H and its first four derivatives at the tick's end
            [m, m/s … m/s⁴]; the command's height relative to z_H is what the
            arm's shaper filters.
        contact_wrench : (6,) the ball's wrench on the hand, {H} [N, N·m] (default 0).
        noise : (6,) the sensor noise [N, N·m] (default 0).

        Returns
        -------
        The next state and the robot's log fields by name
        (:attr:`sim.robot.interface.Robot.log`).
        """
        parts = self.layout.split(np.asarray(state, dtype=float))
        u = ALONE_INPUTS.pack(command=command, command_rate=command_rate, stroke=stroke,
                              contact_wrench=np.zeros(6) if contact_wrench is None
                              else contact_wrench,
                              noise=np.zeros(6) if noise is None else noise)
        out = self.function(parts["robot"], parts["hand"], parts["sample"], u, self.config,
                            self.params.gravity, 1.0 / self.params.sensor.rate)
        robot_next, hand_next, sample_next, _, log = (np.array(o).ravel() for o in out)
        return (self.layout.pack(robot=robot_next, hand=hand_next, sample=sample_next),
                self.robot.log.split(log))


def robot_alone(params: ParameterSet, robot: str | Robot = "lwr", hand=None,
                acceleration=None, compiled: bool = True) -> RobotAlone:
    """A robot holding the hand at a pose, alone (no ball): the same wiring of
    its controllers as in the closed loop.

    Parameters
    ----------
    params : the parameter set.
    robot : the robot (:func:`sim.robot.catalogue.robot_named`).
    hand : (12,) hand coordinates and rates at the start (default:
        :func:`sim.robot.lwr.regulation_hand`); the stroke's height is the finger plane's.
    acceleration : (6,) the hand's acceleration at the start [m/s², rad/s²]
        (default: zero).
    compiled : step the compiled tick when a C compiler is there (else, or
        with False, CasADi's virtual machine: no compilation, slower ticks).
    """
    robot = robot_named(robot)
    hand = regulation_hand(params) if hand is None else np.asarray(hand, dtype=float)
    along = params.hand.finger_middle_offset
    start = robot.start(params, HandStart(
        hand, np.zeros(6) if acceleration is None else np.asarray(acceleration, dtype=float),
        float(hand[2] - params.hand.plane_offset), along, np.zeros(6)))
    alone = RobotAlone(robot, params, start, robot.config_vector(params, start.setup),
                       robot.alone_function(compiled=compiled), np.zeros(0))
    alone.state = alone.layout.pack(robot=start.state, hand=hand, sample=start.load)
    return alone


@dataclass
class LinearisedArm:
    """The robot's loop linearised at a pose."""

    system: object
    """python-control ``StateSpace`` (discrete, dt = 1/f_s): command p_d (3) → p_E (3)."""
    state: np.ndarray
    """The equilibrium x* of the robot alone (:attr:`RobotAlone.layout`)."""
    position: np.ndarray
    """(3,) the hand's position there [m]."""
    alone: RobotAlone
    """The robot alone, whose tick was linearised."""


def _hold(hand: np.ndarray, plane_offset: float):
    """The command, its rates and the stroke that hold the hand at a pose."""
    stroke = np.zeros(5)
    stroke[0] = hand[2] - plane_offset
    return hand[0:6].copy(), np.zeros(6), stroke


def linearised_arm(params: ParameterSet, hand: np.ndarray | None = None,
                   robot: str | Robot = "lwr") -> LinearisedArm:
    """The robot's loop alone, linearised at rest.

    Parameters
    ----------
    params : the parameter set (``robot.motor_coulomb_friction`` is set to 0 here).
    hand : (12,) hand coordinates and rates of the pose (default: the
        ``regulation`` start, the hand above the set-point at the trajectory's offset).
    robot : the robot (default: the LWR 4).
    """
    import control

    params = params.replace(**{"robot.motor_coulomb_friction": 0.0})
    hand = regulation_hand(params) if hand is None else np.asarray(hand, dtype=float)
    alone = robot_alone(params, robot, hand)
    command, rate, stroke = _hold(hand, params.hand.plane_offset)
    x_eq = alone.state.copy()
    for _ in range(3000):  # settle the few-µm residual of q̄ ≈ q
        x_eq, _ = alone.step(x_eq, command, rate, stroke)
    layout = alone.layout
    x = ca.SX.sym("x", layout.size)
    p_d = ca.SX.sym("p_d", 3)
    parts = layout.split(x)
    u = ALONE_INPUTS.pack(command=ca.vertcat(p_d, command[3:6]), command_rate=rate,
                          stroke=stroke, contact_wrench=np.zeros(6), noise=np.zeros(6))
    out = alone.robot.alone_function(compiled=False)(
        parts["robot"], parts["hand"], parts["sample"], u, alone.config, params.gravity,
        1.0 / params.sensor.rate)
    x_next = layout.pack(robot=out[0], hand=out[1], sample=out[2])
    position = parts["hand"][0:3]
    jacobians = ca.Function("jacobians", [x, p_d], [ca.jacobian(x_next, x),
                                                     ca.jacobian(x_next, p_d),
                                                     ca.jacobian(position, x)])
    a, b, c = (np.array(m) for m in jacobians(x_eq, command[0:3]))
    system = control.ss(a, b, c, np.zeros((3, 3)), 1.0 / params.sensor.rate)
    return LinearisedArm(system, x_eq, layout.split(x_eq)["hand"][0:3].copy(), alone)


def closed_loop_poles(linear: LinearisedArm) -> list[dict]:
    """The discrete poles z of the linearised loop, slowest first, with the
    equivalent continuous s = ln z / Δt, frequency and damping ratio; the
    poles at the origin (|z| < :data:`DELAY_POLE`: the one-tick memories of
    the hand's pose and of the sensor's sample) are left out.

    Parameters
    ----------
    linear : the linearised loop (:func:`linearised_arm`).

    Returns
    -------
    list of dict: ``z`` (complex), ``magnitude`` |z| [-], ``frequency`` |Im s|/2π [Hz],
    ``natural_frequency`` |s|/2π [Hz], ``damping`` −Re s/|s| [-].
    """
    dt = linear.system.dt
    out = []
    for z in linear.system.poles():
        if abs(z) < DELAY_POLE:
            continue
        s = np.log(complex(z)) / dt
        out.append({"z": complex(z), "magnitude": abs(z), "frequency": abs(s.imag) / (2 * np.pi),
                    "natural_frequency": abs(s) / (2 * np.pi),
                    "damping": -s.real / abs(s) if abs(s) > 0 else 1.0})
    return sorted(out, key=lambda p: -p["magnitude"])


def joint_modes(params: ParameterSet, hand: np.ndarray | None = None) -> np.ndarray:
    """The link-side modes of the elastic joints with the motors held,
    ω = √eig(M(q)⁻¹·K_J), at a pose, ascending [rad/s]: what the arm's RK4
    substeps must resolve.

    Parameters
    ----------
    params : the parameter set.
    hand : (12,) hand coordinates and rates of the pose (default: as
        :func:`linearised_arm`).
    """
    from sim.robot.arm import arm_model
    from sim.robot.lwr import arm_start, joint_parameters

    hand = regulation_hand(params) if hand is None else hand
    q = arm_start(params, hand).posture
    mass, _ = arm_model().functions["dynamics"](q, np.zeros(q.size), params.robot.base_height,
                                                params.gravity)
    stiffness = np.diag(joint_parameters(params).stiffness)
    return np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(np.array(mass), stiffness)).real))


def stroke_tracking(params: ParameterSet, accelerations, cycles: int = 3,
                    hand: np.ndarray | None = None, robot: str | Robot = "lwr") -> list[dict]:
    """What the arm can follow: a vertical sine stroke z_d = z_0 + A·sin(ωt)
    of the hand, without the ball, at the trajectory's period T (ω = 2π/T)
    and peak accelerations a = A·ω², the robot alone as the closed loop
    runs it (:func:`robot_alone`), the stroke's derivatives exact.

    Parameters
    ----------
    params : the parameter set (``trajectory.period``, the arm and its controller).
    accelerations : peak hand accelerations a [m/s²] to try.
    cycles : periods simulated per acceleration [-]; the errors are taken
        over the last one, the torques over all.
    hand : (12,) hand coordinates at the stroke's middle (default: as
        :func:`linearised_arm`); the arm starts moving with the stroke.
    robot : the robot (default: the LWR 4; it must log the torques, their
        demands and the motors' bound, and ``pose_error``, as
        :class:`sim.robot.lwr_robot.LwrRobot` does).

    Returns
    -------
    list of dict per acceleration: ``acceleration`` [m/s²], ``amplitude`` A [m],
    ``tracking_error`` max |x̃| of the impedance's position error [m],
    ``height_error`` its largest vertical part [m], ``tilt`` the largest
    orientation error [rad], per joint (n,): ``peak_joint_torque_share``
    max |τ_J|/τ_J,max (the rated joint torques) [-], ``peak_motor_torque_share``
    max |τ_m|/τ_m,max (the motors' bound) [-] and ``peak_torque_share`` the
    larger of the two [-]; ``limited_share`` the share of ticks with some joint
    at a torque bound (the commanded joint torque at τ_J,max or τ_m at
    τ_m,max) [-].
    """
    from sim.robot.arm import arm_model

    period = params.trajectory.period
    omega = 2 * np.pi / period
    dt = 1.0 / params.sensor.rate
    hand = regulation_hand(params) if hand is None else np.asarray(hand, dtype=float)
    offset = params.hand.plane_offset
    rated = arm_model().limits.torque
    ticks = int(round(cycles * period / dt))
    last = int(round(period / dt))
    times = (np.arange(ticks) + 1) * dt
    out = []
    for a in accelerations:
        amplitude = float(a) / omega ** 2
        stroke = SineTrajectory().derivatives(times, amplitude, period, hand[2] - offset, 4)
        moving = hand.copy()
        moving[8] = amplitude * omega
        alone = robot_alone(params, robot, moving)
        x = alone.state
        errors, heights, tilts, joint_shares, motor_shares, limited = [], [], [], [], [], 0
        for k in range(ticks):
            command = hand[0:6].copy()
            command[2] = stroke[0, k] + offset
            rate = np.zeros(6)
            rate[2] = stroke[1, k]
            x, log = alone.step(x, command, rate, stroke[:, k])
            motor_bound = np.asarray(log["motor_torque_limit"])
            joint_shares.append(np.abs(log["joint_torque"]) / rated)
            motor_shares.append(np.abs(log["motor_torque"]) / motor_bound)
            # A limit acted where the demand before it reached the bound.
            limited += bool(np.any(np.abs(log["joint_torque_demand"]) >= rated * (1 - 1e-9))
                            or np.any(np.abs(log["torque_demand"]) >= motor_bound * (1 - 1e-9)))
            if k >= ticks - last:
                e = log["pose_error"]
                errors.append(np.linalg.norm(e[0:3]))
                heights.append(abs(e[2]))
                tilts.append(np.linalg.norm(e[3:6]))
        out.append({"acceleration": float(a), "amplitude": amplitude,
                    "tracking_error": float(max(errors)), "height_error": float(max(heights)),
                    "tilt": float(max(tilts)),
                    "peak_joint_torque_share": np.max(joint_shares, axis=0),
                    "peak_motor_torque_share": np.max(motor_shares, axis=0),
                    "peak_torque_share": np.maximum(np.max(joint_shares, axis=0),
                                                    np.max(motor_shares, axis=0)),
                    "limited_share": limited / ticks})
    return out


@dataclass(frozen=True)
class StrokeDemand:
    """What a stroke asks of the arm's joints with rigid links and the hand
    held level above the set-point (:func:`stroke_demand`): the demand of the
    motion itself, before any controller, against the data sheet's limits."""

    times: np.ndarray
    """(K,) samples of one period [s]."""
    joint_positions: np.ndarray
    """(K, n) q(t) [rad]."""
    joint_velocities: np.ndarray
    """(K, n) q̇(t) = J⁺·ẋ_d [rad/s]."""
    joint_torques: np.ndarray
    """(K, n) τ_J(t) = M(q)·q̈ + n(q, q̇), the torque the joints carry [N·m]."""
    hand_acceleration: np.ndarray
    """(K,) z̈_H(t), the stroke's commanded acceleration [m/s²]."""
    rated_torque: np.ndarray
    """(n,) τ_J,max, the rated joint torques [N·m]."""
    speed_limit: np.ndarray
    """(n,) q̇_max, the joint speed limits [rad/s]."""

    @property
    def peak_torque_share(self) -> np.ndarray:
        """(n,) max |τ_J|/τ_J,max over the period [-]."""
        return np.max(np.abs(self.joint_torques), axis=0) / self.rated_torque

    @property
    def peak_speed_share(self) -> np.ndarray:
        """(n,) max |q̇|/q̇_max over the period [-]."""
        return np.max(np.abs(self.joint_velocities), axis=0) / self.speed_limit

    @property
    def torque_over_share(self) -> float:
        """Share of the period with some joint's |τ_J| above its rating [-]."""
        return float(np.mean(np.any(np.abs(self.joint_torques) > self.rated_torque, axis=1)))

    @property
    def speed_over_share(self) -> float:
        """Share of the period with some joint above its speed limit [-]."""
        return float(np.mean(np.any(np.abs(self.joint_velocities) > self.speed_limit, axis=1)))


def stroke_demand(params: ParameterSet, arm=None, samples: int = 200) -> StrokeDemand:
    """The joint motion and torques of ``params``' stroke on the arm, rigid
    links, without the ball or a controller: the hand held level above the
    set-point (as :func:`regulation_hand`) moving along z_H(t); q(t) follows
    it by Newton steps on the hand pose from the inverse kinematics at t = 0,
    q̇ = J⁺·ż, q̈ = J⁺·(z̈ − J̇·q̇), τ_J = M(q)·q̈ + n(q, q̇).

    The joints' flexibility and the motors are left out: what is measured is
    what the motion asks of the joints that the rated torques and speed
    limits bound, whatever controller plays it.

    Parameters
    ----------
    params : the parameter set (the trajectory, ``robot.base_height``, the
        set-point, the hand's offsets).
    arm : the rigid-body model (default: the shipped LWR 4).
    samples : K, samples of the stroke's period [-], at least 2.

    Raises
    ------
    ValueError
        For fewer than 2 samples (``samples``).
    sim.robot.lwr.IKError
        When the stroke's first pose is out of the arm's reach.
    """
    from controllers.hand_pose import euler_rotation
    from controllers.trajectories import trajectory_for
    from sim.robot.arm import arm_model
    from sim.robot.lwr import inverse_kinematics

    if samples < 2:
        raise ValueError(f"samples: {samples} is too few; allowed: an integer of at least 2")
    arm = arm or arm_model()
    h0, g = params.robot.base_height, params.gravity
    trajectory = params.trajectory
    times = np.arange(samples) * trajectory.period / samples
    stroke = trajectory_for(trajectory.shape).derivatives(
        times, trajectory.amplitude, trajectory.period, trajectory.offset, 2)
    hand = regulation_hand(params)
    rotation = np.array(euler_rotation(*hand[3:6]), dtype=float)
    position = hand[0:3].copy()
    position[2] = stroke[0, 0] + params.hand.plane_offset
    q = inverse_kinematics(position, rotation, h0, arm)
    qs, dqs, taus = [], [], []
    for k in range(samples):
        position[2] = stroke[0, k] + params.hand.plane_offset
        for _ in range(6):
            p, r, jac = (np.array(v) for v in arm.functions["kinematics"](q, h0))
            tilt = 0.5 * sum(np.cross(r[:, i], rotation[:, i]) for i in range(3))
            q = q + np.linalg.pinv(jac) @ np.concatenate([position - p.ravel(), tilt])
        pinv = np.linalg.pinv(jac)
        dq = pinv @ np.array([0, 0, stroke[1, k], 0, 0, 0])
        bias = np.array(arm.functions["acceleration_bias"](q, dq, h0)).ravel()
        ddq = pinv @ (np.array([0, 0, stroke[2, k], 0, 0, 0]) - bias)
        mass, rest = arm.functions["dynamics"](q, dq, h0, g)
        qs.append(q.copy())
        dqs.append(dq)
        taus.append(np.array(mass) @ ddq + np.array(rest).ravel())
    return StrokeDemand(times, np.array(qs), np.array(dqs), np.array(taus), stroke[2].copy(),
                        np.asarray(arm.limits.torque, float),
                        np.asarray(arm.limits.velocity, float))


@dataclass(frozen=True)
class LinkDynamicsComparison:
    """Two sets of link dynamics of the same arm compared
    (:func:`link_dynamics_comparison`); each field holds (first, second)."""

    effective_mass: tuple[float, float]
    """1/(Λ⁻¹)_zz, the mass a vertical force at the hand meets, at the task's
    ``regulation`` posture [kg]."""
    peak_link_torque: np.ndarray
    """(2, n) max |τ| per joint along the stroke, τ = M(q)·q̈ + n(q, q̇) [N·m]."""
    peak_acceleration: float
    """The stroke's largest |z̈_H| [m/s²]."""


def link_dynamics_comparison(params: ParameterSet, first, second,
                             samples: int = 400) -> LinkDynamicsComparison:
    """Two rigid-body models of the arm (the same kinematics, different link
    dynamics) at the arm's task: the effective vertical mass at the hand at
    the task's ``regulation`` posture (as :func:`analysis.studies.full_robot`),
    and the link torques of the stroke of ``params`` by inverse dynamics
    (:func:`stroke_demand`; the defaults: the paper's stroke, 77 m/s² at its
    peak).

    Parameters
    ----------
    params : the parameter set (its trajectory is the stroke; the arm's task
        file, :func:`sim.robot.lwr.task_parameters`, gives the posture of
        the effective mass).
    first, second : the two :class:`sim.robot.arm.ArmModel` (e.g. the shipped
        arm and ``ArmModel(TOOLBOX_URDF_PATH)``).
    samples : samples of the stroke's period [-].
    """
    from sim.robot.lwr import arm_start, cartesian_inertia, task_parameters

    task = task_parameters(params)
    masses, torques = [], []
    for arm in (first, second):
        posture = arm_start(task, regulation_hand(task), arm=arm).posture
        inertia = cartesian_inertia(arm, posture, task.robot.base_height, task.gravity)
        # Λ's z-z entry alone would leave out the coupling (as in the study).
        masses.append(float(1.0 / np.linalg.inv(inertia)[2, 2]))
        demand = stroke_demand(params, arm, samples)
        torques.append(np.max(np.abs(demand.joint_torques), axis=0))
    acceleration = float(np.max(np.abs(demand.hand_acceleration)))
    return LinkDynamicsComparison((masses[0], masses[1]), np.array(torques), acceleration)
