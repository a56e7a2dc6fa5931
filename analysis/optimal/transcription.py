"""Transcription of the periodic optimal-control problem into a nonlinear
program (CasADi ``Opti``), solved by IPOPT.

The problem is stated in :mod:`analysis.optimal.problem`; this module decides
how it is discretised:

* **flights** are parabolas in closed form: their end states and every path
  constraint along them are exact functions of the start state and duration;
* **contacts** are integrated by multiple shooting with the Taylor-series
  steps of the event-located engine (:func:`sim.vertical.steps.contact_expansion`,
  the same contact laws and orders): each phase is cut into a fixed number of
  equal steps whose length is a decision (the phase duration over the step
  count), kept below the engine's step limit; a node variable holds the state
  at every step boundary;
* **event conditions** (touchdown, lift-off, hand entry, apex, hand exit)
  are equality constraints on the phase ends; **path constraints** (contact
  or its absence, the direction of the ball, the epigraphs of the peak
  objectives) are imposed at interior samples of every step and flight, and
  the hand limits at :attr:`Discretisation.limit_samples` phases of the
  period (the optimum is checked afterwards on a 20 times finer grid);
* the **monodromy matrix** M is the product of the state-transition matrices
  of the phases: exact for the flights, the Jacobians of the Taylor steps for
  the contacts. The contact forces vanish on the switching surfaces, so the
  saltation matrices are the identity and M is the Jacobian of the
  stroboscopic map of the discrete flow (to the truncation error of a step).

The transcription's time origin is the hand exit; the solution is shifted so
that its phase 0 lies in the middle of the flight up, far from any contact
switch (a smooth stroboscopic section), and its predicted state and
monodromy matrix are those of that point.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from analysis.optimal.initial_guess import baseline_guess
from analysis.optimal.problem import OptimalControlProblem
from controllers.trajectories import FourierTrajectory
from sim.contact import spring_force
from sim.contact_metrics import (derivative_coefficients, floor_dissipation, floor_force_at,
                                 hand_power_at, hand_work)
from sim.taylor import horner
from sim.vertical.steps import (FLOOR_MODE, HAND_MODE, MODEL_KEYS, TaylorSettings,
                                contact_expansion, contact_step_limit, hand_stiffness,
                                parameter_symbols)

__all__ = ["Discretisation", "OptimalResult", "solve", "Transcription"]

_INDEX = {k: i for i, k in enumerate(MODEL_KEYS)}
_CODESIGN_KEYS = ("hand.finger_thickness", "hand.contact_distance")


@dataclass(frozen=True)
class Discretisation:
    """How finely the problem is transcribed."""

    floor_steps: int = 6
    """Taylor steps of the floor contact."""
    rise_steps: int = 3
    """Taylor steps of the hand contact while the ball rises."""
    fall_steps: int = 4
    """Taylor steps of the hand contact while it falls."""
    samples: int = 6
    """Interior samples of every step and flight for the path constraints."""
    limit_samples: int = 400
    """Phases of the period at which the hand limits are imposed."""
    limit_tightening: float = 0.005
    """The limits are imposed this much (relatively) tighter at the samples, so
    that they also hold between them (checked on a 20 times finer grid) [-]."""
    regularisation: float = 1e-4
    """Weight of the hand's mean square acceleration (over its limit squared),
    relative to the objective's scale (see :class:`Transcription`) [-]."""


@dataclass
class OptimalResult:
    """The outcome of one solve.

    Attributes
    ----------
    status : ``"optimal"``, ``"infeasible"`` (IPOPT found no feasible point:
        infeasible problem detected, restoration failed or local
        infeasibility) or ``"failed"`` (IPOPT stopped for another reason);
        ``reason`` says more.
    reason : why the solve is not optimal (IPOPT's status, its iterations and
        the problem); None for an optimum.
    problem : the problem solved.
    objective_value : the objective at the solution, without the regularisation
        [J, W, N or -]: W_H [J], max |F_H·dz_H/dt| [W], max |F_H| [N] or the
        bound ρ̄ on ρ(M) [-]; None when the solve failed.
    trajectory : the hand motion (numeric Fourier series), or None.
    hand : co-designed finger parameters (thickness, contact distance [m]) or None.
    durations : the five phase durations [s].
    state : the predicted orbit state (z, v) at phase 0 of the trajectory,
        the middle of the flight up.
    monodromy : the predicted 2×2 monodromy matrix there (the Jacobian of the
        stroboscopic map at phase 0).
    predicted : predicted metrics keyed like the orbit metrics: work and
        dissipation exact (Gauss-Legendre on the steps), contact times exact,
        peaks the largest of the transcription's samples (a lower bound).
    limit_violation : largest violation of the hand limits on a fine grid,
        relative to each limit [-] (<= 0: within the limits).
    solve_seconds, iterations, ipopt_status : solver statistics: IPOPT's wall
        time [s] (:func:`analysis.optimal.workflow.optimize` adds that of the
        fixed-hand solve a co-design starts from), its iteration count and its
        return status.
    values : every decision at the solution (the initial guess of a warm start).
    """

    status: str
    reason: str | None
    problem: OptimalControlProblem
    objective_value: float | None = None
    trajectory: FourierTrajectory | None = None
    hand: dict | None = None
    durations: np.ndarray | None = None
    state: np.ndarray | None = None
    monodromy: np.ndarray | None = None
    predicted: dict = field(default_factory=dict)
    limit_violation: float | None = None
    solve_seconds: float = 0.0
    iterations: int = 0
    ipopt_status: str = ""
    values: dict | None = None
    origin_shift: float = 0.0
    """Time from the hand exit (the transcription's t = 0) to phase 0 [s]."""

    @property
    def multipliers(self) -> np.ndarray:
        """Eigenvalues of the predicted :attr:`monodromy`, largest modulus first."""
        mult = np.linalg.eigvals(self.monodromy)
        return mult[np.argsort(-np.abs(mult), kind="stable")]

    @property
    def spectral_radius(self) -> float:
        """ρ, the largest modulus of the predicted multipliers [-]."""
        return float(np.max(np.abs(self.multipliers)))

    @property
    def ok(self) -> bool:
        """The solve found an optimum (``status == "optimal"``)."""
        return self.status == "optimal"


class Transcription:
    """The NLP of one problem (built once; solved cold or warm).

    Parameters
    ----------
    problem : the problem.
    discretisation : step counts and samples.
    settings : the Taylor orders and step limits (the engine's by default).
    """

    def __init__(self, problem: OptimalControlProblem,
                 discretisation: Discretisation | None = None,
                 settings: TaylorSettings | None = None):
        self.problem = problem
        self.disc = discretisation or Discretisation()
        self.settings = settings or TaylorSettings()
        self.K = problem.harmonics
        #: Typical size of each objective (the paper's values at the default
        #: point): the scale of the regularisation.
        self._scale = {"energy": 0.7, "peak-power": 44.0, "peak-force": 38.0, "stability": 0.64}
        self._build()

    # --- symbolic pieces (SX functions, called with the NLP's symbols) ------

    def contact_step_function(self, mode: int) -> ca.Function:
        """One Taylor step of a contact: end state, state-transition matrix,
        guard, velocity, force and power at interior samples, and the hand's
        work (the floor's dissipation) over the step, with the engine's metric
        functions (:mod:`sim.contact_metrics`).

        Parameters
        ----------
        mode : int
            The contact: :data:`sim.vertical.steps.FLOOR_MODE` or
            :data:`~sim.vertical.steps.HAND_MODE`.

        Returns
        -------
        casadi.Function
            ``(z, v, t, h, c, p) ↦ (end, vec(Φ), δ, v, F, P, W, h_max)``: from the
            state (z [m], v [m/s]) at time t [s] over a step h [s], with the
            series coefficients c and the model parameters p
            (:data:`~sim.vertical.steps.MODEL_KEYS`); δ, v, F and P at
            :attr:`Discretisation.samples` interior samples (P zero on the
            floor), W the hand's work or the floor's dissipation [J], h_max the
            engine's step limit [s].
        """
        z, v, t, h = (ca.SX.sym(n) for n in ("z", "v", "t", "h"))
        c = ca.SX.sym("c", 2 * self.K + 1)
        p = ca.SX.sym("p", len(MODEL_KEYS))
        sym = parameter_symbols(p)
        trajectory = self._series(c)
        zc, vc, zh, guard = contact_expansion(mode, z, v, t, h, sym, trajectory, self.settings)
        end = ca.vertcat(horner(zc, h), horner(vc, h))
        phi = ca.jacobian(end, ca.vertcat(z, v))
        n = self.disc.samples
        s = [h * (j + 1) / (n + 1) for j in range(n)]
        penetrations = [horner(guard, x) for x in s]
        pen = ca.vertcat(*penetrations)
        vel = ca.vertcat(*[horner(vc, x) for x in s])
        limit = contact_step_limit(mode, z, v, sym, trajectory, self.settings)
        if mode == HAND_MODE:
            k_hand = hand_stiffness(sym)
            dzh = derivative_coefficients(zh)
            force = ca.vertcat(*[spring_force(value, k_hand) for value in penetrations])
            power = ca.vertcat(*[hand_power_at(x, guard, dzh, k_hand) for x in s])
            work = hand_work(h, guard, dzh, k_hand, self.settings.hand_order)
        else:
            r = sym["ball.radius"]
            k_floor, d_floor = sym["floor.stiffness"], sym["floor.damping"]
            force = ca.vertcat(*[floor_force_at(x, zc, r, k_floor, d_floor) for x in s])
            power = ca.SX.zeros(n)
            # For the floor, "work" is the energy it dissipates, −∫ F_F·v dt.
            work = floor_dissipation(h, zc, r, k_floor, d_floor, self.settings.floor_order)
        return ca.Function(f"ocp_step_{mode}", [z, v, t, h, c, p],
                           [end, ca.vec(phi), pen, vel, force, power, work, limit])

    def _series(self, c) -> FourierTrajectory:
        """The decision's Fourier series on the coefficient vector c = [c_0, a_k, b_k]."""
        return FourierTrajectory(c[0], ca.vertsplit(c[1:self.K + 1]), ca.vertsplit(c[self.K + 1:]))

    def _hand_function(self) -> ca.Function:
        """``(t, c, T) ↦ (z_H, dz_H/dt, d²z_H/dt²)`` of the decision's series."""
        t = ca.SX.sym("t")
        c = ca.SX.sym("c", 2 * self.K + 1)
        period = ca.SX.sym("T")
        return ca.Function("hand", [t, c, period], list(self._series(c).motion(t, period)))

    # --- the NLP ------------------------------------------------------------

    def _build(self) -> None:
        prob, disc = self.problem, self.disc
        params = prob.params
        opti = ca.Opti()
        self.opti = opti
        K = self.K
        period = prob.task.period
        self.p_values = np.array([float(params.get(k)) if k != "trajectory.period" else period
                                  for k in MODEL_KEYS])
        self.c = opti.variable(2 * K + 1)
        self.d = opti.variable(5)
        self.x_exit = opti.variable(2)
        self.x_floor = opti.variable(2, disc.floor_steps + 1)
        self.x_rise = opti.variable(2, disc.rise_steps + 1)
        self.x_fall = opti.variable(2, disc.fall_steps - 1)
        # Parameters, not constants: one NLP serves neighbouring parameter points
        # and tasks (warm starts).
        self.p_parameter = opti.parameter(len(MODEL_KEYS))
        self.apex = opti.parameter()
        opti.set_value(self.p_parameter, self.p_values)
        opti.set_value(self.apex, prob.task.apex_height)
        self.apex_value = prob.task.apex_height
        p = self.p_parameter
        self.codesign_vars = None
        if prob.codesign:
            # Logarithms relative to the given fingers: well scaled (K_H ∝ h³/l³
            # spans decades) and positive whatever the iterate.
            self.codesign_vars = opti.variable(2)
            self._codesign_reference = np.array([params.hand.finger_thickness,
                                                 params.hand.contact_distance])
            thickness = self._codesign_reference[0] * ca.exp(self.codesign_vars[0])
            distance = self._codesign_reference[1] * ca.exp(self.codesign_vars[1])
            parts = ca.vertsplit(p)
            parts[_INDEX["hand.finger_thickness"]] = thickness
            parts[_INDEX["hand.contact_distance"]] = distance
            p = ca.vertcat(*parts)
            self.codesign_values = ca.vertcat(thickness, distance)
        self.p = p
        floor_step = self.contact_step_function(FLOOR_MODE)
        hand_step = self.contact_step_function(HAND_MODE)
        hand = self._hand_function()
        c, d = self.c, self.d
        steps = (floor_step, hand_step, hand)
        nominal = self._orbit_block(p, d, self.x_exit, self.x_floor, self.x_rise, self.x_fall,
                                    self.apex, steps)
        self.origin_time = nominal["origin_time"]
        self.origin_state = nominal["origin_state"]
        self.to_origin = nominal["to_origin"]
        monodromy, dissipation, work = nominal["monodromy"], nominal["dissipation"], nominal["work"]
        forces, powers = nominal["forces"], nominal["powers"]
        peaks_floor = nominal["floor_forces"]
        k_hand = nominal["k_hand"]
        # The hand's workspace, speed and acceleration.
        lim = prob.limits
        phases = period * np.arange(disc.limit_samples) / disc.limit_samples
        hz, hv, ha = hand.map(disc.limit_samples)(ca.DM(phases).T, c, period)
        tight = 1 - disc.limit_tightening
        opti.subject_to(opti.bounded(lim.height_min / tight, hz.T, lim.height_max * tight))
        opti.subject_to(opti.bounded(-lim.speed * tight, hv.T, lim.speed * tight))
        opti.subject_to(opti.bounded(-lim.acceleration * tight, ha.T, lim.acceleration * tight))
        # Stability: the Jury conditions of M/ρ for ρ = 1 − margin (or ρ̄).
        det = monodromy[0, 0] * monodromy[1, 1] - monodromy[0, 1] * monodromy[1, 0]
        tr = monodromy[0, 0] + monodromy[1, 1]
        # A millionth inside: IPOPT meets constraints only to its tolerance.
        rho_max = (1 - prob.stability_margin) * (1 - 1e-6)
        objective = prob.objective
        self.epigraph = None
        if objective == "stability":
            rho = self.epigraph = opti.variable()
            opti.subject_to(opti.bounded(1e-3, rho, rho_max))
        else:
            rho = rho_max
        opti.subject_to(opti.bounded(-rho ** 2, det, rho ** 2))
        opti.subject_to(rho * tr <= rho ** 2 + det)
        opti.subject_to(-rho * tr <= rho ** 2 + det)
        self.corners = []
        if prob.robust is not None:
            self._robust_constraints(p, steps, nominal)
        if objective == "energy":
            cost = work
        elif objective == "peak-power":
            self.epigraph = opti.variable()
            opti.subject_to(opti.bounded(-self.epigraph, powers, self.epigraph))
            cost = self.epigraph
        elif objective == "peak-force":
            self.epigraph = opti.variable()
            opti.subject_to(forces <= self.epigraph)
            cost = self.epigraph
        else:
            cost = rho
        # The task leaves directions along which no objective changes (the
        # energy, for one, depends on the touchdown speed alone): a small
        # penalty on the hand's mean square acceleration makes the optimum unique
        # and smooth without moving the objective beyond its solver tolerance.
        effort = ca.sumsqr(ha) / (disc.limit_samples * lim.acceleration ** 2)
        self.cost = cost
        opti.minimize(cost + disc.regularisation * self._scale[objective] * effort)
        if prob.codesign:
            bounds = prob.bounds
            ref = self._codesign_reference
            lo, hi = self._codesign_box()
            # A millionth inside the box: IPOPT meets bounds to its tolerance only,
            # and the fingers written to the file must lie within the parameters'.
            inset = 1e-6
            lo_h, hi_h = np.log(np.array([lo[0], hi[0]]) / ref[0]) + [inset, -inset]
            lo_l, hi_l = np.log(np.array([lo[1], hi[1]]) / ref[1]) + [inset, -inset]
            opti.subject_to(opti.bounded(lo_h, self.codesign_vars[0], hi_h))
            opti.subject_to(opti.bounded(lo_l, self.codesign_vars[1], hi_l))
            h_f, l_c = self.codesign_values[0], self.codesign_values[1]
            # Bending stress at the clamp, σ = 6·F·l/(n_f·b·h²), and small deflection.
            hp = params.hand
            # (as ratios: the constraints stay of order one, see IPOPT_OPTIONS).
            stress = 6 * forces * l_c / (hp.fingers * hp.finger_width * h_f ** 2)
            opti.subject_to(stress / bounds.allowed_stress <= 1)
            opti.subject_to(forces / (k_hand * bounds.deflection_ratio * l_c) <= 1)
        self.monodromy = monodromy
        self.dissipation = dissipation
        self.work = work
        self.forces = forces
        self.powers = powers
        self.floor_forces = peaks_floor
        self._prepare_solvers()

    def _orbit_block(self, p, d, x_exit, x_floor, x_rise, x_fall, apex, steps,
                     offset=None) -> dict:
        """One periodic orbit of the five phases under the shared hand series:
        its decisions' constraints (events, paths, periodicity) and its pieces.

        Parameters
        ----------
        p : the model parameters (symbols or values, :data:`MODEL_KEYS`).
        d, x_exit, x_floor, x_rise, x_fall : the orbit's decisions.
        apex : the task apex the end of phase 4 must reach, or None: then
            only the apex state's velocity is fixed (a corner model's orbit).
        steps : (floor_step, hand_step, hand) functions of the transcription.
        offset : the hand's time at the orbit's hand exit, a decision of a
            corner model's orbit (its ball leaves the hand at its own phase);
            None: 0, the nominal orbit's, the transcription's time origin.

        Returns
        -------
        dict
            ``monodromy``, ``dissipation``, ``work``, ``forces``, ``powers``,
            ``floor_forces``, ``origin_time``, ``origin_state``, ``to_origin``,
            ``k_hand``, ``apex_state``.
        """
        prob, disc, opti = self.problem, self.disc, self.opti
        params = prob.params
        g, r = params.gravity, params.ball.radius
        period = prob.task.period
        floor_step, hand_step, hand = steps
        c = self.c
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
        to_origin = ca.mtimes(ca.vertcat(ca.horzcat(1, d[2] / 2), ca.horzcat(0, 1)),
                                   monodromy)
        monodromy = ca.mtimes(ca.vertcat(ca.horzcat(1, d[2]), ca.horzcat(0, 1)), monodromy)
        t = t + d[2]
        # 4, 5. Hand contact, rising to the apex, then falling to the exit.
        forces, powers, work = [], [], 0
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
                work = work + w_step
                if nodes is not None and j == steps - 1:
                    opti.subject_to(x1[1] == 0)                           # the apex
                    if apex is not None:
                        opti.subject_to(x1[0] == apex)
            t = t + duration
        opti.subject_to(ca.sum1(d) == period)
        opti.subject_to(d >= 1e-4)
        return {"monodromy": monodromy, "dissipation": dissipation, "work": work,
                "forces": ca.vertcat(*forces), "powers": ca.vertcat(*powers),
                "floor_forces": ca.vertcat(*peaks_floor), "origin_time": origin_time,
                "origin_state": origin_state, "to_origin": to_origin, "k_hand": k_hand,
                "apex_state": x_rise[:, -1]}

    def _robust_constraints(self, p, steps, nominal) -> None:
        """The robust variant (:class:`~analysis.optimal.problem.RobustSettings`):
        an orbit per parameter corner under the same hand, each stable within
        ρ̄_c and near the task apex, and the hand decelerating around the
        contact."""
        prob, disc, opti = self.problem, self.disc, self.opti
        settings = prob.robust
        period = prob.task.period
        for changes in settings.corners:
            factors = np.ones(len(MODEL_KEYS))
            for key, factor in changes:
                factors[_INDEX[key]] = factor
            corner = {"offset": opti.variable(), "d": opti.variable(5), "x_exit": opti.variable(2),
                      "x_floor": opti.variable(2, disc.floor_steps + 1),
                      "x_rise": opti.variable(2, disc.rise_steps + 1),
                      "x_fall": opti.variable(2, disc.fall_steps - 1)}
            block = self._orbit_block(p * ca.DM(factors), corner["d"], corner["x_exit"],
                                      corner["x_floor"], corner["x_rise"], corner["x_fall"],
                                      None, steps, corner["offset"])
            opti.subject_to(opti.bounded(-period / 4, corner["offset"], period / 4))
            m = block["monodromy"]
            det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
            tr = m[0, 0] + m[1, 1]
            rho = settings.corner_spectral_radius * (1 - 1e-6)
            opti.subject_to(opti.bounded(-rho ** 2, det, rho ** 2))
            opti.subject_to(rho * tr <= rho ** 2 + det)
            opti.subject_to(-rho * tr <= rho ** 2 + det)
            if settings.corner_apex_tolerance is not None:
                opti.subject_to(opti.bounded(self.apex - settings.corner_apex_tolerance,
                                             block["apex_state"][0],
                                             self.apex + settings.corner_apex_tolerance))
            self.corners.append((changes, corner, block))
        # The hand decelerates over the window around the nominal contact,
        # which runs from the hand entry (d0 + d1 + d2) to the exit (T).
        d = self.d
        hand = steps[2]
        entry = d[0] + d[1] + d[2]
        w = settings.contact_window
        span = period - entry + 2 * w
        for j in range(settings.window_samples):
            t = entry - w + span * j / (settings.window_samples - 1)
            opti.subject_to(hand(t, self.c, period)[2] <= 0)

    #: IPOPT's options. Limited-memory quasi-Newton steps: the exact Hessian of
    #: the Taylor steps and their sensitivities takes longer to build (4.4 s)
    #: than the quasi-Newton iterations it saves. Without IPOPT's gradient-based
    #: scaling the problem, whose constraints are already of order one, converges
    #: in fewer iterations (measured). A warm start passes the neighbouring
    #: solution as the initial point: 10-20 iterations, where IPOPT's
    #: multiplier warm start (a small initial barrier) took 30-50.
    IPOPT_OPTIONS = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                     "ipopt.tol": 1e-9, "ipopt.acceptable_tol": 1e-7, "ipopt.max_iter": 1500,
                     "ipopt.mu_strategy": "adaptive", "ipopt.nlp_scaling_method": "none",
                     "ipopt.hessian_approximation": "limited-memory"}

    def _prepare_solvers(self) -> None:
        """The NLP as one SX graph (several times faster to evaluate than the
        MX graph of the transcription), and the functions that read a solution."""
        opti = self.opti
        nlp = ca.Function("nlp", [opti.x, opti.p], [opti.f, opti.g]).expand()
        xs, ps = ca.SX.sym("x", opti.nx), ca.SX.sym("p", opti.np)
        f, g = nlp(xs, ps)
        self._nlp = {"x": xs, "f": f, "g": g, "p": ps}
        # Opti moves parameter-only terms into the bounds: evaluate them per solve.
        self._bounds = ca.Function("bounds", [opti.p], [opti.lbg, opti.ubg])
        names = list(self.variables())
        self._read = ca.Function("read", [opti.x, opti.p],
                                 [self.variables()[n] for n in names] +
                                 [self.cost, self.work, self.forces, self.powers,
                                  self.floor_forces, self.monodromy, self.dissipation,
                                  self.origin_time, self.origin_state, self.to_origin,
                                  ca.horzcat(ca.DM.zeros(2, 0),
                                             *[block["monodromy"] for _, _, block in self.corners]),
                                  ca.vertcat(ca.DM.zeros(0, 1),
                                             *[block["apex_state"][0]
                                               for _, _, block in self.corners])])
        self._names = names
        options = dict(self.IPOPT_OPTIONS)
        if self.problem.codesign:
            # Symmetric-rank-one updates suit the strongly curved co-design
            # directions (measured: 50-70 iterations from the fixed-hand optimum,
            # against about 200 with BFGS updates).
            options["ipopt.limited_memory_update_type"] = "sr1"
        self._solver = ca.nlpsol("ocp", "ipopt", self._nlp, options)

    def set_problem_values(self, params=None, apex_height: float | None = None) -> None:
        """New parameter values and task apex for the same NLP (co-design keys
        stay decisions).

        Parameters
        ----------
        params : ParameterSet, optional
            The new parameter point (the values of
            :data:`~sim.vertical.steps.MODEL_KEYS`; the period stays the task's).
            None keeps the current values.
        apex_height : float, optional
            The new task apex height of the ball centre [m]; None keeps it.
        """
        if params is not None:
            self.p_values = np.array([float(params.get(k)) if k != "trajectory.period"
                                      else self.problem.task.period for k in MODEL_KEYS])
            self.opti.set_value(self.p_parameter, self.p_values)
        if apex_height is not None:
            self.opti.set_value(self.apex, apex_height)
            self.apex_value = float(apex_height)

    def parameter_values(self) -> np.ndarray:
        """The values of the NLP's parameters, in the order of ``opti.p``."""
        return np.concatenate([self.p_values, [self.apex_value]])

    def _codesign_box(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of (thickness, contact distance) [m]; the contact
        stays on the finger, :attr:`CodesignBounds.tip_margin` from its tip."""
        b = self.problem.bounds
        reach = min(b.contact_distance[1],
                    self.problem.params.hand.finger_length - b.tip_margin)
        return (np.array([b.thickness[0], b.contact_distance[0]]),
                np.array([b.thickness[1], reach]))

    # --- solving --------------------------------------------------------------

    def variables(self) -> dict:
        """The NLP's decision variables by name: ``c`` (series coefficients
        [m]), ``d`` (phase durations [s]), the node states ``x_exit``,
        ``x_floor``, ``x_rise``, ``x_fall`` [m, m/s], and ``codesign``
        (logarithms of h and l relative to the given fingers) and ``epigraph``
        where the problem has them, and ``corner<j>_<name>`` for the orbits
        of the robust problem's corners; the keys of an initial guess (a
        corner missing from it starts from the nominal orbit's values)."""
        out = {"c": self.c, "d": self.d, "x_exit": self.x_exit, "x_floor": self.x_floor,
               "x_rise": self.x_rise, "x_fall": self.x_fall}
        if self.codesign_vars is not None:
            out["codesign"] = self.codesign_vars
        if self.epigraph is not None:
            out["epigraph"] = self.epigraph
        for j, (_, corner, _) in enumerate(self.corners):
            out.update({f"corner{j}_{name}": var for name, var in corner.items()})
        return out

    def solve(self, initial: dict) -> OptimalResult:
        """Solve from an initial guess: the baseline's orbit (cold) or the
        decisions of a neighbouring solution, ``result.values`` (warm)."""
        prob, opti = self.problem, self.opti
        for name, var in self.variables().items():
            if name in initial:
                opti.set_initial(var, initial[name])
            elif name.startswith("corner") and name.split("_", 1)[1] in initial:
                opti.set_initial(var, initial[name.split("_", 1)[1]])
            elif name.startswith("corner") and name.endswith("_offset"):
                opti.set_initial(var, 0.0)
        x0 = np.array(opti.debug.value(opti.x, opti.initial())).ravel()
        p0 = self.parameter_values()
        lbg, ubg = (np.array(b).ravel() for b in self._bounds(p0))
        solver = self._solver
        t0 = time.perf_counter()
        out = solver(x0=x0, p=p0, lbg=lbg, ubg=ubg)
        seconds = time.perf_counter() - t0
        stats = solver.stats()
        ipopt_status = str(stats.get("return_status", "unknown"))
        x = np.array(out["x"]).ravel()
        read = self._read(x, p0)
        values = {n: np.array(v) for n, v in zip(self._names, read[:len(self._names)])}
        (cost, work, forces, powers, floor_forces, monodromy, dissipation, origin_time,
         origin_state, to_origin, corner_monodromies, corner_apexes) = \
            (np.array(v) for v in read[len(self._names):])
        iterations = int(stats.get("iter_count", 0))
        if not stats.get("success", False):
            infeasible = ipopt_status in ("Infeasible_Problem_Detected",
                                          "Restoration_Failed", "Local_Infeasibility")
            return OptimalResult("infeasible" if infeasible else "failed",
                                 f"IPOPT: {ipopt_status} after {iterations} iterations "
                                 f"({prob.describe()})", prob, solve_seconds=seconds,
                                 iterations=iterations, ipopt_status=ipopt_status, values=values)
        # Phase 0 moved to the middle of the flight up: the series shifted in time,
        # the monodromy matrix carried to that point of the orbit.
        shift = float(origin_time.ravel()[0])
        c = values["c"].ravel()
        trajectory = FourierTrajectory(float(c[0]), c[1:self.K + 1].tolist(),
                                       c[self.K + 1:].tolist()).shifted(shift, prob.task.period)
        monodromy = to_origin @ monodromy @ np.linalg.inv(to_origin)
        state = origin_state.ravel()
        hand = None
        if prob.codesign:
            cd = self._codesign_reference * np.exp(values["codesign"].ravel())
            # The 6-DoF scenarios hold the ball under the finger middle Δ: it
            # follows the co-designed contact distance, so that a robot plays
            # the fingers it was designed for.
            hand = {"finger_thickness": float(cd[0]), "contact_distance": float(cd[1]),
                    "finger_middle_offset": float(cd[1])}
        d = values["d"].ravel()
        predicted = {
            "hand_work": float(work.ravel()[0]),
            "peak_hand_force": float(np.max(forces)),
            "peak_hand_power": float(np.max(np.abs(powers))),
            "peak_floor_force": float(np.max(floor_forces)),
            "hand_contact_time": float(d[3] + d[4]),
            "floor_contact_time": float(d[1]),
            "apex_height": self.apex_value,
            "floor_dissipation": float(dissipation.ravel()[0]),
            "hand_contacts": 1,
            "floor_contacts": 1,
        }
        if self.corners:
            radii = [float(np.max(np.abs(np.linalg.eigvals(corner_monodromies[:, 2 * j:2 * j + 2]))))
                     for j in range(len(self.corners))]
            predicted["corners"] = [
                {"changes": dict(changes), "spectral_radius": radius, "apex_height": float(a)}
                for (changes, _, _), radius, a in zip(self.corners, radii, corner_apexes.ravel())]
        return OptimalResult(
            "optimal", None, prob, float(cost.ravel()[0]), trajectory, hand, d, state,
            monodromy, predicted, _limit_violation(trajectory, prob), seconds, iterations,
            ipopt_status, values, shift)


def _limit_violation(trajectory: FourierTrajectory, prob: OptimalControlProblem,
                     samples: int = 4000) -> float:
    """Largest relative violation of the hand limits on a fine grid (<= 0: none)."""
    T, lim = prob.task.period, prob.limits
    tau = T * np.arange(samples) / samples
    z = trajectory.evaluate(tau, T, 0)
    v = trajectory.evaluate(tau, T, 1)
    a = trajectory.evaluate(tau, T, 2)
    return float(max(np.max((lim.height_min - z) / lim.height_min),
                     np.max((z - lim.height_max) / lim.height_max),
                     np.max(np.abs(v) / lim.speed - 1), np.max(np.abs(a) / lim.acceleration - 1)))


def solve(problem: OptimalControlProblem, initial: dict | None = None,
          discretisation: Discretisation | None = None) -> OptimalResult:
    """Build and solve a problem (from the baseline's orbit without ``initial``).

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem to transcribe.
    initial : dict, optional
        Values of the decisions (:meth:`Transcription.variables`), e.g.
        ``result.values`` of a neighbouring solution; by default
        :func:`~analysis.optimal.initial_guess.baseline_guess`.
    discretisation : Discretisation, optional
        Step counts and samples (the defaults without it).
    """
    transcription = Transcription(problem, discretisation)
    guess = initial if initial is not None else baseline_guess(problem, transcription.disc)
    return transcription.solve(guess)
