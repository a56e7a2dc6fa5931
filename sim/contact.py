"""Contact laws, defined once for every model (docs/model.rst, "The 1-DoF hybrid system").

The 1-DoF analysis model and the 6-DoF simulation model call these same
functions, so that the vertical model is the restriction of the full one.
They are written with plain arithmetic, so they accept floats, CasADi
symbols and the Taylor series of :mod:`sim.taylor` alike.
"""

from __future__ import annotations

import math

import casadi as ca

__all__ = ["hunt_crossley_force", "hunt_crossley_polynomial", "hunt_crossley_rates",
           "hunt_crossley_restitution",
           "finger_stiffness", "finger_thickness", "spring_force", "stribeck_coefficient",
           "slip_speed", "lugre_bristle_rate", "lugre_force", "SLIP_SPEED_REGULARISATION"]

#: ε in the slip speed sqrt(|v|² + ε²) − ε [m/s]: keeps the LuGre law
#: differentiable at zero slip, where the vertical motion of the 1-DoF
#: restriction sits; far below any slip speed that matters.
SLIP_SPEED_REGULARISATION = 1e-9


def hunt_crossley_polynomial(penetration, penetration_rate, stiffness, damping):
    """The Hunt-Crossley law without its clamp: ``δ·(K + D·dδ/dt)`` [N].

    During a floor contact entered from above (dδ/dt > 0 at the start) this is
    never negative: it could only reach zero where dδ/dt = −K/D, and there the
    acceleration still points into the floor, so the clamp of
    :func:`hunt_crossley_force` never acts and the contact dynamics are this
    polynomial (which the Taylor integration of :mod:`sim.taylor` needs).

    Parameters
    ----------
    penetration : float, casadi.SX or sim.taylor.Series
        δ = r − z, penetration depth [m].
    penetration_rate : float, casadi.SX or sim.taylor.Series
        dδ/dt [m/s] (= −v for the floor).
    stiffness : float or casadi.SX
        K, Hunt-Crossley stiffness (K_F for the floor) [N/m].
    damping : float or casadi.SX
        D, Hunt-Crossley damping (D_F for the floor) [N·s/m²].
    """
    return penetration * (stiffness + damping * penetration_rate)


def hunt_crossley_rates(penetration, rate, acceleration, jerk, stiffness, damping):
    """First and second time derivatives of :func:`hunt_crossley_polynomial` [N/s, N/s²].

    With ``F = δ·(K + D·δ̇)``: ``dF/dt = δ̇·(K + D·δ̇) + δ·D·δ̈`` and
    ``d²F/dt² = δ̈·(K + D·δ̇) + 2·D·δ̇·δ̈ + δ·D·δ⃛``, for a penetration δ [m]
    and its rate δ̇ [m/s], acceleration δ̈ [m/s²] and jerk δ⃛ [m/s³]. Locating
    the peak floor force needs them (Newton's method on dF/dt).

    Parameters
    ----------
    penetration : float or casadi.SX
        δ, penetration depth [m].
    rate : float or casadi.SX
        δ̇, its rate [m/s].
    acceleration : float or casadi.SX
        δ̈ [m/s²].
    jerk : float or casadi.SX
        δ⃛ [m/s³].
    stiffness : float or casadi.SX
        K, Hunt-Crossley stiffness [N/m].
    damping : float or casadi.SX
        D, Hunt-Crossley damping [N·s/m²].

    Returns
    -------
    first, second : float or casadi.SX
        dF/dt [N/s] and d²F/dt² [N/s²].
    """
    spring = stiffness + damping * rate
    first = rate * spring + penetration * damping * acceleration
    second = acceleration * spring + 2 * damping * rate * acceleration + penetration * damping * jerk
    return first, second


def hunt_crossley_force(penetration, penetration_rate, stiffness, damping):
    """Normal force of the Hunt-Crossley floor (paper eq. 4, sign-corrected).

    ``F = max(0, K·δ + D·δ·dδ/dt)`` for ``δ > 0``: the damping opposes the
    motion and the floor never pulls.

    Parameters
    ----------
    penetration : float or casadi.SX
        δ = r − z, penetration depth [m]; the caller applies the law only
        while δ > 0.
    penetration_rate : float or casadi.SX
        dδ/dt [m/s] (= −v for the floor).
    stiffness : float or casadi.SX
        K, Hunt-Crossley stiffness (K_F for the floor) [N/m].
    damping : float or casadi.SX
        D, Hunt-Crossley damping (D_F for the floor) [N·s/m²].

    Returns
    -------
    float or casadi.SX
        Magnitude of the normal force along the contact normal [N].
    """
    return ca.fmax(0, hunt_crossley_polynomial(penetration, penetration_rate, stiffness, damping))


def hunt_crossley_restitution(stiffness: float, damping: float, speed: float) -> float:
    """Coefficient of restitution e of a Hunt-Crossley impact (eq. 4) at an
    approach speed, in closed form: independent of the mass, without gravity
    (with it, the engine's :func:`analysis.orbit_search.floor_restitution` is
    0.5 % lower at 3 m/s on the default floor: the impact lasts 10 ms, and g
    presses the ball into the floor meanwhile).

    With λ = D/K and u = dδ/dt, m·u·du/dδ = −K·δ·(1 + λu) separates into
    u·du/(1 + λu) = −(K/m)·δ·dδ; from touchdown to lift-off (δ = 0 at both)
    G(u_out) = G(u_in) with G(u) = u/λ − ln(1 + λu)/λ², whose root
    u_out ∈ (−1/λ, 0) gives e = −u_out/u_in (solved by bisection: G is convex
    with its minimum at 0). A float function, unlike the laws above.

    Parameters
    ----------
    stiffness : float
        K [N/m], > 0.
    damping : float
        D [N·s/m²], ≥ 0 (0: e = 1).
    speed : float
        The approach speed u_in = dδ/dt at touchdown [m/s], > 0.
    """
    lam = damping / stiffness
    if lam * speed < 1e-12:
        return 1.0

    def g(u):
        return u / lam - math.log1p(lam * u) / lam ** 2

    target = g(speed)
    lo, hi = -1.0 / lam * (1 - 1e-15), 0.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(mid) > target:
            lo = mid
        else:
            hi = mid
    return -0.5 * (lo + hi) / speed


def finger_stiffness(fingers, youngs_modulus, width, thickness, distance):
    """Hand stiffness K_H(l) of n_f cantilever fingers in parallel (eq. 12-14).

    ``I_y = b·h³/12`` and ``K_H = n_f·3·E·I_y/l³`` for a point load at
    distance ``l`` from the clamp.

    Parameters
    ----------
    fingers : int, float or casadi.SX
        n_f, number of fingers acting in parallel [-].
    youngs_modulus : float or casadi.SX
        E, Young's modulus of the finger material [Pa].
    width : float or casadi.SX
        b, finger width [m].
    thickness : float or casadi.SX
        h, finger thickness [m].
    distance : float or casadi.SX
        l, distance of the load (the contact point) from the clamp [m], > 0.

    Returns
    -------
    float or casadi.SX
        K_H(l) [N/m].
    """
    area_moment = width * thickness**3 / 12
    return fingers * 3 * youngs_modulus * area_moment / distance**3


def finger_thickness(fingers, youngs_modulus, width, distance, stiffness):
    """The finger thickness h [m] that gives a hand stiffness K_H [N/m]: the
    inverse of :func:`finger_stiffness` in h, ``h = (12·l³·K_H/(3·n_f·E·b))^(1/3)``.

    Parameters
    ----------
    fingers : int, float or casadi.SX
        n_f, number of fingers [-].
    youngs_modulus : float or casadi.SX
        E, Young's modulus [Pa].
    width : float or casadi.SX
        b, finger width [m].
    distance : float or casadi.SX
        l, clamp-to-contact distance [m].
    stiffness : float or casadi.SX
        K_H, the hand stiffness wanted at l [N/m].
    """
    return (12.0 * distance**3 * stiffness / (3.0 * fingers * youngs_modulus * width)) ** (1.0 / 3.0)


def spring_force(penetration, stiffness):
    """Magnitude of the undamped finger force ``K_H·δ_H`` (eq. 11) [N].

    Parameters
    ----------
    penetration : float, casadi.SX or sim.taylor.Series
        δ_H, penetration of the ball into the finger plane [m].
    stiffness : float or casadi.SX
        K_H, hand stiffness at the contact point [N/m].
    """
    return stiffness * penetration


# --- tangential friction: lumped LuGre (paper eq. 5-9) ----------------------

def stribeck_coefficient(speed, mu_c, mu_s, v_s, alpha):
    """Friction coefficient of steady sliding, g(v) = μ_C + (μ_S − μ_C)·exp(−|v/v_s|^α)
    (eq. 7) [-].

    Parameters
    ----------
    speed : float or casadi.SX
        |v| ≥ 0, the slip speed [m/s].
    mu_c : float or casadi.SX
        μ_C, Coulomb friction coefficient [-].
    mu_s : float or casadi.SX
        μ_S, static friction coefficient [-].
    v_s : float or casadi.SX
        v_s, Stribeck velocity [m/s].
    alpha : float or casadi.SX
        α, Stribeck exponent [-].
    """
    return mu_c + (mu_s - mu_c) * ca.exp(-(speed / v_s) ** alpha)


def slip_speed(velocity):
    """|v| of a tangential slip velocity vector [m/s], regularised at zero
    (:data:`SLIP_SPEED_REGULARISATION`)."""
    eps = SLIP_SPEED_REGULARISATION
    return ca.sqrt(ca.dot(velocity, velocity) + eps * eps) - eps


def lugre_bristle_rate(bristle, velocity, sigma0, mu_c, mu_s, v_s, alpha):
    """Bristle deflection rate of the lumped LuGre law (eq. 5, vector form):
    ``ds/dt = v − σ0·|v|·s/g(|v|)`` [m/s].

    Parameters
    ----------
    bristle : casadi.SX
        s, mean bristle deflection in the contact plane (2-vector) [m].
    velocity : casadi.SX
        v, slip velocity of the contact point in the same plane (2-vector) [m/s].
    sigma0 : float or casadi.SX
        σ0, bristle stiffness normalised by the normal force [1/m].
    mu_c, mu_s : float or casadi.SX
        μ_C, μ_S, Coulomb and static friction coefficients [-].
    v_s : float or casadi.SX
        v_s, Stribeck velocity [m/s].
    alpha : float or casadi.SX
        α, Stribeck exponent [-].
    """
    speed = slip_speed(velocity)
    return velocity - sigma0 * speed * bristle / stribeck_coefficient(speed, mu_c, mu_s, v_s, alpha)


def lugre_force(bristle, bristle_rate, velocity, normal_force, sigma0, sigma1, sigma2):
    """Tangential friction force on the body (eq. 6, normalised sigmas):
    ``F_t = −(σ0·s + σ1·ds/dt + σ2·v)·|F_n|`` [N] (2-vector).

    In steady sliding (ds/dt = 0) its magnitude is ``g(|v|)·|F_n| + σ2·|v|·|F_n|``;
    at rest it holds up to ``μ_S·|F_n|`` through the bristle deflection.

    Parameters
    ----------
    bristle : casadi.SX
        s, mean bristle deflection (2-vector) [m].
    bristle_rate : casadi.SX
        ds/dt of :func:`lugre_bristle_rate` (2-vector) [m/s].
    velocity : casadi.SX
        v, slip velocity of the contact point (2-vector) [m/s].
    normal_force : float or casadi.SX
        F_n, normal force of the contact [N]; only its magnitude enters.
    sigma0 : float or casadi.SX
        σ0, bristle stiffness normalised by the normal force [1/m].
    sigma1 : float or casadi.SX
        σ1, bristle damping normalised by the normal force [s/m].
    sigma2 : float or casadi.SX
        σ2, viscous friction normalised by the normal force [s/m].
    """
    return -(sigma0 * bristle + sigma1 * bristle_rate + sigma2 * velocity) * ca.fabs(normal_force)
