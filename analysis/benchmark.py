"""Benchmark of the analysis at the nominal point (``dribble benchmark``).

Times model construction, one map evaluation, a map with its Jacobian, a
cold fixed-point solve and a solve warm-started from a neighbouring
parameter point, and, in the same run, the plain scipy baseline
(:mod:`analysis.scipy_baseline`) that settles the stroboscopic map from a
generic start and takes finite differences. The baseline's orbit and
multipliers are compared with the toolkit's as an independent cross-check.
"""

from __future__ import annotations

import math
import time

import numpy as np

from analysis.fixed_points import FixedPointSolver
from analysis.return_maps import StroboscopicMap
from analysis.scipy_baseline import ScipyDribbler
from sim import ParameterSet, VerticalModel

__all__ = ["run_benchmark", "format_benchmark"]

#: Relative change of the amplitude for the warm-start neighbour.
NEIGHBOUR_STEP = 0.01


def _best_time(fn, repeat: int) -> tuple[float, object]:
    """Smallest wall time of ``repeat`` calls (the least disturbed one)."""
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def generic_start(params: ParameterSet) -> np.ndarray:
    """A start a user would pick: the ball just above the floor at phase 0,
    thrown up fast enough to reach the highest finger-plane position."""
    r = params.ball.radius
    rise = params.trajectory.highest_height - 2 * r
    return np.array([r + 0.01, math.sqrt(2 * params.gravity * rise)])


def run_benchmark(params: ParameterSet, repeat: int = 5) -> dict:
    """Run every timing; returns a JSON-ready dict (times in seconds)."""
    shape = params.trajectory.shape
    t_build, model = _best_time(lambda: VerticalModel(shape), 1)
    solver = FixedPointSolver(params, model=model)
    t_cold, orbit = _best_time(solver.solve, max(1, repeat // 2))
    if not orbit.is_orbit:
        raise RuntimeError(f"no orbit at the benchmark point: {orbit.reason}")
    strobe = StroboscopicMap(model, solver.p)
    t_map, _ = _best_time(lambda: strobe.evaluate(orbit.state), repeat)
    t_jac, _ = _best_time(lambda: strobe.evaluate(orbit.state, jacobian=True), repeat)

    key = "trajectory.amplitude"
    neighbour = params.replace(**{key: params.get(key) * (1 + NEIGHBOUR_STEP)})
    neighbour_solver = FixedPointSolver(neighbour, model=model)
    baseline = ScipyDribbler(params)
    start = generic_start(params)
    # Interleaved, so that a slow spell of a shared machine hits both alike.
    t_warm = t_base = math.inf
    for _ in range(repeat):
        t, warm = _best_time(lambda: neighbour_solver.refine(orbit.state), 3)
        t_warm = min(t_warm, t)
        t, base = _best_time(lambda: baseline.settle(start), 1)
        t_base = min(t_base, t)

    state_error = float(np.max(np.abs(base.state - orbit.state)))
    mult_error = float(np.max(np.abs(np.sort_complex(base.multipliers) -
                                     np.sort_complex(orbit.multipliers))))
    return {
        "point": {"trajectory.shape": shape, "trajectory.amplitude": params.trajectory.amplitude,
                  "trajectory.period": params.trajectory.period,
                  "trajectory.offset": params.trajectory.offset},
        "model_build_s": t_build,
        "map_evaluation_s": t_map,
        "map_and_jacobian_s": t_jac,
        "cold_fixed_point_s": t_cold,
        "warm_fixed_point_s": t_warm,
        "warm_newton_iterations": warm.newton_iterations,
        "warm_status": warm.status,
        "baseline_s": t_base,
        "baseline_iterations": base.iterations,
        "baseline_settled": base.settled,
        "speedup_warm": t_base / t_warm,
        "speedup_cold": t_base / t_cold,
        "orbit_state": [float(c) for c in orbit.state],
        "orbit_multipliers": [[float(m.real), float(m.imag)] for m in orbit.multipliers],
        "baseline_state": [float(c) for c in base.state],
        "baseline_multipliers": [[float(m.real), float(m.imag)] for m in base.multipliers],
        "cross_check_state_error": state_error,
        "cross_check_multiplier_error": mult_error,
        "repeat": repeat,
    }


def format_benchmark(r: dict) -> str:
    """Human-readable table of :func:`run_benchmark`'s result."""
    ms = lambda s: f"{1e3 * s:9.3f} ms"  # noqa: E731
    point = ", ".join(f"{k}={v}" for k, v in r["point"].items())
    lines = [
        f"benchmark at {point} (best of {r['repeat']})",
        f"  model build (CasADi functions)        {ms(r['model_build_s'])}",
        f"  one stroboscopic map evaluation       {ms(r['map_evaluation_s'])}",
        f"  map + exact Jacobian                  {ms(r['map_and_jacobian_s'])}",
        f"  cold fixed-point solve (all seeds)    {ms(r['cold_fixed_point_s'])}",
        f"  warm fixed-point solve (A +1 %)       {ms(r['warm_fixed_point_s'])}"
        f"   ({r['warm_newton_iterations']} Newton steps, {r['warm_status']})",
        f"  scipy baseline (settle + FD)          {ms(r['baseline_s'])}"
        f"   ({r['baseline_iterations']} map iterations)",
        f"  speed-up warm / cold vs baseline      {r['speedup_warm']:9.1f} x / {r['speedup_cold']:.2f} x",
        f"  cross-check |state diff| = {r['cross_check_state_error']:.2e}, "
        f"|multiplier diff| = {r['cross_check_multiplier_error']:.2e}",
    ]
    return "\n".join(lines)


def run_region_benchmark(params: ParameterSet, n: int = 100, baseline_points: int = 12,
                         span: float = 0.25, out=None) -> dict:
    """Time an n×n (A, z0) map around the nominal point, serially and on two
    processes, against the scipy baseline on a subsample of its points.

    The map spans ±``span`` of the nominal amplitude and offset. The baseline
    settles each subsampled point from the generic start and takes finite
    differences, as a user without this toolkit would.
    """
    import tempfile
    from pathlib import Path

    from analysis.regions import Axis, RegionSpec
    from analysis.sweep import run_region, status_counts

    a, z0 = params.trajectory.amplitude, params.trajectory.offset
    spec = RegionSpec(params,
                      Axis("trajectory.amplitude", a * (1 - span), a * (1 + span), n),
                      Axis("trajectory.offset", z0 * (1 - span / 2), z0 * (1 + span / 2), n))
    spec.validate()
    out = Path(out or tempfile.mkdtemp(prefix="dribble-bench-"))
    timings, counts = {}, None
    for workers in (1, 2):
        t0 = time.perf_counter()
        ds = run_region(spec, out / f"workers{workers}", workers=workers, progress=False,
                        boundaries=False)
        timings[workers] = time.perf_counter() - t0
        counts = status_counts(ds)
    rng = np.random.default_rng(0)
    picks = rng.choice(n * n, size=baseline_points, replace=False)
    t_base = 0.0
    agree = 0
    for flat in picks:
        j, i = divmod(int(flat), n)
        p = spec.point_params(i, j)
        t0 = time.perf_counter()
        base = ScipyDribbler(p).settle(generic_start(p))
        t_base += time.perf_counter() - t0
        states = ds["state"].values[j, i]
        if base.settled and np.any(np.max(np.abs(states - base.state), axis=-1) < 1e-6):
            agree += 1
    per_point = timings[1] / (n * n)
    per_base = t_base / baseline_points
    return {
        "grid": f"{n}x{n}", "x": spec.x.to_text(), "y": spec.y.to_text(), "counts": counts,
        "serial_s": timings[1], "two_workers_s": timings[2],
        "serial_per_point_s": per_point, "baseline_per_point_s": per_base,
        "baseline_points": baseline_points, "baseline_agreeing_orbits": agree,
        "speedup_per_point": per_base / per_point, "worker_speedup": timings[1] / timings[2],
        "out": str(out),
    }


def format_region_benchmark(r: dict) -> str:
    return "\n".join([
        f"region benchmark: {r['grid']} grid, {r['x']}, {r['y']}",
        f"  counts: {r['counts']}",
        f"  serial: {r['serial_s']:.1f} s = {1e3 * r['serial_per_point_s']:.2f} ms per point",
        f"  2 workers: {r['two_workers_s']:.1f} s (speed-up {r['worker_speedup']:.2f} x)",
        f"  scipy baseline on {r['baseline_points']} sampled points: "
        f"{1e3 * r['baseline_per_point_s']:.1f} ms per point "
        f"({r['baseline_agreeing_orbits']} settled onto an orbit of the map)",
        f"  speed-up per point: {r['speedup_per_point']:.1f} x",
    ])
