"""The 6-DoF ball with floor and finger contacts (docs/model.rst, "The 6-DoF ball", paper eq. 1-14).

State (17): position p, velocity v, unit quaternion q (scalar first), angular
velocity ω (world frame), and one lumped LuGre bristle deflection per
contact, ``s_F`` (floor, world x/y) and ``s_H`` (fingers, hand x/y)::

    m·dv/dt = F_F + F_H + m·g,   dq/dt = ½·[0, ω] ⊗ q,   I·dω/dt = Σ r_c × F_c

with ``I = f_I·m·r²`` (diagonal, a sphere). The contact laws are those of
:mod:`sim.contact`, the same functions the 1-DoF model of
:mod:`sim.vertical` uses: its dynamics are this model restricted to a ball on
the hand's axis without spin, with the fingers' stiffness taken at the
contact distance l (``tests/test_ball.py`` checks the accelerations agree).

* **Floor** (``z < r``): Hunt-Crossley normal force, LuGre friction with the
  slip of the contact point ``v + ω × (−r·e_z)``.
* **Fingers** (contact guard of :func:`sim.hand.finger_contact` positive):
  normal force ``K_H(l)·δ_H·n_H``, LuGre friction with the slip between the
  ball's contact point and the hand's material point there.

Two energy quadratures ride along: the work done by the hand on the ball,
``∫F_H·v_hand(c) dt``, and the energy taken by the floor, ``−∫F_F·v_c dt``
(normal damping and friction), the 6-DoF counterparts of the 1-DoF metrics.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from sim.contact import hunt_crossley_force, lugre_bristle_rate, lugre_force, spring_force
from sim.hand import FingerContact, HandPose, finger_contact

__all__ = ["BALL_KEYS", "STATE_SIZE", "POSITION", "VELOCITY", "QUATERNION", "OMEGA",
           "FLOOR_BRISTLE", "HAND_BRISTLE", "ENERGY_SIZE", "ball_symbols", "quaternion_product",
           "ContactForces", "contact_forces", "ball_derivatives", "ball_parameter_vector"]

#: Parameter keys of the 6-DoF ball, in the order of its parameter vector.
BALL_KEYS = (
    "gravity", "ball.mass", "ball.radius", "ball.inertia_factor",
    "floor.stiffness", "floor.damping",
    "floor.friction.sigma0", "floor.friction.sigma1", "floor.friction.sigma2",
    "floor.friction.mu_c", "floor.friction.mu_s", "floor.friction.v_s", "floor.friction.alpha",
    "hand.fingers", "hand.youngs_modulus", "hand.finger_width", "hand.finger_thickness",
    "hand.finger_length", "hand.plane_offset", "hand.plane_width",
    "hand.friction.sigma0", "hand.friction.sigma1", "hand.friction.sigma2",
    "hand.friction.mu_c", "hand.friction.mu_s", "hand.friction.v_s", "hand.friction.alpha",
)

STATE_SIZE = 17
POSITION = slice(0, 3)
VELOCITY = slice(3, 6)
QUATERNION = slice(6, 10)
OMEGA = slice(10, 13)
FLOOR_BRISTLE = slice(13, 15)
HAND_BRISTLE = slice(15, 17)
#: Energy quadratures: hand work W_H [J], energy taken by the floor [J].
ENERGY_SIZE = 2


def ball_symbols(p) -> dict:
    """The entries of a parameter vector ordered as :data:`BALL_KEYS`, by key.

    Parameters
    ----------
    p : casadi.SX or casadi.MX
        Parameter vector of the 6-DoF ball, ``len(BALL_KEYS)`` entries in the
        order of :data:`BALL_KEYS`.

    Returns
    -------
    dict
        Dotted key (e.g. ``"floor.stiffness"``) → its entry of ``p``.
    """
    return dict(zip(BALL_KEYS, ca.vertsplit(p)))


def ball_parameter_vector(params) -> list[float]:
    """The numeric parameter vector (:data:`BALL_KEYS`) of a parameter set.

    Parameters
    ----------
    params : sim.parameters.ParameterSet
        The parameter set whose values of :data:`BALL_KEYS` are read, in SI
        units; ``hand.fingers`` is converted to a float.
    """
    return [float(params.get(k)) for k in BALL_KEYS]


def quaternion_product(a, b):
    """Hamilton product a ⊗ b of scalar-first quaternions."""
    a0, av = a[0], a[1:4]
    b0, bv = b[0], b[1:4]
    return ca.vertcat(a0 * b0 - ca.dot(av, bv), a0 * bv + b0 * av + ca.cross(av, bv))


def _friction(prefix: str, sym: dict):
    return [sym[f"{prefix}.friction.{k}"] for k in ("sigma0", "sigma1", "sigma2", "mu_c", "mu_s",
                                                    "v_s", "alpha")]


@dataclass
class ContactForces:
    """Forces of both contacts on the ball at one state (world frame unless
    stated otherwise); the quantities of a contact whose flag is off are zero,
    except its geometry (``floor_penetration``, ``fingers``)."""

    floor_force: ca.SX
    """F_F, floor force on the ball (3): LuGre friction in x/y, Hunt-Crossley along z [N]."""
    hand_force: ca.SX
    """F_H, finger force on the ball (3): K_H(l)·δ_H·n_H plus LuGre friction [N]."""
    floor_torque: ca.SX
    """r_c × F_F about the ball centre, r_c = −r·e_z [N·m]."""
    hand_torque: ca.SX
    """r_c × F_H about the ball centre, r_c = c − p to the contact point c [N·m]."""
    floor_bristle_rate: ca.SX
    """ds_F/dt, rate of the floor bristle deflection (2, world x/y) [m/s]."""
    hand_bristle_rate: ca.SX
    """ds_H/dt, rate of the finger bristle deflection (2, hand x_H/y_H) [m/s]."""
    floor_normal: ca.SX
    """Hunt-Crossley normal force of the floor, ≥ 0 [N]."""
    hand_normal: ca.SX
    """Normal finger force K_H(l)·δ_H along n_H [N]."""
    floor_penetration: ca.SX
    """δ_F = r − z, floor penetration (negative in flight) [m]."""
    fingers: FingerContact
    """Geometry of the ball against the finger plane (:func:`sim.hand.finger_contact`)."""
    hand_work_rate: ca.SX
    """dW_H/dt = F_H·v_hand(c), power of the finger force at the velocity of the
    hand's material point at the contact [W]."""
    floor_loss_rate: ca.SX
    """dE_F/dt = −F_F·v_c, power the floor takes from the ball (normal damping
    and friction; v_c the velocity of the ball's contact point) [W]."""


def contact_forces(x, hand: HandPose, sym: dict, floor_on=1, hand_on=1) -> ContactForces:
    """Contact forces on the ball in state ``x`` against ``hand``.

    Parameters
    ----------
    x : casadi.SX or casadi.MX
        Ball state (:data:`STATE_SIZE` = 17): p [m], v [m/s], q [-], ω [rad/s],
        s_F [m], s_H [m].
    hand : HandPose
        Pose and twist of the hand at the same instant.
    sym : dict
        Parameter entries by key, as :func:`ball_symbols` gives them.
    floor_on, hand_on : 0 or 1 (or a symbolic flag)
        Which contacts are active. The integrator decides that from the
        guards, so that every switch is located: the forces are switched by
        these flags, not by the sign of the penetration.

    Returns
    -------
    ContactForces
    """
    r = sym["ball.radius"]
    p, v, w = x[POSITION], x[VELOCITY], x[OMEGA]
    e_z = ca.vertcat(0, 0, 1)
    # Floor: normal e_z, contact point p − r·e_z.
    s0, s1, s2, mu_c, mu_s, v_s, alpha = _friction("floor", sym)
    pen_floor = r - p[2]
    normal_floor = floor_on * hunt_crossley_force(pen_floor, -v[2], sym["floor.stiffness"],
                                                  sym["floor.damping"])
    arm_floor = -r * e_z
    slip_floor = (v + ca.cross(w, arm_floor))[0:2]
    bristle_floor = x[FLOOR_BRISTLE]
    rate_floor = floor_on * lugre_bristle_rate(bristle_floor, slip_floor, s0, mu_c, mu_s, v_s, alpha)
    tangential_floor = lugre_force(bristle_floor, rate_floor, slip_floor, normal_floor, s0, s1, s2)
    force_floor = ca.vertcat(tangential_floor, normal_floor)
    torque_floor = ca.cross(arm_floor, force_floor)
    loss_floor = -ca.dot(force_floor, v + ca.cross(w, arm_floor))
    # Fingers: normal n_H, contact point p − r·n_H.
    s0, s1, s2, mu_c, mu_s, v_s, alpha = _friction("hand", sym)
    geo = finger_contact(p, r, hand, sym["hand.fingers"], sym["hand.youngs_modulus"],
                         sym["hand.finger_width"], sym["hand.finger_thickness"],
                         sym["hand.finger_length"], sym["hand.plane_offset"],
                         sym["hand.plane_width"])
    n = hand.normal
    normal_hand = hand_on * spring_force(geo.penetration, geo.stiffness)
    arm_hand = geo.point - p
    hand_point_velocity = hand.point_velocity(geo.point)
    slip = v + ca.cross(w, arm_hand) - hand_point_velocity
    x_h, y_h = hand.rotation[:, 0], hand.rotation[:, 1]
    slip_hand = ca.vertcat(ca.dot(slip, x_h), ca.dot(slip, y_h))
    bristle_hand = x[HAND_BRISTLE]
    rate_hand = hand_on * lugre_bristle_rate(bristle_hand, slip_hand, s0, mu_c, mu_s, v_s, alpha)
    tangential_hand = lugre_force(bristle_hand, rate_hand, slip_hand, normal_hand, s0, s1, s2)
    force_hand = normal_hand * n + tangential_hand[0] * x_h + tangential_hand[1] * y_h
    torque_hand = ca.cross(arm_hand, force_hand)
    work_hand = ca.dot(force_hand, hand_point_velocity)
    return ContactForces(force_floor, force_hand, torque_floor, torque_hand, rate_floor, rate_hand,
                         normal_floor, normal_hand, pen_floor, geo, work_hand, loss_floor)


def ball_derivatives(x, hand: HandPose, sym: dict, floor_on=1, hand_on=1):
    """Time derivatives and contact forces of the 6-DoF ball (eq. 1).

    Parameters
    ----------
    x : casadi.SX or casadi.MX
        Ball state (:data:`STATE_SIZE` = 17), as in :func:`contact_forces`.
    hand : HandPose
        Pose and twist of the hand.
    sym : dict
        Parameter entries by key (:func:`ball_symbols`).
    floor_on, hand_on : 0 or 1 (or a symbolic flag)
        Which contacts are active.

    Returns
    -------
    xdot : casadi.SX
        dx/dt of the 17 states.
    edot : casadi.SX
        d/dt of the 2 energy quadratures, (dW_H/dt, dE_F/dt) [W].
    forces : ContactForces
        The contact forces at ``x``.
    """
    m, r = sym["ball.mass"], sym["ball.radius"]
    inertia = sym["ball.inertia_factor"] * m * r * r
    f = contact_forces(x, hand, sym, floor_on, hand_on)
    gravity = ca.vertcat(0, 0, -sym["gravity"])
    acc = (f.floor_force + f.hand_force) / m + gravity
    alpha = (f.floor_torque + f.hand_torque) / inertia
    q, w = x[QUATERNION], x[OMEGA]
    qdot = 0.5 * quaternion_product(ca.vertcat(0, w), q)
    xdot = ca.vertcat(x[VELOCITY], acc, qdot, alpha, f.floor_bristle_rate, f.hand_bristle_rate)
    return xdot, ca.vertcat(f.hand_work_rate, f.floor_loss_rate), f
