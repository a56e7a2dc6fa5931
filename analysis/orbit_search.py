"""The complete orbit search: every period-k dribbling orbit in a stated box.

A period-k dribbling orbit touches the floor k times per kT, so it is a
fixed point of the touchdown map ``P_F^k`` (docs/model.rst, "The 1-DoF hybrid system") at each of
its touchdowns. The search covers the touchdown section with a grid of
starts in a box

* touchdown phase ∈ [0, T): the model is T-periodic, so a start at phase
  φ + jT is the start at φ, and the k touchdowns of a period-k orbit are
  all fixed points of ``P_F^k`` with phases in [0, T) (a box [0, kT) would
  hold k copies of this one);
* touchdown speed ∈ [s_low, s_high]: s_low is the touchdown speed whose floor
  bounce leaves at the speed that just reaches the hand's lowest point (a
  slower ball cannot meet the hand after its bounce); s_high is
  :data:`SPEED_MARGIN` times the speed s* at which the floor takes away more
  speed per bounce, s·(1 − e(s)), than an elastic rebound from the hand at
  its fastest, 2·max|ż_H|, can give back (the rigid-hand bound on any
  periodic dribbling motion); e(s) is the Hunt-Crossley restitution of the
  model's own floor,

evaluates ``P_F^k`` and its Jacobian at all starts in one batched call
(:meth:`sim.VerticalModel.integrate_batch`), and takes as candidates

* the Newton predictions ``y − (DP − I)⁻¹(P(y) − y)`` from every start that
  land within :data:`PREDICTION_REACH` grid cells of it, and
* the centres of grid cells where both residual components change sign,

then polishes every candidate by Newton's method (:meth:`FixedPointSolver.newton`
on the touchdown section), removes duplicates (the k touchdowns of one orbit
included) and keeps the dribbling orbits of minimal period k. A start that
fails to integrate is reported, not hidden.

:func:`search_orbits` returns every orbit found (``dribble fixed-point --all``);
:func:`best_orbit` the one with the smallest spectral radius, or why there is
none (``dribble fixed-point``), trying Newton's method from a guess first;
:func:`dribbling_orbit` the period-1 one that the 6-DoF runs start on, or a
:class:`NoOrbitError` with the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from analysis.fixed_points import (FixedPointSolver, NewtonFailure, Orbit, same_orbit)
from analysis.return_maps import SectionError
from sim import MODEL_KEYS, IntegrationFailure, ParameterError, ParameterSet

__all__ = ["SearchBox", "SearchResult", "search_box", "search_orbits", "best_orbit",
           "NoOrbitError", "dribbling_orbit", "SPEED_MARGIN", "PREDICTION_REACH", "floor_restitution", "hand_reach_speed"]

#: s_high = SPEED_MARGIN · s* (see the module documentation).
SPEED_MARGIN = 1.5
#: Newton predictions are kept when they land within this many grid cells.
PREDICTION_REACH = 1.5
_FLOOR_KEYS = [MODEL_KEYS.index(k) for k in ("gravity", "ball.mass", "ball.radius",
                                               "floor.stiffness", "floor.damping")]
_TRAJECTORY_KEYS = [MODEL_KEYS.index(k) for k in ("trajectory.amplitude", "trajectory.period",
                                                    "trajectory.offset")]

#: Default grid: phases per period and speeds over the box.
PHASES_PER_PERIOD = 24
SPEEDS = 24


@dataclass(frozen=True)
class SearchBox:
    """The part of the touchdown section that a search covers.

    Attributes
    ----------
    period_multiple : k.
    phase_span : T [s]; phases lie in [0, T).
    speed_low, speed_high : touchdown speeds [m/s] (the ball moves down at
        these speeds).
    phases, speeds : grid size.
    """

    period_multiple: int
    phase_span: float
    speed_low: float
    speed_high: float
    phases: int
    speeds: int

    @property
    def starts(self) -> int:
        """Number of starts of the grid, phases × speeds [-]."""
        return self.phases * self.speeds

    def phase_grid(self) -> np.ndarray:
        """The start phases [s]: ``phases`` uniform values jT/phases in [0, T)."""
        return self.phase_span * np.arange(self.phases) / self.phases

    def speed_grid(self) -> np.ndarray:
        """The touchdown speeds [m/s]: ``speeds`` values from ``speed_low`` to
        ``speed_high``, both included."""
        # Geometric: the same relative resolution at every speed.
        return np.geomspace(self.speed_low, self.speed_high, self.speeds)

    def describe(self) -> str:
        """One line for messages: the phase and speed ranges and the grid size."""
        return (f"touchdown phase in [0, {self.phase_span:.6g}) s x touchdown speed in "
                f"[{self.speed_low:.4g}, {self.speed_high:.4g}] m/s, {self.phases} x "
                f"{self.speeds} starts")

    def to_dict(self) -> dict:
        """The box as a JSON-ready dictionary of its fields."""
        return {"period_multiple": self.period_multiple, "phase_span": self.phase_span,
                "speed_low": self.speed_low, "speed_high": self.speed_high,
                "phases": self.phases, "speeds": self.speeds}


@dataclass
class SearchResult:
    """Every orbit found in a box, or why there is none.

    Attributes
    ----------
    orbits : the dribbling orbits, smallest spectral radius first.
    box : the searched box (None when no bounce can reach the hand, so that
        there is nothing to search).
    explanation : a ``no-orbit``/``failed`` Orbit saying why (None with orbits).
    failed_starts : starts whose map could not be integrated (or whose first
        bounce leaves the ball on the floor).
    failure : the reason of the first failed start (None when none failed).
    candidates : candidates polished by Newton's method.
    rejected : fixed points found that are not dribbling orbits of minimal
        period k (``no-orbit`` or ``failed`` Orbits, with their reasons).
    """

    orbits: list[Orbit]
    box: SearchBox | None
    explanation: Orbit | None
    failed_starts: int = 0
    failure: str | None = None
    candidates: int = 0
    rejected: list[Orbit] = field(default_factory=list)


#: Touchdown speeds beyond this are not searched [m/s].
SPEED_CAP = 1000.0
#: Speeds at which the floor's lift-off curve is tabulated (geometric, per decade).
_CURVE_POINTS_PER_DECADE = 48


@dataclass(frozen=True)
class _FloorCurve:
    """Lift-off speed of the floor as a function of the touchdown speed,
    tabulated once per floor (the contact is autonomous: nothing else matters)."""

    speeds: np.ndarray
    lift: np.ndarray

    def speed_where(self, values: np.ndarray, target: float) -> float | None:
        """Touchdown speed where an increasing function of the table reaches target."""
        above = np.flatnonzero(values >= target)
        if above.size == 0:
            return None
        k = int(above[0])
        if k == 0:
            return float(self.speeds[0])
        x0, x1 = np.log(self.speeds[k - 1]), np.log(self.speeds[k])
        f0, f1 = values[k - 1], values[k]
        return float(np.exp(x0 + (target - f0) * (x1 - x0) / (f1 - f0)))


_CURVES: dict[tuple, _FloorCurve] = {}


def floor_curve(solver: FixedPointSolver) -> _FloorCurve:
    """The floor's lift-off curve (cached per floor parameters)."""
    p = solver.p
    key = tuple(p[_FLOOR_KEYS])
    if key not in _CURVES:
        speeds = np.geomspace(0.05, SPEED_CAP, int(_CURVE_POINTS_PER_DECADE * np.log10(SPEED_CAP / 0.05)))
        bounce = _bounces(solver, speeds, jacobian=None)
        lift = np.where(bounce.ok, bounce.x_end[:, 1], 0.0)  # 0: the ball stays on the floor
        _CURVES.clear() if len(_CURVES) > 64 else None
        _CURVES[key] = _FloorCurve(speeds, np.maximum.accumulate(lift))
    return _CURVES[key]


def _bounces(solver: FixedPointSolver, speeds: np.ndarray, jacobian: str | None = "state"):
    """One floor contact from each touchdown speed (batched), to its lift-off."""
    r = solver.params.ball.radius
    k_floor = solver.model.contact_constants(solver.p)[0]
    bound = 40 * math.pi * math.sqrt(solver.params.ball.mass / k_floor)
    return solver.model.integrate_batch(
        np.column_stack([np.full(len(speeds), r), -np.asarray(speeds)]), np.zeros(len(speeds)),
        solver.p, floor_exits=1, t_max=np.full(len(speeds), bound), jacobian=jacobian)


def floor_restitution(solver: FixedPointSolver, speeds) -> np.ndarray:
    """Lift-off speed / touchdown speed of the model's floor (0 where the ball
    stays on the floor), from one batched integration of the floor contact.

    Parameters
    ----------
    solver : FixedPointSolver
        Gives the model and its floor parameters (the contact is autonomous:
        neither the phase nor the hand matters).
    speeds : array_like
        Touchdown speeds |v| > 0 [m/s].

    Returns
    -------
    numpy.ndarray
        The restitution e(s) of each speed [-].
    """
    bounce = _bounces(solver, np.asarray(speeds, dtype=float), jacobian=None)
    return np.where(bounce.ok, bounce.x_end[:, 1], 0.0) / np.asarray(speeds)


def hand_reach_speed(solver: FixedPointSolver) -> float:
    """Lift-off speed that just reaches the hand's lowest point,
    ``sqrt(2g·(z_H,min − 2r))`` [m/s] (0 when z_H,min <= 2r), from the
    parameters of the solver (``solver.params``)."""
    params = solver.params
    low = params.trajectory.lowest_height
    return math.sqrt(2 * params.gravity * max(low - 2 * params.ball.radius, 0.0))


def search_box(solver: FixedPointSolver, phases_per_period: int = PHASES_PER_PERIOD,
               speeds: int = SPEEDS) -> SearchBox | None:
    """The default box of a parameter point (see the module documentation), or
    None when no touchdown speed up to :data:`SPEED_CAP` bounces up to the hand.

    Parameters
    ----------
    solver : FixedPointSolver
        The parameter point and its period multiple k.
    phases_per_period : int
        Start phases in [0, T) [-].
    speeds : int
        Start speeds in [s_low, s_high], geometrically spaced [-].
    """
    reach = hand_reach_speed(solver)
    k_floor, _, d_floor = solver.model.contact_constants(solver.p)
    if d_floor > 0 and reach >= k_floor / d_floor:
        return None  # Hunt-Crossley: no lift-off reaches K_F/D_F
    curve = floor_curve(solver)
    s_low = curve.speed_where(curve.lift, reach)
    if s_low is None:
        return None
    # Speed lost per bounce, s − lift(s), increasing in s.
    s_star = curve.speed_where(curve.speeds - curve.lift, 2 * _max_hand_speed(solver))
    s_high = max(SPEED_MARGIN * (s_star or SPEED_CAP), 2 * s_low)
    return SearchBox(solver.k, solver.period, s_low, min(s_high, SPEED_CAP), phases_per_period,
                     speeds)


def _max_hand_speed(solver: FixedPointSolver) -> float:
    key = (solver.model.trajectory.template_identity(), tuple(solver.p[_TRAJECTORY_KEYS]),
           tuple(solver.p[len(MODEL_KEYS):]))
    if key not in _HAND_SPEEDS:
        times = np.linspace(0.0, solver.period, 2001)
        states = np.zeros((2, times.size))
        velocity = solver.model.signals(times, states, solver.p)["hand_velocity"]
        _HAND_SPEEDS.clear() if len(_HAND_SPEEDS) > 4096 else None
        _HAND_SPEEDS[key] = float(np.max(np.abs(velocity)))
    return _HAND_SPEEDS[key]


_HAND_SPEEDS: dict[tuple, float] = {}


def search_orbits(solver: FixedPointSolver, box: SearchBox | None = None,
                  guess=None) -> SearchResult:
    """Every period-k dribbling orbit of the solver's parameter point in the box.

    Parameters
    ----------
    solver : the parameter point, section and period multiple.
    box : the part of the touchdown section to search (default:
        :func:`search_box`).
    guess : optionally a point in section coordinates: the orbit Newton's
        method reaches from it joins the result if the search missed it (it
        may lie outside the box).

    Returns
    -------
    SearchResult
        The orbits in the solver's section coordinates, smallest spectral
        radius first, or the explanation why there is none.
    """
    result = _search(solver, box)
    if guess is not None:
        warm = solver.refine(guess)
        if warm.is_orbit and not any(same_orbit(o, warm.state, solver) for o in result.orbits):
            result.orbits.append(warm)
            result.orbits.sort(key=lambda o: o.spectral_radius)
            result.explanation = None
    return result


def best_orbit(solver: FixedPointSolver, guess=None) -> Orbit:
    """The orbit with the smallest spectral radius, or why there is none.

    With a guess, Newton's method starts there (warm start) and the complete
    search (:func:`search_orbits`) runs only if that fails.

    Parameters
    ----------
    solver : FixedPointSolver
        The parameter point, section and period multiple.
    guess : array_like, optional
        A point in section coordinates. The dribbling orbit that Newton's
        method reaches from it is returned as it is, whatever its spectral
        radius: it is the least unstable one only if the guess was on that branch.

    Returns
    -------
    Orbit
        In the solver's section coordinates; without orbit, the search's
        ``no-orbit``/``failed`` explanation.
    """
    if guess is not None:
        orbit = solver.refine(guess)
        if orbit.is_orbit:
            return orbit
    result = _search(solver, None)
    return result.orbits[0] if result.orbits else result.explanation


class NoOrbitError(ParameterError):
    """A parameter set without the 1-DoF dribbling orbit that a 6-DoF run
    starts on (:func:`dribbling_orbit`): a :class:`sim.ParameterError` naming
    ``trajectory``, with the message ``"no 1-DoF orbit: {reason}"``.

    Parameters
    ----------
    orbit : Orbit
        The answer without an orbit (status ``no-orbit`` or ``failed``), whose
        reason the message gives.

    Attributes
    ----------
    orbit : Orbit
        The ``orbit`` given.
    """

    def __init__(self, orbit: Orbit):
        self.orbit = orbit
        super().__init__("trajectory", f"no 1-DoF orbit: {orbit.reason}")


def dribbling_orbit(params: ParameterSet, orbit: Orbit | None = None) -> Orbit:
    """The 1-DoF orbit that the 6-DoF runs of a parameter set start on and are
    judged against: its period-1 strobe orbit of smallest spectral radius
    (:func:`best_orbit`), solved unless given.

    Parameters
    ----------
    params : ParameterSet
        The parameter set.
    orbit : Orbit, optional
        An orbit of ``params`` already solved (any section and period
        multiple); it is only checked.

    Returns
    -------
    Orbit
        A dribbling orbit (:attr:`Orbit.is_orbit`).

    Raises
    ------
    NoOrbitError
        When there is none (or ``orbit`` is none), with the search's reason.
    """
    if orbit is None:
        orbit = best_orbit(FixedPointSolver(params))
    if not orbit.is_orbit:
        raise NoOrbitError(orbit)
    return orbit


def _search(solver: FixedPointSolver, box: SearchBox | None) -> SearchResult:
    box = box or search_box(solver)
    if box is None:
        return SearchResult([], None, _unreachable(solver))
    touchdown = solver if solver.section == "floor" else \
        FixedPointSolver(solver.params, "floor", solver.k, model=solver.model)
    k, period = solver.k, solver.period
    phases, speeds = box.phase_grid(), box.speed_grid()
    # The first floor contact is autonomous: one bounce per speed serves every phase.
    bounce = _bounces(solver, speeds)
    grid_phase, grid_speed = np.meshgrid(phases, speeds, indexing="ij")
    starts_phase = grid_phase.ravel()
    starts_v = -grid_speed.ravel()
    speed_index = np.tile(np.arange(speeds.size), phases.size)
    bounced = bounce.ok[speed_index]
    lift_time = starts_phase + bounce.t_end[speed_index]
    batch = solver.model.integrate_batch(
        bounce.x_end[speed_index], lift_time, solver.p, floor_entries=k,
        t_max=starts_phase + (k + 4) * period, jacobian="state",
        jacobian0=bounce.jacobian[speed_index])
    ok = batch.ok & bounced
    batch.ok = ok
    failed = int(np.sum(~ok))
    failure = None
    if failed:
        reasons = np.where(bounced, batch.failure, "the ball stays on the floor")
        failure = str(reasons[~ok][0])
    # Residual in lifted coordinates and the 2×2 map Jacobian in (phase, v).
    res = np.column_stack([batch.t_end - k * period - starts_phase, batch.x_end[:, 1] - starts_v])
    jac3 = batch.jacobian
    jac = np.empty((starts_phase.size, 2, 2))
    jac[:, 0, 0] = jac3[:, 2, 2]
    jac[:, 0, 1] = jac3[:, 2, 1]
    jac[:, 1, 0] = jac3[:, 1, 2]
    jac[:, 1, 1] = jac3[:, 1, 1]
    predictions, cells = _candidates(box, starts_phase, starts_v, res, jac, ok)
    scale = _Scale(box)
    fixed: list[tuple] = []
    for y0, near in [(y, 0.3) for y in predictions] + [(y, 1.0) for y in cells]:
        # Newton from a candidate this close to a polished fixed point returns to it.
        if any(scale.distance(y0, y) < near for y, _, _ in fixed):
            continue
        polished = _polish(touchdown, y0, [y for y, _, _ in fixed], scale)
        if polished is not None:
            fixed.append(polished)
    # Near a fold the stable and the unstable orbit can share a cell, and the
    # candidates of that cell lead to one of them only.
    for y, ev, _ in list(fixed):
        partner = _fold_partner(touchdown, y, ev, scale, [q for q, _, _ in fixed if q is not y])
        if partner is not None and not any(_close(partner[0], q, period) for q, _, _ in fixed):
            fixed.append(partner)
    candidates = len(predictions) + len(cells)
    found: list[Orbit] = []
    rejected: list[Orbit] = []
    kept: list[Orbit] = []
    for y, ev, its in fixed:
        if any(same_orbit(o, y, touchdown) for o in kept):
            continue  # another touchdown of a period-k orbit already kept
        kept.append(Orbit("failed", None, "floor", k, y))
        orbit = touchdown.orbit_from(y, ev, its) if solver is touchdown else \
            _on_section(solver, touchdown, y, its)
        if orbit is not None:
            (found if orbit.is_orbit else rejected).append(orbit)
    found.sort(key=lambda o: o.spectral_radius)
    result = SearchResult(found, box, None, failed, failure, candidates, rejected)
    if not found:
        result.explanation = _explain(solver, box, batch, rejected, failed, failure)
    return result


class _Scale:
    """Distances on the touchdown section in grid cells: phase (periodic) in
    cells of T/phases, speed in cells of the geometric speed grid."""

    def __init__(self, box: SearchBox):
        self.period = box.phase_span
        self.d_phase = box.phase_span / box.phases
        speeds = box.speed_grid()
        self.d_speed = float(np.diff(np.log(speeds)).mean()) if box.speeds > 1 else 1.0

    def distance(self, a, b) -> float:
        d_phase = abs(a[0] - b[0]) % self.period
        d_phase = min(d_phase, self.period - d_phase)
        return max(d_phase / self.d_phase, abs(math.log(a[1] / b[1])) / self.d_speed)


def _candidates(box: SearchBox, phase, v, res, jac, ok) -> tuple[list, list]:
    """Candidates for Newton's method: the predictions ``y − (DP − I)⁻¹(P(y) − y)``
    that land within :data:`PREDICTION_REACH` cells of their start (shortest
    first), and the centres of the cells where both residual components change
    sign."""
    n_p, n_s = box.phases, box.speeds
    scale = _Scale(box)
    # Newton steps −(J − I)⁻¹ R of every start, by Cramer's rule.
    a, b = jac[:, 0, 0] - 1, jac[:, 0, 1]
    c, d = jac[:, 1, 0], jac[:, 1, 1] - 1
    det = a * d - b * c
    with np.errstate(divide="ignore", invalid="ignore"):
        step_phase = -(d * res[:, 0] - b * res[:, 1]) / det
        step_v = -(a * res[:, 1] - c * res[:, 0]) / det
        target_v = v + step_v
        reach = np.maximum(np.abs(step_phase) / scale.d_phase,
                           np.abs(np.log(np.abs(target_v / v))) / scale.d_speed)
    keep = np.flatnonzero(ok & np.isfinite(reach) & (target_v < 0) & (reach <= PREDICTION_REACH))
    keep = keep[np.argsort(reach[keep], kind="stable")]
    predictions = [np.array([(phase[i] + step_phase[i]) % box.phase_span, target_v[i]])
                   for i in keep]
    # Cells (periodic in phase) where both components change sign among valid corners.
    grid_res = res.reshape(n_p, n_s, 2)
    grid_ok = ok.reshape(n_p, n_s)
    corners = [grid_res, np.roll(grid_res, -1, axis=0)]
    corners = [g[:, :-1] for g in corners] + [g[:, 1:] for g in corners]
    valid = grid_ok[:, :-1] & np.roll(grid_ok, -1, axis=0)[:, :-1] & grid_ok[:, 1:] & \
        np.roll(grid_ok, -1, axis=0)[:, 1:]
    stack = np.stack(corners)  # (4, n_p, n_s - 1, 2)
    signs = np.sign(stack)
    changes = (np.ptp(signs[..., 0], axis=0) == 2) & (np.ptp(signs[..., 1], axis=0) == 2)
    # The lifted phase residual jumps by about T where a start misses or gains a
    # bounce: such a jump is no root; only cells with small residuals count.
    small = np.max(np.abs(stack[..., 0]), axis=0) < 0.5 * box.phase_span
    grid_phase = phase.reshape(n_p, n_s)
    grid_v = v.reshape(n_p, n_s)
    grid_jac = jac.reshape(n_p, n_s, 2, 2) - np.eye(2)
    cells = []
    for i, j in zip(*np.nonzero(valid & changes & small)):
        i2 = (i + 1) % n_p
        if not _smooth(grid_jac[i, j], grid_res[i, j], [
                (grid_res[i2, j], (scale.d_phase, 0.0)),
                (grid_res[i, j + 1], (0.0, grid_v[i, j + 1] - grid_v[i, j]))]):
            continue  # a sign change across a jump of the map (a graze), not a root
        cells.append(np.array([(grid_phase[i, j] + 0.5 * scale.d_phase) % box.phase_span,
                               -math.sqrt(grid_v[i, j] * grid_v[i, j + 1])]))
    return predictions, cells


def _smooth(jac_minus_identity, res, neighbours) -> bool:
    """Whether the residual changes across a cell as its linearisation predicts
    (to within half the change): a cell that straddles a jump or a kink of the
    map (a contact that appears or vanishes) fails this test."""
    for res_b, step in neighbours:
        actual = res_b - res
        predicted = jac_minus_identity @ np.asarray(step)
        if np.linalg.norm(actual - predicted) > 0.5 * np.linalg.norm(actual) + 1e-12:
            return False
    return True


def _polish(touchdown: FixedPointSolver, y0, known: list, scale: "_Scale",
            iterations: int = 10):
    """Newton's method from a candidate, stopped as soon as an iterate comes
    within a thousandth of a cell of a fixed point already polished (it would
    converge there) or the residual grows twice in a row; returns (point,
    evaluation, iterations) of a new fixed point, or None."""
    y = np.asarray(y0, dtype=float)
    period = touchdown.period
    growth = 0
    norm_before = np.inf
    for it in range(iterations + 1):
        try:
            ev = touchdown.map.evaluate(y, jacobian=True)
        except (IntegrationFailure, SectionError):
            return None
        norm = float(np.max(np.abs(ev.residual)))
        if norm < touchdown.tolerance:
            return (np.array([y[0] % period, y[1]]), ev, it)
        if any(scale.distance(y, q) < 1e-3 for q in known):
            return None
        growth = growth + 1 if norm > norm_before else 0
        if growth >= 2:
            return None
        norm_before = norm
        try:
            step = -np.linalg.solve(ev.jacobian - np.eye(2), ev.residual)
        except np.linalg.LinAlgError:
            return None
        # At most half a cell at a time: the map is smooth on that scale only.
        reach = max(abs(step[0]) / scale.d_phase, abs(step[1] / y[1]) / scale.d_speed)
        if reach > 0.5:
            step = step * (0.5 / reach)
        y = y + step
        if not y[1] < 0:
            return None
    return None


def _fold_partner(touchdown: FixedPointSolver, y, ev, scale: "_Scale", others: list,
                  reach: float = 3.0):
    """The second fixed point of a near-fold pair, or None.

    For a real multiplier λ near 1 with right and left eigenvectors e, w, the
    fixed-point equation restricted to y + s·e is ``g(s) = w·(P(y + s·e) −
    y − s·e) ≈ (λ − 1)·s + a·s²``, whose second root ``s = −(λ − 1)/a`` starts
    Newton's method; a is fitted from g(±h). Partners beyond ``reach`` cells
    are left to the grid."""
    values, right = np.linalg.eig(ev.jacobian)
    near = [i for i in range(2) if abs(values[i].imag) < 1e-12 and abs(values[i].real - 1) < 0.5]
    if not near:
        return None
    i = near[0]
    lam = values[i].real
    e = right[:, i].real
    left_values, left = np.linalg.eig(ev.jacobian.T)
    w = left[:, int(np.argmin(np.abs(left_values - lam)))].real
    if abs(w @ e) < 1e-12:
        return None
    w = w / (w @ e)
    unit = max(abs(e[0]) / scale.d_phase, abs(e[1] / y[1]) / scale.d_speed)
    h = 0.02 / unit
    try:
        g = [float(w @ touchdown.map.evaluate(y + s * e, jacobian=False).residual)
             for s in (h, -h)]
    except (IntegrationFailure, SectionError):
        return None
    curvature = (g[0] + g[1]) / (2 * h * h)
    if curvature == 0 or not np.isfinite(curvature):
        return None
    s = -(lam - 1) / curvature
    if abs(s) * unit > reach or abs(s) * unit < 1e-9:
        return None
    return _polish(touchdown, y + s * e, others, scale)


def _close(a, b, period: float, tolerance: float = 1e-4) -> bool:
    """Two touchdown points within a relative tolerance (phase taken modulo T)."""
    d_phase = abs(a[0] - b[0]) % period
    return min(d_phase, period - d_phase) < tolerance * period and \
        abs(a[1] - b[1]) < tolerance * abs(b[1])


def _on_section(solver: FixedPointSolver, touchdown: FixedPointSolver, y, iterations: int):
    """A touchdown fixed point as an orbit in the solver's (strobe) coordinates."""
    strobe = touchdown.map.to_strobe(y)
    ev = solver.map.evaluate(strobe, jacobian=True)
    if np.max(np.abs(ev.residual)) > 1e-8:
        # Phase 0 inside a floor contact: polish on the strobe section first.
        try:
            strobe, ev, _ = solver.robust_newton(strobe, max_iterations=8)
        except (NewtonFailure, IntegrationFailure, SectionError, np.linalg.LinAlgError):
            return None
    return solver.orbit_from(strobe, ev, iterations)


def _unreachable(solver: FixedPointSolver) -> Orbit:
    k_floor, _, d_floor = solver.model.contact_constants(solver.p)
    limit = f"at most K_F/D_F = {k_floor / d_floor:.4g} m/s" if d_floor > 0 else "too slowly"
    return Orbit("no-orbit", f"the floor bounce never reaches the hand: the floor returns the "
                             f"ball {limit} from any touchdown up to {SPEED_CAP:g} m/s, and the "
                             f"hand's lowest point needs a lift-off at {hand_reach_speed(solver):.4g} "
                             f"m/s", solver.section, solver.k)


def _explain(solver: FixedPointSolver, box: SearchBox, batch, rejected: list[Orbit],
             failed: int, failure: str | None) -> Orbit:
    where = f"searched {box.describe()}"
    k = solver.k
    if failed == box.starts:
        return Orbit("failed", f"integration failed from every start ({failure}); {where}",
                     solver.section, k)
    if not np.any(batch.hand_entries[batch.ok] > 0):
        low = solver.params.trajectory.lowest_height
        return Orbit("no-orbit", f"the ball never reaches the hand (lowest finger-plane height "
                                 f"{low:.4g} m) from any touchdown; {where}", solver.section, k)
    lower = [o for o in rejected if o.reason and "period" in o.reason and "orbit of period" in o.reason]
    if lower:
        return Orbit("no-orbit", f"{lower[0].reason}; no other period-{k} orbit: {where}",
                     solver.section, k)
    if rejected:
        return Orbit("no-orbit", f"{rejected[0].reason}; no dribbling orbit: {where}",
                     solver.section, k)
    note = f" ({failed} starts failed: {failure})" if failed else ""
    return Orbit("no-orbit", f"no period-{k} dribbling orbit: {where}{note}", solver.section, k)
