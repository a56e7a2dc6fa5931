"""The hand's orientation convention (docs/model.rst, "The 6-DoF ball", Fig. 4), defined once
for the plant (:mod:`sim.hand`) and the control laws.

Euler angles ``(ψ, θ1, θ2)``: ``R = Rz(ψ)·Rx(θ1)·Ry(θ2)``, first the yaw
about the base z-axis, then the tilt about the hand's x-axis (across the
fingers), then the tilt about the finger axis. Written with CasADi
operations (floats, SX and MX alike).
"""

from __future__ import annotations

import casadi as ca

__all__ = ["euler_rotation", "euler_angular_velocity", "euler_angles", "euler_rates",
           "hand_coordinates_of"]


def euler_rotation(psi, theta1, theta2):
    """R = Rz(ψ)·Rx(θ1)·Ry(θ2), the hand orientation in the world frame (3×3).

    Parameters
    ----------
    psi : ψ, the yaw about the base z-axis [rad].
    theta1 : θ1, the tilt about the hand's x-axis, across the fingers [rad].
    theta2 : θ2, the tilt about the finger axis (the hand's y-axis) [rad].

    Returns
    -------
    R, whose columns are the hand's x, y (along the fingers) and z axes in
    the world frame (a CasADi matrix of the arguments' type).
    """
    cz, sz = ca.cos(psi), ca.sin(psi)
    cx, sx = ca.cos(theta1), ca.sin(theta1)
    cy, sy = ca.cos(theta2), ca.sin(theta2)
    rz = ca.vertcat(ca.horzcat(cz, -sz, 0), ca.horzcat(sz, cz, 0), ca.horzcat(0, 0, 1))
    rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, cx, -sx), ca.horzcat(0, sx, cx))
    ry = ca.vertcat(ca.horzcat(cy, 0, sy), ca.horzcat(0, 1, 0), ca.horzcat(-sy, 0, cy))
    return ca.mtimes([rz, rx, ry])


def euler_angular_velocity(psi, theta1, rates):
    """World-frame angular velocity of the hand from the Euler-angle rates
    ``(dψ/dt, dθ1/dt, dθ2/dt)``: ``ω = ψ̇·e_z + θ̇1·Rz(ψ)e_x + θ̇2·Rz(ψ)Rx(θ1)e_y`` [rad/s].

    Parameters
    ----------
    psi : ψ, the yaw [rad].
    theta1 : θ1, the tilt across the fingers [rad] (θ2 does not enter).
    rates : (dψ/dt, dθ1/dt, dθ2/dt) [rad/s].
    """
    cz, sz = ca.cos(psi), ca.sin(psi)
    cx, sx = ca.cos(theta1), ca.sin(theta1)
    axis_x = ca.vertcat(cz, sz, 0)
    axis_y = ca.vertcat(-sz * cx, cz * cx, sx)
    return rates[0] * ca.vertcat(0, 0, 1) + rates[1] * axis_x + rates[2] * axis_y


def euler_angles(rotation, psi_reference):
    """(ψ, θ1, θ2) of R = Rz(ψ)·Rx(θ1)·Ry(θ2), ψ taken within π of
    ``psi_reference`` (so that the yaw stays continuous) [rad].

    Parameters
    ----------
    rotation : R (3×3), the hand's orientation; |θ1| < π/2 is assumed.
    psi_reference : a yaw near the one sought, e.g. the last tick's [rad].
    """
    theta1 = ca.asin(ca.fmin(ca.fmax(rotation[2, 1], -1), 1))
    psi = ca.atan2(-rotation[0, 1], rotation[1, 1])
    theta2 = ca.atan2(-rotation[2, 0], rotation[2, 2])
    turn = psi - psi_reference
    psi = psi_reference + ca.atan2(ca.sin(turn), ca.cos(turn))
    return psi, theta1, theta2


def euler_rates(psi, theta1, angular_velocity):
    """(dψ/dt, dθ1/dt, dθ2/dt) from the world-frame angular velocity, the
    inverse of :func:`euler_angular_velocity` (|θ1| < π/2) [rad/s].

    Parameters
    ----------
    psi : ψ, the yaw [rad].
    theta1 : θ1, the tilt across the fingers [rad].
    angular_velocity : ω (3,), world frame [rad/s].
    """
    cz, sz = ca.cos(psi), ca.sin(psi)
    cx, sx = ca.cos(theta1), ca.sin(theta1)
    # Columns: e_z, Rz(ψ)e_x, Rz(ψ)Rx(θ1)e_y.
    basis = ca.horzcat(ca.vertcat(0, 0, 1), ca.vertcat(cz, sz, 0), ca.vertcat(-sz * cx, cz * cx, sx))
    return ca.solve(basis, angular_velocity)


def hand_coordinates_of(position, rotation, twist, psi_reference):
    """The six hand coordinates and their rates from the hand's pose and
    twist: (x, y, z, ψ, θ1, θ2) [m, rad] and their time derivatives.

    Parameters
    ----------
    position : p_E (3,), the {EE} origin [m].
    rotation : R (3×3).
    twist : (6,) the {EE} origin's velocity and the angular velocity, world frame [m/s, rad/s].
    psi_reference : a yaw near the one sought [rad] (:func:`euler_angles`).
    """
    psi, theta1, theta2 = euler_angles(rotation, psi_reference)
    rates = euler_rates(psi, theta1, twist[3:6])
    return (ca.vertcat(position, psi, theta1, theta2), ca.vertcat(twist[0:3], rates))
