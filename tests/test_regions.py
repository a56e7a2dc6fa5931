"""Region maps: classification, exact boundaries, identical results however
they are computed, resume after kill -9, and bad grid options."""

from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from analysis import FixedPointSolver, Orbit, best_orbit
from analysis.boundaries import BOUNDARY_TYPES, boundary_segments
from analysis.regions import (MAX_ORBITS, Axis, RegionSpec, augment_from_neighbours, point_record,
                              read_row_log, row_log_path)
from analysis.sweep import DATASET_NAME, boundary_points, run_region, sweep_in_memory
from tests.command_line import REPO, run_cli

BOUNDARY_TOLERANCE = 1e-8

# A small map around the nominal point that has stable, flip and no-orbit points.
X_AXIS = "trajectory.amplitude=0.1:0.3:5"
Y_AXIS = "trajectory.offset=0.35:0.55:4"


def small_spec(params, x=X_AXIS, y=Y_AXIS):
    return RegionSpec(params, Axis.parse(x, "--x"), Axis.parse(y, "--y"))


@pytest.fixture(scope="module")
def small_map(params):
    return sweep_in_memory(small_spec(params), boundaries=True)


def assert_same_dataset(a: xr.Dataset, b: xr.Dataset):
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        va, vb = a[name].values, b[name].values
        if va.dtype.kind == "f":
            assert np.array_equal(va, vb, equal_nan=True), name
        else:
            assert np.array_equal(va, vb), name
    for key in ("params", "x_key", "y_key", "section"):
        assert a.attrs[key] == b.attrs[key]


def test_grid_classification_agrees_with_direct_solves(params, small_map):
    spec = small_spec(params)
    names = list(small_map["status"].attrs["flag_meanings"].split())
    codes = small_map["status"].values
    assert {names[c] for c in codes.ravel()} >= {"stable", "no_orbit"}
    for i, j in [(0, 0), (2, 2), (4, 1), (1, 3), (3, 0), (4, 3)]:
        p = spec.point_params(i, j)
        solver = FixedPointSolver(p)
        grid_states = small_map["state"].values[j, i]
        grid_status = small_map["orbit_status"].values[j, i]
        # Every orbit of the grid point is reproduced by Newton at that point...
        for k in range(small_map.sizes["orbit"]):
            if grid_status[k] < 0:
                continue
            again = solver.refine(grid_states[k])
            assert again.is_orbit
            np.testing.assert_allclose(again.state, grid_states[k], atol=1e-8)
            assert names[grid_status[k]] == again.status.replace("-", "_")
        # ... and the direct cold solve finds one of them (or none if none exist).
        direct = best_orbit(solver)
        if direct.is_orbit:
            match = [k for k in range(small_map.sizes["orbit"]) if grid_status[k] >= 0 and
                     np.max(np.abs(grid_states[k] - direct.state)) < 1e-6]
            assert match, f"direct orbit at {(i, j)} missing from the grid"
        else:
            assert names[codes[j, i]] == "no_orbit"


def test_boundary_points_satisfy_their_condition(params, small_map):
    spec = small_spec(params)
    points = boundary_points(small_map)
    assert points, "the small map crosses the stability boundary"
    kinds = {p.kind for p in points}
    assert kinds <= set(BOUNDARY_TYPES) and "flip" in kinds
    for p in points:
        assert abs(p.condition) < BOUNDARY_TOLERANCE, p
        (i, j), (i2, j2) = p.edge
        xs, ys = spec.x.values, spec.y.values
        assert min(xs[i], xs[i2]) - 1e-12 <= p.x <= max(xs[i], xs[i2]) + 1e-12
        assert min(ys[j], ys[j2]) - 1e-12 <= p.y <= max(ys[j], ys[j2]) + 1e-12
    # Recompute a flip point independently: a multiplier at -1 to 1e-8.
    flip = next(p for p in points if p.kind == "flip")
    at = params.replace(**{spec.x.key: flip.x, spec.y.key: flip.y})
    solver = FixedPointSolver(at)
    solver.step_tolerance = 0.0
    (i, j), _ = flip.edge
    orbit = solver.refine(small_map["state"].values[j, i, 0])
    assert np.min(np.abs(orbit.multipliers + 1)) < BOUNDARY_TOLERANCE
    segments = boundary_segments(points)
    assert segments["flip"], "flip points join into a curve"


def stable_edges(ds) -> set:
    """Grid edges between a stable and a non-stable best orbit, stable end first."""
    stable = ds["status"].values == 0
    ny, nx = stable.shape
    out = set()
    for j in range(ny):
        for i in range(nx):
            for i2, j2 in ((i + 1, j), (i, j + 1)):
                if i2 < nx and j2 < ny and stable[j, i] != stable[j2, i2]:
                    out.add(((i, j), (i2, j2)) if stable[j, i] else ((i2, j2), (i, j)))
    return out


@pytest.mark.parametrize("x, y", [
    (X_AXIS, Y_AXIS),
    pytest.param("trajectory.amplitude=0.05:0.35:9", "trajectory.offset=0.3:0.7:7",
                 marks=pytest.mark.slow),
    pytest.param("hand.finger_thickness=0.0003:0.003:6", "trajectory.amplitude=0.1:0.3:6",
                 marks=pytest.mark.slow)])
def test_every_boundary_edge_has_a_point_or_a_reason(params, x, y, small_map):
    ds = small_map if (x, y) == (X_AXIS, Y_AXIS) else \
        sweep_in_memory(small_spec(params, x, y), boundaries=True)
    ends = {tuple(map(tuple, e)) for e in ds["edge_ends"].values}
    assert ends == stable_edges(ds)
    located = ds["edge_point"].values >= 0
    reasons = ds["edge_reason"].values
    assert np.all(located | (np.char.str_len(reasons.astype(str)) > 0))
    # Every located point is stored on its edge.
    for k in np.flatnonzero(located):
        point = ds["edge_point"].values[k]
        assert np.array_equal(ds["boundary_edge"].values[point], ds["edge_ends"].values[k])
    # On these maps the tracer leaves no edge without a point.
    assert located.all(), list(reasons[~located])


def test_serial_processes_and_dask_give_identical_datasets(params, tmp_path):
    from distributed import LocalCluster
    spec = small_spec(params, "trajectory.amplitude=0.15:0.3:4", "trajectory.offset=0.4:0.5:3")
    serial = run_region(spec, tmp_path / "serial", progress=False)
    pool = run_region(spec, tmp_path / "pool", workers=2, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        dask = run_region(spec, tmp_path / "dask", scheduler=cluster.scheduler_address,
                          progress=False)
    assert_same_dataset(serial, pool)
    assert_same_dataset(serial, dask)
    on_disk = xr.open_dataset(tmp_path / "serial" / DATASET_NAME, engine="scipy")
    assert_same_dataset(serial, on_disk)


@pytest.mark.slow
def test_killed_sweep_resumes_to_the_uninterrupted_result(params, tmp_path):
    args = ["region", "--x", "trajectory.amplitude=0.12:0.3:6", "--y",
            "trajectory.offset=0.38:0.52:3", "--no-boundaries"]
    full = run_cli(*args, "--out", str(tmp_path / "full"))
    assert full.returncode == 0, full.stderr
    out = tmp_path / "killed"
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "cli.main", *args, "--out", str(out)],
                            cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline:
        done = sum(len(read_row_log(row_log_path(out, j))) for j in range(3))
        if done >= 4:
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {j: row_log_path(out, j).read_text() if row_log_path(out, j).exists() else ""
              for j in range(3)}
    finished = sum(len(read_row_log(row_log_path(out, j))) for j in range(3))
    assert 0 < finished < 18, "killed in the middle"
    resumed = run_cli(*args, "--out", str(out), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    for j, text in before.items():
        # Complete lines only: a line torn by the kill is not a finished point.
        kept = [line for line in text.splitlines(keepends=True) if line.endswith("\n")]
        after = row_log_path(out, j).read_text().splitlines(keepends=True)
        # Finished points are neither lost nor recomputed.
        assert after[:len(kept)] == kept
    a = xr.open_dataset(tmp_path / "full" / DATASET_NAME, engine="scipy")
    b = xr.open_dataset(out / DATASET_NAME, engine="scipy")
    assert_same_dataset(a, b)


BAD_GRIDS = [
    (["--x", "bogus.key=0:1:3", "--y", Y_AXIS], "--x"),
    (["--x", X_AXIS, "--y", "trajectory.offset=0.5:0.4:3"], "--y"),
    (["--x", X_AXIS, "--y", "trajectory.offset=0.4:0.4:3"], "--y"),
    (["--x", "trajectory.amplitude=0.1:0.3:1", "--y", Y_AXIS], "--x"),
    (["--x", "trajectory.shape=0:1:3", "--y", Y_AXIS], "--x"),
    (["--x", "trajectory.amplitude=0.1:0.3", "--y", Y_AXIS], "--x"),
    (["--x", "trajectory.amplitude=a:b:3", "--y", Y_AXIS], "--x"),
    (["--x", X_AXIS, "--y", "trajectory.offset=0.4:0.5:x"], "--y"),
    (["--x", "trajectory.amplitude=0.1:3:3", "--y", Y_AXIS], "--x"),
    (["--x", X_AXIS, "--y", X_AXIS], "--y"),
    (["--x", X_AXIS, "--y", Y_AXIS, "--workers", "0"], "--workers"),
]


@pytest.mark.parametrize("argv, option", BAD_GRIDS, ids=[" ".join(a) for a, _ in BAD_GRIDS])
def test_bad_grid_options_exit_2_naming_them(argv, option, tmp_path, capsys):
    # In-process (the command's own main); the test below runs one as a user would.
    from cli.main import main

    assert main(["region", *argv, "--out", str(tmp_path / "r")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and option in lines[0], lines


def test_a_bad_grid_exits_2_from_the_command_line(tmp_path):
    argv, option = BAD_GRIDS[0]
    proc = run_cli("region", *argv, "--out", str(tmp_path / "r"))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and option in lines[0], proc.stderr


@pytest.mark.slow
def test_resume_of_another_sweep_is_refused(params, tmp_path):
    out = tmp_path / "r"
    first = run_cli("region", "--x", "trajectory.amplitude=0.18:0.22:2", "--y",
                    "trajectory.offset=0.44:0.46:2", "--out", str(out), "--json")
    assert first.returncode == 0, first.stderr
    other = run_cli("region", "--x", "trajectory.amplitude=0.18:0.22:3", "--y",
                    "trajectory.offset=0.44:0.46:2", "--out", str(out), "--resume")
    assert other.returncode == 2 and "--resume" in other.stderr
    assert Path(out / "region.png").stat().st_size > 1000


def test_resumed_boundary_tracing_reuses_logged_edges(params, tmp_path):
    spec = small_spec(params, "trajectory.amplitude=0.2:0.3:3", "trajectory.offset=0.4:0.5:2")
    first = run_region(spec, tmp_path / "r", progress=False)
    logs = sorted((tmp_path / "r" / "edges").glob("edge_*.json"))
    assert logs, "the map crosses the flip boundary"
    stamps = {p: p.stat().st_mtime_ns for p in logs}
    again = run_region(spec, tmp_path / "r", resume=True, progress=False)
    assert {p: p.stat().st_mtime_ns for p in logs} == stamps  # not traced again
    assert_same_dataset(first, again)


def _points_with_orbits(params, nominal_orbit, first_point_orbits):
    """A 2×2 grid over two keys the 1-DoF model does not read (so every point
    has the nominal orbit), rows[j][i]; point (0, 0) holds the given orbits,
    the others the nominal orbit."""
    spec = small_spec(params, "verdict.apex_tolerance=0.01:0.02:2",
                      "verdict.period_tolerance=0.004:0.005:2")
    rows = [[point_record(i, [nominal_orbit], None) for i in range(2)] for _ in range(2)]
    rows[0][0] = point_record(0, first_point_orbits, None)
    return spec, rows


def test_sharing_orbits_between_rows_counts_the_orbits_it_added(params, nominal_orbit):
    """A point without orbits gets its neighbours' orbit: one added. A point
    whose MAX_ORBITS slots hold orbits of smaller spectral radius keeps them:
    the neighbours' orbit found there is not added, and not counted (the
    count used to include it, once per pass)."""
    spec, rows = _points_with_orbits(params, nominal_orbit, [])
    assert augment_from_neighbours(spec, rows) == 1
    assert np.allclose(rows[0][0]["orbits"][0]["state"], nominal_orbit.state)
    # Three records as stable as can be, 1 mm beside the nominal orbit, whose
    # status ("flip" here) differs from the neighbours'.
    full = [Orbit("flip", None, "strobe", 1, nominal_orbit.state + [1e-3 * (n + 1), 0.0],
                  np.array([0.01, 0.005], dtype=complex), None, None, nominal_orbit.metrics)
            for n in range(MAX_ORBITS)]
    spec, rows = _points_with_orbits(params, nominal_orbit, full)
    before = copy.deepcopy(rows)
    assert augment_from_neighbours(spec, rows) == 0
    assert rows == before
