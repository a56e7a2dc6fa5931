"""Fixed points of the return maps: dribbling orbits, multipliers, classification.

A period-k *dribbling orbit* is a fixed point of ``P^k`` with exactly k floor
and k hand contacts per kT and no shorter period. Its multipliers are the
eigenvalues of ``DP^k`` at the fixed point (docs/model.rst, "The 1-DoF hybrid system").

:class:`FixedPointSolver` finds an orbit by Newton's method on ``P^k(x) − x``
with the exact Jacobian from a guess (the fast path of continuation), checks
that a fixed point is a dribbling orbit and classifies it. Finding *every*
orbit of a parameter point, without a guess, is the complete search of
:mod:`analysis.orbit_search` (:func:`~analysis.orbit_search.search_orbits`,
and :func:`~analysis.orbit_search.best_orbit` for the least unstable one).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from analysis.metrics import OrbitMetrics, orbit_metrics
from analysis.return_maps import ReturnMap, SectionError, make_map
from sim import IntegrationFailure, ParameterSet, VerticalModel, model_of

__all__ = ["STATUSES", "STATUS_CODES", "Orbit", "FixedPointSolver", "NewtonFailure", "classify",
           "same_orbit"]

STATUSES = ("stable", "unstable", "flip", "complex-unstable", "no-orbit", "failed")
#: Integer code of each status in datasets (its index in STATUSES).
STATUS_CODES = {s: k for k, s in enumerate(STATUSES)}


def classify(multipliers: np.ndarray) -> str:
    """Stability class from the multipliers (docs/model.rst, "The 1-DoF hybrid system").

    ``stable`` if all lie inside the unit circle; otherwise by the unstable
    ones: a real multiplier > 1 is ``unstable`` (fold side), a real one < −1 is
    ``flip`` (period doubling), a complex pair outside is ``complex-unstable``.
    """
    mult = np.asarray(multipliers, dtype=complex)
    if np.max(np.abs(mult)) < 1.0:
        return "stable"
    outside = mult[np.abs(mult) >= 1.0]
    real = outside[np.abs(outside.imag) <= 1e-12 * np.abs(outside)]
    if np.any(real.real > 0):
        return "unstable"
    if real.size:
        return "flip"
    return "complex-unstable"


@dataclass
class Orbit:
    """A fixed point of a return map, or the reason why there is none.

    Attributes
    ----------
    status : one of :data:`STATUSES`.
    reason : why there is no orbit / what failed (None for an orbit).
    section : ``"strobe"`` or ``"floor"``.
    period_multiple : k.
    state : fixed point in section coordinates: strobe ``(z, v)`` [m, m/s] at hand
        phase 0; floor ``(phase, v)`` [s, m/s] at touchdown.
    multipliers : eigenvalues of DP^k, largest modulus first.
    jacobian : DP^k at the fixed point, in section coordinates.
    strobe_state : the same orbit's state at hand phase 0.
    metrics : orbit metrics over kT.
    newton_iterations : Newton steps that reached the fixed point (0 when the
        guess already was one, or when no fixed point was found).
    """

    status: str
    reason: str | None
    section: str
    period_multiple: int
    state: np.ndarray | None = None
    multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=complex))
    jacobian: np.ndarray | None = None
    strobe_state: np.ndarray | None = None
    metrics: OrbitMetrics | None = None
    newton_iterations: int = 0

    @property
    def spectral_radius(self) -> float | None:
        """ρ = max |λ| over the multipliers [-] (stable: ρ < 1); None without
        multipliers."""
        return float(np.max(np.abs(self.multipliers))) if self.multipliers.size else None

    @property
    def is_orbit(self) -> bool:
        """Whether this is a dribbling orbit (status neither ``no-orbit`` nor ``failed``)."""
        return self.status not in ("no-orbit", "failed")

    def to_json(self, params: ParameterSet | None = None) -> dict:
        """The JSON object of docs/cli.rst (``dribble fixed-point``).

        Parameters
        ----------
        params : ParameterSet, optional
            When given, its full dictionary is added under ``"params"``.
        """
        out = {
            "status": self.status,
            "reason": self.reason,
            "section": self.section,
            "period_multiple": self.period_multiple,
            "state": None if self.state is None else [float(c) for c in self.state],
            "multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
            "spectral_radius": self.spectral_radius,
            "metrics": None if self.metrics is None else self.metrics.to_dict(),
        }
        if params is not None:
            out["params"] = params.to_dict()
        return out


class NewtonFailure(RuntimeError):
    """Newton's method did not converge (with the reason)."""


class FixedPointSolver:
    """Period-k dribbling orbits of the 1-DoF model at one parameter point.

    Parameters
    ----------
    params : the resolved parameter set.
    section : ``"strobe"`` or ``"floor"``.
    period_multiple : k >= 1.
    model : a prebuilt model (default: the cached one for the shape).
    """

    #: Converged when the residual |P^k(y) − y| is below this [m, m/s or s] ...
    tolerance = 1e-11
    #: ... or when the next Newton step is below this; the step is then taken
    #: without another evaluation, so the multipliers and metrics belong to a
    #: point within step_tolerance of the reported fixed point (they change by
    #: about that much, far below what the tests and users resolve).
    step_tolerance = 1e-8
    #: Newton steps allowed where a call does not give its own.
    max_iterations = 30

    def __init__(self, params: ParameterSet, section: str = "strobe", period_multiple: int = 1,
                 model: VerticalModel | None = None):
        self.params = params
        self.model = model or model_of(params)
        self.p = self.model.parameter_vector(params)
        self.map: ReturnMap = make_map(section, self.model, self.p, period_multiple)
        self.section = section
        self.k = self.map.k
        self.period = self.map.period

    # --- Newton -------------------------------------------------------------

    def _max_step(self) -> np.ndarray:
        hand = [0.05, 1.0] if self.model.n_x == 4 else []  # the arm's e [m], ė [m/s]
        if self.section == "strobe":
            return np.array([0.1, 1.0, *hand])
        return np.array([self.period / 8, 1.0, *hand])

    #: Below this residual the next Newton evaluation is likely the last one:
    #: it keeps its dense trajectory, which :meth:`orbit_from` then reuses.
    dense_below = 1e-5

    def newton(self, guess, max_iterations: int | None = None,
               backtracks: int = 8) -> tuple[np.ndarray, "object", int]:
        """Newton's method with backtracking on ``P^k(y) − y = 0``.

        Each step ``−(DP^k − I)⁻¹(P^k(y) − y)`` is first scaled down to at most
        0.1 m and 1 m/s (strobe) or T/8 and 1 m/s (floor) per component, then
        halved until the max-norm of the residual decreases; a trial that leaves
        the section or fails to integrate is halved too.

        Parameters
        ----------
        guess : array_like, shape (2,)
            The start in section coordinates: (z, v) [m, m/s] or (phase, v) [s, m/s].
        max_iterations : int, optional
            Newton steps allowed [-] (default, and for 0: :attr:`max_iterations`).
        backtracks : int
            Halvings of one step allowed before giving up [-].

        Returns
        -------
        (point, evaluation, iterations)
            The fixed point (floor phase in [0, T)); the :class:`MapEvaluation`
            with its Jacobian at the last point evaluated, which is the fixed
            point itself or, when the step criterion stopped the iteration,
            within :attr:`step_tolerance` of it (on the floor section it was
            evaluated at the unwrapped phase, a multiple of T away: its
            trajectory's times are those); the Newton steps taken. Each point
            is evaluated once.

        Raises
        ------
        NewtonFailure
            On a singular Jacobian, on no decrease within ``backtracks``
            halvings, or without convergence after ``max_iterations`` steps.
        """
        max_iterations = max_iterations or self.max_iterations
        y = np.asarray(guess, dtype=float)
        ev = self.map.evaluate(y, jacobian=True)
        norm = np.max(np.abs(ev.residual))
        for it in range(1, max_iterations + 1):
            if norm < self.tolerance:
                return y, ev, it - 1
            step = -np.linalg.solve(ev.jacobian - np.eye(y.size), ev.residual)
            if not np.all(np.isfinite(step)):
                raise NewtonFailure("singular Jacobian")
            if np.max(np.abs(step)) < self.step_tolerance:
                y = y + step
                if self.section == "floor":
                    y = np.r_[y[0] % self.period, y[1:]]
                return y, ev, it
            scale = np.max(np.abs(step) / self._max_step())
            if scale > 1:
                step = step / scale
            for _ in range(backtracks):
                trial = y + step
                try:
                    ev_trial = self.map.evaluate(trial, jacobian=True,
                                                 dense=norm < self.dense_below)
                except (SectionError, IntegrationFailure):
                    step = step / 2
                    continue
                norm_trial = np.max(np.abs(ev_trial.residual))
                if norm_trial < norm or norm_trial < self.tolerance:
                    break
                step = step / 2
            else:
                raise NewtonFailure(f"no decrease of the residual {norm:.3g}")
            y, ev, norm = trial, ev_trial, norm_trial
            if self.section == "floor":
                # Keep the phase in [0, T). The model is T-periodic and the
                # residual lifted, so the trial's evaluation is the wrapped
                # point's: kept, not repeated.
                y = np.r_[y[0] % self.period, y[1:]]
                ev = dataclasses.replace(ev, point=y)
        if norm < self.tolerance:
            return y, ev, max_iterations
        raise NewtonFailure(f"residual {norm:.3g} after {max_iterations} iterations")

    def robust_newton(self, guess, max_iterations: int | None = None):
        """:meth:`newton`, and for the strobe section a second try through the
        touchdown section.

        Where hand phase 0 falls inside the floor contact, the strobe map is
        strongly nonlinear in z (the stiff floor) and Newton's method may wander
        although the orbit exists; on the touchdown section it converges. The
        touchdown fixed point is mapped back to phase 0 and accepted as a strobe
        fixed point when its strobe residual is below 1000 times the tolerance.

        Parameters
        ----------
        guess : array_like, shape (2,)
            The start in section coordinates; the second try runs only on the
            strobe section and for a guess inside the floor (z < r).
        max_iterations : int, optional
            Newton steps allowed per try [-] (default :attr:`max_iterations`).

        Returns
        -------
        (point, evaluation, iterations)
            As :meth:`newton`, in this solver's section; after the second try,
            the strobe evaluation of the mapped-back point and the touchdown
            section's Newton steps.
        """
        try:
            return self.newton(guess, max_iterations)
        except (NewtonFailure, IntegrationFailure, SectionError, np.linalg.LinAlgError):
            # Only the pathology above: the ball inside the floor at phase 0.
            if self.section != "strobe" or not guess[0] < self.params.ball.radius:
                raise
        floor = FixedPointSolver(self.params, "floor", self.k, model=self.model)
        y_floor, _, its = floor.newton(floor.map.from_strobe(guess), max_iterations)
        y = floor.map.to_strobe(y_floor)
        ev = self.map.evaluate(y, jacobian=True)
        if np.max(np.abs(ev.residual)) > 1e3 * self.tolerance:
            raise NewtonFailure("the touchdown fixed point is not a strobe fixed point")
        return y, ev, its

    # --- orbits -------------------------------------------------------------

    def refine(self, guess, max_iterations: int | None = None) -> Orbit:
        """Warm start: Newton's method (:meth:`robust_newton`) from a guess in
        section coordinates, allowed ``max_iterations`` steps (default
        :attr:`max_iterations`); the fixed point is checked by :meth:`orbit_from`.
        A failed Newton iteration gives a ``no-orbit`` Orbit with the reason."""
        try:
            y, ev, its = self.robust_newton(guess, max_iterations)
        except (NewtonFailure, IntegrationFailure, SectionError, np.linalg.LinAlgError) as exc:
            return Orbit("no-orbit", f"Newton from the guess did not converge: {exc}",
                         self.section, self.k)
        return self.orbit_from(y, ev, its)

    def orbit_from(self, y, ev, iterations) -> Orbit:
        """Check that a fixed point is a dribbling orbit of minimal period k.

        Parameters
        ----------
        y : array_like, shape (2,)
            The fixed point in this solver's section coordinates.
        ev : MapEvaluation
            The map's evaluation at ``y`` with its Jacobian ``DP^k``; on the
            strobe section its dense trajectory, if kept, gives the metrics.
        iterations : int
            Newton steps that led to ``y``, recorded in the orbit [-].

        Returns
        -------
        Orbit
            Classified by its multipliers (the eigenvalues of ``ev.jacobian``,
            largest modulus first); ``no-orbit`` with the reason when it has not
            exactly k hand and k floor contacts per kT or is an orbit of a
            shorter period; ``failed`` when a value at the fixed point is not finite.
        """
        strobe = self.map.to_strobe(y)
        traj = ev.trajectory
        if self.section != "strobe" or traj.segments is None:
            traj = self.model.integrate(strobe, 0.0, self.p, periods=self.k, dense=True)
        metrics = orbit_metrics(traj)
        mult = np.linalg.eigvals(ev.jacobian)
        mult = mult[np.argsort(-np.abs(mult), kind="stable")]
        orbit = Orbit("failed", None, self.section, self.k, y, mult, ev.jacobian,
                      strobe, metrics, iterations)
        values = np.concatenate([y, np.abs(mult), list(metrics.to_dict().values())])
        if not np.all(np.isfinite(values)):
            # Reported as a failure with its reason, never as NaN in the results.
            return Orbit("failed", "non-finite values at the fixed point", self.section, self.k)
        if metrics.hand_contacts != self.k or metrics.floor_contacts != self.k:
            orbit.status = "no-orbit"
            orbit.reason = _non_dribbling_reason(metrics, self.k)
            return orbit
        lower = self._lower_period(strobe)
        if lower:
            orbit.status = "no-orbit"
            orbit.reason = f"the fixed point of P^{self.k} is an orbit of period {lower}"
            return orbit
        orbit.status = classify(mult)
        return orbit

    def fixed_point_sensitivity(self, orbit: Orbit) -> np.ndarray:
        """Derivative of the fixed point with respect to the parameters.

        ``d y*/dp = −(DP − I)⁻¹ ∂P/∂p``, a 2×len(p) matrix (columns ordered as
        the model's parameter vector: :data:`sim.MODEL_KEYS`, then the
        trajectory's data): the tangent that continuation in a parameter follows.

        Parameters
        ----------
        orbit : Orbit
            A fixed point of this solver: its ``state`` in this solver's section
            coordinates.
        """
        ev = self.map.evaluate(orbit.state, jacobian=True, parameters=True)
        return -np.linalg.solve(ev.jacobian - np.eye(ev.jacobian.shape[0]), ev.parameter_jacobian)

    def _lower_period(self, strobe) -> int | None:
        for d in range(1, self.k):
            if self.k % d == 0:
                xd = make_map("strobe", self.model, self.p, d)(strobe)
                if np.max(np.abs(xd - strobe)) < 1e-7:
                    return d
        return None


def _non_dribbling_reason(metrics: OrbitMetrics, k: int) -> str:
    if metrics.hand_contacts == 0 and metrics.floor_contacts <= 1 and metrics.floor_contact_time > 0 \
            and metrics.apex_height <= 1.0:
        return (f"the fixed point has no hand contact ({metrics.floor_contacts} floor contacts per "
                f"{k}T): the ball comes to rest on the floor")
    return (f"the fixed point has {metrics.hand_contacts} hand and {metrics.floor_contacts} floor "
            f"contacts per {k}T, not {k} of each")


def same_orbit(orbit: Orbit, y, solver: FixedPointSolver) -> bool:
    """Whether section point y lies on a known orbit (any of its k returns).

    Parameters
    ----------
    orbit : Orbit
        The known orbit; one without a state matches nothing.
    y : array_like, shape (2,)
        The point, in the section coordinates of ``solver``.
    solver : FixedPointSolver
        Gives the section, k, T and the map that generates the orbit's k returns.
        A match is within 1e-6 in every coordinate ([m, m/s] on the strobe
        section; on the floor section 1e-6·max(T, 1) [s] in the phase, taken
        modulo T, and 1e-6 [m/s] in v).
    """
    if orbit.state is None:
        return False
    y = np.asarray(y)
    scale = np.ones(np.size(y))
    scale[0] = solver.period if solver.section == "floor" else 1.0
    point = orbit.state
    for _ in range(solver.k):
        diff = np.abs(point - y)
        if solver.section == "floor":
            diff[0] = min(diff[0], solver.period - diff[0])
        if np.all(diff < 1e-6 * np.maximum(scale, 1.0)):
            return True
        if solver.k > 1:
            point = make_map(solver.section, solver.model, solver.p, 1)(point)
    return False
