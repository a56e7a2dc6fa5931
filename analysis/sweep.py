"""Running region sweeps: serial, on local processes, or on a Dask cluster.

The unit of work is one grid row (:func:`analysis.regions.solve_row`), which
depends on nothing but its own inputs, so every way of running gives the
same records. Finished points are logged per row under ``DIR/rows``; with
``resume`` a sweep continues from those logs after any interruption
(``kill -9`` included). The records are assembled into a labelled
:class:`xarray.Dataset` written as NetCDF (``DIR/region.nc``), which any
NetCDF reader opens without this toolkit.
"""

from __future__ import annotations

import concurrent.futures as cf
import datetime as _dt
import json
import shutil
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.boundaries import BOUNDARY_TYPES, BoundaryPoint, EdgeResult, trace_boundaries
from analysis.fixed_points import STATUS_CODES, STATUSES
from analysis.metrics import OrbitMetrics
from analysis.regions import (MAX_ORBITS, METRIC_NAMES, RegionSpec, augment_from_neighbours,
                              row_log_path, solve_row)
from sim.parameters import field_metadata

__all__ = ["SweepError", "run_region", "records_to_dataset", "sweep_in_memory", "status_counts",
           "DATASET_NAME"]

DATASET_NAME = "region.nc"
BOUNDARY_NAME = "boundaries.json"
SPEC_NAME = "spec.json"

_METRIC_UNITS = {
    "apex_height": "m", "peak_hand_force": "N", "peak_floor_force": "N",
    "hand_contact_time": "s", "floor_contact_time": "s", "hand_work": "J",
    "floor_dissipation": "J", "peak_hand_power": "W", "hand_contacts": "1",
    "floor_contacts": "1",
}


class SweepError(ValueError):
    """A sweep that cannot start (e.g. ``--resume`` of another sweep); names the option.

    Parameters
    ----------
    option : str
        The command-line option at fault (e.g. ``--resume``), kept as :attr:`option`.
    message : str
        What is wrong; the error reads ``"<option>: <message>"``.
    """

    def __init__(self, option: str, message: str):
        self.option = option
        super().__init__(f"{option}: {message}")


def _prepare_directory(spec: RegionSpec, out: Path, resume: bool) -> None:
    spec_path = out / SPEC_NAME
    if resume:
        if not spec_path.exists():
            raise SweepError("--resume", f"no interrupted sweep in {out} (missing {SPEC_NAME})")
        previous = json.loads(spec_path.read_text())
        if previous != spec.to_json():
            raise SweepError("--resume", f"{out} holds a different sweep ({previous['x']}, "
                                         f"{previous['y']}); resume with the same options")
        return
    for logs in ("rows", "edges"):
        if (out / logs).exists():
            shutil.rmtree(out / logs)
    out.mkdir(parents=True, exist_ok=True)
    spec_path.write_text(json.dumps(spec.to_json(), indent=1))


def _done_points(out: Path, n_rows: int) -> int:
    total = 0
    for j in range(n_rows):
        path = row_log_path(out, j)
        if path.exists():
            with path.open("rb") as f:
                total += sum(1 for line in f if line.endswith(b"\n"))
    return total


def _progress_bar(total: int, initial: int, enabled: bool | None):
    from tqdm import tqdm
    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, initial=initial, unit="pt", file=sys.stderr, disable=not enabled,
                smoothing=0.1, desc="region")


def _run_rows(spec: RegionSpec, out: Path, workers: int, scheduler: str | None, bar) -> list:
    spec_json = spec.to_json()
    rows = list(range(spec.y.n))
    total_rows = spec.y.n

    def poll(done_futures):
        bar.n = _done_points(out, total_rows)
        bar.refresh()

    if scheduler:
        from distributed import Client
        with Client(scheduler, timeout="30s") as client:
            futures = client.map(solve_row, [spec_json] * len(rows), rows, [str(out)] * len(rows),
                                 pure=False)
            while not all(f.done() for f in futures):
                time.sleep(0.5)
                poll(None)
            return client.gather(futures)
    if workers > 1:
        with cf.ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(solve_row, spec_json, j, str(out)) for j in rows]
            pending = set(futures)
            while pending:
                done, pending = cf.wait(pending, timeout=0.5, return_when=cf.FIRST_COMPLETED)
                poll(done)
            return [f.result() for f in futures]
    return [solve_row(spec_json, j, str(out), progress=bar.update) for j in rows]


def _trace_in_parallel(spec: RegionSpec, rows, workers: int, scheduler: str | None, out: Path):
    """Boundary tracing with the same engine as the rows (edges are independent);
    traced edges are logged under ``DIR/edges`` for ``--resume``."""
    log_dir = out / "edges"
    if scheduler:
        from distributed import Client
        with Client(scheduler, timeout="30s") as client:
            def mapper(fn, *iterables):
                return client.gather(client.map(fn, *iterables, pure=False)) if iterables[0] \
                    else []
            return trace_boundaries(spec, rows, mapper, log_dir)
    if workers > 1:
        with cf.ProcessPoolExecutor(max_workers=workers) as pool:
            return trace_boundaries(spec, rows, lambda fn, *it: list(pool.map(fn, *it)), log_dir)
    return trace_boundaries(spec, rows, log_dir=log_dir)


def run_region(spec: RegionSpec, out, workers: int = 1, scheduler: str | None = None,
               resume: bool = False, progress: bool | None = None,
               boundaries: bool = True) -> xr.Dataset:
    """Sweep a region, write ``DIR/region.nc`` and return the dataset.

    Parameters
    ----------
    spec : the validated sweep.
    out : output directory (created).
    workers : local processes (1: in this process).
    scheduler : address of a Dask distributed scheduler (overrides workers). The
        workers write the row logs, so ``out`` must be on storage they share.
    resume : continue the interrupted sweep in ``out``.
    progress : show a progress bar on stderr (default: when it is a terminal).
    boundaries : locate the exact stability boundaries (:mod:`analysis.boundaries`).
    """
    out = Path(out)
    spec.validate()
    _prepare_directory(spec, out, resume)
    start = time.perf_counter()
    bar = _progress_bar(spec.x.n * spec.y.n, _done_points(out, spec.y.n), progress)
    try:
        rows = _run_rows(spec, out, workers, scheduler, bar)
    finally:
        bar.n = _done_points(out, spec.y.n)
        bar.close()
    augment_from_neighbours(spec, rows)
    edges = _trace_in_parallel(spec, rows, workers, scheduler, out) if boundaries else []
    ds = with_boundaries(records_to_dataset(spec, rows), edges)
    ds.attrs["seconds"] = time.perf_counter() - start
    ds.to_netcdf(out / DATASET_NAME, engine="scipy")
    (out / BOUNDARY_NAME).write_text(json.dumps([e.to_dict() for e in edges], indent=1))
    return ds


def _versions() -> str:
    names = ("elastic-dribbling", "casadi", "numpy", "scipy", "xarray")
    out = {}
    for n in names:
        try:
            out[n] = metadata.version(n)
        except metadata.PackageNotFoundError:
            out[n] = "not installed"
    return json.dumps(out)


def records_to_dataset(spec: RegionSpec, rows: list[list[dict]]) -> xr.Dataset:
    """Labelled dataset of a sweep: the grid as coordinates, every per-point
    and per-orbit quantity as a variable, parameters and versions as attributes.

    ``status`` is stored as an integer code (CF ``flag_values``/``flag_meanings``);
    absent orbits (``orbit_status`` = −1) have NaN quantities.

    Parameters
    ----------
    spec : RegionSpec
        The sweep: axes, section, period multiple and base parameters.
    rows : list of list of dict
        The point records, ``rows[j][i]`` at x index i and y index j
        (:func:`analysis.regions.point_record`); every row must be complete.

    Raises
    ------
    ValueError
        For a row without a record for every x value.
    """
    ny, nx, no = spec.y.n, spec.x.n, MAX_ORBITS
    status = np.zeros((ny, nx), dtype=np.int8)
    reason = np.full((ny, nx), "", dtype=object)
    count = np.zeros((ny, nx), dtype=np.int8)
    o_status = np.full((ny, nx, no), -1, dtype=np.int8)
    n = spec.states  # 2, or 4 with the arm's hand
    state = np.full((ny, nx, no, n), np.nan)
    mult = np.full((ny, nx, no, n, 2), np.nan)  # (multiplier index, re/im)
    metrics = {m: np.full((ny, nx, no), np.nan) for m in METRIC_NAMES}
    codes = STATUS_CODES
    for j, row in enumerate(rows):
        if len(row) != nx:
            raise ValueError(f"row {j} has {len(row)} of {nx} points")
        for i, rec in enumerate(row):
            status[j, i] = codes[rec["status"]]
            reason[j, i] = rec["reason"] or ""
            count[j, i] = len(rec["orbits"])
            for k, o in enumerate(rec["orbits"]):
                o_status[j, i, k] = codes[o["status"]]
                state[j, i, k] = o["state"]
                mult[j, i, k] = o["multipliers"]
                for m in METRIC_NAMES:
                    metrics[m][j, i, k] = o["metrics"][m]
    moduli = np.hypot(mult[..., 0], mult[..., 1])
    radius = np.max(moduli, axis=-1)
    coord_attrs = lambda key: {"parameter": key, "units": field_metadata(key)["unit"],  # noqa: E731
                               "long_name": f"{key} ({field_metadata(key)['symbol']})"}
    flags = {"flag_values": np.arange(len(STATUSES), dtype=np.int8),
             "flag_meanings": " ".join(s.replace("-", "_") for s in STATUSES)}
    state_names = (["z", "v"] if spec.section == "strobe" else ["phase", "v"]) \
        + (["e", "de"] if n == 4 else [])
    data_vars = {
        "status": (("y", "x"), status, {**flags, "long_name": "classification of the best orbit"}),
        "reason": (("y", "x"), reason.astype(str), {"long_name": "why there is no orbit"}),
        "orbit_count": (("y", "x"), count, {"long_name": "coexisting dribbling orbits found"}),
        "orbit_status": (("y", "x", "orbit"), o_status,
                         {**flags, "long_name": "classification of each orbit", "missing": -1}),
        "state": (("y", "x", "orbit", "coordinate"), state,
                  {"long_name": f"fixed point on the {spec.section} section",
                   "units": ("m, m/s" if spec.section == "strobe" else "s, m/s")
                   + (", m, m/s" if n == 4 else "")}),
        "multiplier_real": (("y", "x", "orbit", "multiplier"), mult[..., 0],
                            {"long_name": "real part of the multipliers"}),
        "multiplier_imag": (("y", "x", "orbit", "multiplier"), mult[..., 1],
                            {"long_name": "imaginary part of the multipliers"}),
        "spectral_radius": (("y", "x", "orbit"), radius, {"long_name": "max |multiplier|"}),
    }
    for m in METRIC_NAMES:
        data_vars[m] = (("y", "x", "orbit"), metrics[m],
                        {"units": _METRIC_UNITS[m],
                         "long_name": OrbitMetrics.__dataclass_fields__[m].name.replace("_", " ")})
    ds = xr.Dataset(
        data_vars,
        coords={
            "x": ("x", spec.x.values, coord_attrs(spec.x.key)),
            "y": ("y", spec.y.values, coord_attrs(spec.y.key)),
            "orbit": ("orbit", np.arange(no)),
            "coordinate": ("coordinate", state_names),
            "multiplier": ("multiplier", np.arange(n)),
        },
        attrs={
            "title": "elastic-dribbling region map",
            "x_key": spec.x.key, "y_key": spec.y.key,
            "section": spec.section, "period_multiple": spec.period_multiple,
            "robot": spec.robot,
            "status_names": json.dumps(list(STATUSES)),
            "params": json.dumps(spec.params.to_dict()),
            "software": _versions(),
            "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "conventions": "orbits sorted by spectral radius; orbit_status -1 marks an empty slot",
        },
    )
    return ds


def status_counts(ds: xr.Dataset) -> dict[str, int]:
    """Number of grid points of every status in a region dataset ``ds`` (from
    its ``status`` codes), for all of :data:`~analysis.fixed_points.STATUSES`,
    zeros included."""
    values = ds["status"].values.ravel()
    return {s: int(np.sum(values == k)) for k, s in enumerate(STATUSES)}


def sweep_in_memory(spec: RegionSpec, boundaries: bool = False) -> xr.Dataset:
    """A region sweep in this process without files (small grids, studies).

    Parameters
    ----------
    spec : RegionSpec
        The sweep; it is validated first.
    boundaries : bool
        Also trace the exact stability boundaries (:mod:`analysis.boundaries`).
    """
    spec.validate()
    spec_json = spec.to_json()
    rows = [solve_row(spec_json, j) for j in range(spec.y.n)]
    augment_from_neighbours(spec, rows)
    edges = trace_boundaries(spec, rows) if boundaries else []
    return with_boundaries(records_to_dataset(spec, rows), edges)


def with_boundaries(ds: xr.Dataset, edges: list[EdgeResult]) -> xr.Dataset:
    """The dataset with the traced edges and their boundary points.

    Every grid edge between a stable and a non-stable point is a variable slot
    along ``boundary_edge``: its ends, the index of its located point along
    ``boundary_point`` (−1 for none) and, when there is none, the reason. The
    points themselves (kind as an integer code, parameters, the residual of
    their condition) lie along ``boundary_point``.
    """
    points = [e.point for e in edges if e.point is not None]
    index, k = [], 0
    for e in edges:
        index.append(k if e.point is not None else -1)
        k += e.point is not None
    kinds = np.array([BOUNDARY_TYPES.index(p.kind) for p in points], dtype=np.int8)
    flags = {"flag_values": np.arange(len(BOUNDARY_TYPES), dtype=np.int8),
             "flag_meanings": " ".join(k.replace("-", "_") for k in BOUNDARY_TYPES)}
    dim = "boundary_point"
    ds = ds.assign(
        edge_ends=(("boundary_edge", "end", "index"),
                   np.array([e.edge for e in edges], dtype=np.int32).reshape(-1, 2, 2),
                   {"long_name": "grid edge between a stable and a non-stable point, "
                                 "((i, j), (i2, j2)), stable end first"}),
        edge_point=("boundary_edge", np.array(index, dtype=np.int32),
                    {"long_name": "index of the edge's located boundary point, -1 for none"}),
        edge_reason=("boundary_edge", np.array([e.reason or "" for e in edges], dtype=object)
                     .astype(str),
                     {"long_name": "why the edge has no located boundary point"}),
    )
    return ds.assign(
        boundary_kind=(dim, kinds, {**flags, "long_name": "type of the boundary point"}),
        boundary_x=(dim, np.array([p.x for p in points]), dict(ds["x"].attrs)),
        boundary_y=(dim, np.array([p.y for p in points]), dict(ds["y"].attrs)),
        boundary_condition=(dim, np.array([p.condition for p in points]),
                            {"long_name": "residual of the boundary condition at the point: "
                                          "|λ+1| (flip), |λ−1| (fold), max|λ|−1 "
                                          "(neimark-sacker) of the critical multiplier, or "
                                          "δ_H [m] (grazing)"}),
        boundary_edge=((dim, "end", "index"), np.array([p.edge for p in points],
                                                      dtype=np.int32).reshape(-1, 2, 2),
                       {"long_name": "grid edge ((i, j), (i2, j2)), stable end first"}),
    )


def boundary_points(ds: xr.Dataset) -> list[BoundaryPoint]:
    """The boundary points stored in a dataset."""
    out = []
    for k in range(ds.sizes.get("boundary_point", 0)):
        edge = ds["boundary_edge"].values[k]
        out.append(BoundaryPoint(BOUNDARY_TYPES[int(ds["boundary_kind"].values[k])],
                                 float(ds["boundary_x"].values[k]), float(ds["boundary_y"].values[k]),
                                 (tuple(int(c) for c in edge[0]), tuple(int(c) for c in edge[1])),
                                 float("nan"), float(ds["boundary_condition"].values[k]), ()))
    return out
