"""The hand's own load on the wrist sensor, observed and subtracted (paper
eq. 20-21, Fig. 6; docs/model.rst, "The sensor and the force-only observer", step 2).

The wrist sensor measures what the hand transmits to the flange: the ball's
contact wrench plus the hand's weight and inertia, m_h·(g⃗ − a_c). In the
dribbling stroke a_c reaches 77 m/s², so a hand of half a kilogram loads the
sensor with tens of newtons, more than the ball's contact force. The sensor's
sample is its mean over the tick just ended, so the load to subtract is that
tick's mean too: m_h·(g⃗ − Δv/Δt), with Δv the change of the {EE} origin's
velocity over the tick (eq. 21 integrated over the tick). An estimate at an
instant, the tick's start or its end, is half a tick off the mean, and at
the paper's stroke the hand's acceleration changes by up to 14 m/s² from
one tick to the next in a contact.

The link rates at the tick's two ends come from the velocity disturbance
observer of eq. 20, run for that tick::

    d/dt q̂̇ = M(q)⁻¹·(τ_J + Jᵀ·F̂ − n(q, q̇)) − k_O·(q̂̇ − q̇)

(the paper's gain matrix K_O taken as k_O·M, so that the observer's error
decays at the rate k_O in every joint): the model's acceleration predicts
q̂̇ at the tick's end, and the measured rate corrects it by the share
1 − exp(−k_O·Δt) of the difference, what the correction term removes in a
tick. The mean acceleration over the tick is then (q̂̇(t_k+1) − q̂̇(t_k))/Δt;
with k_O·Δt ≫ 1 it is the measured rates' difference, with a small k_O the
model's acceleration, which filters the rates' noise. During a contact the
ball's force accelerates the arm too; the wrist sensor measures it, so its
last compensated wrench enters the model as a known torque Jᵀ·F̂. Link
positions and rates come from the motor encoders and joint torque sensors:
q = θ − K_J⁻¹·τ_J, q̇ = θ̇ − K_J⁻¹·τ̇_J. The hand's twist at each end is
J(q)·q̂̇, and the load over the tick is :func:`hand_load_wrench` at the mean
acceleration (the twists' difference over Δt), the mean angular rate and
the tick's end orientation, as the sensor averages it
(:func:`sim.sensor.wrist_load`). Written with CasADi operations.
"""

from __future__ import annotations

import casadi as ca

__all__ = ["measured_link_state", "acceleration_observer_step", "hand_load_wrench"]


def measured_link_state(theta, dtheta, tau_j, dtau_j, stiffness):
    """Link positions and rates from motor encoders and joint torque sensors:
    q = θ − K_J⁻¹·τ_J, q̇ = θ̇ − K_J⁻¹·τ̇_J (exact without joint damping) [rad, rad/s].

    Parameters
    ----------
    theta, dtheta : motor positions and rates, link side [rad, rad/s].
    tau_j, dtau_j : joint torques and their rates [N·m, N·m/s].
    stiffness : K_J [N·m/rad] (the controller's model of it).
    """
    return theta - tau_j / stiffness, dtheta - dtau_j / stiffness


def acceleration_observer_step(velocity_estimate, dq, tau_j, mass, bias, gain, dt,
                               contact_torque=0):
    """Eq. 20 over the tick just ended: the model's acceleration predicts the
    link rates at the tick's end, the measured rates correct the prediction by
    the share 1 − exp(−k_O·Δt) (what the k_O term removes in a tick).

    Parameters
    ----------
    velocity_estimate : q̂̇ (n,) at the tick's start, the observer's state [rad/s].
    dq : q̇ (n,), the measured link rates at the tick's end [rad/s].
    tau_j : τ_J (n,) at the tick's end [N·m].
    mass : M(q) (n×n) at the tick's end [kg·m²].
    bias : n(q, q̇) (n,) at the tick's end [N·m].
    gain : k_O [1/s]; k_O·Δt ≫ 1 takes the measured rates as they are.
    dt : the control period Δt [s].
    contact_torque : Jᵀ·F̂ (n,), the last compensated wrench (the ball's contact,
        as the sensor sees it) through the Jacobian [N·m]; 0 leaves the
        contact's acceleration to the correction.

    Returns
    -------
    q̂̇ (n,) at the tick's end [rad/s] and the mean acceleration over the tick
    (q̂̇(t_k+1) − q̂̇(t_k))/Δt (n,) [rad/s²].
    """
    predicted = velocity_estimate + dt * ca.solve(mass, tau_j + contact_torque - bias)
    estimate = predicted + (1 - ca.exp(-gain * dt)) * (dq - predicted)
    return estimate, (estimate - velocity_estimate) / dt


def hand_load_wrench(acceleration, angular_velocity, rotation, mass, centre, inertia, gravity):
    """The wrench the hand's own weight and inertia put on the sensor, at the
    {EE} origin, in {H}: force m_h·(g⃗ − a_c) and moment r_c × F − I_c·α − ω × I_c·ω.

    Parameters
    ----------
    acceleration : (6,) the {EE} origin's linear acceleration and the angular
        acceleration α, world frame [m/s², rad/s²] (eq. 21).
    angular_velocity : ω (3,), world frame [rad/s].
    rotation : R, the hand frame {H} in the world (3×3).
    mass : m_h [kg].
    centre : r_c (3,), the hand's centre of mass from the {EE} origin, in {H} [m].
    inertia : I_c (3×3), about the centre of mass, in {H} [kg·m²].
    gravity : g [m/s²] along −z.

    Returns
    -------
    (6,) [N, N·m]: force then moment, in {H}.
    """
    omega = ca.mtimes(rotation.T, angular_velocity)
    alpha = ca.mtimes(rotation.T, acceleration[3:6])
    linear = ca.mtimes(rotation.T, acceleration[0:3])
    g_hand = ca.mtimes(rotation.T, ca.vertcat(0, 0, -gravity))
    a_centre = linear + ca.cross(alpha, centre) + ca.cross(omega, ca.cross(omega, centre))
    force = mass * (g_hand - a_centre)
    spin = ca.mtimes(inertia, omega)
    moment = ca.cross(centre, force) - ca.mtimes(inertia, alpha) - ca.cross(omega, spin)
    return ca.vertcat(force, moment)
