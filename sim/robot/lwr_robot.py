"""The LWR 4 in the loop: the flexible-joint arm under its controllers, one
tick at a time (robot ``lwr``).

Each tick, between the wrist sensor and the ball:

1. **load compensation** (:meth:`LwrRobot.measure`, paper eq. 20-21): the
   motor encoders and joint torque sensors give the link state, the
   velocity disturbance observer the link rates at the last tick's two ends,
   and the hand's weight and inertia at its mean acceleration over that tick
   (the tick the sensor averaged) are subtracted from the wrist sensor's
   sample; the observer gets the rest, with the sensor's noise;
2. **command shaper** (:meth:`LwrRobot.advance`): the lateral laws' command,
   taken relative to the stroke, through a critically damped second-order
   filter (the tilt laws step the tilts at a contact; an arm cannot follow
   a step), its horizontal position led by the filter's lag so that a ball
   moving steadily is followed without lag; the stroke itself passes
   exactly, with its exact derivatives;
3. **impedance control** (:func:`controllers.impedance.impedance_torque`):
   the motor torques that pull the hand toward the shaped command, the
   commanded joint torque within the rated joint torques (the URDF's) and
   the motor torque within the motors' own bound (``robot.motor_torque_limit_*``);
4. **the arm** (:func:`sim.robot.joints.arm_step`): the flexible joints over
   the tick under those torques and the ball's mean wrench of the last tick,
   the hand's pose and rates at the tick's end from the link state;
5. **the wrist sensor** (:meth:`LwrRobot.sensor_load`): the hand's own load
   over the tick, which the next sample carries besides the ball's wrench.

The set-up of a run (the joint parameters, the gains, the inverse
kinematics, the arm at rest) is :mod:`sim.robot.lwr`.
"""

from __future__ import annotations

import hashlib
import math
import sys
from dataclasses import dataclass

import casadi as ca
import numpy as np

from controllers.hand_pose import euler_angular_velocity, euler_rotation, hand_coordinates_of
from controllers.impedance import GAINS, impedance_torque
from controllers.load_compensation import (acceleration_observer_step, hand_load_wrench,
                                           measured_link_state)
from controllers.ports import Layout
from sim.compiled import source_digest
from sim.hand import HandPose
from sim.parameters import ParameterError, ParameterSet
from sim.robot.arm import JOINTS, URDF_PATH, arm_model
from sim.robot.interface import HandStart, Robot, RobotMotion, RobotStart, TickSignals
from sim.robot.joints import ARM_STATE, JointParameters, arm_step, joint_sensors, motor_friction
from sim.sensor import wrist_load

__all__ = ["LwrRobot", "ArmSetup"]


@dataclass(frozen=True)
class ArmSetup:
    """What the arm's configuration takes from a run's start."""

    posture: np.ndarray
    """(n,) q_ref, the null-space posture (the start's q), at which D_x is designed [rad]."""
    compliance_centre: tuple[float, float, float]
    """(c_x, c_y, c_z), the point fixed in the hand where the impedance acts, in {H}'s axes [m]."""


def _bound_measures(values: np.ndarray, bound, demand: np.ndarray | None = None) -> dict:
    """Per joint: the peak of |values|, its share of the bound, and per tick
    whether the joint is at the bound: the demand before the limit beyond it
    (the limit acted) or, without a demand, |values| at or above it.

    Parameters
    ----------
    values : (ticks, n) the logged quantity.
    bound : (n,) or (ticks, n) its bound, positive.
    demand : (ticks, n) what was asked before the limit, if it was limited.
    """
    magnitude = np.abs(values)
    reached = np.abs(values if demand is None else demand)
    # A demand clipped to the bound lands on it to rounding.
    at_bound = reached >= np.asarray(bound) * (1 - 1e-9)
    peak = magnitude.max(axis=0)
    return {"peak": peak, "share": (magnitude / bound).max(axis=0), "at_bound": at_bound}


class LwrRobot(Robot):
    """The flexible-joint KUKA LWR 4 under Cartesian impedance control, with
    its load compensation and command shaper (see the module's text)."""

    name = "lwr"
    description = ("the flexible-joint LWR 4 under Cartesian impedance control; the wrist "
                   "sensor also feels the hand's own load")
    state = Layout("arm state", [
        ("arm", ARM_STATE.size), ("velocity_estimate", JOINTS), ("twist_estimate", 6),
        ("shaped_pose", 6), ("shaped_rate", 6), ("contact_estimate", 6)])
    config = Layout("arm config", [
        ("joints", 5 * JOINTS), ("model_stiffness", JOINTS), ("gains", GAINS.size),
        ("posture", JOINTS), ("joint_torque_limit", JOINTS),
        ("motor_torque_limit", JOINTS), ("base_height", 1),
        ("observer_gain", 1), ("command_bandwidth", 1), ("compliance_centre", 3)])
    log = Layout("arm log", [
        ("joint_positions", JOINTS), ("joint_torque", JOINTS), ("motor_torque", JOINTS),
        ("torque_demand", JOINTS), ("pose_error", 6), ("load_estimate", 6),
        ("estimated_hand_acceleration", 6), ("true_load", 6), ("hand_acceleration", 6),
        ("joint_velocities", JOINTS), ("joint_torque_demand", JOINTS),
        ("joint_torque_command", JOINTS), ("motor_torque_limit", JOINTS),
        ("feedforward_scale", 1)])

    # --- numbers, once per run ------------------------------------------------

    def start(self, params: ParameterSet, hand: HandStart) -> RobotStart:
        """The arm holding the hand at its start pose, moving with it, its
        joints deflected by the torques that takes (:func:`sim.robot.lwr.arm_start`);
        the load observer starts on the link rates, the shaper on the command.

        Parameters
        ----------
        params : the parameter set.
        hand : the hand's start.

        Raises
        ------
        ParameterError
            When no joint configuration within the limits reaches the start pose
            (key ``--robot``).
        """
        from sim.robot.lwr import IKError, arm_start, compliance_centre, static_hand_load

        coords = np.asarray(hand.coordinates, dtype=float)
        try:
            arm = arm_start(params, coords, np.asarray(hand.acceleration, dtype=float))
        except IKError as exc:
            raise ParameterError("--robot", f"lwr: {exc} (robot.base_height = "
                                            f"{params.robot.base_height:g} m)") from None
        shaped = np.concatenate([coords[0:2], [coords[2] - hand.stroke_height], coords[3:6]])
        link = ARM_STATE.split(arm.state)
        jacobian = arm_model().kinematics(ca.DM(link["q"]), params.robot.base_height).jacobian
        twist = np.asarray(ca.evalf(ca.mtimes(jacobian, ca.DM(link["dq"])))).ravel()
        state = self.state.pack(arm=arm.state, velocity_estimate=link["dq"], twist_estimate=twist,
                                shaped_pose=shaped, shaped_rate=np.zeros(6),
                                contact_estimate=hand.contact_wrench)
        setup = ArmSetup(arm.posture, compliance_centre(params, hand.contact_distance))
        return RobotStart(state, setup, static_hand_load(params, coords))

    def config_vector(self, params: ParameterSet, setup: ArmSetup) -> np.ndarray:
        """The joint parameters, the controller's model stiffness, the
        impedance gains (D_x designed at the posture), the posture, the rated
        joint torques (the URDF's) and the motors' bound (``robot.motor_torque_limit_*``),
        h_0, the load observer's gain, the shaper's bandwidth and the
        compliance centre.

        Parameters
        ----------
        params : the parameter set.
        setup : the run's :class:`ArmSetup`.

        Raises
        ------
        ValueError
            Without a setup (the arm's configuration needs its start).
        """
        from sim.robot.lwr import (controller_stiffness, impedance_gains, joint_parameters,
                                   motor_torque_limits)

        if setup is None:
            raise ValueError("the arm's configuration needs its start's ArmSetup")
        posture = np.asarray(setup.posture, dtype=float)
        centre = np.asarray(setup.compliance_centre, dtype=float)
        r = params.robot
        return self.config.pack(
            joints=joint_parameters(params).vector(), model_stiffness=controller_stiffness(params),
            gains=impedance_gains(params, posture, centre=centre).vector(), posture=posture,
            joint_torque_limit=arm_model().limits.torque,
            motor_torque_limit=motor_torque_limits(params),
            base_height=r.base_height,
            observer_gain=params.observer.load_observer_gain,
            command_bandwidth=params.impedance.command_bandwidth, compliance_centre=centre)

    def wrench_noise(self, params: ParameterSet) -> tuple[float, float]:
        """(σ_F [N], σ_M [N·m]) the observer assumes: the sensor's noise and what
        the load compensation leaves (``observer.load_residual``; its moment
        taken at the hand's centre-of-mass lever, a few cm).

        Parameters
        ----------
        params : the parameter set.
        """
        residual = params.observer.load_residual
        return (math.hypot(params.sensor.force_noise, residual),
                math.hypot(params.sensor.torque_noise, 0.05 * residual))

    def graph_sources(self) -> str:
        """The arm's modules, the controllers' and the URDF."""
        return "|".join([self.name, source_digest(
            sys.modules[__name__], sys.modules["sim.robot.arm"], sys.modules["sim.robot.joints"],
            sys.modules["controllers.impedance"], sys.modules["controllers.load_compensation"]),
            hashlib.sha256(URDF_PATH.read_bytes()).hexdigest()[:16]])

    def initial_log(self, start: RobotStart) -> dict:
        """The joint positions and rates at the start.

        Parameters
        ----------
        start : the run's start.
        """
        link = ARM_STATE.split(self.state.split(start.state)["arm"])
        return {"joint_positions": link["q"], "joint_velocities": link["dq"]}

    def metrics(self, log) -> dict:
        """What the arm did: the hand against its command, the joints against
        the hardware's bounds, the load compensation's residual.

        The bounds: the rated joint torques τ_J,max (the URDF's) on the
        measured joint torque τ_J and on the law's command u; the motors'
        bound τ_m,max (``robot.motor_torque_limit_*``) on τ_m; the joint speed
        limits q̇_max (the URDF's) on the link rates. The arm does not clip
        the speeds: the real arm's safety stop would halt it there, so a
        share above zero says the run would have been stopped.

        Parameters
        ----------
        log : the run's log.

        Returns
        -------
        dict, per joint lists unless said: ``hand_tracking_error`` (largest
        |p_E − p_E,cmd| [m]), ``hand_height_error`` (largest |z − z_cmd| [m]);
        ``joint_torque_limit`` τ_J,max [N·m], ``peak_joint_torque`` max |τ_J|
        [N·m], ``peak_joint_torque_share`` max |τ_J|/τ_J,max [-],
        ``joint_torque_limited_share`` (the share of ticks with the command u
        at ±τ_J,max [-]); ``motor_torque_limit`` τ_m,max [N·m],
        ``peak_motor_torque`` max |τ_m| [N·m], ``peak_motor_torque_share``
        max |τ_m|/τ_m,max [-], ``motor_torque_limited_share`` (ticks with τ_m
        at ±τ_m,max [-]); ``joint_speed_limit`` q̇_max [rad/s],
        ``peak_joint_speed`` max |q̇| [rad/s], ``peak_joint_speed_share``
        max |q̇|/q̇_max [-], ``joint_speed_exceeded_share`` (ticks with
        |q̇| ≥ q̇_max [-]); ``peak_torque_share`` (the larger of the two torque
        shares [-]), ``torque_limited_share`` (one number: the share of ticks
        with some joint at a torque bound, τ_J's or τ_m's [-]);
        ``load_residual`` (RMS of the true minus the estimated hand load on the
        sensor, per force axis in {H} [N]); ``feedforward_scale_min`` (one
        number: the smallest share s of the feed-forward the rated torques
        let through, 1 when the commanded motion never asked too much [-])
        and ``feedforward_scaled_share`` (the share of ticks with s < 1 [-]).
        """
        limits = arm_model().limits
        rows = slice(1, None)
        error = log["hand_coordinates"][rows, 0:3] - log["commanded_hand"][rows, 0:3]
        # A tick's sample (its mean load) is compensated at the next tick's
        # start: row k's true load against row k+1's estimate.
        residual = log["true_load"][1:-1, 0:3] - log["load_estimate"][2:, 0:3]
        joint = _bound_measures(log["joint_torque"][rows], limits.torque,
                                log["joint_torque_demand"][rows])
        motor_limit = log["motor_torque_limit"][rows]
        motor = _bound_measures(log["motor_torque"][rows], motor_limit,
                                log["torque_demand"][rows])
        speed = _bound_measures(log["joint_velocities"][rows], limits.velocity)
        listed = lambda values: [float(v) for v in values]  # noqa: E731
        return {"hand_tracking_error": float(np.linalg.norm(error, axis=1).max()),
                "hand_height_error": float(np.abs(error[:, 2]).max()),
                "joint_torque_limit": listed(limits.torque),
                "peak_joint_torque": listed(joint["peak"]),
                "peak_joint_torque_share": listed(joint["share"]),
                "joint_torque_limited_share": listed(joint["at_bound"].mean(axis=0)),
                "motor_torque_limit": listed(motor_limit.max(axis=0)),
                "peak_motor_torque": listed(motor["peak"]),
                "peak_motor_torque_share": listed(motor["share"]),
                "motor_torque_limited_share": listed(motor["at_bound"].mean(axis=0)),
                "joint_speed_limit": listed(limits.velocity),
                "peak_joint_speed": listed(speed["peak"]),
                "peak_joint_speed_share": listed(speed["share"]),
                "joint_speed_exceeded_share": listed(speed["at_bound"].mean(axis=0)),
                "peak_torque_share": listed(np.maximum(joint["share"], motor["share"])),
                "torque_limited_share": float(np.mean(np.any(joint["at_bound"] |
                                                             motor["at_bound"], axis=1))),
                "load_residual": listed(np.sqrt(np.mean(residual ** 2, axis=0))),
                "feedforward_scale_min": float(np.min(log["feedforward_scale"][rows])),
                "feedforward_scaled_share": float(np.mean(log["feedforward_scale"][rows]
                                                          < 1.0 - 1e-12))}

    def dataset_variables(self, log) -> dict:
        """The command, the joints and their rates, the torques and the hand's load.

        Parameters
        ----------
        log : the run's log.
        """
        vec, joint, wrench = ("time", "axis"), ("time", "joint"), ("time", "wrench")
        return {
            "commanded_hand_position": (vec, log["commanded_hand"][:, 0:3],
                                        {"units": "m", "frame": "world",
                                         "meaning": "the impedance controller's set-point"}),
            "joint_position": (joint, log["joint_positions"], {"units": "rad"}),
            "joint_torque": (joint, log["joint_torque"],
                             {"units": "N m", "meaning": "tau_J, at the tick's start"}),
            "joint_velocity": (joint, log["joint_velocities"],
                               {"units": "rad/s", "meaning": "link rates at the tick's end"}),
            "joint_torque_command": (joint, log["joint_torque_command"],
                                     {"units": "N m", "meaning": "u, the joint torque the "
                                                                "impedance law asks for, within "
                                                                "the rated joint torques"}),
            "motor_torque": (joint, log["motor_torque"],
                             {"units": "N m", "meaning": "tau_m after the motors' bound"}),
            "sensor_wrench": (wrench, log["wrench"] + log["true_load"],
                              {"units": "N, N m", "frame": "hand",
                               "meaning": "the wrist sensor's sample before noise: contact "
                                          "plus the hand's own load"}),
            "load_estimate": (wrench, log["load_estimate"],
                              {"units": "N, N m", "frame": "hand",
                               "meaning": "the hand's load as eq. 20-21 estimate it"}),
        }

    # --- the tick, symbolic -----------------------------------------------------

    def measure(self, signals: TickSignals):
        """Load compensation: the sample less the hand's estimated load over the
        tick the sample averaged, with the noise.

        The state's ``velocity_estimate`` and ``twist_estimate`` are q̂̇ and the
        hand's twist J·q̂̇ at the last tick's start; eq. 20 takes q̂̇ to now (the
        last tick's end), and the twists' difference over Δt is the hand's mean
        acceleration over the tick the sample averaged.

        Parameters
        ----------
        signals : the tick's signals.
        """
        arm, c, g = arm_model(), signals.config, signals.gravity
        h0 = c["base_height"]
        stiffness, damping, _, _, _ = JointParameters.split(c["joints"])
        # Encoders and joint torque sensors (exact); the wrist sensor is noisy.
        sensed = joint_sensors(signals.state["arm"], stiffness, damping)
        q_m, dq_m = measured_link_state(sensed["theta"], sensed["dtheta"], sensed["tau_j"],
                                        sensed["dtau_j"], c["model_stiffness"])
        mass_m = arm.mass_matrix(q_m, h0)
        bias_m = arm.bias_torques(q_m, dq_m, h0, g)
        kin_m = arm.kinematics(q_m, h0)
        seen = signals.state["contact_estimate"]
        seen_world = ca.vertcat(ca.mtimes(kin_m.rotation, seen[0:3]),
                                ca.mtimes(kin_m.rotation, seen[3:6]))
        estimate_next, _ = acceleration_observer_step(
            signals.state["velocity_estimate"], dq_m, sensed["tau_j"], mass_m, bias_m,
            c["observer_gain"], signals.dt, ca.mtimes(kin_m.jacobian.T, seen_world))
        # The tick's mean, as the sensor averages it (sim.sensor.wrist_load).
        twist_start, twist_end = signals.state["twist_estimate"], ca.mtimes(kin_m.jacobian,
                                                                            estimate_next)
        acc_hat = (twist_end - twist_start) / signals.dt
        omega_mean = 0.5 * (twist_start[3:6] + twist_end[3:6])
        body = arm.hand
        load = hand_load_wrench(acc_hat, omega_mean, kin_m.rotation, body.mass,
                                ca.DM(body.centre), ca.DM(body.inertia), g)
        measured = signals.sample - load + signals.noise
        return measured, {"sensed": sensed, "velocity_estimate": estimate_next,
                          "twist_estimate": twist_end, "load": load, "acceleration": acc_hat,
                          "measured": measured}

    def advance(self, signals: TickSignals, command, command_rate, carried: dict) -> RobotMotion:
        """Shaper, impedance control and the flexible-joint arm over the tick.

        Parameters
        ----------
        signals : the tick's signals.
        command : (6,) the lateral laws' hand coordinates for the tick's end [m, rad].
        command_rate : not used: the shaper makes the rates.
        carried : what :meth:`measure` returned.
        """
        arm, c, g, dt = arm_model(), signals.config, signals.gravity, signals.dt
        h0 = c["base_height"]
        _, _, rotor, viscous, coulomb = JointParameters.split(c["joints"])
        z, zdot, zddot, jerk, snap = ca.vertsplit(signals.stroke)
        # The pose relative to the stroke is shaped; the stroke passes exactly.
        raw = ca.vertcat(command[0:2], command[2] - z, command[3:6])
        shaped, shaped_rate = signals.state["shaped_pose"], signals.state["shaped_rate"]
        omega = 2 * ca.pi * c["command_bandwidth"]
        shaped_acc = omega ** 2 * (raw - shaped) - 2 * omega * shaped_rate
        shaped_rate = shaped_rate + dt * shaped_acc
        shaped = shaped + dt * shaped_rate
        # The horizontal position leads by the shaper's own lag 2/ω
        # ((1 + 2s/ω)/(1 + s/ω)²): a ball moving at constant speed is followed
        # without lag (a lagging hand catches up under the sticking ball and
        # pushes it ahead); a step still arrives smoothly, 13.5 % over. Its
        # acceleration feed-forward leaves out the lead's jerk term.
        lead = 2.0 / omega
        pose = ca.vertcat(shaped[0:2] + lead * shaped_rate[0:2], z + shaped[2], shaped[3:6])
        rate = ca.vertcat(shaped_rate[0:2] + lead * shaped_acc[0:2], zdot + shaped_rate[2],
                          shaped_rate[3:6])
        target = {"position": pose[0:3], "rotation": euler_rotation(pose[3], pose[4], pose[5]),
                  "velocity": ca.vertcat(rate[0:3],
                                         euler_angular_velocity(pose[3], pose[4], rate[3:6])),
                  "acceleration": ca.vertcat(shaped_acc[0:2], zddot + shaped_acc[2],
                                             euler_angular_velocity(pose[3], pose[4],
                                                                    shaped_acc[3:6])),
                  "jerk": ca.vertcat(0, 0, jerk, 0, 0, 0),
                  "snap": ca.vertcat(0, 0, snap, 0, 0, 0)}
        law = impedance_torque(arm, carried["sensed"], target, c["gains"], c["model_stiffness"],
                               rotor, c["posture"], c["joint_torque_limit"],
                               c["motor_torque_limit"], h0, g, c["compliance_centre"],
                               lambda rate_: motor_friction(rate_, viscous, coulomb))
        # The plant: the ball's mean wrench of the last tick acts on the hand.
        x = signals.state["arm"]
        kin = arm.kinematics(ARM_STATE.split(x)["q"], h0)
        wrench = signals.contact_wrench
        wrench_world = ca.vertcat(ca.mtimes(kin.rotation, wrench[0:3]),
                                  ca.mtimes(kin.rotation, wrench[3:6]))
        x_next = arm_step(arm, x, law["motor_torque"], ca.mtimes(kin.jacobian.T, wrench_world),
                          c["joints"], h0, g, dt)
        link = ARM_STATE.split(x_next)
        kin_next = arm.kinematics(link["q"], h0)
        hand, hand_rate = hand_coordinates_of(kin_next.position, kin_next.rotation,
                                              ca.mtimes(kin_next.jacobian, link["dq"]),
                                              signals.hand[3])
        state = {"arm": x_next, "velocity_estimate": carried["velocity_estimate"],
                 "twist_estimate": carried["twist_estimate"],
                 "shaped_pose": shaped, "shaped_rate": shaped_rate,
                 "contact_estimate": carried["measured"]}
        log = {"joint_positions": link["q"], "joint_torque": carried["sensed"]["tau_j"],
               "motor_torque": law["motor_torque"], "torque_demand": law["demand"],
               "pose_error": law["pose_error"], "load_estimate": carried["load"],
               "estimated_hand_acceleration": carried["acceleration"],
               "joint_velocities": link["dq"], "joint_torque_demand": law["joint_torque_demand"],
               "joint_torque_command": law["joint_torque_command"],
               "motor_torque_limit": c["motor_torque_limit"],
               "feedforward_scale": law["feedforward_scale"]}
        return RobotMotion(hand, hand_rate, state, pose, log)

    def sensor_load(self, signals: TickSignals, start: HandPose, end: HandPose):
        """The hand's own weight and inertia over the tick on the wrist sensor
        (:func:`sim.sensor.wrist_load`), and the hand's mean acceleration.

        Parameters
        ----------
        signals : the tick's signals.
        start, end : the hand's pose and twist at the tick's start and end.
        """
        body = arm_model().hand
        load = wrist_load(start, end, body.mass, ca.DM(body.centre), ca.DM(body.inertia),
                          signals.gravity, signals.dt)
        acceleration = ca.vertcat(end.velocity - start.velocity,
                                  end.angular_velocity - start.angular_velocity) / signals.dt
        return load, {"true_load": load, "hand_acceleration": acceleration}
