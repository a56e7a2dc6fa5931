"""The hand's orientation convention (MODEL.md Section 4, Fig. 4), defined once
for the plant (:mod:`sim.hand`) and the control laws.

Euler angles ``(ψ, θ1, θ2)``: ``R = Rz(ψ)·Rx(θ1)·Ry(θ2)``, first the yaw
about the base z-axis, then the tilt about the hand's x-axis (across the
fingers), then the tilt about the finger axis. Written with CasADi
operations (floats, SX and MX alike).
"""

from __future__ import annotations

import casadi as ca

__all__ = ["euler_rotation", "euler_angular_velocity"]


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
