"""Orbit metrics of one contact step, from the laws of :mod:`sim.contact`.

A contact of the 1-DoF model is integrated by Taylor steps (:mod:`sim.taylor`):
over a step of duration σ the ball's height z(s), the finger plane's height
z_H(s) and the penetration δ(s) are polynomials in the time s from the
step's start. The metrics of docs/model.rst, "The 1-DoF hybrid system" are extremes and integrals
of the contact laws along these polynomials:

* hand: the apex of the ball centre, the peak finger force ``max K_H·δ_H``,
  the peak hand power ``max |K_H·δ_H·ż_H|`` and the hand's work
  ``W_H = ∫ F_H·ż_H ds`` with ``F_H = −K_H·δ_H`` (the hand pushes the ball down);
* floor: the peak Hunt-Crossley force and the energy the floor dissipates,
  ``E_F = −∫ F_F·ż ds``.

Peaks are found by Newton's method on the exact derivative
(:func:`sim.events.maximum_on`), integrals by Gauss-Legendre rules that
integrate the product polynomials exactly. The event-located engine
(:mod:`sim.vertical`) and the optimal-control transcription
(:mod:`analysis.optimal.transcription`) both call these functions, so the
optimiser and the engine measure an orbit with the same arithmetic. The
functions accept CasADi symbols and floats alike.
"""

from __future__ import annotations

import casadi as ca

from sim.contact import hunt_crossley_polynomial, hunt_crossley_rates, spring_force
from sim.events import gauss_legendre, maximum_on
from sim.taylor import horner

__all__ = ["derivative_coefficients", "hand_power", "hand_power_at",
           "floor_force_at", "hand_work", "floor_dissipation", "hand_step_metrics",
           "floor_step_metrics"]


def derivative_coefficients(coeffs: list) -> list:
    """Coefficients of the derivative of the polynomial Σ c_n s^n (at least one term).

    Parameters
    ----------
    coeffs : list of float or casadi.SX
        c_0, ..., c_N, in increasing powers of s.

    Returns
    -------
    list
        ``[c_1, 2·c_2, ..., N·c_N]``, or ``[0.0]`` for a constant.
    """
    return [n * coeffs[n] for n in range(1, len(coeffs))] or [0.0]


def hand_power(penetration, hand_velocity, stiffness):
    """K_H·δ_H·ż_H [W]: the power of the finger force K_H·δ_H (eq. 11) at the
    hand's speed ż_H [m/s]; the hand's power on the ball is its negative.

    Parameters
    ----------
    penetration : float or casadi.SX
        δ_H = z + r − z_H, penetration of the ball into the finger plane [m].
    hand_velocity : float or casadi.SX
        ż_H, vertical velocity of the finger plane [m/s].
    stiffness : float or casadi.SX
        K_H, hand stiffness [N/m].
    """
    return spring_force(penetration, stiffness) * hand_velocity


def _hand_power_rates(stiffness, pen, pen_rate, pen_accel, velocity, accel, jerk):
    """First and second time derivatives of :func:`hand_power` [W/s, W/s²]."""
    first = stiffness * (pen_rate * velocity + pen * accel)
    second = stiffness * (pen_accel * velocity + 2 * pen_rate * accel + pen * jerk)
    return first, second


def hand_power_at(s, penetration, hand_velocity, stiffness):
    """:func:`hand_power` [W] at a time s of a step.

    Parameters
    ----------
    s : float or casadi.SX
        Time from the step's start [s].
    penetration : list
        Coefficients of δ_H(s) [m/sⁿ].
    hand_velocity : list
        Coefficients of the hand's velocity ż_H(s) [m/sⁿ⁺¹].
    stiffness : float or casadi.SX
        K_H, hand stiffness [N/m].
    """
    return hand_power(horner(penetration, s), horner(hand_velocity, s), stiffness)


def floor_force_at(s, height, radius, stiffness, damping):
    """Hunt-Crossley force (eq. 4) [N] at a time s of a floor step, from the
    coefficients of the ball's height z: δ_F = r − z, dδ_F/dt = −ż.

    The polynomial law without its clamp
    (:func:`sim.contact.hunt_crossley_polynomial`), which is the force
    throughout a floor contact.

    Parameters
    ----------
    s : float or casadi.SX
        Time from the step's start [s].
    height : list
        Coefficients of the ball's height z(s) [m/sⁿ].
    radius : float or casadi.SX
        r_B, ball radius [m].
    stiffness : float or casadi.SX
        K_F, floor stiffness [N/m].
    damping : float or casadi.SX
        D_F, floor damping [N·s/m²].
    """
    velocity = derivative_coefficients(height)
    return hunt_crossley_polynomial(radius - horner(height, s), -horner(velocity, s),
                                    stiffness, damping)


def hand_work(duration, penetration, hand_velocity, stiffness, points: int):
    """W_H = ∫ F_H·ż_H ds over [0, σ] [J] with F_H = −K_H·δ_H, by a
    Gauss-Legendre rule of ``points`` nodes (exact for the product of the
    step's polynomials when ``points`` is the Taylor order).

    Parameters
    ----------
    duration : float or casadi.SX
        σ, the step's duration [s].
    penetration : list
        Coefficients of δ_H(s) [m/sⁿ].
    hand_velocity : list
        Coefficients of ż_H(s) [m/sⁿ⁺¹].
    stiffness : float or casadi.SX
        K_H, hand stiffness [N/m].
    points : int
        Nodes of the Gauss-Legendre rule.
    """
    nodes, weights = gauss_legendre(points)
    # Each node's weight scales the stiffness: the power is linear in K_H.
    return -duration * sum(hand_power(horner(penetration, duration * x),
                                      horner(hand_velocity, duration * x), w * stiffness)
                           for x, w in zip(nodes, weights))


def floor_dissipation(duration, height, radius, stiffness, damping, order: int):
    """E_F = −∫ F_F·ż ds over [0, σ] [J], by the Gauss-Legendre rule that
    integrates F_F·ż exactly: degree about 3N for Taylor order N.

    Parameters
    ----------
    duration : float or casadi.SX
        σ, the step's duration [s].
    height : list
        Coefficients of the ball's height z(s) [m/sⁿ].
    radius : float or casadi.SX
        r_B, ball radius [m].
    stiffness : float or casadi.SX
        K_F, floor stiffness [N/m].
    damping : float or casadi.SX
        D_F, floor damping [N·s/m²].
    order : int
        N, Taylor order of the step; the rule has ``3N//2 + 1`` nodes.
    """
    velocity = derivative_coefficients(height)
    nodes, weights = gauss_legendre((3 * order) // 2 + 1)
    return -duration * sum(w * floor_force_at(duration * x, height, radius, stiffness, damping)
                           * horner(velocity, duration * x) for x, w in zip(nodes, weights))


def hand_step_metrics(duration, height, hand_height, penetration, stiffness, order: int,
                      samples: int, iterations: int) -> list:
    """Apex z_max [m], peak finger force [N], peak hand power [W] and hand work
    W_H [J] over a hand-contact step [0, σ].

    Parameters
    ----------
    duration : σ, the step's duration [s].
    height, hand_height, penetration : coefficients of z(s), z_H(s) and
        δ_H(s) = z + r − z_H.
    stiffness : K_H [N/m].
    order : Taylor order N_H (the quadrature has N_H nodes).
    samples, iterations : samples and Newton iterations of the peak search.
    """
    d = derivative_coefficients
    z1, z2 = d(height), d(d(height))
    g0, g1, g2 = penetration, d(penetration), d(d(penetration))
    u0 = d(hand_height)
    u1, u2 = d(u0), d(d(u0))

    def power(x):
        return hand_power_at(x, g0, u0, stiffness)

    def power_rates(x):
        return _hand_power_rates(stiffness, horner(g0, x), horner(g1, x), horner(g2, x),
                                 horner(u0, x), horner(u1, x), horner(u2, x))

    apex = maximum_on(lambda x: horner(height, x), lambda x: horner(z1, x),
                      lambda x: horner(z2, x), duration, samples, iterations)
    peak = spring_force(maximum_on(lambda x: horner(g0, x), lambda x: horner(g1, x),
                                   lambda x: horner(g2, x), duration, samples, iterations),
                        stiffness)
    peak_power = maximum_on(power, lambda x: power_rates(x)[0], lambda x: power_rates(x)[1],
                            duration, samples, iterations, absolute=True)
    work = hand_work(duration, penetration, u0, stiffness, order)
    return [apex, peak, peak_power, work]


def floor_step_metrics(duration, height, radius, stiffness, damping, order: int, samples: int,
                       iterations: int) -> list:
    """Highest ball centre [m], peak Hunt-Crossley force [N] and dissipated
    energy E_F [J] over a floor-contact step [0, σ].

    Parameters
    ----------
    duration : σ [s]; height : coefficients of z(s); radius : r_B [m];
    stiffness, damping : K_F [N/m], D_F [N·s/m²]; order : Taylor order N_F;
    samples, iterations : of the peak search.
    """
    d = derivative_coefficients
    z1 = d(height)
    z2, z3 = d(z1), d(d(z1))

    def kinematics(x):
        """δ_F and its rate, acceleration and jerk at x."""
        return (radius - horner(height, x), -horner(z1, x), -horner(z2, x), -horner(z3, x))

    def rates(x):
        return hunt_crossley_rates(*kinematics(x), stiffness, damping)

    peak = maximum_on(lambda x: floor_force_at(x, height, radius, stiffness, damping),
                      lambda x: rates(x)[0], lambda x: rates(x)[1], duration, samples, iterations)
    dissipation = floor_dissipation(duration, height, radius, stiffness, damping, order)
    top = ca.fmax(height[0], horner(height, duration))  # below r: never the apex of an orbit
    return [top, peak, dissipation]
