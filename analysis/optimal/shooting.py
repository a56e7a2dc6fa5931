"""The periodic cycle in the nonlinear program: the five phases of one orbit
under the decision's hand series, as constraints of a CasADi ``Opti``.

* **flights** are parabolas in closed form: their end states and every path
  constraint along them are exact functions of the start state and duration;
* **contacts** are integrated by multiple shooting with the Taylor-series
  steps of the event-located engine (:func:`sim.vertical.steps.contact_expansion`,
  the same contact laws and orders): each phase is cut into a fixed number of
  equal steps whose length is a decision (the phase duration over the step
  count), kept below the engine's step limit; a node variable holds the state
  at every step boundary (:func:`contact_step_function`);
* **event conditions** (touchdown, lift-off, hand entry, apex, hand exit)
  are equality constraints on the phase ends; **path constraints** (contact
  or its absence, the direction of the ball) are imposed at interior samples
  of every step and flight;
* the **monodromy matrix** M is the product of the state-transition matrices
  of the phases: exact for the flights, the Jacobians of the Taylor steps for
  the contacts. The contact forces vanish on the switching surfaces, so the
  saltation matrices are the identity and M is the Jacobian of the
  stroboscopic map of the discrete flow (to the truncation error of a step).

With the arm's hand (``robot="lwr"``: hand model ``"arm"`` of the engine,
:mod:`sim.vertical.arm_hand`) every node holds (z, v, e, ė), the hand's
deflection from its command and its rate: the flights carry the free hand in
closed form, the contacts expand ball and hand together, the hand surface is
at z_c + e and M is 4×4.

The cycle's time origin is the hand exit; :attr:`Cycle.origin_time` is the
middle of the flight up, the phase origin of the trajectory file.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from analysis.optimal.problem import OptimalControlProblem
from controllers.trajectories import FourierTrajectory
from sim.contact import spring_force
from sim.contact_metrics import (derivative_coefficients, floor_dissipation, floor_force_at,
                                 hand_power_at, hand_work)
from sim.taylor import horner
from sim.vertical.arm_hand import ARM_KEYS, arm_contact_expansion, free_deflection
from sim.vertical.steps import (FLOOR_MODE, HAND_MODE, MODEL_KEYS, TaylorSettings,
                                contact_expansion, contact_step_limit, hand_stiffness,
                                parameter_symbols)

__all__ = ["fourier_series", "hand_motion_function", "contact_step_function", "flight_function",
           "model_symbols", "CycleFunctions", "CycleDecisions", "Cycle", "periodic_cycle"]


def model_symbols(arm: bool):
    """The model parameters' symbol p and its entries by key: the values of
    :data:`~sim.vertical.steps.MODEL_KEYS`, then with the arm's hand those of
    :data:`~sim.vertical.arm_hand.ARM_KEYS`.

    Parameters
    ----------
    arm : bool
        The arm's hand (state (z, v, e, ė)) rather than the ideal one.
    """
    p = ca.SX.sym("p", len(MODEL_KEYS) + (len(ARM_KEYS) if arm else 0))
    sym = parameter_symbols(p[:len(MODEL_KEYS)])
    if arm:
        sym.update(zip(ARM_KEYS, ca.vertsplit(p[len(MODEL_KEYS):])))
    return p, sym


def fourier_series(c, harmonics: int) -> FourierTrajectory:
    """The decision's Fourier series on the coefficient vector c = [c_0, a_k, b_k].

    Parameters
    ----------
    c : casadi symbol
        The 2K + 1 coefficients [m].
    harmonics : int
        K, the number of harmonics.
    """
    return FourierTrajectory(c[0], ca.vertsplit(c[1:harmonics + 1]),
                             ca.vertsplit(c[harmonics + 1:]))


def hand_motion_function(harmonics: int) -> ca.Function:
    """``(t, c, T) ↦ (z_H, dz_H/dt, d²z_H/dt²)`` of the decision's series.

    Parameters
    ----------
    harmonics : int
        K, the number of harmonics of the series.
    """
    t = ca.SX.sym("t")
    c = ca.SX.sym("c", 2 * harmonics + 1)
    period = ca.SX.sym("T")
    return ca.Function("hand", [t, c, period],
                       list(fourier_series(c, harmonics).motion(t, period)))


def contact_step_function(mode: int, harmonics: int, samples: int,
                          settings: TaylorSettings, arm: bool = False) -> ca.Function:
    """One Taylor step of a contact: end state, state-transition matrix,
    guard, velocity, force and power at interior samples, and the hand's
    work (the floor's dissipation) over the step, with the engine's metric
    functions (:mod:`sim.contact_metrics`).

    Parameters
    ----------
    mode : int
        The contact: :data:`sim.vertical.steps.FLOOR_MODE` or
        :data:`~sim.vertical.steps.HAND_MODE`.
    harmonics : int
        K, the number of harmonics of the hand series.
    samples : int
        Interior samples of the step for the path constraints
        (:attr:`~analysis.optimal.transcription.Discretisation.samples`).
    settings : TaylorSettings
        The Taylor orders and step limits of the engine.
    arm : bool
        The arm's hand: state (z, v, e, ė), the hand free on the floor and
        expanded with the ball in hand contact.

    Returns
    -------
    casadi.Function
        ``(x, t, h, c, p) ↦ (end, vec(Φ), δ, v, F, P, W, h_max)``: from the
        state x, (z [m], v [m/s]) or (z, v, e [m], ė [m/s]), at time t [s] over a
        step h [s], with the series coefficients c and the model parameters p
        (:func:`model_symbols`); δ, v, F and P at the interior samples (P zero
        on the floor; the hand's velocity is that of z_c + e), W the hand's
        work or the floor's dissipation [J], h_max the engine's step limit [s].
    """
    x = ca.SX.sym("x", 4 if arm else 2)
    t, h = ca.SX.sym("t"), ca.SX.sym("h")
    z, v = x[0], x[1]
    c = ca.SX.sym("c", 2 * harmonics + 1)
    p, sym = model_symbols(arm)
    trajectory = fourier_series(c, harmonics)
    if arm and mode == HAND_MODE:
        zc, vc, ec, dec, zh, guard = arm_contact_expansion(
            z, v, x[2], x[3], t, h, sym, hand_stiffness(sym), trajectory, settings.hand_order)
        end = ca.vertcat(horner(zc, h), horner(vc, h), horner(ec, h), horner(dec, h))
    else:
        zc, vc, zh, guard = contact_expansion(mode, z, v, t, h, sym, trajectory, settings)
        free = free_deflection(x[2], x[3], sym)(h)[:2] if arm else []
        end = ca.vertcat(horner(zc, h), horner(vc, h), *free)
    phi = ca.jacobian(end, x)
    n = samples
    s = [h * (j + 1) / (n + 1) for j in range(n)]
    penetrations = [horner(guard, x) for x in s]
    pen = ca.vertcat(*penetrations)
    vel = ca.vertcat(*[horner(vc, x) for x in s])
    limit = contact_step_limit(mode, z, v, sym, trajectory, settings)
    if mode == HAND_MODE:
        k_hand = hand_stiffness(sym)
        dzh = derivative_coefficients(zh)
        force = ca.vertcat(*[spring_force(value, k_hand) for value in penetrations])
        power = ca.vertcat(*[hand_power_at(x, guard, dzh, k_hand) for x in s])
        work = hand_work(h, guard, dzh, k_hand, settings.hand_order)
    else:
        r = sym["ball.radius"]
        k_floor, d_floor = sym["floor.stiffness"], sym["floor.damping"]
        force = ca.vertcat(*[floor_force_at(x, zc, r, k_floor, d_floor) for x in s])
        power = ca.SX.zeros(n)
        # For the floor, "work" is the energy it dissipates, −∫ F_F·v dt.
        work = floor_dissipation(h, zc, r, k_floor, d_floor, settings.floor_order)
    return ca.Function(f"ocp_step_{mode}{'_arm' if arm else ''}", [x, t, h, c, p],
                       [end, ca.vec(phi), pen, vel, force, power, work, limit])


def flight_function(samples: int, arm: bool = False) -> ca.Function:
    """A flight in closed form: the parabola, and the arm's free hand.

    Parameters
    ----------
    samples : int
        Interior samples for the path constraints.
    arm : bool
        The arm's hand: state (z, v, e, ė), the hand decaying freely
        (:func:`sim.vertical.arm_hand.free_deflection`).

    Returns
    -------
    casadi.Function
        ``(x, d, p) ↦ (end, Φ, z_j, e_j)``: the state after a flight of d [s]
        from x, its state-transition matrix, and the ball's height and the
        hand's deflection at the interior samples s_j = d·(j + 1)/(n + 1)
        (e_j zero for the ideal hand) [m].
    """
    x = ca.SX.sym("x", 4 if arm else 2)
    d = ca.SX.sym("d")
    p, sym = model_symbols(arm)
    g = sym["gravity"]
    free = free_deflection(x[2], x[3], sym) if arm else None

    def ball(s):
        return [x[0] + x[1] * s - g * s ** 2 / 2, x[1] - g * s]

    end = ca.vertcat(*ball(d), *(free(d)[:2] if arm else []))
    times = [d * (j + 1) / (samples + 1) for j in range(samples)]
    heights = ca.vertcat(*[ball(s)[0] for s in times])
    deflections = ca.vertcat(*[free(s)[0] for s in times]) if arm else ca.SX.zeros(samples)
    return ca.Function(f"ocp_flight{'_arm' if arm else ''}", [x, d, p],
                       [end, ca.jacobian(end, x), heights, deflections])


@dataclass
class CycleFunctions:
    """The symbolic pieces every orbit of one NLP calls (SX functions)."""

    floor_step: ca.Function
    """A Taylor step of the floor contact (:func:`contact_step_function`)."""
    hand_step: ca.Function
    """A Taylor step of the hand contact (:func:`contact_step_function`)."""
    hand: ca.Function
    """The hand's motion (:func:`hand_motion_function`)."""
    flight: ca.Function = None
    """A flight (:func:`flight_function`)."""
    arm: bool = False
    """The arm's hand (state (z, v, e, ė))."""

    @property
    def states(self) -> int:
        """n_x, the length of a node's state: 2, or 4 with the arm's hand."""
        return 4 if self.arm else 2

    @classmethod
    def build(cls, harmonics: int, samples: int, settings: TaylorSettings,
              arm: bool = False) -> "CycleFunctions":
        """The functions of a series of K harmonics.

        Parameters
        ----------
        harmonics : int
            K, the number of harmonics.
        samples : int
            Interior samples of every step.
        settings : TaylorSettings
            The engine's Taylor orders and step limits.
        arm : bool
            The arm's hand (state (z, v, e, ė)).
        """
        return cls(contact_step_function(FLOOR_MODE, harmonics, samples, settings, arm),
                   contact_step_function(HAND_MODE, harmonics, samples, settings, arm),
                   hand_motion_function(harmonics), flight_function(samples, arm), arm)


@dataclass
class CycleDecisions:
    """The decision variables of one orbit (the hand series is shared)."""

    d: ca.MX
    """The five phase durations [s]."""
    x_exit: ca.MX
    """The state (z [m], v [m/s], with the arm's hand e [m], ė [m/s]) at the hand exit."""
    x_floor: ca.MX
    """The states at the step boundaries of the floor contact, (n_x, floor steps + 1)."""
    x_rise: ca.MX
    """The states at the step boundaries of the hand contact while the ball
    rises, (n_x, rise steps + 1); the last one is the apex."""
    x_fall: ca.MX
    """The states at the interior step boundaries of the hand contact while
    it falls, (n_x, fall steps − 1) (its end is :attr:`x_exit`)."""
    offset: ca.MX | None = None
    """The hand's time at the orbit's hand exit [s], a decision of a corner
    model's orbit (its ball leaves the hand at its own phase); None: 0, the
    nominal orbit's, the transcription's time origin."""

    @classmethod
    def variables(cls, opti: ca.Opti, disc, offset: bool = False,
                  states: int = 2) -> "CycleDecisions":
        """New variables of ``opti`` for one orbit (the offset first, if any).

        Parameters
        ----------
        opti : casadi.Opti
            The NLP.
        disc : Discretisation
            The step counts, which fix the number of nodes.
        offset : bool
            The orbit has its own phase offset (a corner model's orbit).
        states : int
            n_x, the length of a node's state (4 with the arm's hand).
        """
        shift = opti.variable() if offset else None
        n = states
        return cls(opti.variable(5), opti.variable(n), opti.variable(n, disc.floor_steps + 1),
                   opti.variable(n, disc.rise_steps + 1), opti.variable(n, disc.fall_steps - 1),
                   shift)

    def named(self) -> dict:
        """The variables by name (``offset`` first, when there is one), as
        :meth:`~analysis.optimal.transcription.Transcription.variables` names them."""
        out = {} if self.offset is None else {"offset": self.offset}
        out.update(d=self.d, x_exit=self.x_exit, x_floor=self.x_floor, x_rise=self.x_rise,
                   x_fall=self.x_fall)
        return out


@dataclass
class Cycle:
    """What the constraints of one orbit leave to the rest of the NLP
    (expressions of its decisions)."""

    monodromy: ca.MX
    """The n_x×n_x monodromy matrix from the hand exit."""
    dissipation: ca.MX
    """The floor's dissipation over the cycle [J]."""
    work: ca.MX
    """The hand's work on the ball over the cycle, W_H [J]."""
    forces: ca.MX
    """The hand force F_H at the interior samples of the hand contact [N]."""
    powers: ca.MX
    """The hand power F_H·dz_H/dt there [W]."""
    floor_forces: ca.MX
    """The floor force at the interior samples of the floor contact [N]."""
    origin_time: ca.MX
    """Time of the middle of the flight up after the hand exit [s]."""
    origin_state: ca.MX
    """The state there (z [m], v [m/s], with the arm's hand e [m], ė [m/s])."""
    to_origin: ca.MX
    """The state-transition matrix from the hand exit to there."""
    k_hand: ca.MX
    """The hand stiffness K_H [N/m] of the orbit's parameters."""
    apex_state: ca.MX
    """The state at the apex (the end of phase 4)."""
    force_times: ca.MX = None
    """The times of :attr:`forces`' samples, on the hand series' clock [s]."""
    velocities: ca.MX = None
    """The ball's velocity at those samples [m/s]."""


def periodic_cycle(opti: ca.Opti, problem: OptimalControlProblem, disc,
                   functions: CycleFunctions, c, p, decisions: CycleDecisions,
                   apex) -> Cycle:
    """One periodic orbit of the five phases under the shared hand series: its
    decisions' constraints (events, paths, periodicity) and its pieces.

    Parameters
    ----------
    opti : casadi.Opti
        The NLP the constraints go to.
    problem : OptimalControlProblem
        Its gravity, ball radius and period T.
    disc : Discretisation
        Step counts and samples.
    functions : CycleFunctions
        The step and hand functions of the NLP.
    c : casadi symbol
        The hand series' coefficients (decisions).
    p : casadi symbol
        The model parameters (:func:`model_symbols`; symbols or values).
    decisions : CycleDecisions
        The orbit's decisions.
    apex : casadi symbol or None
        The task apex the end of phase 4 must reach [m], or None: then only
        the apex state's velocity is fixed (a corner model's orbit).
    """
    params = problem.params
    r = params.ball.radius
    period = problem.task.period
    floor_step, hand_step, hand = functions.floor_step, functions.hand_step, functions.hand
    d, x_exit, x_floor = decisions.d, decisions.x_exit, decisions.x_floor
    x_rise, x_fall, offset = decisions.x_rise, decisions.x_fall, decisions.offset
    n = disc.samples
    nx = functions.states

    def shift(t):
        return t if offset is None else t + offset

    def hand_at(t):
        return hand(shift(t), c, period)

    def surface(x, t):
        """δ_H and its rate at a state and time: the hand at z_c + e."""
        motion = hand_at(t)
        e, de = (x[2], x[3]) if functions.arm else (0, 0)
        return x[0] + r - motion[0] - e, x[1] - motion[1] - de

    def flight(x, duration):
        """(end, Φ) of a flight, and (z − r, δ_H) at its interior samples."""
        end, phi, heights, deflections = functions.flight(x, duration, p)
        return end, phi, heights, deflections

    def flight_path(t0, duration, heights, deflections):
        pens = [heights[j] + r - hand_at(t0 + duration * (j + 1) / (n + 1))[0] - deflections[j]
                for j in range(n)]
        return heights - r, ca.vertcat(*pens)

    monodromy = ca.MX.eye(nx)
    # 1. Flight down from the hand exit (t = 0) to the touchdown.
    x = x_exit
    pen_exit, rate_exit = surface(x, 0)
    opti.subject_to(pen_exit == 0)                           # on the hand surface
    opti.subject_to(rate_exit <= 0)                          # leaving it
    landing, phi, heights, deflections = flight(x, d[0])
    opti.subject_to(landing[0] == r)
    opti.subject_to(landing[1] <= 0)
    heights, pens = flight_path(0, d[0], heights, deflections)
    opti.subject_to(heights >= 0)
    opti.subject_to(pens <= 0)
    opti.subject_to(x_floor[:, 0] == landing)
    monodromy = ca.mtimes(phi, monodromy)
    t = d[0]
    # 2. Floor contact.
    h_floor = d[1] / disc.floor_steps
    peaks_floor = []
    dissipation = 0
    for j in range(disc.floor_steps):
        out = floor_step(x_floor[:, j], shift(t + j * h_floor), h_floor, c, p)
        end, phi, pen, vel, force = out[0], out[1], out[2], out[3], out[4]
        dissipation = dissipation + out[6]
        opti.subject_to(x_floor[:, j + 1] == end)
        opti.subject_to(pen >= 0)
        if j == 0:
            opti.subject_to(h_floor <= out[7])  # within the engine's step limit
        monodromy = ca.mtimes(ca.reshape(phi, nx, nx), monodromy)
        peaks_floor.append(force)
    lift = x_floor[:, -1]
    opti.subject_to(lift[0] == r)
    opti.subject_to(lift[1] >= 0)
    t = d[0] + d[1]
    # 3. Flight up to the hand entry.
    entry, phi, heights, deflections = flight(lift, d[2])
    heights, pens = flight_path(t, d[2], heights, deflections)
    opti.subject_to(heights >= 0)
    opti.subject_to(pens <= 0)
    pen_entry, rate_entry = surface(entry, t + d[2])
    opti.subject_to(pen_entry == 0)
    opti.subject_to(rate_entry >= 0)                         # approaching the hand
    opti.subject_to(x_rise[:, 0] == entry)
    # The middle of this flight, far from every contact switch, is the phase
    # origin of the trajectory file (a smooth section for the playback).
    origin_time = t + d[2] / 2
    origin_state, half, _, _ = flight(lift, d[2] / 2)
    to_origin = ca.mtimes(half, monodromy)
    monodromy = ca.mtimes(phi, monodromy)
    t = t + d[2]
    # 4, 5. Hand contact, rising to the apex, then falling to the exit.
    forces, powers, work, force_times, velocities = [], [], 0, [], []
    k_hand = hand_stiffness(parameter_symbols(p[:len(MODEL_KEYS)]))
    for nodes, steps, duration, sign in ((x_rise, disc.rise_steps, d[3], 1),
                                         (None, disc.fall_steps, d[4], -1)):
        h = duration / steps
        for j in range(steps):
            if nodes is not None:
                x0, x1 = nodes[:, j], nodes[:, j + 1]
            else:
                x0 = x_rise[:, -1] if j == 0 else x_fall[:, j - 1]
                x1 = x_fall[:, j] if j < steps - 1 else x_exit
            out = hand_step(x0, shift(t + j * h), h, c, p)
            end, phi, pen, vel, force, power, w_step, limit = out
            opti.subject_to(x1 == end)
            opti.subject_to(pen >= 0)
            opti.subject_to(sign * vel >= 0)
            if j == 0:
                opti.subject_to(h <= limit)
            monodromy = ca.mtimes(ca.reshape(phi, nx, nx), monodromy)
            forces.append(force)
            powers.append(power)
            velocities.append(vel)
            force_times += [shift(t + j * h + h * (k + 1) / (n + 1)) for k in range(n)]
            work = work + w_step
            if nodes is not None and j == steps - 1:
                opti.subject_to(x1[1] == 0)                           # the apex
                if apex is not None:
                    opti.subject_to(x1[0] == apex)
        t = t + duration
    opti.subject_to(ca.sum1(d) == period)
    opti.subject_to(d >= 1e-4)
    return Cycle(monodromy, dissipation, work, ca.vertcat(*forces), ca.vertcat(*powers),
                 ca.vertcat(*peaks_floor), origin_time, origin_state, to_origin, k_hand,
                 x_rise[:, -1], ca.vertcat(*force_times), ca.vertcat(*velocities))
