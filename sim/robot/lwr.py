"""The full robot of a parameter set: joint parameters, impedance gains, the
arm's posture for a hand pose and its state at rest (docs/model.rst, "The robot").

Everything here is numeric set-up done once per run; the robot's tick is
:class:`sim.robot.lwr_robot.LwrRobot`, the laws :mod:`sim.robot.joints`,
:mod:`controllers.impedance` and :mod:`controllers.load_compensation`.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.optimize import least_squares

from controllers.hand_pose import euler_rotation
from controllers.impedance import ImpedanceGains, cartesian_damping, centre_jacobian
from controllers.lateral import polar_position
from sim.parameters import ParameterSet
from sim.robot.arm import JOINTS, ArmModel, arm_model
from sim.robot.joints import ARM_STATE_SIZE, JointParameters

__all__ = ["TASK_FILE", "task_parameters", "compliance_centre", "joint_parameters",
           "motor_torque_limits", "controller_stiffness", "impedance_gains", "cartesian_inertia", "inverse_kinematics",
           "ArmStart", "arm_start", "IKError", "static_hand_load",
           "VerticalImpedance", "vertical_impedance", "stroke_effective_masses",
           "regulation_hand"]

#: The shipped task the LWR 4 can dribble: a sine within its torques and
#: integral lateral gains (its comments say why).
TASK_FILE = Path(__file__).with_name("lwr_task.toml")

#: Joint classes of the ``robot.*`` joint parameters: shoulder, elbow, wrist.
_CLASSES = (0, 0, 1, 1, 1, 2, 2)


def motor_torque_limits(params: ParameterSet) -> np.ndarray:
    """τ_m,max (n,), the motors' bound per joint, link side, from its drive
    class (``robot.motor_torque_limit_*``) [N·m].

    Parameters
    ----------
    params : the parameter set.
    """
    r = params.robot
    return _per_joint(r.motor_torque_limit_shoulder, r.motor_torque_limit_elbow,
                      r.motor_torque_limit_wrist)


class IKError(RuntimeError):
    """No joint configuration within the limits puts the hand at the pose asked for."""


def _per_joint(shoulder: float, elbow: float, wrist: float) -> np.ndarray:
    values = (shoulder, elbow, wrist)
    return np.array([values[c] for c in _CLASSES], dtype=float)


def task_parameters(params: ParameterSet, trajectory: bool = True) -> ParameterSet:
    """``params`` with the keys of :data:`TASK_FILE` over it.

    Parameters
    ----------
    params : the parameter set to start from.
    trajectory : also take the file's ``trajectory.*`` keys (False keeps
        the trajectory of ``params``, e.g. an optimum's, and takes the rest).
    """
    with TASK_FILE.open("rb") as f:
        tree = tomllib.load(f)
    keys = {f"{group}.{key}": value for group, values in tree.items()
            for key, value in values.items() if trajectory or group != "trajectory"}
    return params.replace(**keys)


def compliance_centre(params: ParameterSet, along: float) -> tuple[float, float, float]:
    """Where the impedance acts (``impedance.compliance_centre``), in {H}'s
    axes [m]: the ball's nominal contact point on the finger plane, ``along``
    the finger from the {EE} origin and δ1 below it, or the origin itself.

    Parameters
    ----------
    params : the parameter set (``impedance.compliance_centre``, ``hand.plane_offset``).
    along : the contact's distance along the finger [m] (l in ``vertical``,
        Δ with the lateral laws).
    """
    if params.impedance.compliance_centre == "contact":
        return (0.0, float(along), -params.hand.plane_offset)
    return (0.0, 0.0, 0.0)


def joint_parameters(params: ParameterSet) -> JointParameters:
    """The plant's joint parameters (n = 7 each) from the ``robot.*`` joint keys.

    Parameters
    ----------
    params : the parameter set.
    """
    r = params.robot
    stiffness = _per_joint(r.joint_stiffness_shoulder, r.joint_stiffness_elbow,
                           r.joint_stiffness_wrist)
    ratio = np.full(JOINTS, r.gear_ratio)
    ratio[4] = r.gear_ratio_joint5
    rotor = _per_joint(r.rotor_inertia_shoulder, r.rotor_inertia_elbow, r.rotor_inertia_wrist)
    return JointParameters(stiffness, r.joint_damping_time * stiffness, ratio ** 2 * rotor,
                           np.full(JOINTS, r.motor_viscous_friction),
                           np.full(JOINTS, r.motor_coulomb_friction))


def controller_stiffness(params: ParameterSet) -> np.ndarray:
    """K̂_J, the joint stiffness the controller and the load observer assume (n,) [N·m/rad].

    Parameters
    ----------
    params : the parameter set (``robot.joint_stiffness_model_scale``).
    """
    return joint_parameters(params).stiffness * params.robot.joint_stiffness_model_scale


def cartesian_inertia(arm: ArmModel, q: np.ndarray, base_height: float,
                      gravity: float, centre=None) -> np.ndarray:
    """Λ(q) = (J·M⁻¹·Jᵀ)⁻¹, the hand's Cartesian inertia (6×6) [kg, kg·m²]
    at a point c fixed in the hand (J that of the point).

    Parameters
    ----------
    arm : the rigid-body model.
    q : (n,) joint positions [rad].
    base_height : h_0 [m].
    gravity : g [m/s²] (not used by Λ; passed to the dynamics function).
    centre : (3,) c in {H}'s axes [m] (default: the {EE} origin).
    """
    mass, _ = arm.functions["dynamics"](q, np.zeros(JOINTS), base_height, gravity)
    _, rotation, jac = arm.functions["kinematics"](q, base_height)
    mass, jac = np.array(mass), np.array(jac)
    if centre is not None:
        lever = np.array(rotation) @ np.asarray(centre, dtype=float)
        jac = np.array(centre_jacobian(ca.DM(jac), ca.DM(lever)))
    return np.linalg.inv(jac @ np.linalg.solve(mass, jac.T))


def impedance_gains(params: ParameterSet, design_posture: np.ndarray,
                    arm: ArmModel | None = None, centre=None) -> ImpedanceGains:
    """The impedance gains of ``impedance.*``, D_x designed at ``design_posture``.

    Parameters
    ----------
    params : the parameter set.
    design_posture : (n,) the joint positions at which Λ is taken for D_x [rad].
    arm : the rigid-body model (default: the shipped LWR 4).
    centre : (3,) the compliance centre c in {H}'s axes [m], where Λ is taken
        (default: the {EE} origin).
    """
    arm = arm or arm_model()
    imp = params.impedance
    k = np.array([imp.translational_stiffness] * 3 + [imp.rotational_stiffness] * 3)
    inertia = cartesian_inertia(arm, design_posture, params.robot.base_height, params.gravity,
                                centre)
    d = cartesian_damping(k, inertia, imp.damping_ratio)
    return ImpedanceGains(k, d, imp.feedforward_share, imp.nullspace_stiffness,
                          imp.nullspace_damping, imp.inertia_share, imp.torque_damping)


def regulation_hand(params: ParameterSet) -> np.ndarray:
    """The hand above the set-point at the trajectory's offset, at rest: (12,)
    hand coordinates and rates, as ``regulation`` starts it (level, ψ = φ_B,des).

    Parameters
    ----------
    params : the parameter set (``lateral.distance``, ``lateral.azimuth``,
        ``trajectory.offset``, the hand's offsets).
    """
    hand = np.zeros(12)
    d = params.lateral.distance - params.hand.finger_middle_offset
    hand[0:2] = polar_position(d, params.lateral.azimuth)
    hand[2] = params.trajectory.offset + params.hand.plane_offset
    hand[3] = params.lateral.azimuth
    return hand


def _pose_residual(arm: ArmModel, q, position, rotation, base_height):
    """Position error and R − R_d (12,), with its Jacobian (the full matrix
    difference: a rotation vector from ½·Σ R_d,i × R_i vanishes at half turns)."""
    p, r, jac = arm.functions["kinematics"](q, base_height)
    r, jac = np.array(r), np.array(jac)
    err = np.concatenate([np.array(p).ravel() - position, (r - rotation).ravel()])
    d_rot = np.stack([(np.array(ca.skew(jac[3:6, j])) @ r).ravel() for j in range(jac.shape[1])],
                     axis=1)
    return err, np.vstack([jac[0:3], d_rot])


#: Postures the inverse kinematics starts from, in the plane of joint 1
#: (q3 = q5 = 0): shoulder a, elbow b and wrist c = b − a, which keeps the
#: hand level (at q = 0 the arm hangs straight down, the hand pointing down).
#: Upper arm near horizontal (elbow up) or near vertical (elbow out); the
#: flange turned by ±π/2 (q7) to lay the fingers in that plane.
_POSTURES = tuple(np.array([0.0, a, 0.0, b, 0.0, b - a, w])
                  for a, b in ((-1.5, -1.35), (1.5, 1.35), (0.25, -1.35), (-0.25, 1.35))
                  for w in (-np.pi / 2, np.pi / 2))


@lru_cache(maxsize=64)
def _inverse_kinematics(position: tuple, rotation: tuple, base_height: float,
                        urdf: str) -> tuple:
    arm = arm_model() if urdf == str(arm_model().urdf) else ArmModel(urdf)
    position = np.array(position)
    rotation = np.array(rotation).reshape(3, 3)
    limits = arm.limits.position
    # The hand's azimuth seen from the base axis turns joint 1 (the base's
    # z-axis points down, so the angle changes sign).
    azimuth = -np.arctan2(-position[0], position[1])
    best, best_score = None, -np.inf
    for posture in _POSTURES:
        for turn in (-np.pi / 2, np.pi / 2):
            start = posture.copy()
            start[0] = np.arctan2(np.sin(azimuth + turn), np.cos(azimuth + turn))
            start = np.clip(start, -0.99 * limits, 0.99 * limits)
            scale = 1e-1 / limits

            def residual(q):
                err, _ = _pose_residual(arm, q, position, rotation, base_height)
                return np.concatenate([1e3 * err, scale * (q - start)])

            def jacobian(q):
                _, jac = _pose_residual(arm, q, position, rotation, base_height)
                return np.vstack([1e3 * jac, np.diag(scale)])

            sol = least_squares(residual, start, jac=jacobian, bounds=(-limits, limits),
                                xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=200)
            err, _ = _pose_residual(arm, sol.x, position, rotation, base_height)
            if np.max(np.abs(err)) > 1e-7:
                continue
            # Of a redundant arm's solutions, the one nearest its planar start,
            # as long as it keeps 10 % of every joint's range.
            score = -float(np.linalg.norm((sol.x - start) / limits))
            if np.any(np.abs(sol.x) > 0.9 * limits):
                score -= 10.0
            if score > best_score:
                best, best_score = sol.x, score
    if best is None:
        raise IKError(f"no joint configuration within the limits puts the hand at "
                      f"{np.round(position, 4).tolist()} m")
    return tuple(best)


def inverse_kinematics(position, rotation, base_height: float,
                       arm: ArmModel | None = None) -> np.ndarray:
    """Joint positions that put the hand frame {H} at a pose (cached).

    Parameters
    ----------
    position : (3,) p_E, the {EE} origin in the world frame [m].
    rotation : (3, 3) R, the hand's orientation.
    base_height : h_0 [m].
    arm : the rigid-body model (default: the shipped LWR 4).

    Raises
    ------
    IKError
        When the pose is out of reach within the joint limits.
    """
    arm = arm or arm_model()
    key_p = tuple(np.round(np.asarray(position, float), 12))
    key_r = tuple(np.round(np.asarray(rotation, float).ravel(), 12))
    return np.array(_inverse_kinematics(key_p, key_r, float(base_height), str(arm.urdf)))


@dataclass(frozen=True)
class ArmStart:
    """The arm at the start of a run."""

    state: np.ndarray
    """(4n,) x = (q, q̇, θ, θ̇) [rad, rad/s]."""
    posture: np.ndarray
    """(n,) q_ref, the null-space posture (the initial q) [rad]."""
    joint_torque: np.ndarray
    """(n,) τ_J at the start [N·m]."""


def arm_start(params: ParameterSet, hand: np.ndarray, acceleration: np.ndarray | None = None,
                arm: ArmModel | None = None) -> ArmStart:
    """The arm holding the hand at the pose of six hand coordinates, moving with
    their rates and accelerating as asked, its joints deflected by the torques
    that takes: q from the inverse kinematics, q̇ = J⁺·ẋ, q̈ = J⁺·(ẍ − J̇·q̇),
    τ_J = M·q̈ + n(q, q̇), θ = q + K_J⁻¹·τ_J and θ̇ = q̇ (at rest: θ = q + K_J⁻¹·g(q)).
    A run that starts moving then starts without a jolt.

    Parameters
    ----------
    params : the parameter set.
    hand : (12,) the hand coordinates (x, y, z [m], ψ, θ1, θ2 [rad]) and their rates.
    acceleration : (6,) the {EE} origin's linear and the hand's angular
        acceleration, world frame [m/s², rad/s²] (default: zero).
    arm : the rigid-body model (default: the shipped LWR 4).
    """
    from controllers.hand_pose import euler_angular_velocity

    arm = arm or arm_model()
    h0, g = params.robot.base_height, params.gravity
    rotation = np.array(euler_rotation(*hand[3:6]), dtype=float)
    q = inverse_kinematics(hand[0:3], rotation, h0, arm)
    _, _, jac = arm.functions["kinematics"](q, h0)
    pinv = np.linalg.pinv(np.array(jac))
    omega = np.array(euler_angular_velocity(hand[3], hand[4], hand[9:12]), dtype=float).ravel()
    dq = pinv @ np.concatenate([hand[6:9], omega])
    bias_acc = np.array(arm.functions["acceleration_bias"](q, dq, h0)).ravel()
    wanted = np.zeros(6) if acceleration is None else np.asarray(acceleration, dtype=float)
    ddq = pinv @ (wanted - bias_acc)
    mass, bias = arm.functions["dynamics"](q, dq, h0, g)
    torque = np.array(mass) @ ddq + np.array(bias).ravel()
    joints = joint_parameters(params)
    theta = q + torque / joints.stiffness
    state = np.zeros(ARM_STATE_SIZE)
    state[0:7], state[7:14], state[14:21], state[21:28] = q, dq, theta, dq
    return ArmStart(state, q, torque)


def static_hand_load(params: ParameterSet, hand: np.ndarray, arm: ArmModel | None = None) -> np.ndarray:
    """The hand's weight on the wrist sensor at rest, at the {EE} origin in {H} (6) [N, N·m].

    Parameters
    ----------
    params : the parameter set (``gravity``).
    hand : the six hand coordinates (x, y, z [m], ψ, θ1, θ2 [rad]) (more entries are ignored).
    arm : the rigid-body model (default: the shipped LWR 4).
    """
    from controllers.load_compensation import hand_load_wrench

    body = (arm or arm_model()).hand
    rotation = np.array(euler_rotation(*hand[3:6]), dtype=float)
    load = hand_load_wrench(np.zeros(6), np.zeros(3), rotation, body.mass, body.centre,
                            body.inertia, params.gravity)
    return np.array(load, dtype=float).ravel()


@dataclass(frozen=True)
class VerticalImpedance:
    """The arm's hand along the vertical at the task pose, as the arm-aware
    1-DoF model sees it (hand model ``"arm"`` of :class:`sim.VerticalModel`):
    ``Λ_z·ë + D_z·ė + K_z·e = F`` for the deflection e = z_H − z_c under the
    finger force F, the commanded motion fed forward exactly.

    Λ_z is the mobility's inverse, 1/(J_z·M_θ⁻¹·J_zᵀ) with M_θ = M + b·B
    (the links and the motors' apparent inertia b·B behind the torque loop)
    and J_z the vertical row of the compliance centre's Jacobian: the mass a
    vertical force meets when the other five directions, held by their own
    springs of a few hertz, are free over a contact of some 40 ms. With those
    directions held rigid it would be Λ_zz, :attr:`held_mass` (the other end
    of the assumption, reported beside it). Left out: the joints'
    compliance (their modes lie at 12-214 Hz, above the contact's 11 Hz), the
    motors' friction, the change of Λ along the stroke
    (:func:`stroke_effective_masses`) and the 1 kHz sampling.
    """

    effective_mass: float
    """Λ_z [kg]."""
    stiffness: float
    """K_z, the impedance's vertical stiffness (``impedance.translational_stiffness``) [N/m]."""
    damping: float
    """D_z, the vertical entry of D_x as the controller designs it [N·s/m]."""
    held_mass: float
    """Λ_zz of the 6×6 Cartesian inertia (the other directions held) [kg]."""
    posture: np.ndarray
    """(n,) the set-point's joint positions, where Λ_z and D_x are taken [rad]."""

    @property
    def damping_ratio(self) -> float:
        """ζ_z = D_z/(2·√(K_z·Λ_z)) [-]."""
        return float(self.damping / (2 * np.sqrt(self.stiffness * self.effective_mass)))

    @property
    def natural_frequency(self) -> float:
        """ω_z = √(K_z/Λ_z) [rad/s]."""
        return float(np.sqrt(self.stiffness / self.effective_mass))

    def values(self) -> np.ndarray:
        """(Λ_z, K_z, D_z), the order of :data:`sim.vertical.steps.ARM_KEYS`."""
        return np.array([self.effective_mass, self.stiffness, self.damping])


def _vertical_mobility(arm: ArmModel, q, params: ParameterSet, centre) -> tuple[float, np.ndarray]:
    """(J_z·M_θ⁻¹·J_zᵀ, Λ_θ) at q: the vertical mobility and the 6×6 inertia
    with M_θ = M + b·B at the compliance centre."""
    h0, g = params.robot.base_height, params.gravity
    mass, _ = arm.functions["dynamics"](q, np.zeros(JOINTS), h0, g)
    _, rotation, jac = arm.functions["kinematics"](q, h0)
    lever = np.array(rotation) @ np.asarray(centre, dtype=float)
    jac = np.array(centre_jacobian(ca.DM(np.array(jac)), ca.DM(lever)))
    m_theta = np.array(mass) + np.diag(params.impedance.inertia_share
                                       * joint_parameters(params).motor_inertia)
    mobility = jac @ np.linalg.solve(m_theta, jac.T)
    return float(mobility[2, 2]), np.linalg.inv(mobility)


def vertical_impedance(params: ParameterSet, arm: ArmModel | None = None) -> VerticalImpedance:
    """The arm's hand at the task pose along the vertical (see :class:`VerticalImpedance`).

    The task pose is the set-point's (``regulation``'s start: the hand level
    above ``lateral.*`` at ``trajectory.offset``), the compliance centre that
    of ``impedance.compliance_centre`` at the contact distance l.

    Parameters
    ----------
    params : the parameter set.
    arm : the rigid-body model (default: the shipped LWR 4).

    Raises
    ------
    sim.ParameterError
        Naming ``trajectory.offset`` when the arm does not reach the set-point.
    """
    from sim.parameters import ParameterError

    arm = arm or arm_model()
    h0 = params.robot.base_height
    hand = regulation_hand(params)
    rotation = np.array(euler_rotation(*hand[3:6]), dtype=float)
    try:
        posture = inverse_kinematics(hand[0:3], rotation, h0, arm)
    except IKError as exc:
        raise ParameterError("trajectory.offset",
                             f"the arm does not reach the set-point: {exc}") from None
    centre = compliance_centre(params, params.hand.contact_distance)
    gains = impedance_gains(params, posture, arm, centre)
    mobility, inertia = _vertical_mobility(arm, posture, params, centre)
    return VerticalImpedance(1.0 / mobility, float(gains.stiffness[2]),
                             float(gains.damping[2, 2]), float(inertia[2, 2]), posture)


def stroke_effective_masses(params: ParameterSet,
                            arm: ArmModel | None = None) -> tuple[float | None, float | None]:
    """Λ_z (as :func:`vertical_impedance` takes it) at the stroke's lowest and
    highest command, z_c = offset ∓ amplitude: how much the mass the contact
    meets changes along the stroke (None where the arm does not reach it) [kg].

    Apart from :func:`vertical_impedance`, which every model build calls: two
    more inverse kinematics per amplitude made tuning a sine's amplitude on
    the arm-aware model take minutes (measured).

    Parameters
    ----------
    params : the parameter set.
    arm : the rigid-body model (default: the shipped LWR 4).
    """
    arm = arm or arm_model()
    h0 = params.robot.base_height
    hand = regulation_hand(params)
    rotation = np.array(euler_rotation(*hand[3:6]), dtype=float)
    centre = compliance_centre(params, params.hand.contact_distance)
    masses = []
    for sign in (-1.0, 1.0):
        target = hand[0:3].copy()
        target[2] += sign * params.trajectory.amplitude
        try:
            q = inverse_kinematics(target, rotation, h0, arm)
            masses.append(1.0 / _vertical_mobility(arm, q, params, centre)[0])
        except IKError:
            masses.append(None)
    return masses[0], masses[1]
