"""The closed loop at the control rate: sensor → observer → controllers → robot → ball.

Plant and control laws meet only through signals. Every tick k (period Δt,
1 kHz by default):

1. the sensor samples the contact wrench of the current state and adds its
   noise (:mod:`sim.sensor`);
2. the observer (:class:`controllers.observer.BallObserver`) turns the
   wrench and the hand's pose into a ball estimate;
3. the lateral laws (:mod:`controllers.lateral`) take the filtered estimate
   (or, only if asked for, the true ball state: the *oracle*) and the
   set-point and give the hand's target pose for the next tick: the finger
   middle above the ball at the vertical trajectory's height, the yaw on
   the ball's azimuth, the two tilts;
4. the robot moves the hand: the ideal velocity source from its current pose
   and velocity to the target ones along a cubic per coordinate (the hand
   follows the commanded pose exactly at every tick and moves smoothly in
   between); the full robot (``robot="lwr"``) through its load
   compensation, command shaper, impedance controller and flexible joints
   over the tick (:mod:`sim.robot`), the hand's pose and rates at the tick's
   ends then joined by the same cubic;
5. the ball is integrated over the tick with every contact switch located
   (:mod:`sim.integrator`).

The control laws are written with CasADi operations and are traced once into
one graph with the plant. The graph of ``chunk`` ticks is compiled to C and
cached (:mod:`sim.compiled`); its parameters (ball, observer tuning and
filters, gains, flags) are inputs, so one library serves every parameter
set. Python runs once per chunk: it feeds the noise, the set-points and the
trajectory samples, stores the log and checks whether the ball is lost.
"""

from __future__ import annotations

import copy
import hashlib
import math
import sys
from dataclasses import dataclass, fields
from functools import cached_property, lru_cache
from typing import Callable

import casadi as ca
import numpy as np

import controllers.filters
import controllers.hand_pose
import controllers.lateral
import controllers.observer
import sim.ball
import sim.contact
import sim.events
import sim.hand
import sim.integrator
import sim.sensor
from controllers.hand_pose import euler_angular_velocity, euler_rotation, hand_coordinates_of
from controllers.impedance import impedance_torque
from controllers.load_compensation import acceleration_observer_step, hand_load_wrench, measured_link_state
from controllers.lateral import LateralGains, TiltController, ball_polar, hand_coordinates, wrap_angle
from controllers.observer import OBSERVER_OUTPUTS, BallObserver, ObserverModel, ObserverSettings
from sim.ball import BALL_KEYS, STATE_SIZE, ball_parameter_vector, ball_symbols
from sim.compiled import compile_functions, source_digest
from sim.contact import finger_stiffness, hunt_crossley_force
from sim.fastcall import BufferedFunction
from sim.hand import HandPose
from sim.integrator import FULL_STATE, WRENCH_IMPULSE, BallIntegrator, IntegratorSettings
from sim.parameters import ParameterSet
from sim.robot.arm import JOINTS, URDF_PATH, arm_model
from sim.robot.joints import ARM_STATE_SIZE, arm_step, joint_sensors, motor_friction
from sim.sensor import contact_wrench, wrist_load

__all__ = ["ClosedLoop", "LoopConfig", "LOG_FIELDS", "LoopLog", "ROBOT_LOG_FIELDS",
           "ARM_CONFIG_FIELDS"]

SEGMENTS = IntegratorSettings().segments
#: What the robot adds to the log (zeros with the ideal robot, apart from the
#: command): the commanded hand coordinates (for the arm: after the shaper), then the arm's joint positions q
#: at the tick's end, τ_J and the motor torques τ_m at its start (and τ_m before
#: the torque limits), the estimated hand load on the sensor and the hand
#: acceleration of eq. 21 it comes from, the true load in the sample and the
#: hand's true mean acceleration over the tick.
ROBOT_LOG_FIELDS = (
    ("commanded_hand", 6), ("joint_positions", JOINTS), ("joint_torque", JOINTS),
    ("motor_torque", JOINTS), ("torque_demand", JOINTS), ("load_estimate", 6),
    ("estimated_hand_acceleration", 6), ("true_load", 6), ("hand_acceleration", 6),
)
ROBOT_LOG_SIZE = sum(n for _, n in ROBOT_LOG_FIELDS)
#: The robot's log fields known only after the ball's tick (the true load and
#: the hand's mean acceleration); the control step logs the others.
_AFTER_TICK_LOG = 12
#: The full robot's constant inputs, name and size, in order.
ARM_CONFIG_FIELDS = (
    ("joints", 5 * JOINTS), ("model_stiffness", JOINTS), ("gains", 47), ("posture", JOINTS),
    ("torque_limit", JOINTS), ("base_height", 1), ("gravity", 1), ("observer_gain", 1),
    ("command_bandwidth", 1), ("compliance_centre", 3),
)
#: The per-tick log (at the tick's end time), field name and size, in order.
LOG_FIELDS = (
    ("ball_state", STATE_SIZE), ("energy", 2), ("mode", 1), ("status", 1),
    ("hand_coordinates", 6), ("hand_rates", 6),
    *OBSERVER_OUTPUTS,
    ("wrench", 6), ("measured_wrench", 6), ("hand_force", 3), ("floor_force", 3),
    ("tilt", 2), ("setpoint_error", 2),
    ("event_times", SEGMENTS), ("event_codes", SEGMENTS),
    ("peak_floor_force", 1), ("peak_hand_force", 1), ("max_height", 1),
    *ROBOT_LOG_FIELDS,
)
LOG_SIZE = sum(n for _, n in LOG_FIELDS)
#: Per-tick inputs: noise (6), set-point (d, φ), trajectory (z_H, dz_H/dt) now and
#: next, the set-point's rate (ḋ, φ̇) and its mean horizontal velocity over the
#: coming hand period (v_x, v_y), and d²z_H/dt², d³z_H/dt³ and d⁴z_H/dt⁴ at the
#: tick's end (the full robot's feed-forward).
INPUT_SIZE = 19


@lru_cache(maxsize=None)
def log_slices() -> dict[str, slice]:
    """Field name → its columns in a log row (one dict, shared: do not modify)."""
    out, k = {}, 0
    for name, n in LOG_FIELDS:
        out[name] = slice(k, k + n)
        k += n
    return out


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
    posture : (q_ref [rad] × 7) the full robot's null-space posture, at which
        its Cartesian damping is also designed (robot ``lwr`` only).
    compliance_centre : (c_x, c_y, c_z [m]) the point, fixed in the hand and
        given in {H}'s axes, where the full robot's impedance acts
        (:func:`controllers.impedance.impedance_torque`; robot ``lwr`` only).
    """

    lateral: bool = True
    oracle: bool = False
    fixed_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    planar: bool = False
    posture: tuple[float, ...] | None = None
    compliance_centre: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class LoopLog:
    """The record of a run: the log rows (ticks × :data:`LOG_SIZE`) at the
    times ``time`` (the first row is the initial state). ``log[name]`` is the
    block of columns of one field of :data:`LOG_FIELDS`."""

    time: np.ndarray
    """(n,) times of the rows [s]: 0 for the initial state, then the end of each tick."""
    rows: np.ndarray
    """(n, :data:`LOG_SIZE`) log rows, the fields of :data:`LOG_FIELDS` side by side."""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.rows[:, log_slices()[name]]


def _wrench_noise(params: ParameterSet, robot: str) -> tuple[float, float]:
    """(σ_F [N], σ_M [N·m]) the observer assumes of the wrench it gets: the
    sensor's noise, and on the arm also what the load compensation leaves
    (``observer.load_residual``; the residual moment taken at the hand's
    centre-of-mass lever, a few cm)."""
    force, torque = params.sensor.force_noise, params.sensor.torque_noise
    if robot == "ideal":
        return force, torque
    residual = params.observer.load_residual
    return math.hypot(force, residual), math.hypot(torque, 0.05 * residual)


def _split_arm_config(arm_config) -> dict:
    """The full robot's constant inputs by name (:data:`ARM_CONFIG_FIELDS`)."""
    out, k = {}, 0
    for name, size in ARM_CONFIG_FIELDS:
        out[name] = arm_config[k:k + size]
        k += size
    return out


def _observer_for(params: ParameterSet, dt: float, robot: str = "ideal") -> BallObserver:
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
                          *_wrench_noise(params, robot), dt)
    return BallObserver.design(settings, model, hunt_crossley_force)


def _gains(params: ParameterSet) -> LateralGains:
    lat = params.lateral
    return LateralGains(lat.kp_distance, lat.ki_distance, lat.kd_distance, lat.kp_azimuth,
                        lat.ki_azimuth, lat.kd_azimuth, lat.max_tilt, lat.tilt_per_speed)


class ClosedLoop:
    """The compiled closed loop for one observer structure.

    Parameters
    ----------
    params : ParameterSet
        The parameter set (values enter as inputs; only the observer's
        centre direction shapes the graph, and ``sensor.rate`` sets Δt).
    chunk : int, optional
        Ticks per call of the compiled function.
    settings : IntegratorSettings, optional
        Numerical settings of the ball's tick integrator.
    robot : str, optional
        ``"ideal"``: the hand follows the command exactly (a velocity source);
        ``"lwr"``: the flexible-joint LWR 4 under Cartesian impedance control
        moves it, and the wrist sensor feels the hand's own load.
    """

    def __init__(self, params: ParameterSet, chunk: int = 50,
                 settings: IntegratorSettings = IntegratorSettings(), robot: str = "ideal"):
        self.params = params
        self.robot = robot
        self.chunk = chunk
        self.settings = settings
        self.dt = 1.0 / params.sensor.rate
        self.observer = _observer_for(params, self.dt, robot)
        self.tilt = TiltController(_gains(params))
        self.integrator = BallIntegrator(settings)

    def with_parameters(self, params: ParameterSet) -> "ClosedLoop":
        """This loop, its compiled functions shared, for other values of a
        parameter set with the same centre direction and control rate.

        Parameters
        ----------
        params : ParameterSet
            The new values; ``observer.centre_direction`` and ``sensor.rate``
            must equal this loop's (not checked here: :func:`sim.scenarios.closed_loop_for`
            keys its cache on them).
        """
        self._buffered()  # compile (or load) once, before the copy shares it
        other = copy.copy(self)
        other.params = params
        other.observer = _observer_for(params, self.dt, self.robot)
        other.tilt = TiltController(_gains(params))
        return other

    # --- sizes and vectors ------------------------------------------------

    @property
    def acc_size(self) -> int:
        """Length of the loop state: ball state with quadratures (:data:`FULL_STATE`),
        contact mode, hand coordinates (6) and rates (6), the wrench sample (6),
        the observer's state and the tilt laws' state."""
        return (FULL_STATE + 1 + 12 + 6 + self.observer.state_size + TiltController.state_size
                + self.robot_state_size)

    @property
    def robot_state_size(self) -> int:
        """The robot's share of the loop state: none for the ideal robot; the
        arm state (q, q̇, θ, θ̇), the acceleration observer's q̂̇, the last
        command of the lateral laws (six hand coordinates), the command shaper's
        pose (the height relative to the stroke) and rates, the last compensated
        wrench (the contact as the sensor saw it, for the acceleration
        observer), and the ball's mean contact wrench of the last tick for the arm."""
        return 0 if self.robot == "ideal" else ARM_STATE_SIZE + JOINTS + 6 + 12 + 6 + 6

    @property
    def arm_config_size(self) -> int:
        """Length of the full robot's constant inputs (:data:`ARM_CONFIG_FIELDS`)."""
        return 0 if self.robot == "ideal" else sum(n for _, n in ARM_CONFIG_FIELDS)

    def config_vector(self, config: LoopConfig) -> np.ndarray:
        """The constant inputs: ball parameters, observer, gains, geometry, flags.

        Parameters
        ----------
        config : LoopConfig
            The run's flags and fixed hand pose.

        Returns
        -------
        numpy.ndarray
            :data:`sim.ball.BALL_KEYS` values, the observer's parameter vector,
            the tilt gains, then (δ1 [m], Δ [m], Δt [s], lateral, oracle,
            planar) and the fixed pose (x_E [m], y_E [m], ψ [rad]); for the
            full robot then :data:`ARM_CONFIG_FIELDS`.
        """
        h = self.params.hand
        parts = [
            ball_parameter_vector(self.params), self.observer.parameter_vector(),
            self.tilt.parameter_vector(),
            [h.plane_offset, h.finger_middle_offset, self.dt, float(config.lateral),
             float(config.oracle), float(config.planar)],
            np.asarray(config.fixed_pose, dtype=float)]
        if self.robot != "ideal":
            from sim.robot.lwr import controller_stiffness, impedance_gains, joint_parameters

            if config.posture is None:
                raise ValueError("the full robot's loop needs LoopConfig.posture")
            posture = np.asarray(config.posture, dtype=float)
            centre = np.asarray(config.compliance_centre, dtype=float)
            pr = self.params
            parts += [joint_parameters(pr).vector(), controller_stiffness(pr),
                      impedance_gains(pr, posture, centre=centre).vector(), posture,
                      arm_model().limits.torque,
                      [pr.robot.base_height, pr.gravity, pr.observer.load_observer_gain,
                       pr.impedance.command_bandwidth], centre]
        return np.concatenate(parts)

    # --- the graph --------------------------------------------------------

    def _tick_function(self) -> ca.Function:
        n_ball = len(BALL_KEYS)
        n_obs = len(self.observer.parameter_vector())
        n_gain = len(self.tilt.parameter_vector())
        n_config = n_ball + n_obs + n_gain + 6 + 3 + self.arm_config_size
        acc = ca.MX.sym("acc", self.acc_size)
        u = ca.MX.sym("u", INPUT_SIZE)
        config = ca.MX.sym("config", n_config)
        # The control side is traced on SX and embedded as one function.
        control = self._control_function(n_config)
        plant_in, control_log, hand_next, robot_state, robot_log = control(acc, u, config)
        plant_out = self.integrator.tick(plant_in)
        after = self._after_tick_function(n_config)
        new_acc, log = after(acc, plant_out, control_log, hand_next, robot_state, robot_log,
                             config)
        return ca.Function("closed_loop_tick", [acc, u, config], [new_acc, log])

    def split_state(self, acc):
        """The loop state's parts by name (views of ``acc``): the ball ``y``,
        ``mode``, ``hand`` and ``hand_rate``, the sensor's ``wrench`` sample,
        ``observer``, ``tilt`` and, for the arm, ``arm``, ``dob``, ``command``,
        ``shaped``, ``contact_estimate``, ``contact_wrench``.

        Parameters
        ----------
        acc : the loop state (:attr:`acc_size`), numbers or CasADi expression.
        """
        k = 0
        out = {}
        for name, n in (("y", FULL_STATE), ("mode", 1), ("hand", 6), ("hand_rate", 6),
                        ("wrench", 6), ("observer", self.observer.state_size),
                        ("tilt", TiltController.state_size),
                        *((("arm", ARM_STATE_SIZE), ("dob", JOINTS), ("command", 6),
                           ("shaped", 12), ("contact_estimate", 6), ("contact_wrench", 6))
                          if self.robot != "ideal" else ())):
            out[name] = acc[k:k + n]
            k += n
        return out

    def _split_config(self, config):
        n_ball = len(BALL_KEYS)
        n_obs = len(self.observer.parameter_vector())
        n_gain = len(self.tilt.parameter_vector())
        k = 0
        p = config[k:k + n_ball]
        k += n_ball
        obs = config[k:k + n_obs]
        k += n_obs
        gains = config[k:k + n_gain]
        k += n_gain
        rest = config[k:]
        return p, obs, gains, rest

    def _command(self, a, u, config, measured, reference):
        """Observer and lateral laws of one tick: the hand's target pose and rates
        for the tick's end, from the measured wrench (SX). ``reference`` is the
        last command (the ideal robot's hand, the arm's set-point): the new
        one continues it, and its rates are its own finite differences."""
        p, obs_p, gain_p, rest = self._split_config(config)
        plane_offset, middle_offset, dt, lateral_on, oracle, planar = (rest[i] for i in range(6))
        fixed = rest[6:9]
        observer = self.observer.symbolic(obs_p)
        tilt = TiltController.symbolic(gain_p)
        setpoint = u[6:8]
        z_now, z_next, zdot_next = u[8], u[10], u[11]
        setpoint_rate = u[12:14]
        setpoint_velocity = u[14:16]
        hand, hand_rate = a["hand"], a["hand_rate"]
        obs_state, obs_out = observer.step(a["observer"], measured, hand, hand_rate)
        est_p, est_v = obs_out[6:9], obs_out[9:12]  # filtered estimate
        ball_p = a["y"][0:3]
        ball_v = a["y"][3:6]
        use_p = ca.if_else(oracle, ball_p, est_p)
        use_v = ca.if_else(oracle, ball_v, est_v)
        # Planar: the estimate projected on the plane of azimuth ψ0.
        radial = ca.vertcat(-ca.sin(fixed[2]), ca.cos(fixed[2]), 0)
        flat_p = ca.vertcat(ca.dot(use_p[0:2], radial[0:2]) * radial[0:2], use_p[2])
        flat_v = ca.vertcat(ca.dot(use_v[0:2], radial[0:2]) * radial[0:2], use_v[2])
        use_p = ca.if_else(planar, flat_p, use_p)
        use_v = ca.if_else(planar, flat_v, use_v)
        tilt_state, angles, errors = tilt.step(a["tilt"], use_p, use_v, setpoint, dt,
                                                 setpoint_rate, setpoint_velocity)
        angles = ca.vertcat(angles[0], angles[1] * (1 - planar))
        _, phi, _, _ = ball_polar(use_p, use_v)
        psi = reference[3] + wrap_angle(phi - reference[3])  # continuous yaw
        psi = ca.if_else(planar, fixed[2], psi)
        follow = hand_coordinates(use_p[0:2], z_next, psi, angles[0], angles[1], plane_offset,
                                  middle_offset)
        # While the ball is in the hand (as the wrench says) the lateral pose is
        # held: moving the fingers under a sticking ball would drag it, and the
        # tilt laws would react to their own drag within the contact.
        in_hand = obs_out[12]
        rot_now = euler_rotation(reference[3], reference[4], reference[5])
        held = hand_coordinates(reference[0:2] + plane_offset * (-rot_now[0:2, 2])
                                + middle_offset * rot_now[0:2, 1], z_next, reference[3],
                                reference[4], reference[5], plane_offset, middle_offset)
        follow = ca.if_else(in_hand, held, follow)
        tilt_state = ca.if_else(in_hand, a["tilt"], tilt_state)
        angles = ca.if_else(in_hand, reference[4:6], angles)
        level = ca.vertcat(fixed[0], fixed[1], z_next + plane_offset, fixed[2], 0, 0)
        target = ca.if_else(lateral_on, follow, level)
        tilt_state = ca.if_else(lateral_on, tilt_state, a["tilt"])
        angles = angles * lateral_on
        # Target rates: the trajectory's exact vertical rate plus finite
        # differences of everything the lateral laws add.
        target_rate = (target - reference) / dt
        offset_now = reference[2] - z_now
        offset_next = target[2] - z_next
        target_rate[2] = zdot_next + (offset_next - offset_now) / dt
        control_log = ca.vertcat(obs_out, measured, angles, errors, obs_state, tilt_state)
        return target, target_rate, control_log

    def _control_function(self, n_config: int) -> ca.Function:
        """Sensor, observer, controllers and, for the arm, the robot's tick (SX).

        Returns (plant input of the ball's tick, control log, the hand's pose
        and rates at the tick's end (12), the robot's next state and log)."""
        acc = ca.SX.sym("acc", self.acc_size)
        u = ca.SX.sym("u", INPUT_SIZE)
        config = ca.SX.sym("config", n_config)
        a = self.split_state(acc)
        p, _, _, rest = self._split_config(config)
        dt = rest[2]
        noise = u[0:6]
        hand, hand_rate = a["hand"], a["hand_rate"]
        if self.robot == "ideal":
            measured = a["wrench"] + noise
            target, target_rate, control_log = self._command(a, u, config, measured, hand)
            hand_end, rate_end = target, target_rate
            robot_state = ca.SX.zeros(0)
            robot_log = ca.vertcat(target, ca.SX.zeros(ROBOT_LOG_SIZE - _AFTER_TICK_LOG - 6))
        else:
            arm_config = config[n_config - self.arm_config_size:]
            hand_end, rate_end, robot_state, robot_log, control_log = self._arm_step(
                a, u, config, arm_config, noise)
        coefficients = []
        for i in range(6):
            p0, p1, d0, d1 = hand[i], hand_end[i], hand_rate[i], rate_end[i]
            coefficients += [p0, d0, (3 * (p1 - p0) / dt - 2 * d0 - d1) / dt,
                             (2 * (p0 - p1) / dt + d0 + d1) / (dt * dt)]
        # The wrench's integral starts afresh each tick (the sensor's mean).
        y_in = ca.vertcat(a["y"][0:WRENCH_IMPULSE.start], ca.DM.zeros(6))
        plant_in = ca.vertcat(y_in, a["mode"], dt, *coefficients, p)
        hand_next = ca.vertcat(hand_end, rate_end)
        return ca.Function("control", [acc, u, config],
                           [plant_in, control_log, hand_next, robot_state, robot_log])

    def _arm_step(self, a, u, config, arm_config, noise):
        """The full robot's tick (SX): load compensation, observer and lateral
        laws, impedance control, and the flexible-joint arm over the tick."""
        arm = arm_model()
        n = JOINTS
        parts = _split_arm_config(arm_config)
        _, _, _, rest = self._split_config(config)
        dt = rest[2]
        h0, gravity = parts["base_height"][0], parts["gravity"][0]
        x = a["arm"]
        q = x[0:n]
        joints = parts["joints"]
        # Encoders and joint torque sensors (exact); the wrist sensor is noisy.
        sensed = joint_sensors(x, joints[0:n], joints[n:2 * n])
        theta, dtheta, tau_j, dtau_j = (sensed[k] for k in ("theta", "dtheta", "tau_j", "dtau_j"))
        model_k = parts["model_stiffness"]
        q_m, dq_m = measured_link_state(theta, dtheta, tau_j, dtau_j, model_k)
        mass_m = arm.mass_matrix(q_m, h0)
        bias_m = arm.bias_torques(q_m, dq_m, h0, gravity)
        kin_m = arm.kinematics(q_m, h0)
        seen = a["contact_estimate"]
        seen_world = ca.vertcat(ca.mtimes(kin_m.rotation, seen[0:3]),
                                ca.mtimes(kin_m.rotation, seen[3:6]))
        dob_next, ddq_hat = acceleration_observer_step(
            a["dob"], dq_m, tau_j, mass_m, bias_m, parts["observer_gain"][0], dt,
            ca.mtimes(kin_m.jacobian.T, seen_world))
        acc_hat = ca.mtimes(kin_m.jacobian, ddq_hat) + arm.jacobian_rate_product(q_m, dq_m, h0)
        omega_m = ca.mtimes(kin_m.jacobian[3:6, :], dq_m)
        body = arm.hand
        load = hand_load_wrench(acc_hat, omega_m, kin_m.rotation, body.mass,
                                ca.DM(body.centre), ca.DM(body.inertia), gravity)
        compensated = a["wrench"] - load
        measured = compensated + noise
        target, _, control_log = self._command(a, u, config, measured, a["command"])
        # The arm gets the command through a critically damped second-order
        # shaper (the lateral laws step the tilts at a contact; an arm cannot
        # follow a step): the pose relative to the stroke, which passes exactly.
        z_next, zdot_next, zddot_next = u[10], u[11], u[16]
        jerk_next, snap_next = u[17], u[18]
        raw = ca.vertcat(target[0:2], target[2] - z_next, target[3:6])
        shaped, shaped_rate = a["shaped"][0:6], a["shaped"][6:12]
        omega = 2 * ca.pi * parts["command_bandwidth"][0]
        shaped_acc = omega ** 2 * (raw - shaped) - 2 * omega * shaped_rate
        shaped_rate = shaped_rate + dt * shaped_acc
        shaped = shaped + dt * shaped_rate
        pose = ca.vertcat(shaped[0:2], z_next + shaped[2], shaped[3:6])
        rate = ca.vertcat(shaped_rate[0:2], zdot_next + shaped_rate[2], shaped_rate[3:6])
        rotation_d = euler_rotation(pose[3], pose[4], pose[5])
        omega_d = euler_angular_velocity(pose[3], pose[4], rate[3:6])
        alpha_d = euler_angular_velocity(pose[3], pose[4], shaped_acc[3:6])
        command = {"position": pose[0:3], "rotation": rotation_d,
                   "velocity": ca.vertcat(rate[0:3], omega_d),
                   "acceleration": ca.vertcat(shaped_acc[0:2], zddot_next + shaped_acc[2],
                                              alpha_d),
                   "jerk": ca.vertcat(0, 0, jerk_next, 0, 0, 0),
                   "snap": ca.vertcat(0, 0, snap_next, 0, 0, 0)}
        law = impedance_torque(arm, sensed, command, parts["gains"], model_k,
                               joints[2 * n:3 * n], parts["posture"], parts["torque_limit"], h0,
                               gravity, parts["compliance_centre"],
                               lambda rate: motor_friction(rate, joints[3 * n:4 * n],
                                                           joints[4 * n:5 * n]))
        # The plant: the ball's mean wrench of the last tick acts on the hand.
        kin = arm.kinematics(q, h0)
        wrench_world = ca.vertcat(ca.mtimes(kin.rotation, a["contact_wrench"][0:3]),
                                  ca.mtimes(kin.rotation, a["contact_wrench"][3:6]))
        tau_ext = ca.mtimes(kin.jacobian.T, wrench_world)
        x_next = arm_step(arm, x, law["motor_torque"], tau_ext, joints, h0, gravity, dt)
        q1, dq1 = x_next[0:n], x_next[n:2 * n]
        kin1 = arm.kinematics(q1, h0)
        twist = ca.mtimes(kin1.jacobian, dq1)
        hand_end, rate_end = hand_coordinates_of(kin1.position, kin1.rotation, twist,
                                                 a["hand"][3])
        robot_state = ca.vertcat(x_next, dob_next, target, shaped, shaped_rate, measured)
        robot_log = ca.vertcat(pose, q1, tau_j, law["motor_torque"], law["demand"], load,
                               acc_hat)
        return hand_end, rate_end, robot_state, robot_log, control_log

    def _after_tick_function(self, n_config: int) -> ca.Function:
        """New loop state and the log row after the plant's tick (SX)."""
        acc = ca.SX.sym("acc", self.acc_size)
        plant_out = ca.SX.sym("plant", self.integrator.tick_output_size)
        n_log = sum(n for _, n in OBSERVER_OUTPUTS) + 6 + 2 + 2 + self.observer.state_size + \
            TiltController.state_size
        control_log = ca.SX.sym("control_log", n_log)
        hand_next = ca.SX.sym("hand_next", 12)
        robot_state = ca.SX.sym("robot_state", self.robot_state_size - (6 if self.robot != "ideal" else 0))
        robot_log = ca.SX.sym("robot_log", ROBOT_LOG_SIZE - _AFTER_TICK_LOG)
        config = ca.SX.sym("config", n_config)
        p, _, _, _ = self._split_config(config)
        sym = ball_symbols(p)
        n = FULL_STATE
        y, mode, status = plant_out[0:n], plant_out[n], plant_out[n + 1]
        times = plant_out[n + 2:n + 2 + SEGMENTS]
        codes = plant_out[n + 2 + SEGMENTS:n + 2 + 2 * SEGMENTS]
        peaks = plant_out[n + 2 + 2 * SEGMENTS:]
        hand_pose = HandPose.from_coordinates(hand_next[0:6], hand_next[6:12])
        floor_on = (mode == 1) + (mode == 3)
        hand_on = mode >= 2
        _, hand_force, floor_force = contact_wrench(y[0:STATE_SIZE], hand_pose, sym,
                                                    floor_on, hand_on)
        # The sensor's sample: the mean wrench over the tick just integrated.
        dt = config[len(BALL_KEYS) + len(self.observer.parameter_vector())
                    + len(self.tilt.parameter_vector()) + 2]
        wrench = y[WRENCH_IMPULSE] / dt
        if self.robot == "ideal":
            sample, true_load, hand_acceleration = wrench, ca.SX.zeros(6), ca.SX.zeros(6)
            robot_next = ca.SX.zeros(0)
        else:
            # The wrist sensor also carries the hand's own weight and inertia.
            a = self.split_state(acc)
            start = HandPose.from_coordinates(a["hand"], a["hand_rate"])
            body = arm_model().hand
            gravity = _split_arm_config(config[n_config - self.arm_config_size:])["gravity"]
            true_load = wrist_load(start, hand_pose, body.mass, ca.DM(body.centre),
                                   ca.DM(body.inertia), gravity, dt)
            sample = wrench + true_load
            hand_acceleration = ca.vertcat(hand_pose.velocity - start.velocity,
                                           hand_pose.angular_velocity
                                           - start.angular_velocity) / dt
            robot_next = ca.vertcat(robot_state, wrench)
        k = sum(n_ for _, n_ in OBSERVER_OUTPUTS)
        obs_out = control_log[0:k]
        measured = control_log[k:k + 6]
        angles = control_log[k + 6:k + 8]
        errors = control_log[k + 8:k + 10]
        obs_state = control_log[k + 10:k + 10 + self.observer.state_size]
        tilt_state = control_log[k + 10 + self.observer.state_size:]
        new_acc = ca.vertcat(y, mode, hand_next, sample, obs_state, tilt_state, robot_next)
        log = ca.vertcat(y[0:STATE_SIZE], y[STATE_SIZE:STATE_SIZE + 2], mode, status, hand_next, obs_out,
                         wrench, measured, hand_force, floor_force, angles, errors, times, codes,
                         peaks, robot_log, true_load, hand_acceleration)
        return ca.Function("after_tick", [acc, plant_out, control_log, hand_next, robot_state,
                                          robot_log, config], [new_acc, log])

    def _chunk_function(self) -> ca.Function:
        tick = self._tick_function()
        acc = ca.MX.sym("acc", self.acc_size)
        inputs = ca.MX.sym("inputs", INPUT_SIZE, self.chunk)
        config = ca.MX.sym("config", tick.size1_in(2))
        logs = []
        state = acc
        for k in range(self.chunk):
            state, log = tick(state, inputs[:, k], config)
            logs.append(log)
        return ca.Function("closed_loop_chunk", [acc, inputs, config],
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
        """The chunk and the initial-wrench functions, compiled when possible."""
        names = ["closed_loop_chunk", "initial_wrench"]
        # Everything that shapes the traced graph is part of the recipe.
        sources = source_digest(sim.contact, sim.ball, sim.hand, sim.integrator, sim.events,
                                sim.sensor, sys.modules[__name__], controllers.observer,
                                controllers.lateral, controllers.filters, controllers.hand_pose)
        if self.robot != "ideal":
            sources += source_digest(sys.modules["sim.robot.arm"], sys.modules["sim.robot.joints"],
                                     sys.modules["controllers.impedance"],
                                     sys.modules["controllers.load_compensation"])
            sources += hashlib.sha256(URDF_PATH.read_bytes()).hexdigest()[:16]
        recipe = "|".join([sources,
                           repr(self.settings), str(self.chunk),
                           self.observer.settings.centre_direction, self.robot])

        def build():
            return [self._chunk_function(), self._initial_wrench_function()]

        compiled = compile_functions(names, build, f"closed-loop-{self.robot}", recipe)
        if compiled is not None:
            return compiled
        built = build()
        return dict(zip(names, built))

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
        fn = self.functions["initial_wrench"]
        out = fn(y, mode, hand, p)
        return [np.array(o).ravel() for o in out]

    def run(self, acc0: np.ndarray, inputs: np.ndarray, config: np.ndarray,
            stop: Callable[[np.ndarray, np.ndarray], tuple[int, str] | None] | None = None,
            progress=None, kicks: dict[int, np.ndarray] | None = None
            ) -> tuple[np.ndarray, np.ndarray, tuple[int, str] | None]:
        """Run the loop over ``inputs`` (ticks × :data:`INPUT_SIZE`).

        ``stop(rows, tick0)`` inspects each chunk's log rows and returns
        (tick index, reason) to end the run there, or None. Returns
        (final loop state, log rows, stop or None).

        Parameters
        ----------
        acc0 : numpy.ndarray
            Initial loop state (:attr:`acc_size`).
        inputs : numpy.ndarray
            (ticks, :data:`INPUT_SIZE`) per-tick inputs: sensor noise (6), set-point
            (d_B,des [m], φ_B,des [rad]), z_H [m] and dz_H/dt [m/s] at the tick's
            start and end, the set-point's rate [m/s, rad/s], its mean horizontal
            velocity over the coming hand period (v_x, v_y) [m/s]. A last partial chunk
            is padded with the last row.
        config : numpy.ndarray
            The constant inputs (:meth:`config_vector`).
        stop : callable, optional
            ``stop(rows, tick0)`` as above, called after every chunk; ``tick0`` is
            the index of the chunk's first tick.
        progress : callable, optional
            Called after every chunk with the number of ticks done.
        kicks : dict, optional
            Tick index → a change added to the loop state before that tick
            (a push on the ball: its velocity entries); each index a multiple
            of :attr:`chunk`.

        Returns
        -------
        acc : numpy.ndarray
            The loop state after the last chunk evaluated (whole chunks: it can lie
            past the last tick of the log).
        rows : numpy.ndarray
            (ticks done, :data:`LOG_SIZE`) log rows, up to and including a stop.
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
        padded = np.zeros((chunks * self.chunk, INPUT_SIZE))
        padded[:n] = inputs
        if n < padded.shape[0]:
            padded[n:] = inputs[-1]
        rows = np.empty((chunks * self.chunk, LOG_SIZE))
        acc = np.asarray(acc0, dtype=float)
        ended = None
        done = 0
        for c in range(chunks):
            if c * self.chunk in kicks:
                acc = acc + np.asarray(kicks[c * self.chunk], dtype=float)
            # (chunk, INPUT_SIZE) in C order is CasADi's column-major matrix.
            fn.inputs[0][:] = acc
            fn.inputs[1][:] = padded[c * self.chunk:(c + 1) * self.chunk].ravel()
            fn.inputs[2][:] = config
            acc_out, log = fn()
            acc = acc_out.copy()
            rows[c * self.chunk:(c + 1) * self.chunk] = log.reshape(self.chunk, LOG_SIZE)
            done = min((c + 1) * self.chunk, n)
            if progress is not None:
                progress(done)
            if stop is not None:
                ended = stop(rows[c * self.chunk:done], c * self.chunk)
                if ended is not None:
                    done = ended[0] + 1
                    break
        return acc, rows[:done], ended
