"""The flexible joints (paper eq. 15-17, docs/model.rst, "The robot") and their
integration over one control tick.

Link side and motor side of each joint are coupled by a spring and a damper::

    M(q)·q̈ + C(q, q̇)·q̇ + g(q) = τ_J + τ_ext          (15)
    B·θ̈ + τ_J = τ_m − τ_f(θ̇)                          (16)
    τ_J = K_J·(θ − q) + D_J·(θ̇ − q̇)                   (17, with damping)

with τ_ext = Jᵀ·F_ext from the ball's contact wrench on the hand and the
motor friction τ_f = f_v·θ̇ + f_c·tanh(θ̇/ω_f). The arm state is
x = (q, q̇, θ, θ̇), 4n values.

Over one tick the motor torque τ_m and the contact wrench are held (the
controller's zero-order hold, and the ball's mean wrench over the previous
tick), and so are M(q) and n(q, q̇) = C·q̇ + g: the arm turns by at most a
few mrad in 1 ms, while the joint springs oscillate at up to 1342 rad/s
at the start pose (:func:`analysis.robot_control.joint_modes`). The spring-damper-motor system is integrated with RK4 on
``substeps`` substeps with M⁻¹ factored once per tick; the tests hold this
against Pinocchio's articulated-body dynamics integrated by LSODA with M and
n evaluated continuously.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from controllers.ports import Layout

__all__ = ["ARM_STATE", "ARM_STATE_SIZE", "ARM_SUBSTEPS", "FRICTION_SPEED", "JointParameters", "joint_torque",
           "motor_friction", "arm_derivatives", "arm_tick", "joint_sensors", "arm_step"]

#: The arm state x of n = 7 joints: link positions q and rates q̇, motor
#: positions θ and rates θ̇ (link side) [rad, rad/s].
ARM_STATE = Layout("arm state", [("q", 7), ("dq", 7), ("theta", 7), ("dtheta", 7)])
#: Its length, 4n.
ARM_STATE_SIZE = ARM_STATE.size
#: RK4 steps of the arm per control tick (0.25 ms at 1 kHz: the stiffest joint
#: mode, 1342 rad/s at the start pose, then turns by 0.34 rad per step).
ARM_SUBSTEPS = 4
#: ω_f, the rate below which Coulomb friction fades linearly (tanh) [rad/s]:
#: it keeps the law smooth for the integrator; 0.01 rad/s is 0.6 deg/s.
FRICTION_SPEED = 0.01


@dataclass(frozen=True)
class JointParameters:
    """The joints' dynamic parameters, each (n,), link-side units."""

    stiffness: np.ndarray
    """K_J, joint stiffness [N·m/rad]."""
    damping: np.ndarray
    """D_J, joint damping [N·m·s/rad]."""
    motor_inertia: np.ndarray
    """B = N²·I_rotor, the rotor inertia seen through the gear [kg·m²]."""
    viscous_friction: np.ndarray
    """f_v, viscous motor friction [N·m·s/rad]."""
    coulomb_friction: np.ndarray
    """f_c, Coulomb motor friction [N·m]."""

    def vector(self) -> np.ndarray:
        """The five arrays side by side (5n,), the order of :meth:`split`."""
        return np.concatenate([self.stiffness, self.damping, self.motor_inertia,
                               self.viscous_friction, self.coulomb_friction])

    @staticmethod
    def split(vector):
        """(K_J, D_J, B, f_v, f_c) from a vector of :meth:`vector`'s layout.

        Parameters
        ----------
        vector : (5n,) values or CasADi expression.
        """
        n = vector.shape[0] // 5
        return tuple(vector[k * n:(k + 1) * n] for k in range(5))


def joint_torque(q, dq, theta, dtheta, stiffness, damping):
    """τ_J = K_J·(θ − q) + D_J·(θ̇ − q̇), the torque the gear transmits [N·m].

    Parameters
    ----------
    q, dq : link positions [rad] and rates [rad/s].
    theta, dtheta : motor positions and rates, link side [rad, rad/s].
    stiffness, damping : K_J [N·m/rad], D_J [N·m·s/rad].
    """
    return stiffness * (theta - q) + damping * (dtheta - dq)


def motor_friction(dtheta, viscous, coulomb):
    """τ_f = f_v·θ̇ + f_c·tanh(θ̇/ω_f) [N·m].

    Parameters
    ----------
    dtheta : motor rates, link side [rad/s].
    viscous, coulomb : f_v [N·m·s/rad], f_c [N·m].
    """
    return viscous * dtheta + coulomb * ca.tanh(dtheta / FRICTION_SPEED)


def arm_derivatives(x, motor_torque, external_torque, inverse_mass, bias, joint_vector):
    """dx/dt of the arm state with M⁻¹ and n held (eq. 15-17).

    Parameters
    ----------
    x : (4n,) arm state (q, q̇, θ, θ̇).
    motor_torque : τ_m (n,) [N·m].
    external_torque : τ_ext = Jᵀ·F_ext (n,) [N·m].
    inverse_mass : M(q)⁻¹ (n×n) [1/(kg·m²)].
    bias : n(q, q̇) = C·q̇ + g (n,) [N·m].
    joint_vector : :meth:`JointParameters.vector` (5n,).
    """
    n = x.shape[0] // 4
    q, dq, theta, dtheta = x[0:n], x[n:2 * n], x[2 * n:3 * n], x[3 * n:]
    k, d, b, fv, fc = JointParameters.split(joint_vector)
    tau_j = joint_torque(q, dq, theta, dtheta, k, d)
    ddq = ca.mtimes(inverse_mass, tau_j + external_torque - bias)
    ddtheta = (motor_torque - tau_j - motor_friction(dtheta, fv, fc)) / b
    return ca.vertcat(dq, ddq, dtheta, ddtheta)


def arm_tick(x, motor_torque, external_torque, mass, bias, joint_vector, dt, substeps: int):
    """The arm state after one tick of length ``dt`` (RK4, ``substeps`` steps).

    Parameters
    ----------
    x : (4n,) arm state at the tick's start.
    motor_torque : τ_m, held over the tick (n,) [N·m].
    external_torque : τ_ext, held (n,) [N·m].
    mass : M(q) at the tick's start (n×n) [kg·m²].
    bias : n(q, q̇) at the tick's start (n,) [N·m].
    joint_vector : :meth:`JointParameters.vector` (5n,).
    dt : the tick [s].
    substeps : RK4 steps per tick.

    Returns
    -------
    (4n,) arm state at the tick's end.
    """
    n = x.shape[0] // 4
    inverse_mass = ca.solve(mass, ca.SX.eye(n))

    def f(state):
        return arm_derivatives(state, motor_torque, external_torque, inverse_mass, bias,
                               joint_vector)

    h = dt / substeps
    for _ in range(substeps):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def joint_sensors(x, stiffness, damping):
    """What the arm's own sensors read (exactly: encoders on the motors and
    torque sensors in the joints): θ, θ̇, τ_J and τ̇_J ≈ K_J·(θ̇ − q̇) (the
    damper's rate left out), as a dict of (n,) expressions.

    Parameters
    ----------
    x : (4n,) arm state (q, q̇, θ, θ̇).
    stiffness, damping : K_J [N·m/rad], D_J [N·m·s/rad] (n,).
    """
    n = x.shape[0] // 4
    q, dq, theta, dtheta = x[0:n], x[n:2 * n], x[2 * n:3 * n], x[3 * n:]
    return {"theta": theta, "dtheta": dtheta,
            "tau_j": joint_torque(q, dq, theta, dtheta, stiffness, damping),
            "dtau_j": stiffness * (dtheta - dq)}


def arm_step(arm, x, motor_torque, external_torque, joint_vector, base_height, gravity, dt):
    """The arm over one control tick: M(q) and n(q, q̇) of the rigid-body model
    at the tick's start, then :func:`arm_tick` on :data:`ARM_SUBSTEPS` substeps.

    Parameters
    ----------
    arm : the rigid-body model (:class:`sim.robot.arm.ArmModel`).
    x : (4n,) arm state at the tick's start.
    motor_torque, external_torque : τ_m and τ_ext, held over the tick (n,) [N·m].
    joint_vector : :meth:`JointParameters.vector` (5n,).
    base_height : h_0 [m].
    gravity : g [m/s²].
    dt : the tick [s].
    """
    n = x.shape[0] // 4
    q, dq = x[0:n], x[n:2 * n]
    return arm_tick(x, motor_torque, external_torque, arm.mass_matrix(q, base_height),
                    arm.bias_torques(q, dq, base_height, gravity), joint_vector, dt,
                    ARM_SUBSTEPS)
