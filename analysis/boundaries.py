"""Exact stability boundaries of a region map.

The boundary is not read off the grid: on every grid edge between a point
whose best orbit is stable and one whose best orbit is not, the stable orbit
is continued along the edge and the crossing is located to high precision:

* **flip** — a real multiplier through −1: root of ``p(−1) = 1 + tr J + det J``;
* **fold** — a real multiplier through +1: root of ``p(+1) = 1 − tr J + det J``
  where the orbit goes on as an unstable one, or, where the branch ends in a
  saddle-node, Newton's method on the extended system
  ``P(y, s) − y = 0, det(J − I) = 0`` in the state y and the edge parameter s;
* **neimark-sacker** — a complex pair leaving the unit circle: root of ``det J − 1``;
* **grazing** — the contact sequence changes: a hand contact shrinks to a
  touch (its peak penetration δ_H reaches 0) or a new one appears (the
  closest approach of the ball to the hand reaches 0). The function is the
  n-th largest local maximum of δ_H(t) over the orbit, which is continuous
  through the graze.

Boundary points are joined into curves cell by cell (like contour lines
through exactly located edge points), for plotting over the map.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from analysis.fixed_points import FixedPointSolver, NewtonFailure, classify
from analysis.regions import RegionSpec
from sim import IntegrationFailure, ParameterError

__all__ = ["BOUNDARY_TYPES", "BoundaryPoint", "EdgeResult", "trace_boundaries", "second_compound",
           "boundary_segments", "hand_penetration_maxima"]

BOUNDARY_TYPES = ("fold", "flip", "neimark-sacker", "grazing")

#: Tolerance on the edge parameter s of a located boundary point.
S_TOLERANCE = 1e-13


@dataclass(frozen=True)
class BoundaryPoint:
    """A located boundary point on a grid edge.

    Attributes
    ----------
    kind : one of :data:`BOUNDARY_TYPES`.
    x, y : parameter values [their units].
    edge : ((i, j), (i2, j2)) grid indices of the edge, stable end first.
    s : position along the edge, 0 at the stable end, 1 at the other [-].
    condition : the residual of the boundary condition at the point [-, or m]:
        for the critical multiplier λ, |λ + 1| (flip), |λ − 1| (fold) or
        max |λ| − 1 (neimark-sacker) [-]; the grazing penetration maximum δ_H [m].
    state : the orbit's fixed point there, in the sweep's section coordinates.
    """

    kind: str
    x: float
    y: float
    edge: tuple
    s: float
    condition: float
    state: tuple

    def to_dict(self) -> dict:
        """The point as a JSON-ready dictionary of its fields."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "BoundaryPoint":
        """The point of a :meth:`to_dict` dictionary ``data`` (lists back to tuples)."""
        data = dict(data)
        data["edge"] = tuple(tuple(e) for e in data["edge"])
        data["state"] = tuple(data["state"])
        return cls(**data)


@dataclass(frozen=True)
class EdgeResult:
    """What the tracing of one grid edge between a stable and a non-stable
    point gave: the located boundary point, or why there is none.

    Attributes
    ----------
    edge : ((i, j), (i2, j2)) grid indices, stable end first.
    point : the boundary point, or None.
    reason : why no point was located (None with a point).
    """

    edge: tuple
    point: BoundaryPoint | None
    reason: str | None

    def to_dict(self) -> dict:
        """The result as a JSON-ready dictionary (the edge log of a resumable sweep)."""
        return {"edge": [list(e) for e in self.edge],
                "point": None if self.point is None else self.point.to_dict(),
                "reason": self.reason}

    @classmethod
    def from_dict(cls, data: dict) -> "EdgeResult":
        """The result of a :meth:`to_dict` dictionary ``data``."""
        point = None if data["point"] is None else BoundaryPoint.from_dict(data["point"])
        return cls(tuple(tuple(e) for e in data["edge"]), point, data["reason"])


class _NoPoint(Exception):
    """The tracing of an edge ended without a boundary point (with the reason)."""


# --- grazing function -----------------------------------------------------------


def hand_penetration_maxima(solver: FixedPointSolver, strobe_state) -> list[float]:
    """Local maxima of δ_H(t) over one orbit period, largest first [m].

    Each sampled maximum is refined by a secant iteration on dδ_H/dt = 0 on the
    exact flow, so the values are accurate to the integration tolerance.

    Parameters
    ----------
    solver : FixedPointSolver
        Gives the model, its parameter vector and k: the orbit period is kT.
    strobe_state : array_like, shape (2,)
        The orbit's state (z, v) [m, m/s] at hand phase 0; the samples over
        [0, kT] are treated as periodic.

    Returns
    -------
    list of float
        The maxima of the hand penetration δ_H = z + r − z_H [m]: positive for a
        hand contact, negative for a closest approach without contact.
    """
    model, p, k = solver.model, solver.p, solver.k
    traj = model.integrate(np.asarray(strobe_state), 0.0, p, periods=k, dense=True)
    times, states = traj.dense()
    # Drop duplicate times at segment joins.
    keep = np.concatenate([[True], np.diff(times) > 0])
    times, states = times[keep], states[:, keep]
    sig = model.signals(times, states, p)
    rate = states[1] - sig["hand_velocity"]  # dδ_H/dt
    maxima = []
    n = times.size
    # The orbit is periodic: treat the samples cyclically.
    for i in range(n - 1):
        prev_rate = rate[i - 1] if i > 0 else rate[n - 2]
        if not (prev_rate > 0 and rate[i] <= 0) and not (rate[i] > 0 and rate[i + 1] <= 0):
            continue
        lo, hi = (i - 1, i) if (prev_rate > 0 and rate[i] <= 0 and i > 0) else (i, i + 1)
        if lo < 0:
            continue
        maxima.append(_refine_maximum(model, p, times, states, lo, hi, rate))
    # Each maximum may be found from both sides of a sample: merge duplicates.
    maxima.sort(key=lambda tv: tv[0])
    merged = []
    for t, v in maxima:
        if merged and abs(t - merged[-1][0]) < 1e-9:
            continue
        merged.append((t, v))
    return sorted((v for _, v in merged), reverse=True)


def _refine_maximum(model, p, times, states, lo, hi, rate):
    """Time and value of the maximum of δ_H between samples lo and hi."""
    t0, x0 = times[lo], states[:2, lo]

    def pen_rate(t):
        if t <= t0:
            x = x0
        else:
            x = model.integrate(x0, t0, p, t_end=t).final_state
        return model.hand_penetration_at(x, t, p)

    a, b = times[lo], times[hi]
    ra, rb = rate[lo], rate[hi]
    if ra == 0:
        return a, pen_rate(a)[0]
    for _ in range(60):
        t = b - rb * (b - a) / (rb - ra) if rb != ra else 0.5 * (a + b)
        if not a < t < b:
            t = 0.5 * (a + b)
        _, rt = pen_rate(t)
        if rt > 0:
            a, ra = t, rt
        else:
            b, rb = t, rt
        if b - a < 1e-14 or rt == 0:
            break
    t = 0.5 * (a + b)
    return t, pen_rate(t)[0]


# --- tracing along one edge -----------------------------------------------------


class _Edge:
    """Continuation of the stable orbit along a grid edge, s ∈ [0, 1]."""

    def __init__(self, spec: RegionSpec, a: tuple[int, int], b: tuple[int, int], state_a,
                 force_floor: bool = False):
        self.spec = spec
        self.a, self.b = a, b
        self.xa, self.ya = spec.x.values[a[0]], spec.y.values[a[1]]
        self.xb, self.yb = spec.x.values[b[0]], spec.y.values[b[1]]
        self.section = spec.section
        state_a = np.asarray(state_a, dtype=float)
        if spec.section == "strobe" and (force_floor or state_a[0] < spec.params.ball.radius):
            # Phase 0 inside the floor contact: the strobe map is strongly
            # nonlinear there; continue on the touchdown section (same multipliers).
            self.section = "floor"
            state_a = self.solver(0.0).map.from_strobe(state_a)
        self.known = {0.0: state_a}

    def params(self, s: float):
        return self.spec.params.replace(**{
            self.spec.x.key: self.xa + s * (self.xb - self.xa),
            self.spec.y.key: self.ya + s * (self.yb - self.ya)})

    def solver(self, s: float) -> FixedPointSolver:
        solver = self.spec.solver(self.params(s), self.section)
        solver.step_tolerance = 0.0  # converge the residual: J belongs to the point
        return solver

    def fixed_point(self, s: float, min_step: float = 1e-3):
        """(solver, state, Jacobian) of the continued orbit at s (any contact
        sequence). Steps from the nearest solved point, halving the step (down
        to ``min_step``) where Newton's method fails, so that the branch is
        followed, not jumped."""
        s_known = min(self.known, key=lambda q: abs(q - s))
        step = s - s_known
        while True:
            target = s_known + step
            try:
                solver = self.solver(target)
                y, ev, _ = solver.robust_newton(self.known[s_known], max_iterations=8)
            except (NewtonFailure, IntegrationFailure, np.linalg.LinAlgError):
                if abs(step) < min_step:
                    raise
                step /= 2
                continue
            self.known[target] = y
            if target == s:
                return solver, y, ev.jacobian
            s_known, step = target, s - target


def _char(jac: np.ndarray, which: str) -> float:
    """The boundary's condition on J: flip det(I + J), fold det(I − J),
    Neimark-Sacker det(J∧J − I) with J∧J the second compound matrix, whose
    eigenvalues are the products λ_i·λ_j (for 2×2: 1 + tr J + det J,
    1 − tr J + det J and det J − 1)."""
    if jac.shape[0] == 2:
        tr, det = np.trace(jac), np.linalg.det(jac)
        if which == "flip":
            return 1 + tr + det
        if which == "fold":
            return 1 - tr + det
        return det - 1
    eye = np.eye(jac.shape[0])
    if which == "flip":
        return float(np.linalg.det(eye + jac))
    if which == "fold":
        return float(np.linalg.det(eye - jac))
    compound = second_compound(jac)
    return float(np.linalg.det(compound - np.eye(compound.shape[0])))


def second_compound(matrix: np.ndarray) -> np.ndarray:
    """The second compound matrix: the 2×2 minors of an n×n matrix over the
    pairs i < j of rows and of columns; its eigenvalues are the products
    λ_i·λ_j of the matrix's.

    Parameters
    ----------
    matrix : (n, n) array.
    """
    n = matrix.shape[0]
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    return np.array([[matrix[i, k] * matrix[j, l] - matrix[i, l] * matrix[j, k]
                      for k, l in pairs] for i, j in pairs])


def _critical_modulus(jac: np.ndarray, kind: str) -> float:
    mult = np.linalg.eigvals(jac)
    if kind == "flip":
        return float(np.min(np.abs(mult + 1)))
    if kind == "fold":
        return float(np.min(np.abs(mult - 1)))
    return float(np.max(np.abs(mult)) - 1)


def _grazing_function(edge: _Edge, s: float, rank: int) -> float:
    solver, y, _ = edge.fixed_point(s)
    maxima = hand_penetration_maxima(solver, solver.map.to_strobe(y))
    return maxima[rank] if rank < len(maxima) else -np.inf


def _locate_multiplier(edge: _Edge, kind: str) -> BoundaryPoint:
    g = lambda s: _char(edge.fixed_point(s)[2], kind)  # noqa: E731
    g0, g1 = g(0.0), g(1.0)
    if np.sign(g0) == np.sign(g1):
        raise _NoPoint(f"the orbit continued along the edge reaches the far end as a {kind} "
                       f"orbit, but its {kind} condition has the same sign at both ends "
                       f"({g0:.3g}, {g1:.3g}): an even number of crossings")
    s = brentq(g, 0.0, 1.0, xtol=S_TOLERANCE, rtol=1e-15)
    _, y, jac = edge.fixed_point(s)
    return _point(edge, kind, s, _critical_modulus(jac, kind), y)


def _locate_grazing(edge: _Edge, n_in: int, n_out: int, s_far: float) -> BoundaryPoint:
    """Graze between s = 0 (n_in hand contacts) and s_far (n_out of them)."""
    rank = n_in - 1 if n_out < n_in else n_in
    g = lambda s: _grazing_function(edge, s, rank)  # noqa: E731
    g0, g1 = g(0.0), g(s_far)
    if not (np.isfinite(g0) and np.isfinite(g1)) or np.sign(g0) == np.sign(g1):
        raise _NoPoint(f"the hand contacts change from {n_in} to {n_out} along the edge (up to "
                       f"s = {s_far:.4g}), but the grazing function (penetration maximum "
                       f"{rank + 1}) does not change sign ({g0:.3g}, {g1:.3g})")
    s = brentq(g, 0.0, s_far, xtol=S_TOLERANCE, rtol=1e-15)
    return _point(edge, "grazing", s, g(s), edge.known[s])


def _branch_end(edge: _Edge) -> float:
    """Largest s (to about 1e-3) up to which the orbit is continued; the exact
    end follows from the fold's extended system or the grazing function."""
    lo, hi = 0.0, 1.0
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        try:
            edge.fixed_point(mid)
            lo = mid
        except (NewtonFailure, IntegrationFailure, np.linalg.LinAlgError):
            hi = mid
    return max(q for q in edge.known if q <= hi)


def _locate_fold(edge: _Edge, s_end: float) -> BoundaryPoint:
    """Saddle-node near the end of the branch: Newton on the extended system
    (fixed point and det(J − I) = 0) in (y, s)."""
    y = edge.known[s_end]
    n = y.size
    w = np.r_[y, s_end]

    def residual(w):
        ev = edge.solver(w[n]).map.evaluate(w[:n], jacobian=True)
        return np.concatenate([ev.residual, [np.linalg.det(ev.jacobian - np.eye(n))]])

    scale = np.ones(n + 1)
    f = residual(w)
    for _ in range(30):
        norm = np.max(np.abs(f / scale))
        if norm < 1e-13:
            break
        jac_w = np.zeros((n + 1, n + 1))
        for c in range(n + 1):
            h = 1e-7 * max(abs(w[c]), 1e-2) if c < n else 1e-7
            e = np.zeros(n + 1)
            e[c] = h
            jac_w[:, c] = (residual(w + e) - residual(w - e)) / (2 * h)
        step = np.linalg.solve(jac_w, -f)
        # Damped: the extended system is well defined on both sides of the fold.
        for _ in range(12):
            trial = w + step
            if 0 <= trial[n] <= 1:
                f_trial = residual(trial)
                if np.max(np.abs(f_trial / scale)) < norm:
                    break
            step = step / 2
        else:
            raise _NoPoint(f"the branch ends near s = {s_end:.4g} with the same contacts, but "
                           f"Newton's method on the fold's extended system stalls at residual "
                           f"{norm:.3g}")
        w, f = trial, f_trial
        if np.max(np.abs(step)) < 1e-15:
            break
    if not 0 <= w[n] <= 1:
        raise _NoPoint(f"the fold's extended system converges off the edge (s = {w[n]:.4g})")
    ev = edge.solver(w[n]).map.evaluate(w[:n], jacobian=True)
    condition = _critical_modulus(ev.jacobian, "fold")
    if np.max(np.abs(ev.residual)) > 1e-9 or condition > 1e-6:
        raise _NoPoint(f"the branch ends near s = {s_end:.4g}, but the extended system reaches "
                       f"no saddle-node there (fixed-point residual "
                       f"{np.max(np.abs(ev.residual)):.3g}, |λ − 1| = {condition:.3g})")
    return _point(edge, "fold", float(w[n]), condition, w[:n])


def _point(edge: _Edge, kind, s, condition, state) -> BoundaryPoint:
    if edge.section != edge.spec.section:
        state = edge.solver(s).map.to_strobe(state)
    return BoundaryPoint(kind, float(edge.xa + s * (edge.xb - edge.xa)),
                         float(edge.ya + s * (edge.yb - edge.ya)), (edge.a, edge.b), float(s),
                         float(condition), tuple(float(c) for c in state))


def _contacts(edge: _Edge, s: float) -> tuple[int, int]:
    solver = edge.solver(s)
    y = edge.known[s]
    m = solver.orbit_from(y, solver.map.evaluate(y, jacobian=True), 0).metrics
    return m.hand_contacts, m.floor_contacts


def locate_on_edge(spec: RegionSpec, a, b, rec_a: dict, rec_b: dict) -> EdgeResult:
    """Boundary point between grid point a (best orbit stable) and b (not), or
    why there is none.

    On the strobe section, an edge left without a point is tried again on the
    touchdown section, which is better conditioned where hand phase 0 falls
    into the floor contact somewhere along the edge.
    """
    reasons = []
    for force_floor in ((False, True) if spec.section == "strobe" else (False,)):
        try:
            return EdgeResult((tuple(a), tuple(b)),
                              _locate_on_edge(spec, a, b, rec_a, rec_b, force_floor), None)
        except _NoPoint as exc:
            reasons.append(str(exc))
        except (NewtonFailure, IntegrationFailure, np.linalg.LinAlgError, ParameterError) as exc:
            reasons.append(f"the continuation along the edge failed: {exc}")
    if len(reasons) == 2 and reasons[0] != reasons[1]:
        reasons[1] = f"on the touchdown section: {reasons[1]}"
    return EdgeResult((tuple(a), tuple(b)), None, "; ".join(dict.fromkeys(reasons)))


def _locate_on_edge(spec, a, b, rec_a, rec_b, force_floor) -> BoundaryPoint:
    orbit_a = rec_a["orbits"][0]
    edge = _Edge(spec, a, b, orbit_a["state"], force_floor)
    inside = (orbit_a["metrics"]["hand_contacts"], orbit_a["metrics"]["floor_contacts"])
    try:
        _, _, jac_b = edge.fixed_point(1.0)
        s_far = 1.0
    except (NewtonFailure, IntegrationFailure, np.linalg.LinAlgError):
        s_far = _branch_end(edge)
        jac_b = edge.fixed_point(s_far)[2]
    outside = _contacts(edge, s_far)
    if outside != inside:
        return _locate_grazing(edge, inside[0], outside[0], s_far)
    if s_far < 1.0:
        # Same contacts up to where the branch ends: a saddle-node (the
        # extended system checks that it really is one).
        return _locate_fold(edge, s_far)
    status = classify(np.linalg.eigvals(jac_b))
    kind = {"flip": "flip", "unstable": "fold", "complex-unstable": "neimark-sacker"}.get(status)
    if kind is None:
        raise _NoPoint(f"the stable orbit continues along the whole edge and is still stable at "
                       f"the other end, whose grid point recorded {rec_b['status']} "
                       f"({rec_b['reason'] or 'no stable orbit'}): that point misses it")
    return _locate_multiplier(edge, kind)


def boundary_edges(spec: RegionSpec, rows: list[list[dict]]) -> list[tuple]:
    """Grid edges between a stable and a non-stable best orbit, as
    (stable end, other end) index pairs, in grid order."""
    stable = np.array([[rec["status"] == "stable" for rec in row] for row in rows])
    edges = []
    for j in range(spec.y.n):
        for i in range(spec.x.n):
            for di, dj in ((1, 0), (0, 1)):
                i2, j2 = i + di, j + dj
                if i2 >= spec.x.n or j2 >= spec.y.n or stable[j, i] == stable[j2, i2]:
                    continue
                a, b = ((i, j), (i2, j2)) if stable[j, i] else ((i2, j2), (i, j))
                edges.append((a, b))
    return edges


def locate_edge_task(spec_json: dict, a, b, rec_a: dict, rec_b: dict,
                     log_path: str | None = None) -> EdgeResult:
    """One edge as an independent task (for process pools and Dask).

    With ``log_path`` the result is also written there (atomically), so that a
    resumed sweep does not trace the edge again.
    """
    spec = RegionSpec.from_json(spec_json)
    result = locate_on_edge(spec, tuple(a), tuple(b), rec_a, rec_b)
    if log_path is not None:
        tmp = Path(log_path).with_suffix(".tmp")
        tmp.write_text(json.dumps(result.to_dict()))
        os.replace(tmp, log_path)
    return result


def trace_boundaries(spec: RegionSpec, rows: list[list[dict]], mapper=map,
                     log_dir=None) -> list[EdgeResult]:
    """Every grid edge between a stable and a non-stable point, traced: with its
    boundary point, or the reason why there is none.

    ``mapper(fn, *iterables)`` evaluates the edges (the built-in ``map``, or a
    parallel one); the result does not depend on it. With ``log_dir``, every
    traced edge is logged there and edges already logged are not traced again.

    Parameters
    ----------
    spec : RegionSpec
        The sweep.
    rows : list of list of dict
        The point records of the sweep, ``rows[j][i]`` at x index i and y index j
        (:func:`analysis.regions.solve_row`); a record's first orbit is its best one.
    mapper : callable
        ``mapper(fn, *iterables)``, as above.
    log_dir : path-like, optional
        Directory of the per-edge logs (created).

    Returns
    -------
    list of EdgeResult
        One per edge, in grid order (:func:`boundary_edges`).
    """
    edges = boundary_edges(spec, rows)
    spec_json = spec.to_json()
    logs: list[Path | None] = [None] * len(edges)
    if log_dir is not None:
        Path(log_dir).mkdir(parents=True, exist_ok=True)
        logs = [Path(log_dir) / f"edge_{a[0]}_{a[1]}_{b[0]}_{b[1]}.json" for a, b in edges]
    todo = [k for k, path in enumerate(logs) if path is None or not path.exists()]
    computed = mapper(locate_edge_task, [spec_json] * len(todo), [edges[k][0] for k in todo],
                      [edges[k][1] for k in todo],
                      [rows[edges[k][0][1]][edges[k][0][0]] for k in todo],
                      [rows[edges[k][1][1]][edges[k][1][0]] for k in todo],
                      [None if logs[k] is None else str(logs[k]) for k in todo])
    results = dict(zip(todo, computed))
    return [results[k] if k in results else EdgeResult.from_dict(json.loads(logs[k].read_text()))
            for k in range(len(edges))]


def boundary_segments(points: list[BoundaryPoint]) -> dict[str, list[tuple]]:
    """Curve pieces per boundary type: in every grid cell, its edge points of
    one type are joined pairwise (nearest first)."""
    cells: dict[tuple, list[BoundaryPoint]] = {}
    for pt in points:
        (i, j), (i2, j2) = pt.edge
        i0, j0 = min(i, i2), min(j, j2)
        # An edge borders up to two cells.
        if i == i2:
            neighbours = [(i0 - 1, j0), (i0, j0)]
        else:
            neighbours = [(i0, j0 - 1), (i0, j0)]
        for cell in neighbours:
            cells.setdefault((cell, pt.kind), []).append(pt)
    out: dict[str, list[tuple]] = {k: [] for k in BOUNDARY_TYPES}
    for (cell, kind), pts in cells.items():
        pts = list(pts)
        while len(pts) >= 2:
            a = pts.pop(0)
            b = min(pts, key=lambda q: (q.x - a.x) ** 2 + (q.y - a.y) ** 2)
            pts.remove(b)
            out[kind].append(((a.x, a.y), (b.x, b.y)))
    return out
