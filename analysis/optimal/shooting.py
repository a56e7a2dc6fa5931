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
from sim.vertical.steps import (FLOOR_MODE, HAND_MODE, MODEL_KEYS, TaylorSettings,
                                contact_expansion, contact_step_limit, hand_stiffness,
                                parameter_symbols)

__all__ = ["fourier_series", "hand_motion_function", "contact_step_function", "CycleFunctions",
           "CycleDecisions", "Cycle", "periodic_cycle"]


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
                          settings: TaylorSettings) -> ca.Function:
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

    Returns
    -------
    casadi.Function
        ``(z, v, t, h, c, p) ↦ (end, vec(Φ), δ, v, F, P, W, h_max)``: from the
        state (z [m], v [m/s]) at time t [s] over a step h [s], with the
        series coefficients c and the model parameters p
        (:data:`~sim.vertical.steps.MODEL_KEYS`); δ, v, F and P at the
        interior samples (P zero on the floor), W the hand's work or the
        floor's dissipation [J], h_max the engine's step limit [s].
    """
    z, v, t, h = (ca.SX.sym(n) for n in ("z", "v", "t", "h"))
    c = ca.SX.sym("c", 2 * harmonics + 1)
    p = ca.SX.sym("p", len(MODEL_KEYS))
    sym = parameter_symbols(p)
    trajectory = fourier_series(c, harmonics)
    zc, vc, zh, guard = contact_expansion(mode, z, v, t, h, sym, trajectory, settings)
    end = ca.vertcat(horner(zc, h), horner(vc, h))
    phi = ca.jacobian(end, ca.vertcat(z, v))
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
    return ca.Function(f"ocp_step_{mode}", [z, v, t, h, c, p],
                       [end, ca.vec(phi), pen, vel, force, power, work, limit])


@dataclass
class CycleFunctions:
    """The symbolic pieces every orbit of one NLP calls (SX functions)."""

    floor_step: ca.Function
    """A Taylor step of the floor contact (:func:`contact_step_function`)."""
    hand_step: ca.Function
    """A Taylor step of the hand contact (:func:`contact_step_function`)."""
    hand: ca.Function
    """The hand's motion (:func:`hand_motion_function`)."""

    @classmethod
    def build(cls, harmonics: int, samples: int, settings: TaylorSettings) -> "CycleFunctions":
        """The functions of a series of K harmonics.

        Parameters
        ----------
        harmonics : int
            K, the number of harmonics.
        samples : int
            Interior samples of every step.
        settings : TaylorSettings
            The engine's Taylor orders and step limits.
        """
        return cls(contact_step_function(FLOOR_MODE, harmonics, samples, settings),
                   contact_step_function(HAND_MODE, harmonics, samples, settings),
                   hand_motion_function(harmonics))


@dataclass
class CycleDecisions:
    """The decision variables of one orbit (the hand series is shared)."""

    d: ca.MX
    """The five phase durations [s]."""
    x_exit: ca.MX
    """The state (z [m], v [m/s]) at the hand exit."""
    x_floor: ca.MX
    """The states at the step boundaries of the floor contact, (2, floor steps + 1)."""
    x_rise: ca.MX
    """The states at the step boundaries of the hand contact while the ball
    rises, (2, rise steps + 1); the last one is the apex."""
    x_fall: ca.MX
    """The states at the interior step boundaries of the hand contact while
    it falls, (2, fall steps − 1) (its end is :attr:`x_exit`)."""
    offset: ca.MX | None = None
    """The hand's time at the orbit's hand exit [s], a decision of a corner
    model's orbit (its ball leaves the hand at its own phase); None: 0, the
    nominal orbit's, the transcription's time origin."""

    @classmethod
    def variables(cls, opti: ca.Opti, disc, offset: bool = False) -> "CycleDecisions":
        """New variables of ``opti`` for one orbit (the offset first, if any).

        Parameters
        ----------
        opti : casadi.Opti
            The NLP.
        disc : Discretisation
            The step counts, which fix the number of nodes.
        offset : bool
            The orbit has its own phase offset (a corner model's orbit).
        """
        shift = opti.variable() if offset else None
        return cls(opti.variable(5), opti.variable(2), opti.variable(2, disc.floor_steps + 1),
                   opti.variable(2, disc.rise_steps + 1), opti.variable(2, disc.fall_steps - 1),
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
    """The 2×2 monodromy matrix from the hand exit."""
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
    """The state (z [m], v [m/s]) there."""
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
        The model parameters (:data:`~sim.vertical.steps.MODEL_KEYS`; symbols
        or values).
    decisions : CycleDecisions
        The orbit's decisions.
    apex : casadi symbol or None
        The task apex the end of phase 4 must reach [m], or None: then only
        the apex state's velocity is fixed (a corner model's orbit).
    """
    params = problem.params
    g, r = params.gravity, params.ball.radius
    period = problem.task.period
    floor_step, hand_step, hand = functions.floor_step, functions.hand_step, functions.hand
    d, x_exit, x_floor = decisions.d, decisions.x_exit, decisions.x_floor
    x_rise, x_fall, offset = decisions.x_rise, decisions.x_fall, decisions.offset
    n = disc.samples

    def shift(t):
        return t if offset is None else t + offset

    def hand_at(t):
        return hand(shift(t), c, period)

    def flight(x, duration):
        return ca.vertcat(x[0] + x[1] * duration - g * duration ** 2 / 2, x[1] - g * duration)

    def flight_path(x, t0, duration):
        """(z − r, δ_H) at interior samples of a flight."""
        heights, pens = [], []
        for j in range(n):
            s = duration * (j + 1) / (n + 1)
            zs = x[0] + x[1] * s - g * s ** 2 / 2
            heights.append(zs - r)
            pens.append(zs + r - hand_at(t0 + s)[0])
        return ca.vertcat(*heights), ca.vertcat(*pens)

    monodromy = ca.MX.eye(2)
    # 1. Flight down from the hand exit (t = 0) to the touchdown.
    t = 0
    x = x_exit
    opti.subject_to(x[0] + r - hand_at(0)[0] == 0)          # on the hand surface
    opti.subject_to(x[1] - hand_at(0)[1] <= 0)              # leaving it
    landing = flight(x, d[0])
    opti.subject_to(landing[0] == r)
    opti.subject_to(landing[1] <= 0)
    heights, pens = flight_path(x, 0, d[0])
    opti.subject_to(heights >= 0)
    opti.subject_to(pens <= 0)
    opti.subject_to(x_floor[:, 0] == landing)
    monodromy = ca.mtimes(ca.vertcat(ca.horzcat(1, d[0]), ca.horzcat(0, 1)), monodromy)
    t = d[0]
    # 2. Floor contact.
    h_floor = d[1] / disc.floor_steps
    peaks_floor = []
    dissipation = 0
    for j in range(disc.floor_steps):
        out = floor_step(x_floor[0, j], x_floor[1, j], shift(t + j * h_floor), h_floor, c, p)
        end, phi, pen, vel, force = out[0], out[1], out[2], out[3], out[4]
        dissipation = dissipation + out[6]
        opti.subject_to(x_floor[:, j + 1] == end)
        opti.subject_to(pen >= 0)
        if j == 0:
            opti.subject_to(h_floor <= out[7])  # within the engine's step limit
        monodromy = ca.mtimes(ca.reshape(phi, 2, 2), monodromy)
        peaks_floor.append(force)
    lift = x_floor[:, -1]
    opti.subject_to(lift[0] == r)
    opti.subject_to(lift[1] >= 0)
    t = d[0] + d[1]
    # 3. Flight up to the hand entry.
    entry = flight(lift, d[2])
    heights, pens = flight_path(lift, t, d[2])
    opti.subject_to(heights >= 0)
    opti.subject_to(pens <= 0)
    hand_entry = hand_at(t + d[2])
    opti.subject_to(entry[0] + r - hand_entry[0] == 0)
    opti.subject_to(entry[1] - hand_entry[1] >= 0)          # approaching the hand
    opti.subject_to(x_rise[:, 0] == entry)
    # The middle of this flight, far from every contact switch, is the phase
    # origin of the trajectory file (a smooth section for the playback).
    origin_time = t + d[2] / 2
    origin_state = flight(lift, d[2] / 2)
    to_origin = ca.mtimes(ca.vertcat(ca.horzcat(1, d[2] / 2), ca.horzcat(0, 1)), monodromy)
    monodromy = ca.mtimes(ca.vertcat(ca.horzcat(1, d[2]), ca.horzcat(0, 1)), monodromy)
    t = t + d[2]
    # 4, 5. Hand contact, rising to the apex, then falling to the exit.
    forces, powers, work, force_times, velocities = [], [], 0, [], []
    k_hand = hand_stiffness(parameter_symbols(p))
    for nodes, steps, duration, sign in ((x_rise, disc.rise_steps, d[3], 1),
                                         (None, disc.fall_steps, d[4], -1)):
        h = duration / steps
        for j in range(steps):
            if nodes is not None:
                x0, x1 = nodes[:, j], nodes[:, j + 1]
            else:
                x0 = x_rise[:, -1] if j == 0 else x_fall[:, j - 1]
                x1 = x_fall[:, j] if j < steps - 1 else x_exit
            out = hand_step(x0[0], x0[1], shift(t + j * h), h, c, p)
            end, phi, pen, vel, force, power, w_step, limit = out
            opti.subject_to(x1 == end)
            opti.subject_to(pen >= 0)
            opti.subject_to(sign * vel >= 0)
            if j == 0:
                opti.subject_to(h <= limit)
            monodromy = ca.mtimes(ca.reshape(phi, 2, 2), monodromy)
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
