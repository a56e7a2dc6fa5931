"""Cartesian impedance control of the flexible-joint arm (paper eq. 26,
docs/model.rst, "The robot"), with an inner joint-torque loop.

Outer law, on the motor side (so that the loop stays passive, as in the DLR
controllers): the link positions that the motor positions θ hold at rest,
q̄ = θ − K_J⁻¹·g(θ), give the hand's pose x(q̄) and Jacobian J(q̄), and::

    u = −J(q̄)ᵀ·(K_x·x̃ + D_x·(J(q̄)·θ̇ − ẋ_d)) + ĝ + τ_ff + τ_null

with x̃ the pose error (position, and the rotation vector from the command
to the hand), ĝ = g(q̄) the gravity compensation from motor positions, and
ẋ_d the commanded hand velocity (the velocity feed-forward). Two terms are
not in eq. 26:

* τ_ff = β·(Jᵀ·Λ·(ẍ_d − J̇·θ̇) + C·θ̇), the commanded acceleration fed through the
  Cartesian inertia Λ = (J·M_θ⁻¹·Jᵀ)⁻¹ of links and motors, M_θ = M + B_θ
  (the motors turn with the links), with the Coriolis and centrifugal
  torques C(q̄, θ̇)·θ̇: the dribbling stroke needs up to
  77 m/s², and a 1500 N/m spring on the hand's few kilograms (natural
  frequency some 3 Hz) could not follow a 2.5 Hz stroke without it.
  β (``impedance.feedforward_share``) = 0 gives the paper's law;
* τ_null = (I − Jᵀ·Λ·J·M_θ⁻¹)·(−k_n·(q̄ − q_ref) − d_n·θ̇): the redundant
  arm's seventh degree of freedom held near its initial posture, without
  disturbing the hand (dynamically consistent projection).

Inner loop (Albu-Schäffer, Ott, Hirzinger 2007): joint-torque feedback
scales the apparent motor inertia from B to B_θ = b·B and damps the joint
springs::

    τ_m = u/b + (1 − 1/b)·τ_J − D_τ·τ̇_J

so that the motor side becomes B_θ·θ̈ + τ_J = u (without friction and
D_τ): u is the joint torque the law asks for (with b·B·θ̈ on top while the
motors accelerate). Two limits act, each where the hardware has it:

* the rated joint torques bound τ_J, which the joints' torque sensors
  measure (the KUKA data, the URDF's ``effort``): u is limited to them before
  the torque loop turns it into τ_m (the DLR controllers limit the desired
  joint torque the same way). Where the commanded motion is what asks too
  much, the feed-forward τ_ff of *every* joint is first scaled by the one
  share s that brings the worst joint to its rating, u = u_fb + s·τ_ff:
  the stroke is slowed as a whole and the hand lags along it, where a clip
  of each joint on its own would change the direction of the hand's motion
  and turn the hand (the paper's stroke asks joint 4 for 1.14 times its
  rating; clipped alone, the hand tilts by some 10 mrad as the ball lands
  and the ball drifts off the fingers in ``vertical``);
* the motors' own bound (their peak torque through the gears, link side)
  clips τ_m: the motor also accelerates its rotor B, so τ_m = τ_J + B·θ̈
  exceeds τ_J by the rotor's share while the joint accelerates.

Both limitings are returned, to be reported.

Written with CasADi operations; the arm's rigid-body expressions come from
an ``arm`` object with ``mass_matrix``, ``bias_torques``,
``gravity_torques``, ``kinematics`` and ``jacobian_rate_product`` (the
plant's :class:`sim.robot.arm.ArmModel`: the controller knows the arm
exactly, apart from what the measurements leave out).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from controllers.ports import Layout

__all__ = ["ImpedanceGains", "GAINS", "orientation_error", "static_link_positions",
           "cartesian_damping", "centre_jacobian", "link_torque_functions", "impedance_torque"]


#: The gains' vector (:meth:`ImpedanceGains.vector`), one field per gain; K_x
#: the diagonal, D_x column-major.
GAINS = Layout("impedance gains", [
    ("stiffness", 6), ("damping", 36), ("feedforward_share", 1), ("nullspace_stiffness", 1),
    ("nullspace_damping", 1), ("inertia_share", 1), ("torque_damping", 1)])


@dataclass(frozen=True)
class ImpedanceGains:
    """The impedance law's gains (numbers; :meth:`vector` feeds the graph)."""

    stiffness: np.ndarray
    """(6,) K_x, diagonal Cartesian stiffness [N/m ×3, N·m/rad ×3]."""
    damping: np.ndarray
    """(6, 6) D_x, Cartesian damping [N·s/m, N·m·s/rad], from the damping ratio."""
    feedforward_share: float
    """β, share of the commanded acceleration fed forward [-]."""
    nullspace_stiffness: float
    """k_n, posture stiffness in the null space [N·m/rad]."""
    nullspace_damping: float
    """d_n, posture damping [N·m·s/rad]."""
    inertia_share: float
    """b = B_θ/B, the motor inertia the torque loop leaves [-]."""
    torque_damping: float
    """D_τ, joint-torque rate feedback [s]."""

    def vector(self) -> np.ndarray:
        """The gains as one vector of the layout :data:`GAINS` (47 values)."""
        return GAINS.pack(stiffness=self.stiffness, damping=self.damping.ravel(order="F"),
                          feedforward_share=self.feedforward_share,
                          nullspace_stiffness=self.nullspace_stiffness,
                          nullspace_damping=self.nullspace_damping,
                          inertia_share=self.inertia_share, torque_damping=self.torque_damping)

    @staticmethod
    def split(vector):
        """(K_x, D_x, β, k_n, d_n, b, D_τ) from a vector of the layout :data:`GAINS`.

        Parameters
        ----------
        vector : the (47,) vector, numbers or CasADi expression.
        """
        g = GAINS.split(vector)
        return (g["stiffness"], ca.reshape(g["damping"], 6, 6), g["feedforward_share"],
                g["nullspace_stiffness"], g["nullspace_damping"], g["inertia_share"],
                g["torque_damping"])


def orientation_error(rotation, commanded):
    """δ = ½·Σᵢ R_d,i × R_i, the rotation vector that turns the commanded
    orientation into the actual one (exact to first order) [rad].

    Parameters
    ----------
    rotation : R, the hand's orientation (3×3, columns the hand axes).
    commanded : R_d, the commanded orientation (3×3).
    """
    return 0.5 * sum(ca.cross(commanded[:, i], rotation[:, i]) for i in range(3))


def static_link_positions(arm, theta, stiffness, base_height, gravity):
    """q̄ = θ − K_J⁻¹·g(θ − K_J⁻¹·g(θ)): the link positions that motor
    positions θ hold against gravity at rest (two fixed-point steps; the
    joints bend by some mrad, so the next step changes q̄ by less than 1e-5 rad).

    Parameters
    ----------
    arm : the rigid-body model (``gravity_torques``).
    theta : (n,) motor positions, link side [rad].
    stiffness : K_J (n,) [N·m/rad].
    base_height : h_0 [m].
    gravity : g [m/s²].

    Returns
    -------
    q̄ (n,) [rad] and ĝ = g(q̄) (n,) [N·m].
    """
    first = theta - arm.gravity_torques(theta, base_height, gravity) / stiffness
    g_hat = arm.gravity_torques(first, base_height, gravity)
    return theta - g_hat / stiffness, g_hat


def cartesian_damping(stiffness: np.ndarray, inertia: np.ndarray, ratio: float) -> np.ndarray:
    """D_x = Λ^½·ζ·K_x^½ + K_x^½·ζ·Λ^½, the factorisation design (Albu-Schäffer
    et al. 2003): each mode of the Cartesian mass-spring system Λ, K_x gets
    the damping ratio ζ.

    Parameters
    ----------
    stiffness : (6,) K_x [N/m, N·m/rad].
    inertia : (6, 6) Λ, the Cartesian inertia at the design pose [kg, kg·m²].
    ratio : ζ [-].
    """
    from scipy.linalg import sqrtm

    root_inertia = np.real(sqrtm(0.5 * (inertia + inertia.T)))
    root_k = np.diag(np.sqrt(stiffness))
    return ratio * (root_inertia @ root_k + root_k @ root_inertia)


def centre_jacobian(jacobian, lever):
    """J_c = [J_v − [r]×·J_ω; J_ω], the Jacobian of the point r away from
    the frame whose Jacobian is J (world axes).

    Parameters
    ----------
    jacobian : (6, n) J, [linear; angular] velocity per joint rate.
    lever : (3,) r, from the frame's origin to the point, world axes [m].
    """
    return ca.vertcat(jacobian[0:3, :] - ca.mtimes(ca.skew(lever), jacobian[3:6, :]),
                      jacobian[3:6, :])


def link_torque_functions(arm):
    """The commanded motion's joint torques and their time derivative, as
    CasADi functions (their own symbols, so that the derivative is exact).

    ``motion(q, q̇, ẍ_d, b·B, h_0)`` → (τ_dyn, q̈_d, J̄, Λ, M, J): the joint
    accelerations q̈_d = J̄·(ẍ_d − J̇·q̇) that give the hand the acceleration
    ẍ_d through the dynamically consistent inverse J̄ = M_θ⁻¹·Jᵀ·Λ, with
    M_θ = M + b·B and Λ = (J·M_θ⁻¹·Jᵀ)⁻¹, and the torques the links need for
    them, τ_dyn = M·q̈_d + C(q, q̇)·q̇ (gravity apart).

    ``rate(q, q̇, ẍ_d, b·B, h_0, q̈, x⃛_d)`` → dτ_dyn/dt along q̇, q̈ and x⃛_d.

    Parameters
    ----------
    arm : the rigid-body model (see the module's text).
    """
    n = arm.limits.torque.size
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    acc, jerk = ca.SX.sym("acc", 6), ca.SX.sym("jerk", 6)
    rotor, h0 = ca.SX.sym("rotor", n), ca.SX.sym("h0")
    link_mass = arm.mass_matrix(q, h0)
    jac = arm.kinematics(q, h0).jacobian
    inverse_mass_jt = ca.solve(link_mass + ca.diag(rotor), jac.T)
    inertia = ca.solve(ca.mtimes(jac, inverse_mass_jt), ca.SX.eye(6))
    inverse_jac = ca.mtimes(inverse_mass_jt, inertia)
    ddq_d = ca.mtimes(inverse_jac, acc - arm.jacobian_rate_product(q, dq, h0))
    tau = ca.mtimes(link_mass, ddq_d) + arm.bias_torques(q, dq, h0, 0)
    tau_rate = ca.jtimes(tau, ca.vertcat(q, dq, acc), ca.vertcat(dq, ddq, jerk))
    motion = ca.Function("commanded_motion", [q, dq, acc, rotor, h0],
                         [tau, ddq_d, inverse_jac, inertia, link_mass, jac])
    rate = ca.Function("commanded_torque_rate", [q, dq, acc, rotor, h0, ddq, jerk], [tau_rate])
    return motion, rate


def impedance_torque(arm, measured, command, gains_vector, joint_stiffness, motor_inertia,
                     posture, joint_torque_limit, motor_torque_limit, base_height, gravity,
                     centre=None, friction=None):
    """The motor torques of one control tick.

    Parameters
    ----------
    arm : the rigid-body model (see the module's text).
    measured : dict of (n,) ``theta``, ``dtheta`` (motor encoders, link side
        [rad, rad/s]), ``tau_j``, ``dtau_j`` (joint torque sensors [N·m, N·m/s]).
    command : dict: ``position`` p_d (3,) [m], ``rotation`` R_d (3×3),
        ``velocity`` (6,) ẋ_d [m/s, rad/s], ``acceleration`` (6,) ẍ_d
        [m/s², rad/s²]; optional ``jerk`` x⃛_d and ``snap`` x⃜_d (6,)
        [m/s³, rad/s³; m/s⁴, rad/s⁴] (default zero) for the joints' deflection
        rates.
    gains_vector : :meth:`ImpedanceGains.vector`.
    joint_stiffness : K_J (n,) [N·m/rad] (the controller's model of it).
    motor_inertia : B (n,) [kg·m²], the rotor inertias through the gears; the
        torque loop leaves b·B of it, which the feed-forward accelerates with
        the links (the inertia M + b·B).
    posture : q_ref (n,) [rad], the null-space posture.
    joint_torque_limit : (n,) τ_J,max, the rated joint torques that bound the
        commanded joint torque u [N·m].
    motor_torque_limit : (n,) τ_m,max, the motors' bound on |τ_m|, link side [N·m].
    base_height : h_0 [m].
    gravity : g [m/s²].
    centre : (3,) c, the compliance centre in {H}'s axes [m] (default: the
        {EE} origin): the stiffness and damping act on the pose of the point
        p_E + R·c, the command carried there rigidly.
    friction : callable θ̇ → τ_f (n,) [N·m], the controller's model of the
        motor friction, compensated at the commanded motor rates (default: none).

    Returns
    -------
    dict of (n,) [N·m] unless said: ``joint_torque_demand`` u, the law's
    joint torque before its limit; ``feedforward`` τ_ff, its feed-forward
    share; ``feedforward_scale`` s ∈ [0, 1] (a number), the share of τ_ff
    that brings the worst joint to its rating (1 when none is over);
    ``joint_torque_command`` u − (1 − s)·τ_ff limited to ±τ_J,max; ``demand`` τ_m before its clip (from the limited u);
    ``motor_torque`` τ_m clipped to ±τ_m,max; ``pose_error`` x̃ (6,) [m, rad],
    ``link_positions`` q̂ [rad], ``gravity`` ĝ.
    """
    k, d, share, k_null, d_null, b, d_tau = ImpedanceGains.split(gains_vector)
    theta, dtheta = measured["theta"], measured["dtheta"]
    n = theta.shape[0]
    q_bar, _ = static_link_positions(arm, theta, joint_stiffness, base_height, gravity)
    zeros = ca.DM.zeros(6)
    jerk, snap = command.get("jerk", zeros), command.get("snap", zeros)
    motion, rate = link_torque_functions(arm)
    rotor = b * motor_inertia
    tau_dyn, ddq_d, inverse_jac, cartesian_inertia, link_mass, jac_bar = motion(
        q_bar, dtheta, command["acceleration"], rotor, base_height)
    tau_rate = rate(q_bar, dtheta, command["acceleration"], rotor, base_height, ddq_d, jerk)
    # Flexible-joint feed-forward: to give the links the commanded motion the
    # springs must carry τ_J,d = τ_dyn + g, so the motors lead the links by
    # K_J⁻¹·τ_J,d. q̄ takes out the static share K_J⁻¹·g; the dynamic share δ
    # (several mrad at the shoulder in the stroke), its rate δ̇ and its
    # acceleration δ̈ (the last from the snap, M and J̄ held) are taken out
    # here, so that the law acts on where the links are, q̂ = q̄ − δ, moving at
    # θ̇ − δ̇, and the motors get the torque b·B·δ̈ to lead them.
    deflection = share * tau_dyn / joint_stiffness
    deflection_rate = share * tau_rate / joint_stiffness
    deflection_acc = share * ca.mtimes([link_mass, inverse_jac, snap]) / joint_stiffness
    q_hat = q_bar - deflection
    g_hat = arm.gravity_torques(q_hat, base_height, gravity)
    kin = arm.kinematics(q_hat, base_height)
    # The impedance at the compliance centre c (the feed-forward above is the
    # same at any point of the hand: J̄ carries the rigid motion).
    centre = ca.DM.zeros(3) if centre is None else centre
    lever = ca.mtimes(kin.rotation, centre)
    jac = centre_jacobian(kin.jacobian, lever)
    lever_d = ca.mtimes(command["rotation"], centre)
    omega_d = command["velocity"][3:6]
    velocity_d = ca.vertcat(command["velocity"][0:3] + ca.cross(omega_d, lever_d), omega_d)
    error = ca.vertcat(kin.position + lever - command["position"] - lever_d,
                       orientation_error(kin.rotation, command["rotation"]))
    rate_error = ca.mtimes(jac, dtheta - deflection_rate) - velocity_d
    wrench = -(k * error) - ca.mtimes(d, rate_error)
    # τ_ff = β·(M_θ·q̈_d + C·θ̇) = β·(Jᵀ·Λ·(ẍ_d − J̇·θ̇) + C·θ̇), and b·B·δ̈.
    feedforward = share * (ca.mtimes(ca.diag(rotor), ddq_d) + tau_dyn) + rotor * deflection_acc
    # Dynamically consistent null-space projector I − Jᵀ·Λ·J·M⁻¹ (= I − Jᵀ·J̄ᵀ).
    projector = ca.SX.eye(n) - ca.mtimes(jac_bar.T, inverse_jac.T)
    null = ca.mtimes(projector, -k_null * (q_hat - posture) - d_null * dtheta)
    rest = ca.mtimes(jac.T, wrench) + g_hat + null
    u = rest + feedforward
    # Where the commanded motion asks a joint for more than its rating, the
    # feed-forward of every joint is scaled by the one share s that brings
    # the worst joint to its rating: the commanded acceleration is slowed as
    # a whole (the hand lags along its stroke) instead of each joint being
    # clipped on its own, which turns the hand (a tilt under the ball).
    # Where the rest alone is over a rating, s = 0 and the clip below acts.
    over = ca.fabs(u) > joint_torque_limit
    safe_ff = ca.if_else(ca.fabs(feedforward) > 1e-9, feedforward, 1e-9)
    shares = ca.if_else(over, (ca.sign(feedforward) * joint_torque_limit - rest) / safe_ff, 1.0)
    scale = ca.fmax(0.0, ca.fmin(1.0, ca.mmin(shares)))
    # The joint torque the torque loop is asked for stays within the rated
    # torques; the loop then asks the motor for what that takes.
    u_limited = ca.fmin(ca.fmax(rest + scale * feedforward, -joint_torque_limit),
                        joint_torque_limit)
    demand = u_limited / b + (1 - 1 / b) * measured["tau_j"] - d_tau * measured["dtau_j"]
    if friction is not None:
        # The motors' friction at the commanded motor rates θ̇_d = J̄·ẋ_d + δ̇,
        # fed forward on the motor torque (the torque loop alone leaves b of it:
        # b·f_v·θ̇ of viscous friction on the wrist, against the 200 N·m/rad of
        # the rotational stiffness, tilts the hand by some mrad in the stroke).
        rate_d = ca.mtimes(inverse_jac, command["velocity"]) + deflection_rate
        demand = demand + friction(rate_d)
    torque = ca.fmin(ca.fmax(demand, -motor_torque_limit), motor_torque_limit)
    return {"joint_torque_demand": u, "joint_torque_command": u_limited,
            "motor_torque": torque, "demand": demand, "pose_error": error,
            "link_positions": q_hat, "gravity": g_hat, "feedforward": feedforward,
            "feedforward_scale": scale}
