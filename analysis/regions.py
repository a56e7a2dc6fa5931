"""Stable parameter regions: grids of fixed points over two parameters.

A region map classifies every point of a grid over any two numeric
parameters (``--x KEY=LO:HI:N --y KEY=LO:HI:N``). The grid is swept row by
row by *continuation* (:mod:`analysis.continuation`): the first point of a
row gets the complete orbit search of :mod:`analysis.orbit_search` (every
orbit in the search box), and each next point starts Newton's method from
the orbits of its neighbour (secant predictor), so a row costs little more
than one warm-started Newton solve per point and orbit branch. Wherever a
tracked branch is lost and at every point without a stable orbit among the
tracked ones, the complete search runs again, so that no point is called
unstable or orbit-free while a stable orbit exists in the box. Coexisting
orbits are kept, up to :data:`MAX_ORBITS` per point, sorted by spectral
radius.

Rows are independent tasks, so the result does not depend on how they are
distributed (serial, local processes or a Dask cluster, see
:mod:`analysis.sweep`). Each finished point is appended to a per-row log,
which is what ``--resume`` continues from.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.continuation import Start, continue_orbits, secant_predictor
from analysis.fixed_points import FixedPointSolver, Orbit, same_orbit
from analysis.metrics import OrbitMetrics
from sim import ParameterError, ParameterSet
from sim.parameters import field_metadata, numeric_keys

__all__ = ["GridError", "Axis", "RegionSpec", "MAX_ORBITS", "METRIC_NAMES", "solve_point",
           "solve_row", "read_row_log", "row_log_path", "point_record", "augment_from_neighbours"]

#: Keys that a trajectory file fixes (a sweep over them is bad input).
FILE_FIXED_KEYS = ("trajectory.amplitude", "trajectory.offset", "trajectory.period")

#: Coexisting orbits kept per grid point.
MAX_ORBITS = 3
METRIC_NAMES = tuple(OrbitMetrics.__dataclass_fields__)


class GridError(ValueError):
    """A malformed grid option; the message names the option."""

    def __init__(self, option: str, message: str):
        self.option = option
        super().__init__(f"{option}: {message}")


@dataclass(frozen=True)
class Axis:
    """One grid axis: a numeric parameter key and ``n`` values from lo to hi."""

    key: str
    """Dotted key of a numeric parameter (e.g. ``trajectory.amplitude``)."""
    lo: float
    """First value [the unit of ``key``]."""
    hi: float
    """Last value, > lo [the unit of ``key``]."""
    n: int
    """Number of values, >= 2, evenly spaced with both ends included."""

    @property
    def values(self) -> np.ndarray:
        """The ``n`` values from lo to hi, both included [the unit of ``key``]."""
        return np.linspace(self.lo, self.hi, self.n)

    @classmethod
    def parse(cls, text: str, option: str) -> "Axis":
        """Parse ``KEY=LO:HI:N`` (e.g. ``trajectory.amplitude=0.1:0.3:50``).

        Parameters
        ----------
        text : str
            The axis as ``KEY=LO:HI:N``: a numeric key, finite LO < HI, N >= 2
            (for an integer key, values that are integers).
        option : str
            The command-line option the text came from (``--x``, ``--y``), named
            in the error.

        Raises
        ------
        GridError
            For malformed text, an unknown or non-numeric key, or bad values.
        """
        if "=" not in text:
            raise GridError(option, f"expected KEY=LO:HI:N, got {text!r}")
        key, spec = (s.strip() for s in text.split("=", 1))
        try:
            meta = field_metadata(key)
        except ParameterError:
            raise GridError(option, f"unknown key {key!r}; numeric keys: "
                                    f"{', '.join(numeric_keys())}") from None
        if meta["kind"] not in (int, float):
            raise GridError(option, f"{key!r} is not numeric; numeric keys: "
                                    f"{', '.join(numeric_keys())}")
        parts = spec.split(":")
        if len(parts) != 3:
            raise GridError(option, f"expected KEY=LO:HI:N, got {text!r}")
        try:
            lo, hi = float(parts[0]), float(parts[1])
        except ValueError:
            raise GridError(option, f"LO and HI must be numbers, got {parts[0]!r}, {parts[1]!r}") \
                from None
        try:
            n = int(parts[2])
        except ValueError:
            raise GridError(option, f"N must be an integer >= 2, got {parts[2]!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise GridError(option, "LO and HI must be finite")
        if not lo < hi:
            raise GridError(option, f"LO must be < HI, got {lo!r} >= {hi!r}")
        if n < 2:
            raise GridError(option, f"N must be an integer >= 2, got {n}")
        if meta["kind"] is int:
            values = np.linspace(lo, hi, n)
            if not np.allclose(values, np.round(values)):
                raise GridError(option, f"{key!r} is an integer; LO:HI:N must give integers")
        return cls(key, lo, hi, n)

    def to_text(self) -> str:
        """The axis as ``KEY=LO:HI:N``, which :meth:`parse` reads back exactly."""
        return f"{self.key}={self.lo!r}:{self.hi!r}:{self.n}"


@dataclass(frozen=True)
class RegionSpec:
    """A region sweep: base parameters, two axes, section and period multiple."""

    params: ParameterSet
    """Base parameters; a grid point changes only the two axes' keys."""
    x: Axis
    """The axis along a row (index i), swept by continuation."""
    y: Axis
    """The axis across the rows (index j): one row per value, each an
    independent task."""
    section: str = "strobe"
    """``"strobe"`` or ``"floor"``: the section of the fixed points."""
    period_multiple: int = 1
    """k >= 1, the period of the orbits in hand periods."""
    robot: str = "ideal"
    """``"ideal"`` (the hand on its command) or ``"lwr"``: the arm-aware model,
    the hand as the LWR 4's mass behind its impedance (:mod:`analysis.arm_aware`)."""

    def solver(self, params: ParameterSet, section: str | None = None) -> FixedPointSolver:
        """The fixed-point solver of a parameter point of the sweep.

        Parameters
        ----------
        params : ParameterSet
            The point's parameters.
        section : str, optional
            Another section than the sweep's (a boundary's continuation).

        Raises
        ------
        sim.ParameterError
            With the arm-aware model, naming ``trajectory.offset`` where the arm
            does not reach the set-point.
        """
        section = section or self.section
        if self.robot == "lwr":
            from analysis.arm_aware import arm_aware_solver

            return arm_aware_solver(params, section, self.period_multiple)
        return FixedPointSolver(params, section, self.period_multiple)

    @property
    def states(self) -> int:
        """n_x, the coordinates of a section point: 2, or 4 with the arm's hand."""
        return 4 if self.robot == "lwr" else 2

    def point_params(self, i: int, j: int) -> ParameterSet:
        """Parameters of grid point (x index i, y index j)."""
        return self.params.replace(**{self.x.key: _typed(self.x, i), self.y.key: _typed(self.y, j)})

    def validate(self) -> None:
        """Check every grid point's parameters (GridError naming the axis)."""
        if self.x.key == self.y.key:
            raise GridError("--y", f"must vary another key than --x ({self.x.key!r})")
        if self.robot not in ("ideal", "lwr"):
            raise GridError("--robot", f"unknown robot {self.robot!r}; allowed: ideal, lwr")
        if self.params.trajectory.shape == "file":
            for option, axis in (("--x", self.x), ("--y", self.y)):
                if axis.key in FILE_FIXED_KEYS:
                    raise GridError(option, f"{axis.key!r} does not apply to a file trajectory "
                                            "(the file fixes the hand motion and its period); "
                                            "sweep another key")
        for j in range(self.y.n):
            for i in range(self.x.n):
                try:
                    self.point_params(i, j)
                except ParameterError as exc:
                    option = "--x" if exc.key == self.x.key else "--y" if exc.key == self.y.key \
                        else f"--x/--y (via {exc.key})"
                    raise GridError(option, f"grid point {self.x.key}={self.x.values[i]:.6g}, "
                                            f"{self.y.key}={self.y.values[j]:.6g} is not allowed: "
                                            f"{exc}") from None

    def to_json(self) -> dict:
        """The sweep as a JSON-ready dictionary (what the tasks and ``spec.json``
        hold): full parameters, the axes as ``KEY=LO:HI:N``, section, k."""
        return {"params": self.params.to_dict(), "x": self.x.to_text(), "y": self.y.to_text(),
                "section": self.section, "period_multiple": self.period_multiple,
                "robot": self.robot}

    @classmethod
    def from_json(cls, data: dict) -> "RegionSpec":
        """The sweep of a :meth:`to_json` dictionary ``data``."""
        return cls(ParameterSet.from_dict(data["params"]), Axis.parse(data["x"], "--x"),
                   Axis.parse(data["y"], "--y"), data["section"], data["period_multiple"],
                   data.get("robot", "ideal"))


def _typed(axis: Axis, i: int):
    value = float(axis.values[i])
    return int(round(value)) if field_metadata(axis.key)["kind"] is int else value


# --- one grid point -----------------------------------------------------------


def _orbit_record(o: Orbit) -> dict:
    return {
        "status": o.status,
        "state": [float(c) for c in o.state],
        "multipliers": [[float(m.real), float(m.imag)] for m in o.multipliers],
        "metrics": o.metrics.to_dict(),
    }


def point_record(i: int, orbits: list[Orbit], why: Orbit | None) -> dict:
    """JSON record of one grid point (one line of a row log).

    Parameters
    ----------
    i : int
        The point's x index.
    orbits : list of Orbit
        The orbits found; the :data:`MAX_ORBITS` of smallest spectral radius are
        kept, in that order, and the first gives the point's status.
    why : Orbit or None
        Without orbits, the explanation whose status and reason the record takes
        (None: ``no-orbit``, "every continued branch ended").

    Returns
    -------
    dict
        ``i``, ``status``, ``reason`` (None with orbits) and ``orbits`` (each
        with ``status``, ``state``, ``multipliers`` as [re, im] pairs, ``metrics``).
    """
    orbits = sorted(orbits, key=lambda o: o.spectral_radius)[:MAX_ORBITS]
    if orbits:
        status, reason = orbits[0].status, None
    elif why is not None:
        status, reason = why.status, why.reason
    else:
        status, reason = "no-orbit", "every continued branch ended"
    return {"i": i, "status": status, "reason": reason,
            "orbits": [_orbit_record(o) for o in orbits]}


def _previous_state(state: np.ndarray, previous: dict | None) -> np.ndarray | None:
    """The state of the same branch at the point before: the nearest of its
    orbits (records carry no branch identity), or None."""
    if previous is None:
        return None
    best, dist = None, math.inf
    for o in previous["orbits"]:
        d = float(np.max(np.abs(np.asarray(o["state"]) - state)))
        if d < dist:
            best, dist = np.asarray(o["state"]), d
    return best


def solve_point(solver: FixedPointSolver, i: int, records: list[dict]) -> dict:
    """Orbits at one grid point, continued from the records of the row so far.

    The complete search runs at the row start, wherever a continued branch is
    lost, and every :data:`~analysis.continuation.COLD_SEARCH_SPACING` points
    while no stable orbit is tracked (:func:`analysis.continuation.continue_orbits`);
    its orbits join the continued ones. A point is only reported without a
    stable orbit after a complete search of its own. The grid is uniform, so
    the secant predictor extrapolates by one step.

    Parameters
    ----------
    solver : FixedPointSolver
        The solver of this grid point.
    i : int
        The point's x index along the row.
    records : list of dict
        The records of the row's points 0, …, i − 1 (:func:`point_record`).

    Returns
    -------
    dict
        The point's record, with ``cold``: whether the complete search ran.
    """
    last = records[-1] if records else None
    before_last = records[-2] if len(records) > 1 else None
    starts = []
    for o in (last["orbits"] if last is not None else ()):
        state = np.asarray(o["state"])
        guess = secant_predictor(state, _previous_state(state, before_last))
        starts.append(Start(guess, lambda state=state: [state]))
    last_cold = max((r["i"] for r in records if r.get("cold")), default=None)
    step = continue_orbits(solver, starts, i, last_cold, first=last is None)
    rec = point_record(i, step.orbits, step.explanation)
    rec["cold"] = step.cold
    return rec


# --- one row ------------------------------------------------------------------


def row_log_path(out: Path, j: int) -> Path:
    """The log of row j under the sweep directory out: ``out/rows/row_JJJJJ.jsonl``."""
    return Path(out) / "rows" / f"row_{j:05d}.jsonl"


def read_row_log(path: Path) -> list[dict]:
    """Finished points of a row log; a torn last line (killed writer) is dropped.

    Parameters
    ----------
    path : pathlib.Path
        The row log (:func:`row_log_path`); a missing file has no points.

    Returns
    -------
    list of dict
        The records of points 0, 1, … in order; reading stops at the first line
        that is unterminated, not JSON, or not the next point's record.
    """
    records: list[dict] = []
    if not path.exists():
        return records
    with path.open("r", encoding="utf-8") as f:
        for line in f:
            if not line.endswith("\n"):
                break
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                break
            if rec.get("i") != len(records):
                break
            records.append(rec)
    return records


def solve_row(spec_json: dict, j: int, out: str | None = None, progress=None) -> list[dict]:
    """Continuation along row j (fixed y value); returns every point's record.

    With ``out``, finished points are appended to the row log (one flushed
    line each, so a killed run keeps them) and an existing log is continued.

    Parameters
    ----------
    spec_json : dict
        The sweep, as :meth:`RegionSpec.to_json` (plain data, as the process
        pools and Dask pass it).
    j : int
        The row's y index.
    out : str, optional
        The sweep directory of the row logs (:func:`row_log_path`).
    progress : callable, optional
        Called with 1 after each point solved (e.g. a progress bar's ``update``).
    """
    spec = RegionSpec.from_json(spec_json)
    records: list[dict] = []
    log = None
    if out is not None:
        path = row_log_path(Path(out), j)
        path.parent.mkdir(parents=True, exist_ok=True)
        records = read_row_log(path)
        # Rewrite the clean prefix, dropping a torn line.
        with path.open("w", encoding="utf-8") as f:
            for rec in records:
                f.write(json.dumps(rec) + "\n")
        log = path.open("a", encoding="utf-8")
    try:
        for i in range(len(records), spec.x.n):
            try:
                solver = spec.solver(spec.point_params(i, j))
            except ParameterError as exc:
                # (the arm-aware model where the arm does not reach the set-point)
                rec = point_record(i, [], Orbit("failed", str(exc), spec.section,
                                                spec.period_multiple))
                rec["cold"] = False
            else:
                rec = solve_point(solver, i, records)
            records.append(rec)
            if log is not None:
                log.write(json.dumps(rec) + "\n")
                log.flush()
            if progress is not None:
                progress(1)
    finally:
        if log is not None:
            log.close()
    return records



def augment_from_neighbours(spec: RegionSpec, rows: list[list[dict]], passes: int = 3) -> int:
    """Share orbits between neighbouring rows (after all rows are done).

    Rows are swept independently, so an orbit branch found in one row may be
    missed in the next. Wherever the best statuses of two neighbouring points
    differ, Newton is started at one point from each orbit of the other; new
    orbits are added (in place, deterministically, in grid order) where the
    record keeps them. Returns the number of orbits added to the records.

    Parameters
    ----------
    spec : RegionSpec
        The sweep.
    rows : list of list of dict
        The point records, ``rows[j][i]``; an augmented record is replaced by a
        new one (:func:`point_record`, with ``augmented`` set), which keeps at
        most :data:`MAX_ORBITS` orbits.
    passes : int
        Sweeps over the grid at most [-]; it stops after a pass that adds nothing.
    """
    added = 0
    for _ in range(passes):
        changed = 0
        for j in range(spec.y.n):
            for i in range(spec.x.n):
                rec = rows[j][i]
                neighbours = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                              if 0 <= i + di < spec.x.n and 0 <= j + dj < spec.y.n]
                donors = [rows[b][a] for a, b in neighbours if rows[b][a]["status"] != rec["status"]]
                if not donors:
                    continue
                try:
                    solver = spec.solver(spec.point_params(i, j))
                except ParameterError:
                    continue
                known = [_as_orbit(o, solver) for o in rec["orbits"]]
                new = []
                for donor in donors:
                    for o in donor["orbits"]:
                        if any(same_orbit(k, np.asarray(o["state"]), solver) for k in known + new):
                            continue
                        found = solver.refine(np.asarray(o["state"]), max_iterations=10)
                        if found.is_orbit and not any(same_orbit(k, found.state, solver)
                                                      for k in known + new):
                            new.append(found)
                if not new:
                    continue
                merged = point_record(i, known + new, None)
                # Only the new orbits that the record keeps (MAX_ORBITS of
                # smallest spectral radius) are added.
                states = [r["state"] for r in merged["orbits"]]
                kept = sum(_orbit_record(o)["state"] in states for o in new)
                if kept:
                    merged["cold"] = rec.get("cold", False)
                    merged["augmented"] = True
                    rows[j][i] = merged
                    changed += kept
        added += changed
        if not changed:
            break
    return added


def _as_orbit(o: dict, solver: FixedPointSolver) -> Orbit:
    """An Orbit from a stored record (state, multipliers, metrics)."""
    mult = np.array([complex(re, im) for re, im in o["multipliers"]])
    return Orbit(o["status"], None, solver.section, solver.k, np.asarray(o["state"]), mult,
                 None, None, OrbitMetrics(**o["metrics"]))
