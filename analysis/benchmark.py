"""Benchmarks of the analysis against the plain scipy baseline (``dribble benchmark``).

Every figure is measured against the baseline of :mod:`analysis.scipy_baseline`
in the same run, interleaved where it is cheap, so that a slow spell of a
shared machine hits both alike:

* :func:`run_benchmark` — one parameter point: model set-up, one map, a map
  with its Jacobian, a warm fixed point with multipliers and metrics (from the
  orbit of a neighbouring point, as continuation does), and the complete cold
  search; the baseline settles its stroboscopic map from a generic start and
  takes finite differences (what a user without this toolkit would do), and
  runs Newton's method with its variational Jacobian from the same warm guess;
  the complete search is set against a brute-force settling from 40 starts;
* :func:`run_region_benchmark` — an n×n map around the nominal point, serial
  and on two processes, against the baseline on sampled points;
* :func:`run_map_benchmark` — a realistic map with its exact boundaries on two
  processes (a realistic 40×40 amplitude-offset map);
* :func:`run_optimize_benchmark` — every optimal-control solve, cold and warm;
* :func:`run_simulation_benchmark` — the 6-DoF closed loop against real time.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from analysis.fixed_points import FixedPointSolver
from analysis.optimal import OBJECTIVES, OptimalControlProblem, workflow
from analysis.orbit_search import best_orbit, search_box, search_orbits
from analysis.regions import Axis, RegionSpec
from analysis.return_maps import StroboscopicMap
from analysis.scipy_baseline import ScipyDribbler, brute_force_orbits, touchdown_starts
from analysis.sweep import run_region, status_counts
from analysis.validation import orbit_start
from sim import ParameterSet, VerticalModel
from sim.robot.catalogue import robot_named
from sim.robot.interface import Robot
from sim.scenarios import closed_loop_for, simulate

__all__ = ["run_benchmark", "format_benchmark", "run_region_benchmark", "format_region_benchmark",
           "run_map_benchmark", "format_map_benchmark", "run_optimize_benchmark",
           "format_optimize_benchmark", "run_simulation_benchmark", "format_simulation_benchmark",
           "TICK_KINDS", "tick_costs", "generic_start"]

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
    thrown up fast enough to reach the highest finger-plane position.

    Parameters
    ----------
    params : ParameterSet
        Gives the ball radius r [m], gravity g [m/s²] and the highest
        finger-plane height z_H,max [m] of the trajectory.

    Returns
    -------
    numpy.ndarray
        (z, v) = (r + 0.01 m, sqrt(2g·(z_H,max − 2r))) [m, m/s].
    """
    r = params.ball.radius
    rise = params.trajectory.highest_height - 2 * r
    return np.array([r + 0.01, math.sqrt(2 * params.gravity * rise)])


def _baseline_newton(baseline: ScipyDribbler, guess, tolerance: float = 1e-11):
    """Newton's method on the baseline's P − I with its variational Jacobian."""
    x = np.asarray(guess, dtype=float)
    for _ in range(20):
        image, jac = baseline.strobe_jacobian(x)
        if np.max(np.abs(image - x)) < tolerance:
            break
        x = x - np.linalg.solve(jac - np.eye(2), image - x)
    return x, np.linalg.eigvals(jac)


def run_benchmark(params: ParameterSet, repeat: int = 5, brute_force_starts: int = 40) -> dict:
    """Every timing at one parameter point; returns a JSON-ready dict (times in
    seconds, ``*_s``), with the orbit and multipliers of the toolkit and of the
    baseline as a cross-check.

    Parameters
    ----------
    params : ParameterSet
        The benchmark point; it must have a dribbling orbit.
    repeat : int
        Repetitions [-]; each figure is the best of them: map evaluations the
        best of 20·repeat calls, the warm fixed point of 10·repeat, the cold
        search of 3·repeat, the baseline's settling and Newton of ``repeat``.
        The model set-up and the first map are timed once.
    brute_force_starts : int
        Touchdown starts settled by the brute-force baseline [-]: rounded down
        to a multiple of 5, as ``brute_force_starts // 5`` phases times 5
        speeds from the search box's lowest speed up to 3 times that.

    Raises
    ------
    RuntimeError
        If the point has no dribbling orbit.
    """
    shape = params.trajectory.shape
    t_build, model = _best_time(lambda: VerticalModel(params.trajectory.hand_trajectory()), 1)
    t_first, _ = _best_time(lambda: model.integrate(generic_start(params), 0.0,
                                                    model.parameter_vector(params), periods=1,
                                                    jacobian="state"), 1)
    solver = FixedPointSolver(params, model=model)
    orbit = best_orbit(solver)
    if not orbit.is_orbit:
        raise RuntimeError(f"no orbit at the benchmark point: {orbit.reason}")
    strobe = StroboscopicMap(model, solver.p)
    t_map, _ = _best_time(lambda: strobe.evaluate(orbit.state), repeat * 20)
    t_jac, _ = _best_time(lambda: strobe.evaluate(orbit.state, jacobian=True), repeat * 20)

    key = "trajectory.amplitude"
    neighbour = params.replace(**{key: params.get(key) * (1 + NEIGHBOUR_STEP)})
    neighbour_solver = FixedPointSolver(neighbour, model=model)
    box = search_box(solver)
    baseline = ScipyDribbler(params)
    neighbour_baseline = ScipyDribbler(neighbour)
    start = generic_start(params)
    t_warm = t_cold = t_base = t_base_newton = math.inf
    for _ in range(repeat):
        t, warm = _best_time(lambda: neighbour_solver.refine(orbit.state), 10)
        t_warm = min(t_warm, t)
        t, cold = _best_time(lambda: search_orbits(FixedPointSolver(params, model=model), box), 3)
        t_cold = min(t_cold, t)
        t, base = _best_time(lambda: baseline.settle(start), 1)
        t_base = min(t_base, t)
        t, base_warm = _best_time(lambda: _baseline_newton(neighbour_baseline, orbit.state), 1)
        t_base_newton = min(t_base_newton, t)

    # The brute-force counterpart of the complete search: settle many starts.
    speeds = np.geomspace(box.speed_low, min(box.speed_high, 3 * box.speed_low), 5)
    starts = touchdown_starts(params, brute_force_starts // 5, speeds)
    t_brute, brute = _best_time(lambda: brute_force_orbits(params, 1, starts), 1)

    state_error = float(np.max(np.abs(base.state - orbit.state)))
    mult_error = float(np.max(np.abs(np.sort_complex(base.multipliers) -
                                     np.sort_complex(orbit.multipliers))))
    warm_error = float(np.max(np.abs(base_warm[0] - warm.state)))
    return {
        "point": {"trajectory.shape": shape, "trajectory.amplitude": params.trajectory.amplitude,
                  "trajectory.period": params.trajectory.period,
                  "trajectory.offset": params.trajectory.offset},
        "model_build_s": t_build,
        "first_map_s": t_first,
        "map_evaluation_s": t_map,
        "map_and_jacobian_s": t_jac,
        "warm_fixed_point_s": t_warm,
        "warm_newton_iterations": warm.newton_iterations,
        "warm_status": warm.status,
        "cold_search_s": t_cold,
        "cold_search_orbits": [o.status for o in cold.orbits],
        "cold_search_box": cold.box.describe() if cold.box else None,
        "baseline_s": t_base,
        "baseline_iterations": base.iterations,
        "baseline_settled": base.settled,
        "baseline_warm_newton_s": t_base_newton,
        "baseline_brute_force_s": t_brute,
        "baseline_brute_force_starts": len(starts),
        "baseline_brute_force_orbits": len(brute),
        "speedup_warm": t_base / t_warm,
        "speedup_warm_vs_baseline_newton": t_base_newton / t_warm,
        "speedup_cold_vs_brute_force": t_brute / t_cold,
        "orbit_state": [float(c) for c in orbit.state],
        "orbit_multipliers": [[float(m.real), float(m.imag)] for m in orbit.multipliers],
        "baseline_state": [float(c) for c in base.state],
        "baseline_multipliers": [[float(m.real), float(m.imag)] for m in base.multipliers],
        "cross_check_state_error": state_error,
        "cross_check_multiplier_error": mult_error,
        "cross_check_warm_state_error": warm_error,
        "compiled": model.compile,
        "repeat": repeat,
    }


def format_benchmark(r: dict) -> str:
    """Human-readable table of :func:`run_benchmark`'s result ``r`` (a dict)."""
    ms = lambda s: f"{1e3 * s:9.3f} ms"  # noqa: E731
    point = ", ".join(f"{k}={v}" for k, v in r["point"].items())
    lines = [
        f"benchmark at {point} (best of {r['repeat']}; step functions "
        f"{'compiled' if r['compiled'] else 'in the CasADi virtual machine'})",
        f"  model set-up (first map, incl. loading/compiling) {ms(r['model_build_s'] + r['first_map_s'])}",
        f"  one stroboscopic map evaluation       {ms(r['map_evaluation_s'])}",
        f"  map + exact Jacobian                  {ms(r['map_and_jacobian_s'])}",
        f"  warm fixed point + multipliers + metrics {ms(r['warm_fixed_point_s'])}"
        f"   ({r['warm_newton_iterations']} Newton steps, {r['warm_status']})",
        f"  complete cold search                  {ms(r['cold_search_s'])}"
        f"   ({', '.join(r['cold_search_orbits']) or 'no orbit'})",
        f"    box: {r['cold_search_box']}",
        "  scipy baseline:",
        f"    settle from a generic start + FD    {ms(r['baseline_s'])}"
        f"   ({r['baseline_iterations']} map iterations)",
        f"    Newton from the same warm guess     {ms(r['baseline_warm_newton_s'])}",
        f"    brute force, {r['baseline_brute_force_starts']} starts settled   "
        f"{ms(r['baseline_brute_force_s'])}   ({r['baseline_brute_force_orbits']} orbit(s))",
        f"  speed-up warm vs settle / vs baseline Newton   {r['speedup_warm']:9.1f} x / "
        f"{r['speedup_warm_vs_baseline_newton']:.1f} x",
        f"  speed-up cold search vs brute force   {r['speedup_cold_vs_brute_force']:9.1f} x",
        f"  cross-check |state diff| = {r['cross_check_state_error']:.2e}, "
        f"|multiplier diff| = {r['cross_check_multiplier_error']:.2e} (FD-limited), "
        f"warm |state diff| = {r['cross_check_warm_state_error']:.2e}",
    ]
    return "\n".join(lines)


def _sampled_baseline(spec, ds, picks: int, seed: int = 0) -> tuple[float, int]:
    """Seconds per point of the baseline (settle from the generic start) on
    sampled grid points, and how many settle onto an orbit of the map."""
    rng = np.random.default_rng(seed)
    n = spec.x.n * spec.y.n
    t_base, agree = 0.0, 0
    for flat in rng.choice(n, size=min(picks, n), replace=False):
        j, i = divmod(int(flat), spec.x.n)
        p = spec.point_params(i, j)
        t0 = time.perf_counter()
        base = ScipyDribbler(p).settle(generic_start(p))
        t_base += time.perf_counter() - t0
        states = ds["state"].values[j, i]
        if base.settled and np.any(np.max(np.abs(states - base.state), axis=-1) < 1e-6):
            agree += 1
    return t_base / min(picks, n), agree


def run_region_benchmark(params: ParameterSet, n: int = 100, baseline_points: int = 12,
                         span: float = 0.25, out=None) -> dict:
    """Time an n×n (A, z0) map around the nominal point, serially and on two
    processes, without boundaries, against the scipy baseline on a subsample
    of its points.

    The map spans ±``span`` of the nominal amplitude and ±``span``/2 of the
    offset. The baseline settles each subsampled point from the generic start
    and takes finite differences, as a user without this toolkit would.

    Parameters
    ----------
    params : ParameterSet
        The nominal point: the map is centred on its amplitude A and offset z0.
    n : int
        Grid points per axis [-].
    baseline_points : int
        Grid points (drawn at random, seed 0, without repetition) that the
        baseline settles [-]; it also counts how many settle onto an orbit of the map.
    span : float
        Relative half-width of the amplitude range [-] (the offset gets half of it).
    out : path-like, optional
        Directory of the two sweeps (``workers1``, ``workers2``); default: a new
        temporary directory, which is kept and reported under ``"out"``.
    """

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
    per_base, agree = _sampled_baseline(spec, ds, baseline_points)
    per_point = timings[1] / (n * n)
    return {
        "grid": f"{n}x{n}", "x": spec.x.to_text(), "y": spec.y.to_text(), "counts": counts,
        "serial_s": timings[1], "two_workers_s": timings[2],
        "serial_per_point_s": per_point, "baseline_per_point_s": per_base,
        "baseline_points": baseline_points, "baseline_agreeing_orbits": agree,
        "speedup_per_point": per_base / per_point, "worker_speedup": timings[1] / timings[2],
        "out": str(out),
    }


def format_region_benchmark(r: dict) -> str:
    """Human-readable summary of :func:`run_region_benchmark`'s result ``r`` (a dict)."""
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


#: A realistic region map: amplitude and offset, 40 x 40.
#: The real-time factors the simulation benchmark aims at, per robot [-]:
#: the ideal robot must leave room for sweeps of many runs; the arm's
#: flexible joints cost some four times more per tick.
SIMULATION_TARGETS = {"ideal": 50.0, "lwr": 20.0}

MAP_AXES = ("trajectory.amplitude=0.1:0.3:40", "trajectory.offset=0.35:0.75:40")


def run_map_benchmark(params: ParameterSet, axes=MAP_AXES, workers: int = 2,
                      baseline_points: int = 12, out=None) -> dict:
    """Time a map with its exact boundaries on ``workers`` processes, against
    the baseline on sampled points (per point, one core).

    Parameters
    ----------
    params : ParameterSet
        The base parameters of the sweep.
    axes : (str, str)
        The x and y axes as ``KEY=LO:HI:N`` (default :data:`MAP_AXES`, the
        40 × 40 amplitude-offset map).
    workers : int
        Local processes of the sweep [-].
    baseline_points : int
        Grid points (drawn at random, seed 0) that the baseline settles [-].
    out : path-like, optional
        Directory of the sweep; default: a new temporary directory, which is
        kept and reported under ``"out"``.
    """

    spec = RegionSpec(params, Axis.parse(axes[0], "--x"), Axis.parse(axes[1], "--y"))
    spec.validate()
    out = Path(out or tempfile.mkdtemp(prefix="dribble-map-"))
    t0 = time.perf_counter()
    ds = run_region(spec, out, workers=workers, progress=False, boundaries=True)
    seconds = time.perf_counter() - t0
    per_base, agree = _sampled_baseline(spec, ds, baseline_points)
    located = int(np.sum(ds["edge_point"].values >= 0))
    n = spec.x.n * spec.y.n
    return {
        "grid": f"{spec.x.n}x{spec.y.n}", "x": spec.x.to_text(), "y": spec.y.to_text(),
        "counts": status_counts(ds), "workers": workers, "seconds": seconds,
        "per_point_s": seconds / n, "boundary_edges": int(ds.sizes["boundary_edge"]),
        "located_edges": located, "baseline_per_point_s": per_base,
        "baseline_points": baseline_points, "baseline_agreeing_orbits": agree,
        "speedup_vs_baseline_on_one_core": per_base * n / seconds, "out": str(out),
    }


def format_map_benchmark(r: dict) -> str:
    """Human-readable summary of :func:`run_map_benchmark`'s result ``r`` (a dict)."""
    return "\n".join([
        f"map benchmark: {r['grid']} grid with boundaries, {r['x']}, {r['y']}",
        f"  counts: {r['counts']}",
        f"  {r['workers']} workers: {r['seconds']:.1f} s = {1e3 * r['per_point_s']:.2f} ms per point",
        f"  boundary edges: {r['boundary_edges']}, located: {r['located_edges']}",
        f"  scipy baseline on {r['baseline_points']} sampled points: "
        f"{1e3 * r['baseline_per_point_s']:.1f} ms per point on one core "
        f"({r['baseline_agreeing_orbits']} settled onto an orbit of the map)",
        f"  speed-up: {r['speedup_vs_baseline_on_one_core']:.1f} x",
    ])


def run_optimize_benchmark(params: ParameterSet, warm_apex_step: float = 0.005) -> dict:
    """Solve times of every objective (and the co-design and robust ones), cold
    and warm.

    Cold: a fresh transcription (building the NLP and its solver), the paper's
    orbit (the robust problem: the task-tuned sine's; on the arm the plain
    optimum's, solved first and counted) as initial guess, the solve; the rows
    with ``robot`` ``"lwr"`` under the arm's limits
    (:mod:`analysis.optimal.arm_limits`), the last group's with the joint
    speeds not bounded (``joint_speeds=False``). Warm: the task's apex moved by
    ``warm_apex_step`` and the problem re-solved from the optimum on the same
    transcription. IPOPT runs on one core.

    Parameters
    ----------
    params : ParameterSet
        The base parameters: each problem is
        :meth:`~analysis.optimal.OptimalControlProblem.for_baseline` of them.
    warm_apex_step : float
        Change of the task's apex height for the warm solve [m].
    """

    rows = []
    groups = ((False, False, "ideal", True, OBJECTIVES),
              (True, False, "ideal", True, ("energy", "stability")),
              (False, True, "ideal", True, OBJECTIVES),
              (False, False, "lwr", True, OBJECTIVES),
              (False, True, "lwr", True, OBJECTIVES),
              (False, True, "lwr", False, OBJECTIVES))
    for codesign, robust, robot, joint_speeds, objectives in groups:
        for objective in objectives:
            workflow._TRANSCRIPTIONS.clear()
            problem = OptimalControlProblem.for_baseline(params, objective, codesign,
                                                         robust=robust, robot=robot,
                                                         joint_speeds=joint_speeds)
            t0 = time.perf_counter()
            cold = workflow.optimize(problem)
            t_cold = time.perf_counter() - t0
            nearby = problem.with_task(apex_height=problem.task.apex_height + warm_apex_step)
            t0 = time.perf_counter()
            warm = workflow.optimize(nearby, initial=cold.values) if cold.ok else cold
            t_warm = time.perf_counter() - t0
            rows.append({"objective": objective, "codesign": codesign, "robust": robust,
                         "robot": robot, "joint_speeds": joint_speeds, "status": cold.status,
                         "cold_s": t_cold, "cold_iterations": cold.iterations,
                         "cold_ipopt_s": cold.solve_seconds, "warm_s": t_warm,
                         "warm_iterations": warm.iterations, "warm_status": warm.status,
                         "objective_value": cold.objective_value})
    return {"rows": rows, "warm_apex_step": warm_apex_step}


def format_optimize_benchmark(r: dict) -> str:
    """Table of :func:`run_optimize_benchmark`'s result ``r`` (a dict), one row per
    objective (the status shown is the cold solve's)."""
    lines = [f"optimal-control benchmark (one core; warm: apex +{1e3 * r['warm_apex_step']:g} mm "
             "from the optimum)",
             f"  {'objective':40s}cold [s] (iterations, IPOPT s)   warm [s] (iterations)"]
    for row in r["rows"]:
        name = row["objective"] + (" + co-design" if row["codesign"] else "") + \
            (" (robust)" if row.get("robust") else "") + \
            (", lwr" if row.get("robot") == "lwr" else "") + \
            (" (speeds free)" if row.get("robot") == "lwr" and not row.get("joint_speeds", True)
             else "")
        lines.append(f"  {name:39s} {row['cold_s']:7.2f} ({row['cold_iterations']:4d}, "
                     f"{row['cold_ipopt_s']:5.2f})          {row['warm_s']:6.2f} "
                     f"({row['warm_iterations']:3d})   {row['status']}")
    return "\n".join(lines)


def run_simulation_benchmark(params: ParameterSet, duration: float = 10.0,
                             repeat: int = 3, robot: "str | Robot" = "ideal") -> dict:
    """Simulated seconds per wall-clock second of the ``regulation`` scenario
    (6-DoF ball, observer on, 1 kHz loop) on one core, and where the time goes.

    The compiled closed loop is loaded (or built) first and its time reported
    apart. Each chunk of ticks is timed and classed by what happened in it
    (a floor contact, a finger contact, flight only), so the cost per tick of
    each kind is measured, not estimated.

    Parameters
    ----------
    params : ParameterSet
        The parameter set; the scenario starts on its 1-DoF orbit
        (:func:`analysis.validation.orbit_start`).
    duration : float
        Simulated time per run [s].
    repeat : int
        Runs [-]; the real-time factor is from the fastest (and the median)
        one, the cost per tick kind from the chunks of the last one.
    robot : str or Robot
        ``"ideal"`` or ``"lwr"`` (the full robot, target 20× real time), or a
        robot (:func:`sim.robot.catalogue.robot_named`).
    """
    robot = robot_named(robot)
    start = orbit_start(params)
    t0 = time.perf_counter()
    loop = closed_loop_for(params, robot)
    loop.functions
    t_load = time.perf_counter() - t0
    stamps: list[tuple[int, float]] = []
    # On the class: the loop that simulate() gets may be a copy with other
    # parameter values (ClosedLoop.with_parameters).
    loop_class = type(loop)
    original = loop_class.run

    def timed_run(self, acc0, inputs, config, stop=None, progress=None, kicks=None):
        stamps.clear()
        stamps.append((0, time.perf_counter()))
        return original(self, acc0, inputs, config, stop,
                        lambda done: stamps.append((done, time.perf_counter())), kicks)

    loop_class.run = timed_run
    walls, result = [], None
    try:
        for _ in range(repeat):
            result = simulate(params, "regulation", start, duration=duration, progress=False,
                              robot=robot)
            walls.append(result.wall_seconds)
    finally:
        loop_class.run = original
    ticks, per_tick = tick_costs(result.log["mode"][1:, 0], stamps)
    best = min(walls)
    done = result.log.time[-1]
    return {"scenario": "regulation", "robot": robot.name, "duration": duration,
            "simulated": float(done), "status": result.status,
            "wall_seconds": walls, "best_wall_seconds": best,
            "realtime_factor": done / best,
            "median_realtime_factor": done / float(np.median(walls)),
            "load_seconds": t_load, "ticks": ticks,
            "seconds_per_tick": per_tick, "chunk": loop.chunk,
            "target_realtime_factor": SIMULATION_TARGETS.get(robot.name)}


#: The kind of a tick by its contact mode: both contacts at once (mode 3)
#: count as a floor tick, the dearer contact.
TICK_KINDS = {0: "flight", 1: "floor", 2: "fingers", 3: "floor"}
#: The kinds, cheapest first: a chunk of ticks is of its dearest tick's kind.
_KIND_ORDER = ("flight", "fingers", "floor")


def tick_costs(mode: np.ndarray, stamps) -> tuple[dict, dict]:
    """Ticks of each kind and the wall time per tick of each kind, from timed
    chunks of ticks.

    Each tick is of the kind :data:`TICK_KINDS` gives its mode, in the counts
    and in its chunk alike. The flight rate comes from the chunks of flight
    ticks only; the fingers' from the chunks whose dearest tick is a finger
    contact, less their flight ticks at the flight rate; the floor's from the
    other chunks, less their flight and finger ticks at those rates.

    Parameters
    ----------
    mode : numpy.ndarray
        (ticks,) the contact mode of each tick (0 flight, 1 floor, 2 fingers,
        3 floor and fingers at once).
    stamps : sequence of (int, float)
        (ticks done, wall-clock time [s]) at the start and after each chunk.

    Returns
    -------
    (ticks, seconds_per_tick)
        {``"floor"``, ``"fingers"``, ``"flight"``: ticks} and the same keys →
        wall time per tick [s].
    """
    kinds = np.array([TICK_KINDS[int(m)] for m in mode], dtype=object)
    ticks = {kind: int(np.sum(kinds == kind)) for kind in ("floor", "fingers", "flight")}
    # Per chunk kind: the ticks of each kind in those chunks, and their time.
    chunks = {kind: [{k: 0 for k in _KIND_ORDER}, 0.0] for kind in _KIND_ORDER}
    for (d0, t_a), (d1, t_b) in zip(stamps[:-1], stamps[1:]):
        inside = {k: int(np.sum(kinds[d0:d1] == k)) for k in _KIND_ORDER}
        dearest = max((k for k in _KIND_ORDER if inside[k]), key=_KIND_ORDER.index,
                      default="flight")
        for k in _KIND_ORDER:
            chunks[dearest][0][k] += inside[k]
        chunks[dearest][1] += t_b - t_a
    per_tick: dict[str, float] = {}
    for kind in _KIND_ORDER:
        counts, seconds = chunks[kind]
        # The cheaper ticks of these chunks, at the rates found before.
        seconds -= sum(counts[k] * per_tick[k] for k in per_tick)
        per_tick[kind] = seconds / max(counts[kind], 1)
    return ticks, {kind: per_tick[kind] for kind in ("flight", "floor", "fingers")}


def format_simulation_benchmark(r: dict) -> str:
    """Human-readable summary of :func:`run_simulation_benchmark`'s result ``r`` (a
    dict): the real-time factor and the time per tick and share of each tick kind."""
    t = r["ticks"]
    s = r["seconds_per_tick"]
    share = {k: t[k] * s[k] for k in t}
    total = sum(share.values())
    lines = [f"simulation benchmark: {r['simulated']:g} s of '{r['scenario']}' (6-DoF ball, "
             f"observer on, 1 kHz, robot {r['robot']}), one core, best of "
             f"{len(r['wall_seconds'])}",
             f"  {r['realtime_factor']:.0f} x real time (median {r['median_realtime_factor']:.0f} x; "
             f"target {r['target_realtime_factor']:.0f} x); status {r['status']}",
             f"  compiled loop loaded in {r['load_seconds']:.1f} s (built once per machine, cached)",
             "  where the time goes (ticks, µs per tick, share):"]
    for k in ("flight", "fingers", "floor"):
        lines.append(f"    {k:8s} {t[k]:6d} ticks  {1e6 * s[k]:7.1f} µs  "
                     f"{100 * share[k] / total:5.1f} %")
    return "\n".join(lines)
