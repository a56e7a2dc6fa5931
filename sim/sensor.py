"""The wrist force/torque sensor and the contact forces seen in the hand frame.

The sensor sits at the {EE} origin and measures the wrench the ball exerts
on the hand (docs/model.rst, "The robot"): the force ``f = −Rᵀ·F_H`` and the
moment ``m = Rᵀ·((c − p_E) × (−F_H))`` about the {EE} origin, both in the
hand frame, c being the contact point and F_H the fingers' force on the
ball. With the robot an ideal velocity source there is no hand load to
subtract.

Each sample is the *mean* wrench over the sampling period (an integrating,
anti-aliased converter; the integrator carries the wrench's integral as a
quadrature): the stiff friction stops a slipping ball within microseconds
when a contact begins, an impulse that instantaneous samples at 1 kHz would
miss. White Gaussian noise of the given deviations is added per sample
(:func:`sensor_noise`, reproducible from a seed).

On the full robot the sensor sits between the flange and the hand, and the
hand's own weight and inertia load it too (:func:`wrist_load`): the sample
is then the mean of both.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from controllers.load_compensation import hand_load_wrench
from sim.ball import contact_forces
from sim.hand import HandPose

__all__ = ["contact_wrench", "wrench_on_hand", "sensor_noise", "wrist_load"]


def wrench_on_hand(forces, hand: HandPose):
    """The ball's wrench on the hand at the {EE} origin, hand frame (f, m) (6).

    Parameters
    ----------
    forces : sim.ball.ContactForces
        Contact forces on the ball; its finger force F_H and contact point are used.
    hand : HandPose
        The hand pose: {EE} origin p_E and rotation R.

    Returns
    -------
    casadi.SX
        ``(f, m)`` with ``f = −Rᵀ·F_H`` [N] and ``m = Rᵀ·((c − p_E) × (−F_H))`` [N·m].
    """
    rot_t = hand.rotation.T
    on_hand = -forces.hand_force
    moment = ca.cross(forces.fingers.point - hand.position, on_hand)
    return ca.vertcat(ca.mtimes(rot_t, on_hand), ca.mtimes(rot_t, moment))


def contact_wrench(x, hand: HandPose, sym: dict, floor_on, hand_on):
    """(wrench on the hand at the {EE} origin in the hand frame (6), finger
    force on the ball in the hand frame (3), floor force on the ball (3)).

    Parameters
    ----------
    x : casadi.SX or casadi.MX
        Ball state (17), as in :func:`sim.ball.contact_forces`.
    hand : HandPose
        Pose and twist of the hand.
    sym : dict
        Parameter entries by key (:func:`sim.ball.ball_symbols`).
    floor_on, hand_on : 0 or 1 (or a symbolic flag)
        Which contacts are active.

    Returns
    -------
    wrench : casadi.SX
        (f [N], m [N·m]) of :func:`wrench_on_hand`.
    hand_force : casadi.SX
        Rᵀ·F_H, the finger force on the ball in the hand frame [N].
    floor_force : casadi.SX
        F_F, the floor force on the ball in the world frame [N].
    """
    forces = contact_forces(x, hand, sym, floor_on, hand_on)
    wrench = wrench_on_hand(forces, hand)
    return wrench, ca.mtimes(hand.rotation.T, forces.hand_force), forces.floor_force


def sensor_noise(ticks: int, force_std: float, torque_std: float, seed: int) -> np.ndarray:
    """(ticks, 6) samples of the sensor noise [N, N·m]: white Gaussian noise,
    three force axes then three moment axes.

    Parameters
    ----------
    ticks : int
        Number of samples.
    force_std : float
        σ_F, standard deviation on each force axis [N].
    torque_std : float
        σ_M, standard deviation on each moment axis [N·m].
    seed : int
        Seed of :func:`numpy.random.default_rng`; the same seed gives the same noise.
    """
    rng = np.random.default_rng(seed)
    scale = np.array([force_std] * 3 + [torque_std] * 3)
    return rng.standard_normal((ticks, 6)) * scale


def wrist_load(start: HandPose, end: HandPose, mass, centre, inertia, gravity, dt):
    """The mean wrench the hand's own weight and inertia put on the wrist sensor
    over one tick, at the {EE} origin in the hand frame at the tick's end
    (f = m_h·(g⃗ − ā_c), m = r_c × f − I_c·ᾱ − ω × I_c·ω).

    Parameters
    ----------
    start, end : the hand's pose and twist at the tick's start and end.
    mass : m_h [kg].
    centre : r_c (3,), its centre of mass from the {EE} origin, in {H} [m].
    inertia : I_c (3×3), about the centre of mass, in {H} [kg·m²].
    gravity : g [m/s²] along −z.
    dt : the tick [s].

    Returns
    -------
    (6,) [N, N·m]; the accelerations are the tick's means Δv/Δt of the {EE}
    origin and Δω/Δt, the centre's rotational terms taken at the mean ω.
    """
    acceleration = ca.vertcat(end.velocity - start.velocity,
                              end.angular_velocity - start.angular_velocity) / dt
    omega = 0.5 * (start.angular_velocity + end.angular_velocity)
    return hand_load_wrench(acceleration, omega, end.rotation, mass, centre, inertia, gravity)
