"""Bifurcation diagrams: dribbling orbits along one numeric parameter.

For each period multiple k, the period-k orbits (fixed points of the return
map ``P^k``, docs/model.rst, "The 1-DoF hybrid system") are followed along increasing values of one
parameter by *continuation* (:func:`analysis.continuation.continue_orbits`,
as a region map along a grid row):

- at the first value, wherever a continued branch is lost, and every
  :data:`~analysis.continuation.COLD_SEARCH_SPACING` values while no stable
  orbit is tracked, the complete search
  (:func:`analysis.orbit_search.search_orbits`) runs and its orbits join the
  continued ones;
- otherwise Newton's method starts from the orbits of the previous value
  (secant predictor from the two values before, then the plain previous state
  and its other cycle points).

Period-doubled orbits are born where a period-m orbit has a real multiplier
crossing −1 (a *flip*). For k = 2m, the period-m orbits near a flip also give
Newton guesses for ``P^k``: their state perturbed along the eigenvector of the
multiplier near −1, on both sides: a young period-2k orbit lies so close to
the period-m one that the grid of the complete search may not separate them. A fixed point of ``P^k``
that is really of a shorter period is rejected by the solver, so every
period-k orbit reported here has minimal period kT.

The result is a labelled :class:`xarray.Dataset` (see
:func:`bifurcation_diagram`): apex heights of the ball centre in every hand
period of an orbit, the multipliers of ``DP^k`` and the classification, per
parameter value and orbit slot; :func:`flip_values` locates the flips of a
branch. All quantities are in SI units.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from analysis.continuation import Start, continue_orbits, secant_predictor
from analysis.fixed_points import STATUS_CODES, STATUSES, FixedPointSolver, Orbit
from analysis.metrics import period_apexes
from analysis.return_maps import SectionError, make_map
from sim import IntegrationFailure, ParameterError, ParameterSet, model_of
from sim.parameters import field_metadata

__all__ = ["MAX_ORBITS", "FLIP_PERTURBATIONS", "bifurcation_diagram", "flip_values"]

#: Coexisting orbits kept per parameter value and period multiple.
MAX_ORBITS = 4

#: Relative sizes ε of the perturbation ``x* ± ε·|x*|·e`` of a period-m orbit
#: x* along the eigenvector e of its multiplier near −1, tried in turn as
#: Newton guesses for the period-2m orbit (the smallest that converges to a
#: genuine period-2m orbit wins). Newton from the smallest ones mostly returns
#: to x* itself (also a fixed point of P^2m), so larger ones follow.
FLIP_PERTURBATIONS = (1e-3, 1e-2, 3e-2, 1e-1)

#: A branch is treated as near a flip when the real part of its most negative
#: real multiplier crosses −1 between neighbouring values, or is below −1.
_FLIP = -1.0



@dataclass
class _Tracked:
    """One orbit at one parameter value, with its branch identity."""

    orbit: Orbit
    branch: int
    #: Apex height of the ball centre in each of the k hand periods [m], in
    #: the order of the canonical cycle point (highest apex first).
    apex: np.ndarray
    #: The canonical cycle point in section coordinates (equal to orbit.state
    #: for k = 1).
    state: np.ndarray


@dataclass
class _Point:
    """Result of one parameter value for one period multiple."""

    slots: list  # MAX_ORBITS entries, _Tracked or None
    cold: bool
    status: str
    reason: str


# --- helpers ------------------------------------------------------------------


def _typed_values(key: str, values) -> list:
    """Parameter values as the key's type; checks shape, order and type."""
    try:
        meta = field_metadata(key)
    except ParameterError as exc:
        raise ValueError(str(exc)) from None
    if meta["kind"] not in (int, float):
        raise ValueError(f"{key!r} is not a numeric parameter")
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size < 1:
        raise ValueError(f"values must be a non-empty 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("values must be finite")
    if arr.size > 1 and not np.all(np.diff(arr) > 0):
        raise ValueError("values must be strictly increasing")
    if meta["kind"] is int:
        if not np.allclose(arr, np.round(arr)):
            raise ValueError(f"{key!r} is an integer parameter; values must be integers")
        return [int(round(v)) for v in arr]
    return [float(v) for v in arr]


def _period_apexes(solver: FixedPointSolver, strobe_state) -> np.ndarray:
    """Apex height of the ball centre in each hand period of a period-k orbit.

    The orbit is integrated from its strobe state at hand phase 0 over kT;
    the apex of period n is the largest height of the ball centre z_B [m] for
    t in [nT, (n+1)T), from the steps' polynomials
    (:func:`analysis.metrics.period_apexes`).
    """
    k, period = solver.k, solver.period
    traj = solver.model.integrate(np.asarray(strobe_state, dtype=float), 0.0, solver.p,
                                  periods=k, dense=True)
    apex = period_apexes(traj, period, k)
    if not np.all(np.isfinite(apex)):
        raise IntegrationFailure("no samples in a hand period of the orbit")
    return apex


def _track(solver: FixedPointSolver, orbit: Orbit, branch: int) -> _Tracked:
    """An orbit with its per-period apexes, rotated to its canonical cycle point.

    Of the k points in which the orbit crosses the section, the canonical one
    starts the hand period with the highest apex, so that bounce 0 is the
    higher bounce of a period-2 orbit at every value (branches stay continuous
    whichever cycle point Newton converged to).
    """
    apex = _period_apexes(solver, orbit.strobe_state)
    shift = int(np.argmax(apex)) if solver.k > 1 else 0
    state = np.asarray(orbit.state, dtype=float)
    if shift:
        one = make_map(solver.section, solver.model, solver.p, 1)
        for _ in range(shift):
            state = one(state)
        apex = np.roll(apex, -shift)
    return _Tracked(orbit, branch, apex, state)


def _most_negative_real(orbit: Orbit) -> tuple[float, np.ndarray | None]:
    """The most negative real multiplier of an orbit and its unit eigenvector
    (``(inf, None)`` if no multiplier is real)."""
    if orbit.jacobian is None:
        return math.inf, None
    w, vec = np.linalg.eig(orbit.jacobian)
    real = np.abs(w.imag) <= 1e-12 * np.maximum(np.abs(w), 1e-300)
    if not np.any(real):
        return math.inf, None
    idx = np.flatnonzero(real)[np.argmin(w.real[real])]
    e = np.real(vec[:, idx])
    return float(w.real[idx]), e / np.linalg.norm(e)


def _branch_orbit(point: _Point | None, branch: int) -> _Tracked | None:
    if point is None:
        return None
    for t in point.slots:
        if t is not None and t.branch == branch:
            return t
    return None


def _flip_guesses(half: list[_Point], i: int, have_orbits: bool) -> list[np.ndarray]:
    """Newton guesses for P^2m near the flips of the period-m orbits at value i.

    A period-m orbit qualifies if its most negative real multiplier crosses −1
    between value i and a neighbour on the same branch, or is below −1 while
    no period-2m orbit is tracked at i. Each qualifying orbit gives one guess
    list per side of x* (perturbations of growing size, see
    :data:`FLIP_PERTURBATIONS`).
    """
    guesses = []
    for t in half[i].slots:
        if t is None:
            continue
        lam, e = _most_negative_real(t.orbit)
        if e is None:
            continue
        crossing = False
        for j in (i - 1, i + 1):
            if 0 <= j < len(half):
                nb = _branch_orbit(half[j], t.branch)
                if nb is not None:
                    lam_nb, _ = _most_negative_real(nb.orbit)
                    if math.isfinite(lam_nb) and (lam - _FLIP) * (lam_nb - _FLIP) <= 0:
                        crossing = True
        if crossing or (lam < _FLIP and not have_orbits):
            x = np.asarray(t.orbit.state, dtype=float)
            scale = float(np.linalg.norm(x))
            for sign in (1.0, -1.0):
                guesses.append([x + sign * eps * scale * e for eps in FLIP_PERTURBATIONS])
    return guesses


def _cycle_points(solver: FixedPointSolver | None, t: _Tracked) -> list[np.ndarray]:
    """The k section points of an orbit, starting with the Newton state."""
    points = [np.asarray(t.orbit.state, dtype=float)]
    if solver is None or solver.k == 1:
        return points
    one = make_map(solver.section, solver.model, solver.p, 1)
    for _ in range(solver.k - 1):
        try:
            points.append(one(points[-1]))
        except (IntegrationFailure, SectionError):
            break
    return points


def _solve_value(solver: FixedPointSolver, i: int, values: list, points: list[_Point],
                 half: list[_Point] | None, next_branch: list[int],
                 last_solver: FixedPointSolver | None) -> _Point:
    """Orbits at value i, continued from the values before (see the module text).

    ``last_solver`` is the solver of value i − 1 (None at the first value).
    """
    last = points[i - 1] if i > 0 else None
    before = points[i - 2] if i > 1 else None
    slots: list = [None] * MAX_ORBITS
    found: list[_Tracked] = []

    def place(orbit: Orbit, tag) -> bool:
        """Put an orbit in a slot (continued: its own slot and branch, ``tag``;
        new: a free slot, preferably one empty at the value before)."""
        if tag is None:
            empty_before = [j for j in range(MAX_ORBITS) if slots[j] is None
                            and (last is None or last.slots[j] is None)]
            free = [j for j in range(MAX_ORBITS) if slots[j] is None]
            if not free:
                return False
            slot, branch = (empty_before or free)[0], next_branch[0]
            next_branch[0] += 1
        else:
            slot, branch = tag
        try:
            tracked = _track(solver, orbit, branch)
        except (IntegrationFailure, SectionError):
            return False
        slots[slot] = tracked
        found.append(tracked)
        return True

    starts = []
    for j, t in enumerate(last.slots if last is not None else ()):
        if t is None:
            continue
        t_before = _branch_orbit(before, t.branch)
        previous = None if t_before is None or i < 2 else t_before.orbit.state
        steps = (values[i] - values[i - 1], values[i - 1] - values[i - 2]) if i > 1 else (None, None)
        # The plain previous state, then its other cycle points: near the birth
        # of a period-2m orbit, Newton from one of them can fall onto the
        # period-m orbit while another one continues the branch.
        starts.append(Start(secant_predictor(t.orbit.state, previous, *steps),
                            lambda t=t: _cycle_points(last_solver, t), (j, t.branch)))
    ladders = None if half is None else (lambda have: _flip_guesses(half, i, have))
    last_cold = max((j for j, p in enumerate(points) if p.cold), default=None)
    step = continue_orbits(solver, starts, i, last_cold, first=last is None,
                           extra_ladders=ladders, place=place)
    if found:
        best = min(found, key=lambda t: t.orbit.spectral_radius)
        status, reason = best.orbit.status, ""
    elif step.explanation is not None:
        status, reason = step.explanation.status, step.explanation.reason or ""
    else:
        status, reason = "failed", "the orbits found could not be integrated for their apexes"
    return _Point(slots, step.cold, status, reason)


# --- public -------------------------------------------------------------------


def bifurcation_diagram(params: ParameterSet, key: str, values, period_multiples=(1, 2),
                        section: str = "strobe") -> xr.Dataset:
    """Dribbling orbits of several periods along one numeric parameter.

    Parameters
    ----------
    params : ParameterSet
        Base parameter set; only ``key`` varies.
    key : str
        Dotted numeric parameter key, e.g. ``"trajectory.amplitude"`` (the hand
        amplitude A [m]).
    values : array_like, shape (n,)
        Strictly increasing values of ``key`` in its SI unit (integers for an
        integer key).
    period_multiples : sequence of int, optional
        The period multiples k to follow (fixed points of P^k). Each k is swept
        on its own; for k = 2m with m also listed, the flips of the period-m
        branches give extra Newton guesses.
    section : {"strobe", "floor"}, optional
        Return-map section (docs/model.rst, "The 1-DoF hybrid system"); ``state`` is in its
        coordinates.

    Returns
    -------
    xarray.Dataset
        Dimensions ``period_multiple`` (k), ``value`` (the parameter values),
        ``orbit`` (:data:`MAX_ORBITS` slots), ``bounce`` (hand periods
        0 … K−1, K = max k), ``multiplier`` (2) and ``coordinate`` (2).
        Variables:

        - ``status`` (k, value): code into ``STATUSES`` of the orbit with the
          smallest spectral radius, or ``no-orbit``/``failed`` with ``reason``
          when there is none; ``reason`` (k, value): why there is no orbit
          ("" otherwise); ``orbit_count`` (k, value); ``cold_search``
          (k, value): 1 where a cold search ran.
        - ``orbit_status`` (k, value, orbit): code into ``STATUSES``, −1 for an
          empty slot; ``branch`` (k, value, orbit): an id shared by the values
          of one continued branch (−1 empty). A continued orbit keeps its slot.
        - ``apex_height`` (k, value, orbit, bounce): apex height z_apex of the
          ball centre [m] in hand period n of the orbit; a period-k orbit
          repeats with period k, and bounce 0 is its highest one.
        - ``multiplier_real``, ``multiplier_imag``, ``multiplier_modulus``
          (k, value, orbit, multiplier): multipliers λ of DP^k [-], largest
          modulus first; ``spectral_radius`` (k, value, orbit): max |λ|.
        - ``state`` (k, value, orbit, coordinate): the fixed point on the
          section at the start of bounce 0 (strobe: z [m], v [m/s] at hand
          phase 0; floor: phase [s], v [m/s] at touchdown).

        Every orbit quantity is NaN exactly where ``orbit_status`` is −1. The
        coordinate ``value`` carries the parameter key, unit and symbol in its
        attributes; the dataset attributes hold the parameters (JSON), the
        section and the status names.

    Raises
    ------
    ValueError
        For a non-numeric or unknown key, values that are not a strictly
        increasing finite 1-D array, bad period multiples or section.
    sim.ParameterError
        When a value is outside the key's allowed range (names the key).
    """
    typed = _typed_values(key, values)
    ks = [int(k) for k in period_multiples]
    if not ks or any(k < 1 for k in ks) or len(set(ks)) != len(ks):
        raise ValueError(f"period_multiples must be distinct integers >= 1, "
                         f"got {period_multiples!r}")
    if section not in ("strobe", "floor"):
        raise ValueError(f"section must be 'strobe' or 'floor', got {section!r}")
    point_params = [params.replace(**{key: v}) for v in typed]  # validates every value first
    model = model_of(params)

    results: dict[int, list[_Point]] = {}
    for k in sorted(ks):
        half = results.get(k // 2) if k % 2 == 0 else None
        points: list[_Point] = []
        next_branch = [0]
        last_solver = None
        for i, p in enumerate(point_params):
            solver = FixedPointSolver(p, section, k, model=model)
            points.append(_solve_value(solver, i, typed, points, half, next_branch, last_solver))
            last_solver = solver
        results[k] = points
    return _to_dataset(params, key, np.asarray(typed, dtype=float), ks, section, results)


def _to_dataset(params: ParameterSet, key: str, values: np.ndarray, ks: list[int], section: str,
                results: dict[int, list[_Point]]) -> xr.Dataset:
    nk, nv, no, nb = len(ks), values.size, MAX_ORBITS, max(ks)
    status = np.zeros((nk, nv), dtype=np.int8)
    reason = np.full((nk, nv), "", dtype=object)
    count = np.zeros((nk, nv), dtype=np.int8)
    cold = np.zeros((nk, nv), dtype=np.int8)
    o_status = np.full((nk, nv, no), -1, dtype=np.int8)
    branch = np.full((nk, nv, no), -1, dtype=np.int32)
    apex = np.full((nk, nv, no, nb), np.nan)
    # Real and imaginary parts apart: a complex NaN fill would have a zero imaginary part.
    mult_re = np.full((nk, nv, no, 2), np.nan)
    mult_im = np.full((nk, nv, no, 2), np.nan)
    state = np.full((nk, nv, no, 2), np.nan)
    for a, k in enumerate(ks):
        for i, point in enumerate(results[k]):
            status[a, i] = STATUS_CODES[point.status]
            reason[a, i] = point.reason
            cold[a, i] = int(point.cold)
            for j, t in enumerate(point.slots):
                if t is None:
                    continue
                count[a, i] += 1
                o_status[a, i, j] = STATUS_CODES[t.orbit.status]
                branch[a, i, j] = t.branch
                apex[a, i, j] = t.apex[np.arange(nb) % k]
                m = t.orbit.multipliers[:2]
                mult_re[a, i, j, :m.size] = m.real
                mult_im[a, i, j, :m.size] = m.imag
                state[a, i, j] = t.state
    meta = field_metadata(key)
    flags = {"flag_values": np.arange(len(STATUSES), dtype=np.int8),
             "flag_meanings": " ".join(s.replace("-", "_") for s in STATUSES)}
    dims_o = ("period_multiple", "value", "orbit")
    moduli = np.hypot(mult_re, mult_im)
    radius = np.where(o_status >= 0, np.max(np.where(np.isnan(moduli), -np.inf, moduli), axis=-1),
                      np.nan)
    data_vars = {
        "status": (("period_multiple", "value"), status,
                   {**flags, "long_name": "classification of the least unstable orbit"}),
        "reason": (("period_multiple", "value"), reason.astype(str),
                   {"long_name": "why there is no orbit"}),
        "orbit_count": (("period_multiple", "value"), count,
                        {"long_name": "coexisting orbits found"}),
        "cold_search": (("period_multiple", "value"), cold,
                        {"long_name": "1 where a cold search ran"}),
        "orbit_status": (dims_o, o_status,
                         {**flags, "long_name": "classification of each orbit", "missing": -1}),
        "branch": (dims_o, branch, {"long_name": "continuation branch id", "missing": -1}),
        "apex_height": (dims_o + ("bounce",), apex,
                        {"units": "m", "long_name": "apex height of the ball centre z_apex in "
                                                    "hand period n"}),
        "multiplier_real": (dims_o + ("multiplier",), mult_re,
                            {"units": "1", "long_name": "real part of the multipliers of DP^k"}),
        "multiplier_imag": (dims_o + ("multiplier",), mult_im,
                            {"units": "1",
                             "long_name": "imaginary part of the multipliers of DP^k"}),
        "multiplier_modulus": (dims_o + ("multiplier",), moduli,
                               {"units": "1", "long_name": "|lambda|, modulus of the multipliers"}),
        "spectral_radius": (dims_o, radius, {"units": "1", "long_name": "max |lambda|"}),
        "state": (dims_o + ("coordinate",), state,
                  {"long_name": f"fixed point on the {section} section at the start of bounce 0",
                   "units": "m, m/s" if section == "strobe" else "s, m/s"}),
    }
    coords = {
        "period_multiple": ("period_multiple", np.asarray(ks, dtype=np.int32),
                            {"long_name": "period multiple k (orbit period kT)"}),
        "value": ("value", values, {"parameter": key, "units": meta["unit"],
                                    "symbol": meta["symbol"],
                                    "long_name": f"{key} ({meta['symbol']})"}),
        "orbit": ("orbit", np.arange(no)),
        "bounce": ("bounce", np.arange(nb), {"long_name": "hand period n of the orbit"}),
        "multiplier": ("multiplier", np.arange(2)),
        "coordinate": ("coordinate", ["z", "v"] if section == "strobe" else ["phase", "v"]),
    }
    attrs = {
        "title": "elastic-dribbling bifurcation diagram",
        "parameter": key,
        "units": meta["unit"],
        "section": section,
        "status_names": json.dumps(list(STATUSES)),
        "params": json.dumps(params.to_dict()),
        "conventions": "orbit_status -1 marks an empty slot (all its quantities NaN); a "
                       "continued orbit keeps its slot; bounce n of a period-k orbit is hand "
                       "period n mod k, bounce 0 the highest",
    }
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


def flip_values(ds: xr.Dataset, period_multiple: int = 1) -> list[float]:
    """Parameter values where a branch's real multiplier crosses −1 (flips).

    Between two neighbouring values of one branch (same ``branch`` id) whose
    most negative multipliers are both real, a sign change of λ + 1 is located
    by linear interpolation.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`bifurcation_diagram`.
    period_multiple : int, optional
        The k whose branches are searched.

    Returns
    -------
    list of float
        The flip parameter values in the unit of ``ds.value``, increasing.
    """
    sub = ds.sel(period_multiple=period_multiple)
    values = ds["value"].values
    re, im = sub["multiplier_real"].values, sub["multiplier_imag"].values
    branch = sub["branch"].values
    real = np.abs(im) <= 1e-12 * np.maximum(np.hypot(re, im), 1e-300)
    lam = np.where(real, re, np.inf).min(axis=-1)  # (value, orbit); inf: no real multiplier
    flips = []
    for i in range(values.size - 1):
        for j in range(branch.shape[1]):
            b = branch[i, j]
            if b < 0:
                continue
            nxt = np.flatnonzero(branch[i + 1] == b)
            if not nxt.size:
                continue
            l0, l1 = lam[i, j], lam[i + 1, nxt[0]]
            if np.isfinite(l0) and np.isfinite(l1) and (l0 + 1) * (l1 + 1) < 0:
                s = (-1 - l0) / (l1 - l0)
                flips.append(float(values[i] + s * (values[i + 1] - values[i])))
    return sorted(flips)
