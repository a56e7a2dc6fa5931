"""Transcription of the periodic optimal-control problem into a nonlinear
program (CasADi ``Opti``), solved by IPOPT.

The problem is stated in :mod:`analysis.optimal.problem`; the transcription
assembles it from

* the periodic cycle, :mod:`analysis.optimal.shooting`: flights in closed
  form, contacts by multiple shooting with the engine's Taylor-series steps,
  the event conditions and path constraints, and the monodromy matrix from
  the steps' sensitivities;
* the further constraints, :mod:`analysis.optimal.constraints`: the hand
  limits, the Jury conditions of a stable cycle, the robust problem's corner
  orbits, the co-designed fingers;
* the objective, :mod:`analysis.optimal.objectives`, with its regularisation;

and solves it (:class:`Transcription`, :func:`solve`) into an
:class:`OptimalResult`.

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

from analysis.optimal.arm_limits import arm_limit_constraints
from analysis.solver_output import captured_solver_output
from analysis.optimal.constraints import (CodesignDecisions, codesign_constraints, corner_cycles,
                                          hand_limits, jury_conditions)
from analysis.optimal.initial_guess import baseline_guess
from analysis.optimal.objectives import objective_cost, regularised, spectral_radius_bound
from analysis.optimal.problem import OptimalControlProblem
from analysis.optimal.shooting import CycleDecisions, CycleFunctions, fourier_series, periodic_cycle
from controllers.trajectories import FourierTrajectory
from sim.vertical.steps import MODEL_KEYS, TaylorSettings

__all__ = ["Discretisation", "OptimalResult", "solve", "Transcription"]

#: Key of a solution's multipliers (λ_x, λ_g) in ``OptimalResult.values``.
_MULTIPLIERS = "_multipliers"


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
    relative to the objective's scale
    (:func:`~analysis.optimal.objectives.regularised`) [-]."""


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
    solver_warnings: int = 0
    """CasADi's warnings during the solve (NaN evaluations IPOPT backed off
    from), captured off the terminal (:mod:`analysis.solver_output`) [-]."""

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
        self._build()

    def _build(self) -> None:
        """The NLP: decisions and parameters, the nominal cycle, the hand
        limits, stability, the corners, the objective and the co-design, in
        this order (the order of the NLP's variables and constraints)."""
        prob, disc = self.problem, self.disc
        params = prob.params
        opti = ca.Opti()
        self.opti = opti
        period = prob.task.period
        #: The arm's hand behind its impedance (robot "lwr"): nodes (z, v, e, ė).
        self.arm_hand = prob.robot == "lwr"
        self.p_values = self._model_values(params)
        self.c = opti.variable(2 * self.K + 1)
        functions = CycleFunctions.build(self.K, disc.samples, self.settings, self.arm_hand)
        self.nominal = CycleDecisions.variables(opti, disc, states=functions.states)
        # Parameters, not constants: one NLP serves neighbouring parameter points
        # and tasks (warm starts).
        self.p_parameter = opti.parameter(self.p_values.size)
        self.apex = opti.parameter()
        opti.set_value(self.p_parameter, self.p_values)
        opti.set_value(self.apex, prob.task.apex_height)
        self.apex_value = prob.task.apex_height
        self.codesign = CodesignDecisions(opti, prob, self.p_parameter) if prob.codesign else None
        p = self.p_parameter if self.codesign is None else self.codesign.parameters
        cycle = periodic_cycle(opti, prob, disc, functions, self.c, p, self.nominal, self.apex)
        accelerations = hand_limits(opti, prob.limits, disc, functions.hand, self.c, period)
        #: Lifted variables and the expressions they equal (initialised from them).
        self.lifted = []
        if prob.arm is not None:
            k = MODEL_KEYS.index("ball.mass")
            self.lifted = arm_limit_constraints(opti, prob.arm, fourier_series(self.c, self.K), period,
                                  {"times": cycle.force_times, "forces": cycle.forces,
                                   "velocities": cycle.velocities, "stiffness": cycle.k_hand,
                                   "mass": p[k]})
        rho, self.epigraph = spectral_radius_bound(opti, prob.objective, prob.stability_margin)
        jury_conditions(opti, cycle.monodromy, rho)
        self.corners = [] if prob.robust is None else \
            corner_cycles(opti, prob, disc, functions, self.c, self.nominal.d, p, self.apex)
        cost, peak = objective_cost(opti, prob.objective, cycle.work, cycle.powers, cycle.forces,
                                    rho)
        if peak is not None:
            self.epigraph = peak
        self.cost = cost
        opti.minimize(regularised(cost, prob.objective, accelerations, disc, prob.limits))
        if self.codesign is not None:
            codesign_constraints(opti, prob, self.codesign, cycle.forces, cycle.k_hand)
        self.cycle = cycle
        self._prepare_solvers()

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
        opti, cycle = self.opti, self.cycle
        nlp = ca.Function("nlp", [opti.x, opti.p], [opti.f, opti.g]).expand()
        xs, ps = ca.SX.sym("x", opti.nx), ca.SX.sym("p", opti.np)
        f, g = nlp(xs, ps)
        self._nlp = {"x": xs, "f": f, "g": g, "p": ps}
        # Opti moves parameter-only terms into the bounds: evaluate them per solve.
        self._bounds = ca.Function("bounds", [opti.p], [opti.lbg, opti.ubg])
        names = list(self.variables())
        self._read = ca.Function("read", [opti.x, opti.p],
                                 [self.variables()[n] for n in names] +
                                 [self.cost, cycle.work, cycle.forces, cycle.powers,
                                  cycle.floor_forces, cycle.monodromy, cycle.dissipation,
                                  cycle.origin_time, cycle.origin_state, cycle.to_origin,
                                  ca.horzcat(ca.DM.zeros(self.nominal.x_exit.numel(), 0),
                                             *[corner.monodromy for _, _, corner in self.corners]),
                                  ca.vertcat(ca.DM.zeros(0, 1),
                                             *[corner.apex_state[0]
                                               for _, _, corner in self.corners])])
        self._names = names
        options = dict(self.IPOPT_OPTIONS)
        if self.problem.codesign:
            # Symmetric-rank-one updates suit the strongly curved co-design
            # directions (measured: 50-70 iterations from the fixed-hand optimum,
            # against about 200 with BFGS updates).
            options["ipopt.limited_memory_update_type"] = "sr1"
        if self.problem.arm is not None and self.problem.robust is None:
            # (the robust problem's exact Hessian, of nine orbits' Taylor steps
            # and their sensitivities, took more than 12 GB to build: measured)
            options.update(self.ARM_OPTIONS)
        elif self.problem.arm is not None:
            options.update(self.ROBUST_ARM_OPTIONS)
        #: A warm start passes the neighbouring solution's multipliers too.
        self._warm_multipliers = options.get("ipopt.warm_start_init_point") == "yes"
        self._solver = ca.nlpsol("ocp", "ipopt", self._nlp, options)

    #: IPOPT's further options for the arm's problem (``robot="lwr"``), whose
    #: bounds are many and near-active. The exact Hessian: quasi-Newton steps
    #: took 257-408 iterations cold and as many warm, the exact Hessian 91-134
    #: cold, for a longer build (measured at the default point). A warm start
    #: takes the neighbouring solution's multipliers and leaves its iterates
    #: where they are (a primal start alone was pushed off the active bounds
    #: and took 1500 iterations; with them, 16). One solver serves both: the
    #: build is most of a cold solve.
    ARM_OPTIONS = {"ipopt.hessian_approximation": "exact",
                   "ipopt.warm_start_init_point": "yes",
                   "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_bound_frac": 1e-9,
                   "ipopt.warm_start_slack_bound_push": 1e-9,
                   "ipopt.warm_start_slack_bound_frac": 1e-9,
                   "ipopt.warm_start_mult_bound_push": 1e-9}

    #: IPOPT's further options for the robust problem on the arm: a longer
    #: quasi-Newton memory. With IPOPT's default of 6 updates the robust
    #: peak-force problem under the arm's torques stopped at 1500 iterations
    #: from the plain optimum; with 50, 128 iterations (10 s); SR1 updates
    #: failed in restoration (measured at the default point).
    ROBUST_ARM_OPTIONS = {"ipopt.limited_memory_max_history": 50}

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
            self.p_values = self._model_values(params)
            self.opti.set_value(self.p_parameter, self.p_values)
        if apex_height is not None:
            self.opti.set_value(self.apex, apex_height)
            self.apex_value = float(apex_height)

    def _model_values(self, params) -> np.ndarray:
        """The model parameters' values: those of MODEL_KEYS (the period the
        task's), then with the arm's hand Λ_z, K_z, D_z at the task pose."""
        values = [float(params.get(k)) if k != "trajectory.period" else self.problem.task.period
                  for k in MODEL_KEYS]
        if self.arm_hand:
            from sim.robot.lwr import vertical_impedance

            values += list(vertical_impedance(params).values())
        return np.array(values)

    def parameter_values(self) -> np.ndarray:
        """The values of the NLP's parameters, in the order of ``opti.p``."""
        return np.concatenate([self.p_values, [self.apex_value]])

    # --- solving --------------------------------------------------------------

    def variables(self) -> dict:
        """The NLP's decision variables by name: ``c`` (series coefficients
        [m]), ``d`` (phase durations [s]), the node states ``x_exit``,
        ``x_floor``, ``x_rise``, ``x_fall`` [m, m/s], and ``codesign``
        (logarithms of h and l relative to the given fingers) and ``epigraph``
        where the problem has them, and ``corner<j>_<name>`` for the orbits
        of the robust problem's corners; the keys of an initial guess (a
        corner missing from it starts from the nominal orbit's values)."""
        out = {"c": self.c, **self.nominal.named()}
        if self.codesign is not None:
            out["codesign"] = self.codesign.variables
        if self.epigraph is not None:
            out["epigraph"] = self.epigraph
        for j, (_, corner, _) in enumerate(self.corners):
            out.update({f"corner{j}_{name}": var for name, var in corner.named().items()})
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
        for var, expression in self.lifted:
            opti.set_initial(var, opti.debug.value(expression, opti.initial()))
        x0 = np.array(opti.debug.value(opti.x, opti.initial())).ravel()
        p0 = self.parameter_values()
        lbg, ubg = (np.array(b).ravel() for b in self._bounds(p0))
        solver, start = self._solver, {}
        multipliers = initial.get(_MULTIPLIERS)
        if self._warm_multipliers and multipliers is not None and multipliers[0] == id(self):
            start = {"lam_x0": multipliers[1], "lam_g0": multipliers[2]}
        t0 = time.perf_counter()
        with captured_solver_output(prob.objective) as printed:
            out = solver(x0=x0, p=p0, lbg=lbg, ubg=ubg, **start)
        seconds = time.perf_counter() - t0
        stats = solver.stats()
        ipopt_status = str(stats.get("return_status", "unknown"))
        x = np.array(out["x"]).ravel()
        read = self._read(x, p0)
        values = {n: np.array(v) for n, v in zip(self._names, read[:len(self._names)])}
        # (this NLP, λ_x, λ_g): a warm start of the same NLP takes them.
        values[_MULTIPLIERS] = (id(self), np.array(out["lam_x"]).ravel(),
                                np.array(out["lam_g"]).ravel())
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
                                 iterations=iterations, ipopt_status=ipopt_status, values=values,
                                 solver_warnings=printed.warnings)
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
            cd = self.codesign.fingers(values["codesign"])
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
            n = corner_monodromies.shape[0]
            radii = [float(np.max(np.abs(np.linalg.eigvals(corner_monodromies[:, n * j:n * j + n]))))
                     for j in range(len(self.corners))]
            predicted["corners"] = [
                {"changes": dict(changes), "spectral_radius": radius, "apex_height": float(a)}
                for (changes, _, _), radius, a in zip(self.corners, radii, corner_apexes.ravel())]
        return OptimalResult(
            "optimal", None, prob, float(cost.ravel()[0]), trajectory, hand, d, state,
            monodromy, predicted, _limit_violation(trajectory, prob), seconds, iterations,
            ipopt_status, values, shift, printed.warnings)


def _limit_violation(trajectory: FourierTrajectory, prob: OptimalControlProblem,
                     samples: int = 4000) -> float:
    """Largest relative violation of the hand limits on a fine grid (<= 0: none)."""
    T, lim = prob.task.period, prob.limits
    tau = T * np.arange(samples) / samples
    z = trajectory.evaluate(tau, T, 0)
    v = trajectory.evaluate(tau, T, 1)
    a = trajectory.evaluate(tau, T, 2)
    accel = np.max(np.abs(a) / lim.acceleration - 1) if lim.acceleration_imposed else -np.inf
    return float(max(np.max((lim.height_min - z) / lim.height_min),
                     np.max((z - lim.height_max) / lim.height_max),
                     np.max(np.abs(v) / lim.speed - 1), accel))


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
