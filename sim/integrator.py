"""Integration of the 6-DoF ball over one control tick, every contact switch located.

The robot commands the hand at a fixed rate (1 kHz); over one tick the hand
moves along a given polynomial (a cubic in time per hand coordinate, see
:mod:`sim.closed_loop`). One call of :attr:`BallIntegrator.tick` advances the
ball over the whole tick as a chain of *segments*, each in one contact mode
(flight, floor, fingers, both) up to the first switch of a contact guard or
the tick's end:

* **flight** is solved in closed form: a parabola, and a free rotation at
  constant ω (the ball's inertia is isotropic). The floor touchdown is the root
  of a quadratic; the finger guard is sampled along the flight (with a Hermite
  test for grazes between samples) and its root found by safeguarded Newton.
* **contact** segments use the classical explicit Runge-Kutta method (RK4)
  with a substep chosen at the segment's start from bounds on the contact
  forces over the segment, so that the LuGre friction stays inside RK4's
  stability region and the normal oscillation is resolved.

Why an explicit method: the bristle law makes the tangential slip relax at
the rate ``λ = (σ1 + σ2)·|F_n|·(1/m + r²/I)``: about 3.5·10⁵ s⁻¹ at the
peak floor force of the nominal cycle (235 N), 5·10⁴ s⁻¹ at the fingers. The
mode is overdamped (damping ratio near 90), so it is a pure decay, and the
rest of the dynamics is slow and smooth. An implicit method would need a
17×17 solve per stage; RK4 needs only ``h·λ ≤ 2`` (its real stability
limit is 2.79), which costs 256 substeps per millisecond at the floor's peak,
fewer at the fingers and none in flight, where the ball spends 90 % of the
cycle. The substep counts come in levels 4, 6, 8, 11, ..., 2048 per tick
(ratio √2; one compiled loop per level and mode, a CasADi ``fold``); a
contact harder than the finest level allows is reported as a failure, not
integrated unstably. Segments in which the fingers cannot be reached (a
bound on the approach over the segment) skip the finger guard altogether.

Each contact substep checks the guards at its end. The first substep in
which a guard switches is kept, and after the loop the switch time is
located inside it by safeguarded Newton on the length of an RK4 step from
its start, so the located state is the integrator's own state at the event.
At a contact's end its bristle deflection is reset to zero (docs/model.rst:
the bristle state is held at zero out of contact).

The quadratures ride along: the energies of :mod:`sim.ball` and the integral
of the ball's wrench on the hand, from which the sensor's sample is the mean
over the tick (:mod:`sim.sensor`).

Everything is one CasADi expression graph: the tick function can be
composed with a controller and an observer into one closed-loop function
(:mod:`sim.closed_loop`), evaluated in CasADi's virtual machine or compiled.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from controllers.ports import Layout
from sim.ball import (BALL_KEYS, ENERGY_SIZE, FLOOR_BRISTLE, HAND_BRISTLE, OMEGA, POSITION,
                      QUATERNION, STATE_SIZE, VELOCITY, ball_derivatives, ball_symbols,
                      contact_forces, quaternion_product)
from sim.contact import finger_stiffness
from sim.events import first_crossing, hermite_graze, locate_root
from sim.hand import HandPose, finger_contact
from sim.sensor import wrench_on_hand

__all__ = ["IntegratorSettings", "BallIntegrator", "HAND_COORDINATES", "HAND_COEFFICIENTS",
           "FULL_STATE", "WRENCH_IMPULSE", "TICK_STATUS", "EVENT_NAMES", "hand_coordinates_at"]

#: Hand coordinates driven per tick: position of the {EE} origin and Euler angles.
HAND_COORDINATES = ("x", "y", "z", "psi", "theta1", "theta2")
#: Cubic coefficients per coordinate over a tick: c0 + c1·τ + c2·τ² + c3·τ³.
HAND_COEFFICIENTS = 4 * len(HAND_COORDINATES)
#: Integral of the wrench on the hand over the tick (the sensor's mean sample).
WRENCH_IMPULSE = slice(STATE_SIZE + ENERGY_SIZE, STATE_SIZE + ENERGY_SIZE + 6)
#: Ball state plus the quadratures: energies and the wrench impulse.
FULL_STATE = STATE_SIZE + ENERGY_SIZE + 6

FLIGHT, FLOOR, HAND, BOTH = 0, 1, 2, 3
#: Event codes: +1/−1 floor contact starts/ends, +2/−2 finger contact starts/ends.
EVENT_NAMES = {1: "floor contact starts", -1: "floor contact ends", 2: "finger contact starts",
               -2: "finger contact ends"}
#: Status codes of a tick.
TICK_STATUS = {0: "ok", 1: "more contact switches in one tick than segments",
               2: "contact too stiff for the finest substep level",
               3: "non-finite state"}


@dataclass(frozen=True)
class IntegratorSettings:
    """Numerical settings of the tick integrator."""

    segments: int = 4
    """S, segments per tick (at most S − 1 contact switches in one tick)."""
    levels: int = 19
    """Substep levels round(4·2^(k/2)), k < levels (4, 6, 8, 11, ... 2048 per tick)."""
    stability: float = 2.5
    """Largest h·λ of the friction decay and h·ω of the bristle oscillation [-]
    (RK4's stability limits are 2.79 on the real and 2.83 on the imaginary axis)."""
    resolution: float = 0.02
    """Largest h·ω of the normal contact oscillation [rad] (RK4's error per
    step is about (h·ω)⁵/120 of the amplitude)."""
    flight_samples: int = 8
    """Samples of the finger guard per flight segment."""
    newton_iterations: int = 10
    """Safeguarded Newton iterations to locate a switch."""

    def substeps(self, level: int) -> int:
        """RK4 substeps per tick of a substep level: round(4·2^(level/2)).

        Parameters
        ----------
        level : int
            k, the substep level, 0 ≤ k < :attr:`levels`.
        """
        return int(round(4 * 2 ** (level / 2)))


def hand_coordinates_at(coefficients, tau):
    """Hand coordinates and their rates at time τ into the tick.

    Parameters
    ----------
    coefficients : casadi.SX or casadi.MX
        :data:`HAND_COEFFICIENTS` = 24 cubic coefficients, (c0, c1, c2, c3) of
        each of the :data:`HAND_COORDINATES` in turn [m/sⁿ or rad/sⁿ].
    tau : float, casadi.SX or casadi.MX
        τ, time since the tick's start [s].

    Returns
    -------
    coords, rates : casadi.SX or casadi.MX
        ``(x, y, z, ψ, θ1, θ2)`` [m, rad] and their time derivatives [m/s, rad/s].
    """
    c = ca.reshape(coefficients, 4, len(HAND_COORDINATES))
    powers = ca.vertcat(1, tau, tau * tau, tau * tau * tau)
    dpowers = ca.vertcat(0, 1, 2 * tau, 3 * tau * tau)
    return ca.mtimes(c.T, powers), ca.mtimes(c.T, dpowers)


def _hand_at(coefficients, tau) -> HandPose:
    coords, rates = hand_coordinates_at(coefficients, tau)
    return HandPose.from_coordinates(coords, rates)


def _free_flight(y, tau, sym):
    """The ball after a flight of duration τ (closed form)."""
    g = sym["gravity"]
    p, v, q, w = y[POSITION], y[VELOCITY], y[QUATERNION], y[OMEGA]
    gvec = ca.vertcat(0, 0, -g)
    p1 = p + v * tau + 0.5 * gvec * tau * tau
    v1 = v + gvec * tau
    # Free rotation at constant ω: q(τ) = [cos(|ω|τ/2), sin(|ω|τ/2)·ω/|ω|] ⊗ q.
    speed = ca.sqrt(ca.dot(w, w))
    half = 0.5 * speed * tau
    small = half < 1e-4
    sinc = ca.if_else(small, 1 - half * half / 6 + half ** 4 / 120,
                      ca.sin(half) / ca.if_else(small, 1, half))
    turn = ca.vertcat(ca.cos(half), 0.5 * tau * sinc * w)
    q1 = quaternion_product(turn, q)
    return ca.vertcat(p1, v1, q1, w, ca.DM.zeros(4), y[STATE_SIZE:])


def _guards(y, tau, coefficients, sym):
    """(floor guard δ_F, finger guard margin) at a state and tick time."""
    hand = _hand_at(coefficients, tau)
    geo = finger_contact(y[POSITION], sym["ball.radius"], hand, sym["hand.fingers"],
                         sym["hand.youngs_modulus"], sym["hand.finger_width"],
                         sym["hand.finger_thickness"], sym["hand.finger_length"],
                         sym["hand.plane_offset"], sym["hand.plane_width"])
    return sym["ball.radius"] - y[2], geo


class BallIntegrator:
    """The CasADi functions that advance the 6-DoF ball over a tick.

    Parameters vector: :data:`sim.ball.BALL_KEYS`. Built on first use.

    Parameters
    ----------
    settings : IntegratorSettings, optional
        Segments per tick, substep levels and the stability and resolution
        limits of the contact substeps.
    """

    def __init__(self, settings: IntegratorSettings = IntegratorSettings()):
        self.settings = settings

    # --- layout of the packed vectors -------------------------------------

    @property
    def segment_input_size(self) -> int:
        """[y (19), t, mode, Δt, hand coefficients (24), p]."""
        return FULL_STATE + 3 + HAND_COEFFICIENTS + len(BALL_KEYS)

    # A segment's output: [y (19), t, mode, event code, peak floor force,
    # peak finger force, max height, status].

    def _split_segment_input(self, inp):
        n = FULL_STATE
        y = inp[0:n]
        t, mode, dt = inp[n], inp[n + 1], inp[n + 2]
        coef = inp[n + 3:n + 3 + HAND_COEFFICIENTS]
        p = inp[n + 3 + HAND_COEFFICIENTS:]
        return y, t, mode, dt, coef, p

    # --- the right-hand side ----------------------------------------------

    def _rhs(self, y, tau, coef, sym, floor_on, hand_on):
        hand = _hand_at(coef, tau)
        xdot, edot, forces = ball_derivatives(y[0:STATE_SIZE], hand, sym, floor_on, hand_on)
        return ca.vertcat(xdot, edot, wrench_on_hand(forces, hand)), forces

    def _rk4(self, y, tau, h, coef, sym, floor_on, hand_on):
        k1, f1 = self._rhs(y, tau, coef, sym, floor_on, hand_on)
        k2, _ = self._rhs(y + 0.5 * h * k1, tau + 0.5 * h, coef, sym, floor_on, hand_on)
        k3, _ = self._rhs(y + 0.5 * h * k2, tau + 0.5 * h, coef, sym, floor_on, hand_on)
        k4, _ = self._rhs(y + h * k3, tau + h, coef, sym, floor_on, hand_on)
        return y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4), f1

    # --- flight ---------------------------------------------------------------

    def flight_segment(self, watch_hand: bool = True) -> ca.Function:
        """Flight from t to the first contact or the tick's end (without
        ``watch_hand``: to the floor or the tick's end, for segments in which
        the fingers are out of reach)."""
        return self._flight_segments[watch_hand]

    @cached_property
    def _flight_segments(self) -> dict:
        return {watch: self._build_flight(watch) for watch in (True, False)}

    def _build_flight(self, watch_hand: bool) -> ca.Function:
        s = self.settings
        inp = ca.SX.sym("inp", self.segment_input_size)
        y, t, mode, dt, coef, p = self._split_segment_input(inp)
        sym = ball_symbols(p)
        g, r = sym["gravity"], sym["ball.radius"]
        span = ca.fmax(dt - t, 0)
        z, vz = y[2], y[5]
        # Floor: z(τ) = r on the way down.
        height = ca.fmax(z - r, 0)
        root = (vz + ca.sqrt(vz * vz + 2 * g * height)) / g
        floor_hit = root <= span
        tau = ca.SX.sym("tau")
        ball = _free_flight(y, tau, sym)
        if not watch_hand:
            floor_time = ca.if_else(floor_hit, root, span)
            y1 = ca.substitute(ball, tau, floor_time)
            y1[2] = ca.if_else(floor_hit, r, y1[2])
            t1 = ca.if_else(floor_hit, t + floor_time, dt)
            top = ca.if_else((vz > 0) * (vz / g < floor_time), z + vz * vz / (2 * g),
                             ca.fmax(z, y1[2]))
            out = ca.vertcat(y1, t1, floor_hit * FLOOR, floor_hit, 0, 0, top, 0)
            return ca.Function("flight_far_segment", [inp], [out])
        # Fingers: sample the guard along the flight.
        _, geo = _guards(ball, t + tau, coef, sym)
        margin_fn = ca.Function("margin", [tau, inp], [geo.margin])
        dmargin_fn = ca.Function("dmargin", [tau, inp], [ca.jacobian(geo.margin, tau)])
        n = s.flight_samples
        times = [span * j / n for j in range(n + 1)]
        values = [margin_fn(tj, inp) for tj in times]
        slopes = [dmargin_fn(tj, inp) * (span / n) for tj in times]
        crossed, highs = [], []
        for j in range(1, n + 1):
            grazes, s_peak = hermite_graze(values[j - 1], values[j], slopes[j - 1], slopes[j])
            sign_change = (values[j - 1] <= 0) * (values[j] > 0)
            crossed.append(ca.fmax(sign_change, grazes))
            highs.append(ca.if_else(sign_change, times[j], times[j - 1] + s_peak * span / n))
        found, lo, hi, v_lo, _ = first_crossing(times, values, crossed, highs)
        v_hi = margin_fn(hi, inp)
        hand_time = locate_root(lambda x: margin_fn(x, inp), lambda x: dmargin_fn(x, inp),
                                lo, hi, v_lo, v_hi, s.newton_iterations)
        hand_hit = found * (v_hi > 0)
        hand_time = ca.if_else(hand_hit, ca.fmin(ca.fmax(hand_time, lo), hi), span + 1)
        floor_time = ca.if_else(floor_hit, root, span + 1)
        first_floor = floor_hit * (floor_time <= hand_time)
        first_hand = hand_hit * (1 - first_floor)
        duration = ca.if_else(first_floor, floor_time, ca.if_else(first_hand, hand_time, span))
        y1 = ca.substitute(ball, tau, duration)
        # An exact touchdown puts the ball on the guard; keep it there.
        y1[2] = ca.if_else(first_floor, r, y1[2])
        t1 = ca.if_else(first_floor + first_hand, t + duration, dt)
        mode1 = first_floor * FLOOR + first_hand * HAND
        code = first_floor * 1 + first_hand * 2
        apex_time = vz / g
        top = ca.if_else((vz > 0) * (apex_time < duration), z + vz * vz / (2 * g), ca.fmax(z, y1[2]))
        out = ca.vertcat(y1, t1, mode1, code, 0, 0, top, 0)
        return ca.Function("flight_segment", [inp], [out])

    # --- contact ----------------------------------------------------------

    def _flags(self, mode: int):
        return int(mode in (FLOOR, BOTH)), int(mode in (HAND, BOTH))

    def _body(self, mode: int, watch_hand: bool = True) -> ca.Function:
        """One RK4 substep of a contact mode, on the accumulator
        [y, τ, found, y_before, τ_before, peak floor, peak fingers, max z, inp, h]
        (without ``watch_hand`` the finger guard is not checked: out of reach)."""
        floor_on, hand_on = self._flags(mode)
        n = FULL_STATE
        size = self.segment_input_size
        acc = ca.SX.sym("acc", 2 * n + 6 + (size - n) + 1)
        y = acc[0:n]
        tau, found = acc[n], acc[n + 1]
        y_before, tau_before = acc[n + 2:2 * n + 2], acc[2 * n + 2]
        peak_floor, peak_hand, top = acc[2 * n + 3], acc[2 * n + 4], acc[2 * n + 5]
        rest = acc[2 * n + 6:]
        inp_rest, h = rest[:-1], rest[-1]
        # inp_rest = [t, mode, dt, coef, p] (the segment input without y).
        coef = inp_rest[3:3 + HAND_COEFFICIENTS]
        sym = ball_symbols(inp_rest[3 + HAND_COEFFICIENTS:])
        y_new, forces = self._rk4(y, tau, h, coef, sym, floor_on, hand_on)
        if watch_hand:
            g_floor, geo = _guards(y_new, tau + h, coef, sym)
            switched = ca.logic_or((g_floor > 0) != floor_on, (geo.margin > 0) != hand_on)
        else:
            g_floor = sym["ball.radius"] - y_new[2]
            switched = (g_floor > 0) != floor_on
        first = (1 - found) * switched
        keep = 1 - found
        out = ca.vertcat(
            y_new, tau + h, ca.fmax(found, first),
            ca.if_else(first, y, y_before), ca.if_else(first, tau, tau_before),
            ca.if_else(keep, ca.fmax(peak_floor, forces.floor_normal), peak_floor),
            ca.if_else(keep, ca.fmax(peak_hand, forces.hand_normal), peak_hand),
            ca.if_else(keep, ca.fmax(top, y[2]), top),
            rest)
        return ca.Function(f"substep_{mode}_{int(watch_hand)}", [acc], [out])

    def _locate(self, mode: int, watch_hand: bool = True) -> ca.Function:
        """The switch inside the substep [τ_b, τ_b + h] from y_b: inputs
        [y_b, τ_b, h, inp_rest]; output [y*, τ*, mode*, code, floor normal, finger normal]."""
        s = self.settings
        floor_on, hand_on = self._flags(mode)
        n = FULL_STATE
        size = self.segment_input_size
        arg = ca.SX.sym("arg", n + 2 + size - n)
        y_b, tau_b, h = arg[0:n], arg[n], arg[n + 1]
        inp_rest = arg[n + 2:]
        coef = inp_rest[3:3 + HAND_COEFFICIENTS]
        sym = ball_symbols(inp_rest[3 + HAND_COEFFICIENTS:])
        theta = ca.SX.sym("theta")
        y_theta, _ = self._rk4(y_b, tau_b, theta * h, coef, sym, floor_on, hand_on)
        g_floor, geo = _guards(y_theta, tau_b + theta * h, coef, sym)
        # Out of reach, the finger guard stays at its (negative) flag value.
        margin = geo.margin if watch_hand else ca.SX(-1)
        guards = ca.Function("guards", [theta, arg], [g_floor, margin])
        slopes = ca.Function("slopes", [theta, arg],
                             [ca.jacobian(g_floor, theta), ca.jacobian(margin, theta)])
        g0 = guards(0, arg)
        g1 = guards(1, arg)
        flags = (floor_on, hand_on)
        times, switched = [], []
        for i in range(2):
            sw = (g1[i] > 0) != flags[i]
            root = locate_root(lambda x, i=i: guards(x, arg)[i], lambda x, i=i: slopes(x, arg)[i],
                               0, 1, g0[i], g1[i], s.newton_iterations)
            times.append(ca.if_else(sw, ca.fmin(ca.fmax(root, 0), 1), 2))
            switched.append(sw)
        floor_first = switched[0] * (times[0] <= times[1])
        hand_first = switched[1] * (1 - floor_first)
        theta_star = ca.fmin(times[0], times[1])
        y_star = ca.substitute(y_theta, theta, theta_star)
        tau_star = tau_b + theta_star * h
        floor_after = ca.if_else(floor_first, 1 - floor_on, floor_on)
        hand_after = ca.if_else(hand_first, 1 - hand_on, hand_on)
        # A contact that ends lets its bristles relax to zero.
        y_star[FLOOR_BRISTLE] = y_star[FLOOR_BRISTLE] * floor_after
        y_star[HAND_BRISTLE] = y_star[HAND_BRISTLE] * hand_after
        code = floor_first * (2 * floor_after - 1) + hand_first * 2 * (2 * hand_after - 1)
        hand = _hand_at(coef, tau_star)
        forces = contact_forces(y_star[0:STATE_SIZE], hand, sym, floor_on, hand_on)
        out = ca.vertcat(y_star, tau_star, floor_after + 2 * hand_after, code,
                         forces.floor_normal, forces.hand_normal)
        return ca.Function(f"locate_{mode}_{int(watch_hand)}", [arg], [out])

    def _level_index(self, inp, mode: int):
        """The substep level a contact segment needs (from force bounds over it),
        and whether even the finest level is too coarse."""
        s = self.settings
        y, t, _, dt, coef, p = self._split_segment_input(inp)
        sym = ball_symbols(p)
        floor_on, hand_on = self._flags(mode)
        m, r, g = sym["ball.mass"], sym["ball.radius"], sym["gravity"]
        span = ca.fmax(dt - t, 0)
        mobility = (1 + 1 / sym["ball.inertia_factor"]) / m  # 1/m + r²/I
        rate, bristle, omega2 = 0, 0, 0
        hand = _hand_at(coef, t)
        if floor_on:
            k, d = sym["floor.stiffness"], sym["floor.damping"]
            pen, pen_rate = r - y[2], -y[5]
            pen_b = ca.fmax(pen, 0) + ca.fmax(pen_rate, 0) * span + 0.5 * (g + 50) * span ** 2
            rate_b = ca.fmax(pen_rate + (g + 50) * span, 0)
            force_b = pen_b * (k + d * rate_b)
            sigma = sym["floor.friction.sigma1"] + sym["floor.friction.sigma2"]
            rate = ca.fmax(rate, sigma * force_b * mobility + d * pen_b / m)
            bristle = ca.fmax(bristle, ca.sqrt(sym["floor.friction.sigma0"] * force_b * mobility))
            omega2 = omega2 + (k + d * rate_b) / m
        if hand_on:
            _, geo = _guards(y, t, coef, sym)
            c = ca.reshape(coef, 4, len(HAND_COORDINATES))
            accel = ca.norm_2(ca.vertcat(*[2 * ca.fabs(c[2, i]) + 6 * ca.fabs(c[3, i]) * dt
                                           for i in range(3)]))
            slip = y[VELOCITY] - hand.point_velocity(geo.point)
            pen_rate = -ca.dot(hand.normal, slip)
            pen_b = ca.fmax(geo.penetration, 0) + ca.fmax(pen_rate, 0) * span + \
                0.5 * (accel + g + 50) * span ** 2
            reach = ca.norm_2(slip) * span + 0.5 * (accel + g + 50) * span ** 2
            length = sym["hand.finger_length"]
            near = ca.fmax(geo.distance - reach, 0.05 * length)
            stiffness_b = finger_stiffness(sym["hand.fingers"], sym["hand.youngs_modulus"],
                                           sym["hand.finger_width"], sym["hand.finger_thickness"],
                                           near)
            force_b = stiffness_b * pen_b
            sigma = sym["hand.friction.sigma1"] + sym["hand.friction.sigma2"]
            rate = ca.fmax(rate, sigma * force_b * mobility)
            bristle = ca.fmax(bristle, ca.sqrt(sym["hand.friction.sigma0"] * force_b * mobility))
            omega2 = omega2 + stiffness_b / m
        needed = ca.fmax(span * ca.fmax(rate, bristle) / s.stability,
                         span * ca.sqrt(omega2) / s.resolution)
        level = ca.ceil(2 * ca.log(ca.fmax(needed, 4) / 4) / np.log(2) - 1e-9)
        too_stiff = level > s.levels - 1
        return ca.fmin(ca.fmax(level, 0), s.levels - 1), too_stiff

    def _contact_segment(self, mode: int, level: int, watch_hand: bool = True) -> ca.Function:
        n = FULL_STATE
        steps = self.settings.substeps(level)
        inp = ca.MX.sym("inp", self.segment_input_size)
        y = inp[0:n]
        t = inp[n]
        dt = inp[n + 2]
        rest = inp[n:]
        h = (dt - t) / steps
        acc0 = ca.vertcat(y, t, 0, y, t, 0, 0, y[2], rest, h)
        acc = self._bodies[mode, watch_hand].fold(steps)(acc0)
        found = acc[n + 1]
        y_end = acc[0:n]
        peak_floor, peak_hand, top = acc[2 * n + 3], acc[2 * n + 4], acc[2 * n + 5]
        located = self._locator[mode, watch_hand](found, ca.vertcat(acc[n + 2:2 * n + 2], acc[2 * n + 2], h,
                                                        rest))
        y_star = located[0:n]
        # No switch: the segment ends at the tick's end, in the same mode.
        y1 = ca.if_else(found, y_star, y_end)
        t1 = ca.if_else(found, located[n], dt)
        mode1 = ca.if_else(found, located[n + 1], mode)
        code = ca.if_else(found, located[n + 2], 0)
        peak_floor = ca.fmax(peak_floor, ca.if_else(found, located[n + 3], 0))
        peak_hand = ca.fmax(peak_hand, ca.if_else(found, located[n + 4], 0))
        top = ca.fmax(top, y1[2])
        q = y1[QUATERNION]
        y1 = ca.vertcat(y1[0:6], q / ca.norm_2(q), y1[10:])
        out = ca.vertcat(y1, t1, mode1, code, peak_floor, peak_hand, top, 0)
        return ca.Function(f"contact_{mode}_{int(watch_hand)}_{steps}", [inp], [out])

    #: The contact variants: (mode, whether the finger guard is watched).
    _VARIANTS = ((FLOOR, False), (FLOOR, True), (HAND, True), (BOTH, True))

    @cached_property
    def _bodies(self) -> dict:
        return {v: self._body(*v) for v in self._VARIANTS}

    @cached_property
    def _locator(self) -> dict:
        """Per variant: a conditional that locates a switch only when one was found."""
        out = {}
        for mode, watch in self._VARIANTS:
            fn = self._locate(mode, watch)
            arg = ca.MX.sym("arg", fn.size1_in(0))
            skip = ca.Function(f"skip_{mode}_{int(watch)}", [arg],
                               [ca.MX.zeros(fn.size1_out(0))])
            out[mode, watch] = ca.Function.conditional(f"locate_if_{mode}_{int(watch)}",
                                                       [skip, fn], skip)
        return out

    def _fingers_reachable(self, inp):
        """Whether the finger guard can turn positive within the segment: a
        bound on the penetration's growth from its value and rate at the start
        (ball and hand accelerations, the hand's rotation, a millimetre of margin)."""
        y, t, _, dt, coef, p = self._split_segment_input(inp)
        sym = ball_symbols(p)
        span = ca.fmax(dt - t, 0)
        hand = _hand_at(coef, t)
        _, geo = _guards(y, t, coef, sym)
        approach = -ca.dot(hand.normal, y[VELOCITY] - hand.point_velocity(geo.point))
        c = ca.reshape(coef, 4, len(HAND_COORDINATES))
        accel = ca.norm_2(ca.vertcat(*[2 * ca.fabs(c[2, i]) + 6 * ca.fabs(c[3, i]) * dt
                                       for i in range(3)]))
        turn = ca.norm_2(hand.angular_velocity) * (ca.norm_2(geo.point - hand.position) + 0.1)
        growth = (ca.fmax(approach, 0) + turn) * span + \
            0.5 * (accel + sym["gravity"] + 100) * span * span
        return geo.penetration + growth + 1e-3 > 0

    @cached_property
    def segment(self) -> ca.Function:
        """One segment in whichever mode and level the state needs (a switch).

        Only what the current mode needs is evaluated: a segment at the tick's
        end does nothing, and the substep level is computed for the active
        mode alone (CasADi conditionals evaluate one branch)."""
        s = self.settings
        size = self.segment_input_size
        # Per mode: (branch, too stiff) from the state.
        choosers = []
        for md in (FLIGHT, FLOOR, HAND, BOTH):
            inp = ca.SX.sym("inp", size)
            if md == FLIGHT:
                branch, stiff = ca.if_else(self._fingers_reachable(inp), 2, 1), 0
            else:
                level, stiff = self._level_index(inp, md)
                k = [v[0] for v in self._VARIANTS].index(md)
                if md == FLOOR:  # two variants: with and without the finger guard
                    k = k + self._fingers_reachable(inp)
                branch = 3 + k * s.levels + level
            choosers.append(ca.Function(f"choose_{md}", [inp], [branch, stiff]))
        chooser = ca.Function.conditional("choose", choosers, choosers[0])
        idle_in = ca.MX.sym("inp", size)
        iy, it, imode, _, _, _ = self._split_segment_input(idle_in)
        idle = ca.Function("idle", [idle_in], [ca.vertcat(iy, it, imode, 0, 0, 0, iy[2], 0)])
        branches = [idle, self.flight_segment(False), self.flight_segment(True)]
        for md, watch in self._VARIANTS:
            branches += [self._contact_segment(md, lv, watch) for lv in range(s.levels)]
        switch = ca.Function.conditional("segment_switch", branches, idle)
        a_inp = ca.MX.sym("inp", size)
        _, _, a_mode, _, _, _ = self._split_segment_input(a_inp)
        index, too_stiff = chooser(a_mode, a_inp)
        out = switch(index, a_inp)
        status = ca.fmax(out[FULL_STATE + 6], 2 * too_stiff)
        active = ca.Function("active_segment", [a_inp], [ca.vertcat(out[0:FULL_STATE + 6], status)])
        m_inp = ca.MX.sym("inp", size)
        _, m_t, _, m_dt, _, _ = self._split_segment_input(m_inp)
        run = ca.Function.conditional("segment_if_time_left", [idle, active], idle)
        out = run(m_t < m_dt, m_inp)
        return ca.Function("segment", [m_inp], [out])

    # --- the tick -----------------------------------------------------------

    @property
    def tick_inputs(self) -> Layout:
        """The packed input of :attr:`tick`: the ball state with its quadratures
        ``y`` (:data:`FULL_STATE`), the contact ``mode``, the tick ``dt`` [s],
        the hand's cubic ``coefficients`` per coordinate (c0..c3 of x, then of
        y, …; :data:`HAND_COEFFICIENTS`) and the ball parameters ``p``
        (:data:`sim.ball.BALL_KEYS`)."""
        return Layout("tick input", [("y", FULL_STATE), ("mode", 1), ("dt", 1),
                                     ("coefficients", HAND_COEFFICIENTS), ("p", len(BALL_KEYS))])

    @property
    def tick_outputs(self) -> Layout:
        """The packed output of :attr:`tick`: ``y``, ``mode``, ``status``
        (:data:`TICK_STATUS`), the ``event_times`` [s from the tick's start]
        and ``event_codes`` of its S segments, ``peak_floor_force`` and
        ``peak_hand_force`` [N] and ``max_height`` [m]."""
        segments = self.settings.segments
        return Layout("tick output", [("y", FULL_STATE), ("mode", 1), ("status", 1),
                                      ("event_times", segments), ("event_codes", segments),
                                      ("peak_floor_force", 1), ("peak_hand_force", 1),
                                      ("max_height", 1)])

    @property
    def tick_input_size(self) -> int:
        """Length of :attr:`tick_inputs`."""
        return self.tick_inputs.size

    @property
    def tick_output_size(self) -> int:
        """Length of :attr:`tick_outputs`."""
        return self.tick_outputs.size

    @cached_property
    def tick(self) -> ca.Function:
        """Advance the ball over one tick: packed input → packed output
        (:attr:`tick_inputs`, :attr:`tick_outputs`)."""
        n = FULL_STATE
        inp = ca.MX.sym("inp", self.tick_input_size)
        parts = self.tick_inputs.split(inp)
        y, mode, dt = parts["y"], parts["mode"], parts["dt"]
        tail = ca.vertcat(parts["coefficients"], parts["p"])
        t = 0
        status = 0
        times, codes = [], []
        peak_floor = peak_hand = 0
        top = y[2]
        for _ in range(self.settings.segments):
            out = self.segment(ca.vertcat(y, t, mode, dt, tail))
            y, t, mode = out[0:n], out[n], out[n + 1]
            times.append(t)
            codes.append(out[n + 2])
            peak_floor = ca.fmax(peak_floor, out[n + 3])
            peak_hand = ca.fmax(peak_hand, out[n + 4])
            top = ca.fmax(top, out[n + 5])
            status = ca.fmax(status, out[n + 6])
        status = ca.if_else(t < dt, ca.fmax(status, 1), status)
        total = ca.sum1(y)
        finite = ca.logic_and(total == total, ca.fabs(total) < np.inf)
        status = ca.if_else(finite, status, 3)
        out = self.tick_outputs.pack(y=y, mode=mode, status=status, event_times=ca.vertcat(*times),
                                     event_codes=ca.vertcat(*codes), peak_floor_force=peak_floor,
                                     peak_hand_force=peak_hand, max_height=top)
        return ca.Function("tick", [inp], [out])
