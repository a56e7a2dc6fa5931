"""The arm's hand in the 1-DoF model (hand model ``"arm"`` of
:class:`sim.vertical.StepBuilder`): the hand as the arm's effective vertical
mass Λ_z behind its impedance K_z, D_z, its command z_c(t) fed forward, so
that it yields under the finger force F (upward on the hand)::

    Λ_z·ë + D_z·ė + K_z·e = F,    e = z_H − z_c

(:class:`sim.robot.lwr.VerticalImpedance` gives the three values at the task
pose and says what the reduction leaves out). Off the hand the deflection
decays freely in closed form (:func:`free_deflection`); in hand contact ball
and hand are one linear system, expanded in Taylor series like the ideal
hand's contact (:func:`arm_contact_expansion`).
"""

from __future__ import annotations

import casadi as ca

from sim.contact import spring_force
from sim.taylor import known, taylor_coefficients

__all__ = ["ARM_KEYS", "arm_contact_expansion", "free_deflection"]

#: Parameters of the arm's hand (hand model ``"arm"``), after the trajectory's
#: data in the parameter vector: Λ_z, the arm's effective vertical mass at the
#: contact point [kg], and the impedance's vertical stiffness K_z [N/m] and
#: damping D_z [N·s/m].
ARM_KEYS = ("arm.effective_mass", "arm.stiffness", "arm.damping")


def arm_contact_expansion(z, v, e, de, t, h, sym: dict, k_hand, trajectory, order: int):
    """Taylor expansion of hand contact with the arm's hand (hand model ``"arm"``).

    The hand is Λ_z behind the impedance K_z, D_z, its command z_c(t) fed
    forward exactly (the arm's controller feeds the commanded acceleration
    through Λ), so that the deflection e = z_H − z_c obeys
    ``Λ_z·ë + D_z·ė + K_z·e = F`` with F = K_H·δ_H the finger force on the hand
    (upward) and ``m·v̇ = −m·g − F`` on the ball; δ_H = z + r − z_c − e. The
    dynamics are linear, as with the ideal hand.

    Parameters
    ----------
    z, v, e, de : casadi.SX
        State at t: the ball's height [m] and velocity [m/s], the hand's
        deflection [m] and its rate [m/s].
    t, h : casadi.SX
        Start time and length of the step [s] (h selects the trajectory piece).
    sym : dict
        Symbolic parameters by key, with :data:`ARM_KEYS`.
    k_hand : casadi.SX
        K_H, the fingers' stiffness [N/m].
    trajectory : controllers.trajectories.HandTrajectory
        The command z_c(t).
    order : int
        The Taylor order N_H.

    Returns
    -------
    zc, vc, ec, dec, zh, guard : list
        Coefficients (orders 0..N_H) of z, v, e, ė, of the hand's height
        z_H = z_c + e and of δ_H.
    """
    g, m, r = sym["gravity"], sym["ball.mass"], sym["ball.radius"]
    lam, k_arm, d_arm = (sym[k] for k in ARM_KEYS)
    command = trajectory.taylor(t, t + h / 2, order, sym["trajectory.amplitude"],
                                sym["trajectory.period"], sym["trajectory.offset"])

    def field(zs, vs, es, des, zcs):
        force = spring_force(zs + r - zcs - es, k_hand)
        return vs, -g - force / m, des, (force - d_arm * des - k_arm * es) / lam

    zc, vc, ec, dec = taylor_coefficients(field, [z, v, e, de], order, [known(command)])
    zh = [a + b for a, b in zip(command, ec)]
    return zc, vc, ec, dec, zh, [a + r - b if n == 0 else a - b
                                 for n, (a, b) in enumerate(zip(zc, zh))]


def free_deflection(e, de, sym: dict):
    """The arm's hand off contact: e(s), ė(s), ë(s) of the free impedance
    ``Λ_z·ë + D_z·ė + K_z·e = 0`` from (e, ė) at s = 0, in closed form for any
    damping: with σ = D_z/(2Λ_z), ω² = K_z/Λ_z and q = ω² − σ²,
    ``e(s) = exp(−σs)·(e·C(s) + (ė + σe)·S(s))`` and
    ``ė(s) = exp(−σs)·(ė·C(s) − (ω²e + σė)·S(s))``, where C = cos(√q·s),
    S = sin(√q·s)/√q for q ≥ 0 and their hyperbolic forms for q < 0 (both
    tend to C = 1, S = s at q = 0, which the floor on √|q| keeps finite).

    Parameters
    ----------
    e, de : casadi.SX
        Deflection [m] and its rate [m/s] at the step's start.
    sym : dict
        Symbolic parameters by key, with :data:`ARM_KEYS`.

    Returns
    -------
    callable
        ``s ↦ (e, ė, ë)`` for an expression s [s].
    """
    lam, k_arm, d_arm = (sym[k] for k in ARM_KEYS)
    sigma = d_arm / (2 * lam)
    omega2 = k_arm / lam
    q = omega2 - sigma * sigma
    root = ca.fmax(ca.sqrt(ca.fabs(q)), 1e-150)

    def at(s):
        decay = ca.exp(-sigma * s)
        c = ca.if_else(q >= 0, ca.cos(root * s), ca.cosh(root * s))
        sn = ca.if_else(q >= 0, ca.sin(root * s), ca.sinh(root * s)) / root
        e_s = decay * (e * c + (de + sigma * e) * sn)
        de_s = decay * (de * c - (omega2 * e + sigma * de) * sn)
        return e_s, de_s, -2 * sigma * de_s - omega2 * e_s

    return at
