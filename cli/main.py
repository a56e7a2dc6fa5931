"""The ``dribble`` command (contract: docs/cli.rst).

Exit status: 0 when the command did its job (a computed "no orbit" is a
result), 2 for bad input with one line on stderr naming the key or option
and what is allowed, 1 for an unexpected internal failure.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback

import tomli_w

__all__ = ["main"]

# The command's clock starts here: the interpreter's own start-up (some
# 30 ms) is before it.
_STARTED = time.perf_counter()


class UsageError(Exception):
    """Bad command-line input; the message names the option and what is allowed."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2; an unknown option is
    named with the nearest one its subcommand has."""

    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")

    def parse_args(self, args=None, namespace=None):
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            import difflib
            sub = self._subcommand(parsed)
            options = [o for a in (sub or self)._actions for o in a.option_strings]
            wrong = next((e.split("=")[0] for e in extras if e.startswith("-")), extras[0])
            close = difflib.get_close_matches(wrong, options, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]}?" if close else \
                f"; see {(sub or self).prog} --help"
            raise UsageError(f"{(sub or self).prog}: unrecognized arguments: "
                             f"{' '.join(extras)}{hint}")
        return parsed

    def _subcommand(self, parsed):
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                return action.choices.get(getattr(parsed, action.dest, None))
        return None


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("elastic-dribbling")
    except PackageNotFoundError:  # run from a checkout that is not installed
        return "unknown (not installed)"


def _section(text: str) -> str:
    """``--section``: ``touchdown`` is the floor section's other name."""
    return "floor" if text == "touchdown" else text


_SECTION_HELP = ("Poincaré section: strobe (hand phase 0, t = kT) or floor (the floor "
                 "touchdown; touchdown is accepted for it)")


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", metavar="FILE", help="TOML parameter file merged over the "
                                                         "defaults, or a shipped one by name "
                                                         "(dribble params --list)")
    parser.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                        help="override one dotted key (repeatable)")
    parser.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")


def _joint_speeds(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--joint-speeds", choices=("bound", "free"), default=None,
                        help="with --robot lwr: bound (the default) keeps the joint speeds "
                             "within the data sheet's in the NLP; free bounds the joint and "
                             "motor torques alone and reports the speeds (the simulated arm "
                             "does not stop at them)")


def _joint_speeds_bound(args) -> bool:
    """``--joint-speeds`` as a bool; a usage error without ``--robot lwr``."""
    if args.joint_speeds is not None and args.robot != "lwr":
        raise UsageError(f"dribble {args.command}: --joint-speeds needs --robot lwr "
                         f"(the ideal robot has no joints)")
    return args.joint_speeds != "free"


#: Each subcommand's --help: a paragraph, and examples after the options.
_DESCRIPTIONS = {
    'params': ('Print the parameter set a command would use: the shipped defaults, then --params (a TOML file, or a shipped one by name), then each --set. With --list, the shipped parameter files.',
        ['dribble params --set trajectory.amplitude=0.12', 'dribble params --list', 'dribble params --params lwr-task --json']),
    'fixed-point': ("Find the period-K dribbling orbit of the 1-DoF ball-hand-floor model at one parameter point, with its multipliers (the eigenvalues of the return map's exact Jacobian), its stability and its metrics. --all lists every distinct orbit of the complete search; --robot lwr uses the arm-aware model.",
        ['dribble fixed-point', 'dribble fixed-point --section floor --all', 'dribble fixed-point --robot lwr --json']),
    'region': ('Classify a grid of two parameters (stable, unstable, no orbit, ...) and trace the exact stability boundaries between them; writes DIR/region.nc, the boundaries and a figure. Interrupted sweeps resume with --resume.',
        ['dribble region --x trajectory.amplitude=0.08:0.2:20 --y trajectory.period=0.3:0.5:20 --out region']),
    'optimize': ("Solve one periodic optimal-control problem for the hand motion (energy, peak power, peak force or stability) at the paper's task, verify the result in playback and write DIR/trajectory.json, which --set trajectory.shape=file plays back.",
        ['dribble optimize --objective peak-force', 'dribble optimize --objective peak-power --robust --robot lwr --joint-speeds free']),
    'compare': ('Solve every objective (fixed hand, robust, co-design), play each optimum and the sinusoids back, and tabulate them metric by metric with basins, robustness and the 6-DoF recovery (with --robot lwr, also on the arm).',
        ['dribble compare --quick --out compare', 'dribble compare --robot lwr --joint-speeds free --quick']),
    'simulate': ('Run a closed-loop scenario of the 6-DoF ball with the robot, its controllers and the force-only observer; judge it (kept, degraded, lost, failed) and write the time series, figures and an animation into DIR.',
        ['dribble simulate --scenario regulation', 'dribble simulate --scenario tracking --robot lwr --params lwr-task']),
    'report': ('Regenerate every figure and table of the report into DIR/index.html; --quick uses coarse grids (minutes instead of about an hour).',
        ['dribble report --quick --out report']),
    'benchmark': ('Time the analysis against the plain scipy baseline in the same run; the options pick another benchmark (the map, the optimal control, the simulation, a region grid).',
        ['dribble benchmark', 'dribble benchmark --optimize']),
}


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """The description as written, and each option's default where it has
    one worth saying (not a flag's False, not an empty list or None)."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if default in (None, False, [], argparse.SUPPRESS) or "default" in text:
            return text
        return f"{text} (default: {default})"


def _described(name: str) -> dict:
    import textwrap
    description, examples = _DESCRIPTIONS[name]
    return {"description": textwrap.fill(description, 78),
            "epilog": "examples:\n" + "\n".join(f"  {e}" for e in examples),
            "formatter_class": _HelpFormatter}


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="dribble", description="Stability analysis and optimal control of "
                                                 "elastic dribbling.")
    parser.add_argument("--version", action="version", version=f"dribble {_version()}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("params", help="print the resolved parameter set",
                       **_described("params"))
    _common(p)
    p.add_argument("--list", action="store_true",
                   help="list the shipped parameter files, by the name --params takes")

    p = sub.add_parser("fixed-point", help="period-k dribbling orbit and its multipliers",
                       **_described("fixed-point"))
    _common(p)
    p.add_argument("--section", type=_section, choices=("strobe", "floor"), default="strobe",
                   help=_SECTION_HELP)
    p.add_argument("--period-multiple", type=_positive(int, "--period-multiple"), default=1,
                   metavar="K", help="orbits of period K·T")
    p.add_argument("--guess", metavar="A,B", help="start point in section coordinates (with "
                                                  "--robot lwr also A,B,E,DE: the hand's "
                                                  "deflection [m] and its rate [m/s])")
    p.add_argument("--all", action="store_true", help="every distinct dribbling orbit found")
    p.add_argument("--robot", default="ideal", choices=("ideal", "lwr"),
                   help="ideal (the hand on its command, the default) or lwr: the arm-aware "
                        "1-DoF model, the hand as the LWR 4's effective mass behind its "
                        "impedance (state with the hand's deflection e and its rate)")

    p = sub.add_parser("region", help="classify a grid of parameter points, with exact boundaries",
                       **_described("region"))
    _common(p)
    p.add_argument("--x", metavar="KEY=LO:HI:N", required=True, help="first grid axis")
    p.add_argument("--y", metavar="KEY=LO:HI:N", required=True, help="second grid axis")
    p.add_argument("--out", metavar="DIR", default="region",
                   help="the sweep's folder: region.nc, boundaries, row logs")
    p.add_argument("--workers", type=_positive(int, "--workers"), default=1, metavar="N",
                   help="local processes")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask distributed scheduler address")
    p.add_argument("--resume", action="store_true", help="continue the interrupted sweep in DIR")
    p.add_argument("--section", type=_section, choices=("strobe", "floor"), default="strobe",
                   help=_SECTION_HELP)
    p.add_argument("--period-multiple", type=_positive(int, "--period-multiple"), default=1,
                   metavar="K", help="orbits of period K·T")
    p.add_argument("--no-boundaries", action="store_true", help="skip the exact boundary tracing")
    p.add_argument("--robot", default="ideal", choices=("ideal", "lwr"),
                   help="ideal (the hand on its command, the default) or lwr: the arm-aware "
                        "1-DoF model at every grid point (the hand as the LWR 4's mass behind "
                        "its impedance)")

    p = sub.add_parser("optimize", help="optimal periodic hand trajectory for one objective",
                       **_described("optimize"))
    _common(p)
    p.add_argument("--objective", required=True, metavar="NAME",
                   help="energy, peak-power, peak-force or stability")
    p.add_argument("--codesign", action="store_true",
                   help="optimise the finger thickness and contact distance too")
    p.add_argument("--robust", action="store_true",
                   help="the robust variant: one hand for eight parameter corners, each orbit "
                        "stable, the hand decelerating around the contact, 4 harmonics")
    p.add_argument("--out", metavar="DIR", default="optimum",
                   help="where the trajectory file and the result go")
    p.add_argument("--harmonics", type=_positive(int, "--harmonics"), metavar="K",
                   help="harmonics of the Fourier series of the hand motion (default 10, "
                        "robust 4)")
    p.add_argument("--robot", default="ideal", choices=("ideal", "lwr"),
                   help="ideal (the hand-acceleration proxy, the default) or lwr (the LWR 4's "
                        "joint torques, motor torques and joint speeds along the stroke)")
    _joint_speeds(p)

    p = sub.add_parser("compare", help="every optimum against the sinusoidal feed-forward",
                       **_described("compare"))
    _common(p)
    p.add_argument("--out", metavar="DIR", default="compare",
                   help="where the trajectory files and the table go")
    p.add_argument("--quick", action="store_true", help="coarse basin grid and fewer samples")
    p.add_argument("--workers", type=_positive(int, "--workers"), default=1, metavar="N",
                   help="local processes")
    p.add_argument("--robot", default="ideal", choices=("ideal", "lwr"),
                   help="ideal (the default) or lwr: the optima under the LWR 4's limits, "
                        "every row also played on the arm in regulation")
    _joint_speeds(p)

    p = sub.add_parser("simulate", help="run a closed-loop scenario of the 6-DoF ball",
                       **_described("simulate"))
    _common(p)
    p.add_argument("--scenario", required=True, metavar="NAME",
                   help="vertical, planar, regulation or tracking")
    p.add_argument("--robot", default="ideal", metavar="KIND",
                   help="ideal (the hand follows the command exactly, the default) or lwr "
                        "(the KUKA LWR 4 with elastic joints under Cartesian impedance control)")
    p.add_argument("--duration", type=_positive(float, "--duration"), metavar="S",
                   help="simulated time [s] (default: the scenario's)")
    p.add_argument("--out", metavar="DIR", default="simulation",
                   help="where the time series and the figures go")
    p.add_argument("--oracle", action="store_true",
                   help="feed the controllers the true ball state instead of the estimate")
    p.add_argument("--no-animation", action="store_true", help="skip the tracking animation")
    p.add_argument("--ramp-time", type=_positive(float, "--ramp-time"), metavar="S",
                   help="duration of each set-point ramp [s] (tracking; default 4)")

    p = sub.add_parser("report", help="regenerate every figure and table into DIR/index.html",
                       **_described("report"))
    _common(p)
    p.add_argument("--out", metavar="DIR", default="report",
                   help="the report's folder (index.html, figures, tables, data)")
    grids = p.add_mutually_exclusive_group()
    grids.add_argument("--preset", metavar="NAME|FILE",
                       help="the grids and settings: full (the default), quick, or a TOML "
                            "file whose keys change those of full")
    grids.add_argument("--quick", action="store_true",
                       help="coarse grids (for CI): short for --preset quick")

    p = sub.add_parser("benchmark", help="time the analysis against a plain scipy baseline",
                       **_described("benchmark"))
    _common(p)
    p.add_argument("--repeat", type=_positive(int, "--repeat"), default=5, metavar="N",
                   help="repetitions of each timed operation")
    p.add_argument("--region", type=_positive(int, "--region"), metavar="N",
                   help="instead: time an N×N region map (e.g. 100) against the baseline")
    p.add_argument("--map", action="store_true",
                   help="instead: time the 40×40 amplitude-offset map with boundaries on 2 workers")
    p.add_argument("--optimize", action="store_true",
                   help="instead: time every optimal-control solve, cold and warm")
    p.add_argument("--simulate", action="store_true",
                   help="instead: simulated seconds per wall second of 10 s of regulation")
    p.add_argument("--robot", default="ideal", metavar="KIND",
                   help="with --simulate: the robot, ideal (default) or lwr")
    return parser


def _positive(kind: type, option: str):
    """An argparse type: a number of ``kind`` (int or float) that is > 0 and finite;
    an integer must be >= 1."""
    allowed = "an integer >= 1" if kind is int else "a number > 0"

    def convert(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {allowed}, got {text!r}") from None
        if not (value > 0 and math.isfinite(value)):
            raise argparse.ArgumentTypeError(f"expected {allowed}, got {value}")
        return value
    convert.__name__ = option
    return convert


def _resolve_params(args):
    from sim import load_parameters, parse_assignment
    overrides = dict(parse_assignment(item) for item in args.set)
    return load_parameters(args.params, overrides)


def _parse_guess(text: str, section: str, params, lengths=(2,)) -> list[float]:
    parts = text.split(",")
    try:
        values = [float(s) for s in parts]
    except ValueError:
        values = []
    if len(values) not in lengths or not all(math.isfinite(v) for v in values):
        allowed = " or ".join(("two numbers A,B", "four numbers A,B,E,DE")[:len(lengths)])
        raise UsageError(f"--guess: expected {allowed}, got {text!r}")
    if section == "floor":
        period = params.trajectory.period
        if not 0 <= values[0] < period:
            raise UsageError(f"--guess: phase must lie in [0, {period:g}) s for --section floor, "
                             f"got {values[0]!r}")
        if not values[1] < 0:
            raise UsageError(f"--guess: touchdown velocity must be < 0 m/s, got {values[1]!r}")
    return values


def _json_values(value):
    """``value`` with every non-finite float replaced by None (JSON null): a
    value not measured (a failed row's peaks), whose reason the status gives."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_values(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_values(v) for v in value]
    return value


def _emit(args, payload: dict, text: str) -> None:
    if args.json:
        sys.stdout.write(json.dumps(_json_values(payload), allow_nan=False) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")


def _cmd_params(args) -> int:
    if args.list:
        from sim.parameters import SHIPPED_PARAMETER_FILES
        files = {name: str(path) for name, path in SHIPPED_PARAMETER_FILES.items()}
        # What each file is: its own first comment line (up to a colon).
        about = {name: next((line.lstrip("# ").split(":")[0].strip()
                             for line in path.read_text(encoding="utf-8").splitlines()
                             if line.startswith("#")), "")
                 for name, path in SHIPPED_PARAMETER_FILES.items()}
        _emit(args, {"files": files, "descriptions": about},
              "\n".join(f"{name}: {about[name]} ({path})" for name, path in files.items()))
        return 0
    params = _resolve_params(args)
    _emit(args, params.to_dict(), tomli_w.dumps(params.to_dict()))
    return 0


def _orbit_text(o: dict) -> str:
    lines = [f"status: {o['status']}" + (f" ({o['reason']})" if o["reason"] else "")]
    if o["state"] is not None:
        names = (("z [m]", "v [m/s]") if o["section"] == "strobe" else ("phase [s]", "v [m/s]")) \
            + ("e [m]", "de/dt [m/s]")
        lines.append(f"section: {o['section']}, period multiple {o['period_multiple']}")
        lines.append("state: " + ", ".join(f"{n} = {v:.10g}" for n, v in zip(names, o["state"])))
        lines.append("multipliers: " + ", ".join(f"{re:.8g}{im:+.8g}j" for re, im in o["multipliers"]))
        lines.append(f"spectral radius: {o['spectral_radius']:.8g}")
        from analysis.metrics import METRIC_LABELS
        for key, value in o["metrics"].items():
            label = METRIC_LABELS.get(key)
            unit = f" {label.unit}" if label is not None and label.unit != "-" else ""
            lines.append(f"  {key}: {value:.8g}{unit}" if isinstance(value, float)
                         else f"  {key}: {value}{unit}")
    return "\n".join(lines)


def _orbits_text(orbits, payloads) -> str:
    """``fixed-point --all`` as text: how many orbits, then each."""
    count = len(orbits or [])
    head = f"{count} distinct dribbling orbit{'s' if count != 1 else ''} found"
    return "\n\n".join([head] + [_orbit_text(o) for o in payloads])


def _cmd_fixed_point(args) -> int:
    from analysis import FixedPointSolver, best_orbit, search_orbits
    params = _resolve_params(args)
    arm = args.robot == "lwr"
    guess = _parse_guess(args.guess, args.section, params, (2, 4) if arm else (2,)) \
        if args.guess else None
    if arm:
        return _arm_aware_fixed_point(args, params, guess)
    solver = FixedPointSolver(params, args.section, args.period_multiple)
    if args.all:
        result = search_orbits(solver, guess=guess)
        payloads = [o.to_json(params) for o in (result.orbits or [result.explanation])]
        _emit(args, {"orbits": payloads}, _orbits_text(result.orbits, payloads))
    else:
        payload = best_orbit(solver, guess).to_json(params)
        _emit(args, payload, _orbit_text(payload))
    return 0


def _arm_aware_fixed_point(args, params, guess) -> int:
    """``fixed-point --robot lwr``: the arm-aware model's orbits, each JSON object
    with ``"robot": "lwr"`` and the arm's hand (``"arm_hand"``)."""
    from analysis.arm_aware import arm_aware_orbits
    from sim.robot.lwr import vertical_impedance
    hand = vertical_impedance(params)
    extra = {"robot": "lwr", "arm_hand": {
        "effective_mass": hand.effective_mass, "stiffness": hand.stiffness,
        "damping": hand.damping, "damping_ratio": hand.damping_ratio,
        "natural_frequency": hand.natural_frequency}}
    result = arm_aware_orbits(params, args.section, args.period_multiple, guess, every=args.all)
    payloads = [{**o.to_json(params), **extra} for o in (result.orbits or [result.explanation])]
    if args.all:
        _emit(args, {"orbits": payloads}, _orbits_text(result.orbits, payloads))
    else:
        _emit(args, payloads[0], _orbit_text(payloads[0]))
    return 0


def _cmd_region(args) -> int:
    from analysis.boundaries import boundary_segments
    from analysis.regions import Axis, GridError, RegionSpec
    from analysis.sweep import SweepError, boundary_points, run_region, status_counts
    from reports.region_plots import plot_region
    params = _resolve_params(args)
    try:
        spec = RegionSpec(params, Axis.parse(args.x, "--x"), Axis.parse(args.y, "--y"),
                          args.section, args.period_multiple, args.robot)
        spec.validate()
        ds = run_region(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                        resume=args.resume, boundaries=not args.no_boundaries)
    except (GridError, SweepError) as exc:
        raise UsageError(str(exc)) from None
    fig = plot_region(ds, boundary_segments(boundary_points(ds)))
    fig.savefig(f"{args.out}/region.png", dpi=150)
    counts = status_counts(ds)
    payload = {"points": int(ds.sizes["x"] * ds.sizes["y"]), "counts": counts,
               "seconds": float(ds.attrs["seconds"]), "out": str(args.out)}
    text = "\n".join([f"{payload['points']} points in {payload['seconds']:.1f} s -> {args.out}"] +
                     [f"  {k}: {v}" for k, v in counts.items()])
    _emit(args, payload, text)
    return 0


def _cmd_optimize(args) -> int:
    from analysis.optimal import OBJECTIVES, ObjectiveError, OptimalControlProblem
    from analysis.optimal.workflow import optimize, verify, write_optimum
    if args.objective not in OBJECTIVES:
        raise UsageError(str(ObjectiveError(args.objective)))
    params = _resolve_params(args)
    extra = {} if args.harmonics is None else {"harmonics": args.harmonics}
    problem = OptimalControlProblem.for_baseline(params, args.objective, args.codesign,
                                                 robust=args.robust, robot=args.robot,
                                                 joint_speeds=_joint_speeds_bound(args), **extra)
    result = optimize(problem)
    payload = {"status": result.status, "reason": result.reason, "objective": args.objective,
               "codesign": args.codesign, "robust": args.robust, "robot": args.robot,
               "problem": problem.describe(),
               "task": {"period": problem.task.period, "apex_height": problem.task.apex_height},
               "solve_seconds": result.solve_seconds, "iterations": result.iterations,
               "ipopt_status": result.ipopt_status, "solver_warnings": result.solver_warnings,
               "file": None,
               "verified_in_simulation": False}
    if args.robot == "lwr":
        payload["joint_speeds"] = "bound" if _joint_speeds_bound(args) else "free"
    lines = [f"{args.objective}{' with co-design' if args.codesign else ''}"
             f"{' (robust)' if args.robust else ''}: {result.status}"
             + (f" ({result.reason})" if result.reason else ""),
             f"  {problem.describe()}",
             f"  IPOPT: {result.ipopt_status}, {result.iterations} iterations, "
             f"{result.solve_seconds:.2f} s"
             + (f", {result.solver_warnings} NaN evaluations backed off from (captured)"
                if result.solver_warnings else "")]
    if result.ok:
        from pathlib import Path
        path = write_optimum(result, Path(args.out) / "trajectory.json")
        check = verify(result, path)
        payload.update(
            file=str(path), objective_value=result.objective_value, hand=result.hand,
            state=[float(c) for c in result.state],
            multipliers=[[float(m.real), float(m.imag)] for m in result.multipliers],
            spectral_radius=result.spectral_radius, predicted=result.predicted,
            limit_violation=result.limit_violation, verified_in_simulation=check.verified,
            playback={"status": check.orbit.status, "state_error": check.state_error,
                      "monodromy_error": check.monodromy_error, "problem": check.reason,
                      "metrics": check.orbit.metrics.to_dict() if check.orbit.metrics else None})
        lines += [f"  objective value: {result.objective_value:.6g}",
                  f"  spectral radius: {result.spectral_radius:.6g}",
                  f"  playback: {'verified' if check.verified else 'NOT verified: ' + str(check.reason)}"
                  f" (state error {check.state_error:.2g}, monodromy error "
                  f"{check.monodromy_error:.2g})" if check.state_error is not None else
                  f"  playback: NOT verified: {check.reason}",
                  f"  trajectory file: {path}"]
        if problem.arm is not None and check.orbit.is_orbit:
            from analysis.optimal.arm_limits import played_arm_demand
            from analysis.optimal.workflow import playback_parameters
            demand = played_arm_demand(problem.arm, playback_parameters(result, path), check.orbit)
            payload["arm_limits_replay"] = demand.to_json()
            lines.append(f"  arm, dense replay: joint torque {demand.peak_torque_share:.3f}, "
                         f"motor torque {demand.peak_motor_share:.3f}, joint speed "
                         f"{demand.peak_speed_share:.3f} of their limits")
        payload["figures"] = _optimum_figures(args, result, path, params, check.orbit)
        if payload["figures"]:
            lines.append(f"  figures: {', '.join(payload['figures'])} in {args.out}")
        if result.hand:
            lines.append("  fingers: " + ", ".join(f"{k} = {1e3 * v:.4g} mm"
                                                   for k, v in result.hand.items()))
        for corner in result.predicted.get("corners", []):
            change = ", ".join(f"{k} x{v:g}" for k, v in corner["changes"].items())
            lines.append(f"  corner {change}: rho {corner['spectral_radius']:.4f}, apex "
                         f"{corner['apex_height']:.4f} m")
    _emit(args, payload, "\n".join(lines))
    return 0


def _optimum_figures(args, result, path, params, played_orbit) -> list[str]:
    """``optimize``'s figures beside its file: the verified playback's cycle
    on the 1-DoF engine (with the arm's hand, the ideal hand's orbit next to
    it, as ``compare`` draws its rows), the paper's for reference."""
    from analysis import FixedPointSolver, best_orbit, dribbling_orbit
    from analysis.optimal.workflow import playback_parameters
    from analysis.trajectory_measures import cycle_series
    from reports.optimal_figures import save_optimum_figures
    if not played_orbit.is_orbit:
        return []
    played = playback_parameters(result, path)
    paper = params.replace(**{"trajectory.shape": "paper", "trajectory.file": ""})
    orbit, paper_orbit = played_orbit, dribbling_orbit(paper)
    if len(orbit.strobe_state) != 2:
        orbit = best_orbit(FixedPointSolver(played), list(orbit.strobe_state[:2]))
        if not orbit.is_orbit:
            return []
    return save_optimum_figures(args.objective, args.codesign, cycle_series(played, orbit),
                                cycle_series(paper, paper_orbit), params, args.out)


def _cmd_compare(args) -> int:
    from analysis import FULL_PRESET, QUICK_PRESET, studies
    from reports.optimal_figures import save_comparison_figures
    from reports.tables import comparison_table
    params = _resolve_params(args)
    # A line per row on stderr, on a terminal or in a CI log alike.
    say = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    preset = QUICK_PRESET if args.quick else FULL_PRESET
    comparison = studies.comparison(params, args.out, preset, workers=args.workers, progress=say,
                                    robot=args.robot, joint_speeds=_joint_speeds_bound(args))
    figures = save_comparison_figures(comparison, args.out, params)
    payload = comparison.to_json()
    payload["out"] = str(args.out)
    payload["figures"] = figures
    header, body = comparison_table(comparison.rows + comparison.codesign_rows)
    widths = [max(len(h), *(len(r[k]) for r in body)) for k, h in enumerate(header)]
    text = "\n".join(["  ".join(c.ljust(w) for c, w in zip(row, widths)) for row in [header] + body])
    _emit(args, payload, text)
    return 0


def _cmd_simulate(args) -> int:
    from analysis.orbit_search import dribbling_orbit
    from analysis.validation import orbit_start, task_apex
    from sim.robot.catalogue import robot_named
    from sim.scenarios import SCENARIOS, simulate
    params = _resolve_params(args)
    if args.scenario not in SCENARIOS:
        raise UsageError(f"--scenario: got {args.scenario!r}; allowed: {', '.join(SCENARIOS)}")
    robot = robot_named(args.robot)
    orbit = dribbling_orbit(params)
    result = simulate(params, args.scenario, orbit_start(params, orbit), duration=args.duration,
                      robot=robot, oracle=args.oracle, task_apex=task_apex(params, orbit),
                      ramp_time=args.ramp_time)
    # Start-up: everything before the loop ran (imports, the orbit, the
    # compiled loop); the loop's own time is the result's.
    startup = time.perf_counter() - _STARTED - result.wall_seconds
    output_start = time.perf_counter()
    from reports.simulation_figures import save_simulation
    files = save_simulation(result, args.out, animation=not args.no_animation)
    split = {"startup": startup, "simulation": result.wall_seconds,
             "output": time.perf_counter() - output_start}
    payload = result.to_json(wall_split=split)
    payload["out"] = str(args.out)
    payload["files"] = sorted(files)
    m = payload["metrics"]
    fmt = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
    failed = [k for k, c in payload["checks"].items() if not c["passed"]]
    lines = [f"{args.scenario}: {result.status}" + (f" ({result.reason})" if result.reason else ""),
             f"  checks: {len(payload['checks']) - len(failed)} of {len(payload['checks'])} "
             f"passed" + (f"; failed: {', '.join(failed)}" if failed else ""),
             f"  simulated {result.duration:.3f} s in {result.wall_seconds:.3f} s "
             f"({fmt(m.get('realtime_factor'), '.0f')}x real time); the whole command "
             f"{payload['wall_seconds']:.2f} s (start-up {split['startup']:.2f} s, output "
             f"{split['output']:.2f} s)",
             f"  last {min(5, m['cycles'])} cycles: apex {fmt(m['apex_height'], '.5f')} m, period "
             f"{fmt(m['period'], '.5f')} s, peak finger force {fmt(m['peak_hand_force'], '.3f')} N",
             # The observer error as the verdict takes it: every cycle after the first.
             f"  lateral error {fmt(m['lateral_error'], '.4f')} m, observer error "
             f"{fmt(m['observer_error_after_first_cycle'], '.4f')} m (after the first cycle)"]
    if "tracking_lag" in m:
        lines.append(f"  tracking: lag {fmt(m['tracking_lag'], '.3f')} s at 50 %, "
                     f"{fmt(m['tracking_settle_time'], '.3f')} s at 98 %, peak error "
                     f"{fmt(m['peak_tracking_error'], '.4f')} m")
    lines.append(f"  wrote {args.out}/ ({', '.join(sorted(files))})")
    _emit(args, payload, "\n".join(lines))
    return 0


def _cmd_report(args) -> int:
    from analysis import load_preset
    from reports import build_report
    params = _resolve_params(args)
    preset = load_preset("quick" if args.quick else args.preset or "full")
    try:
        # Before the first study: a grid that is no parameter set fails now.
        preset.stiffness.validate(params)
    except ValueError as exc:
        raise UsageError(f"--preset: the stiffness study: {exc}") from None
    # One line per stage on stderr, on a terminal or in a CI log alike.
    index = build_report(params, args.out, preset,
                         progress=lambda line: print(line, file=sys.stderr, flush=True))
    _emit(args, {"out": str(index.parent), "index": str(index)}, f"wrote {index}")
    return 0


def _cmd_benchmark(args) -> int:
    from analysis.benchmark import (format_benchmark, format_map_benchmark,
                                    format_region_benchmark, run_benchmark, run_map_benchmark,
                                    run_region_benchmark)
    params = _resolve_params(args)
    if sum(bool(a) for a in (args.map, args.region, args.optimize, args.simulate)) > 1:
        raise UsageError("--map: give at most one of --map, --region N, --optimize and "
                         "--simulate")
    if args.simulate:
        from analysis.benchmark import format_simulation_benchmark, run_simulation_benchmark
        from sim.robot.catalogue import robot_named
        result = run_simulation_benchmark(params, repeat=args.repeat,
                                          robot=robot_named(args.robot))
        _emit(args, result, format_simulation_benchmark(result))
        return 0
    if args.optimize:
        from analysis.benchmark import format_optimize_benchmark, run_optimize_benchmark
        result = run_optimize_benchmark(params)
        _emit(args, result, format_optimize_benchmark(result))
        return 0
    if args.map:
        result = run_map_benchmark(params)
        _emit(args, result, format_map_benchmark(result))
        return 0
    if args.region:
        if args.region < 2:
            raise UsageError("--region: expected an integer >= 2")
        result = run_region_benchmark(params, n=args.region)
        _emit(args, result, format_region_benchmark(result))
        return 0
    result = run_benchmark(params, repeat=args.repeat)
    _emit(args, result, format_benchmark(result))
    return 0


_COMMANDS = {"params": _cmd_params, "fixed-point": _cmd_fixed_point, "region": _cmd_region,
             "optimize": _cmd_optimize, "compare": _cmd_compare, "simulate": _cmd_simulate,
             "report": _cmd_report,
             "benchmark": _cmd_benchmark}


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``dribble``; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        The command-line arguments without the program name; ``sys.argv[1:]``
        by default.

    Returns
    -------
    int
        0 on success, 1 after an unexpected error (its traceback printed), 2
        for bad input (one line on stderr).
    """
    from sim import ParameterError
    try:
        args = _parser().parse_args(argv)
        return _COMMANDS[args.command](args)
    except (UsageError, ParameterError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except Exception:  # noqa: BLE001 - the contract asks for status 1 and a trace
        traceback.print_exc()
        return 1


def entry_point() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
