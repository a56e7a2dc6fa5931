"""Build the report: compute the nominal orbit once, then write figures, tables and data.

Layout of the output directory (every file is listed in ``manifest.json``)::

    index.html        self-contained page (inline CSS, figures referenced by name)
    orbit.png         time series of the nominal orbit over two orbit periods
    multipliers.png   Floquet multipliers and the unit circle
    metrics.csv       metric, value, unit
    parameters.csv    key, symbol, value, unit, provenance
    orbit.json        ``Orbit.to_json(params)`` (the ``dribble fixed-point`` object)
    manifest.json     {"figures": [...], "tables": [...], "data": [...], "index": ...}

Computation (:func:`compute_results`) is kept apart from writing
(:func:`build_report`) and from drawing (:mod:`reports.figures`): the report
only reads results of :mod:`analysis` and never changes them.
"""

from __future__ import annotations

import csv
import datetime as _dt
import html
import json
import math
import platform
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np

from analysis import FixedPointSolver, Orbit
from reports import figures
from sim import IntegrationFailure, ParameterSet, default_parameters
from sim.parameters import field_metadata, leaf_keys, provenance

__all__ = ["METRIC_INFO", "ReportData", "compute_results", "build_report"]

TITLE = "elastic-dribbling report"

#: Unit and short description of every orbit metric (``OrbitMetrics`` fields).
METRIC_INFO: dict[str, tuple[str, str]] = {
    "apex_height": ("m", "highest ball-centre height z_B"),
    "peak_hand_force": ("N", "peak finger force max |F_H|"),
    "peak_floor_force": ("N", "peak floor force max F_F"),
    "hand_contact_time": ("s", "total duration of hand contact"),
    "floor_contact_time": ("s", "total duration of floor contact"),
    "hand_work": ("J", "energy injected by the hand W_H"),
    "floor_dissipation": ("J", "energy dissipated in the floor E_F"),
    "peak_hand_power": ("W", "peak hand power max |F_H dz_H/dt|"),
    "hand_contacts": ("-", "number of hand contacts"),
    "floor_contacts": ("-", "number of floor contacts"),
}

ORBIT_FIGURE = "orbit.png"
MULTIPLIER_FIGURE = "multipliers.png"
METRICS_TABLE = "metrics.csv"
PARAMETER_TABLE = "parameters.csv"
ORBIT_DATA = "orbit.json"
MANIFEST = "manifest.json"
INDEX = "index.html"

# Print resolution, and a coarser one for --quick (CI only checks that the files exist).
_DPI, _QUICK_DPI = 200, 100


@dataclass
class ReportData:
    """Everything the report shows, computed before anything is written.

    Attributes
    ----------
    params : ParameterSet
        The resolved parameter set.
    orbit : analysis.Orbit
        Nominal orbit (or the no-orbit/failed result with its reason).
    series : dict of str to ndarray, or None
        Time series of the orbit over two orbit periods: ``times`` [s], ``z``
        [m], ``hand_height`` [m], ``floor_force`` [N], ``hand_force`` [N]; None
        when there is no orbit or its integration failed.
    series_note : str or None
        Why ``series`` is None.
    """

    params: ParameterSet
    orbit: Orbit
    series: dict | None
    series_note: str | None


def compute_results(params: ParameterSet, quick: bool = False) -> ReportData:
    """Solve for the nominal orbit and sample it over two orbit periods.

    Parameters
    ----------
    params : ParameterSet
        The resolved parameter set.
    quick : bool, optional
        Unused here: the nominal orbit is always solved to full accuracy (the
        grids of the region, bifurcation and stiffness sections are coarse in
        quick mode).

    Returns
    -------
    ReportData
    """
    solver = FixedPointSolver(params)
    orbit = solver.solve()
    if not orbit.is_orbit:
        return ReportData(params, orbit, None, f"no orbit ({orbit.status}): {orbit.reason}")
    period = params.trajectory.period
    # Two orbit periods show one full cycle between two phase-0 sections plus
    # the repetition, which makes the periodicity visible.
    t_end = 2 * orbit.period_multiple * period
    try:
        traj = solver.model.integrate(orbit.strobe_state, 0.0, solver.p, t_end=t_end, dense=True)
    except IntegrationFailure as exc:
        return ReportData(params, orbit, None, f"integration of the orbit failed: {exc}")
    times, states = traj.dense()
    sig = solver.model.signals(times, states, solver.p)
    series = {"times": times, "z": states[0], "hand_height": sig["hand_height"],
              "floor_force": sig["floor_force"], "hand_force": sig["hand_force"]}
    return ReportData(params, orbit, series, None)


# --- tables ---------------------------------------------------------------

def _metric_rows(orbit: Orbit) -> list[tuple[str, object, str, str]]:
    """(metric, value, unit, description); values are None without an orbit,
    so that the table keeps its rows and columns either way."""
    values = orbit.metrics.to_dict() if (orbit.is_orbit and orbit.metrics is not None) else {}
    names = list(values) or list(METRIC_INFO)
    rows = []
    for name in names:
        unit, description = METRIC_INFO.get(name, ("", ""))
        rows.append((name, values.get(name), unit, description))
    return rows


def _normalise_unit(text: str) -> str:
    """Unit as written in the TOML comments (ASCII) in the notation of the schema."""
    return text.replace("^2", "²").replace("^3", "³").replace("^4", "⁴").replace("*", "·")


def _parameter_rows(params: ParameterSet) -> list[tuple[str, str, object, str, str]]:
    """(key, symbol, value, unit, provenance) for every key, in file order."""
    comments = provenance()
    defaults = default_parameters()
    rows = []
    for key in leaf_keys():
        meta = field_metadata(key)
        unit = meta["unit"]
        source = comments.get(key, "")
        # The comment repeats the unit in brackets; the unit has its own
        # column, so keep only the source (and flag a disagreement).
        if source.startswith("[") and "]" in source:
            comment_unit, source = source[1:].split("]", 1)
            source = source.strip()
            if _normalise_unit(comment_unit.strip()) != unit:
                source += f" (file comment gives the unit [{comment_unit.strip()}])"
        value = params.get(key)
        default = defaults.get(key)
        if value != default:
            # The shipped provenance describes the default, not this value.
            source = f"overridden (default {default!r}: {source})"
        rows.append((key, meta["symbol"], value, unit, source))
    return rows


def _csv_value(value) -> str:
    """Full-precision text of a value (empty for a missing one)."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def _write_csv(path: Path, header, rows) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in rows:
            writer.writerow([_csv_value(v) for v in row])


def _finite(obj):
    """A copy of a JSON tree with non-finite floats replaced by None (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


# --- HTML -----------------------------------------------------------------

_CSS = """
body { font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; } td.num { text-align: right; font-family: monospace; }
figure { margin: 1em 0 2em; } figure img { max-width: 100%; height: auto; }
figcaption { font-size: 0.9em; color: #444; }
.warning { background: #fff3f0; border-left: 4px solid #d55e00; padding: 0.5em 1em; }
.meta { color: #555; font-size: 0.9em; }
"""


def _esc(value) -> str:
    return html.escape(str(value), quote=True)


def _fmt(value) -> str:
    """Short text of a value for the page (the CSV files keep full precision)."""
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else "n/a"
    return str(value)


def _html_table(header, rows, numeric_columns=()) -> str:
    head = "".join(f"<th>{_esc(h)}</th>" for h in header)
    body = []
    for row in rows:
        cells = []
        for i, v in enumerate(row):
            cls = ' class="num"' if i in numeric_columns else ""
            cells.append(f"<td{cls}>{_esc(_fmt(v))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table>\n<tr>{head}</tr>\n" + "\n".join(body) + "\n</table>"


def _complex_text(m: complex) -> str:
    return f"{m.real:.6g} {'+' if m.imag >= 0 else '−'} {abs(m.imag):.6g}i"


def _versions() -> dict[str, str]:
    """Versions of the software that produced the numbers."""
    import casadi
    import matplotlib
    import scipy
    try:
        toolkit = metadata.version("elastic-dribbling")
    except metadata.PackageNotFoundError:
        toolkit = "not installed (source tree)"
    return {"elastic-dribbling": toolkit, "python": platform.python_version(),
            "casadi": casadi.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "matplotlib": matplotlib.__version__}


def _orbit_section(data: ReportData) -> str:
    o = data.orbit
    parts = []
    if not o.is_orbit:
        parts.append(f'<p class="warning"><strong>No nominal orbit ({_esc(o.status)}):</strong> '
                     f"{_esc(o.reason)}. The figures below state this instead of showing "
                     f"data and the metrics are not available.</p>")
    rows = [("status", o.status, "-"), ("reason", o.reason or "-", "-"),
            ("section", o.section, "-"), ("period multiple k", o.period_multiple, "-")]
    if o.is_orbit and o.strobe_state is not None:
        rows += [("ball height z_B at phase 0", float(o.strobe_state[0]), "m"),
                 ("ball velocity v at phase 0", float(o.strobe_state[1]), "m/s")]
        for i, m in enumerate(o.multipliers):
            rows.append((f"multiplier λ{i + 1} (|λ{i + 1}| = {abs(m):.6g})", _complex_text(m), "-"))
        rows.append(("spectral radius ρ = max |λ|", o.spectral_radius, "-"))
        rows.append(("Newton iterations", o.newton_iterations, "-"))
        if o.metrics is not None:
            # Per period the hand's work must equal the floor's losses: a check
            # of the orbit's accuracy that a reader can see at a glance.
            balance = o.metrics.hand_work - o.metrics.floor_dissipation
            rows.append(("energy balance W_H − E_F per orbit period", balance, "J"))
    parts.append(_html_table(("quantity", "value", "unit"), rows, numeric_columns=(1,)))
    return "\n".join(parts)


def _render_index(data: ReportData, figure_captions, generated: str, quick: bool,
                  comparison=None, simulation=None) -> str:
    versions = ", ".join(f"{_esc(k)} {_esc(v)}" for k, v in _versions().items())
    figs = "\n".join(
        f'<figure>\n<img src="{_esc(name)}" alt="{_esc(alt)}">\n'
        f"<figcaption><strong>Figure {i + 1}.</strong> {_esc(caption)}</figcaption>\n</figure>"
        for i, (name, alt, caption) in enumerate(figure_captions))
    metric_table = _html_table(("metric", "value", "unit", "description"),
                               _metric_rows(data.orbit), numeric_columns=(1,))
    parameter_table = _html_table(("key", "symbol", "value", "unit", "provenance"),
                                  _parameter_rows(data.params), numeric_columns=(2,))
    k = data.orbit.period_multiple
    comparison_html = "" if comparison is None else f"""
<h2>5. Optimal hand trajectories against the sinusoids</h2>
<p>The paper's sinusoid, the plain sinusoid with the same task (period and apex height) and
the optimal trajectories of each objective, with and without co-design of the fingers, all
computed by the event-located engine from their trajectory files (file
<a href="{COMPARISON_TABLE}">{COMPARISON_TABLE}</a>, details in
<a href="{COMPARISON_DATA}">{COMPARISON_DATA}</a>, trajectory files in <code>optima/</code>).
W_H: energy injected per cycle; basin: share of perturbed touchdowns (±10 % of T in time,
±1 m/s in speed) that converge; robust: share of parameter perturbations (ball mass ±20 %,
floor stiffness and damping ±30 %, hand stiffness ±30 %) under which the cycle stays stable;
verified: the playback reproduces the optimiser's orbit and monodromy matrix.</p>
{_html_table(comparison[0], comparison[1], numeric_columns=tuple(range(1, 9)))}
"""
    simulation_html = "" if simulation is None else f"""
<h2>6. The 6-DoF simulation and the validation of the analysis</h2>
<p>The <code>vertical</code> scenario runs the 6-DoF ball (17 states, LuGre friction, the
finger plane) with the robot as an ideal velocity source at 1 kHz, on the hand's axis at the
1-DoF contact distance, lateral control off. Started in the 1-DoF fixed point it must
reproduce that orbit (largest difference over the last cycles, file
<a href="{VALIDATION_TABLE}">{VALIDATION_TABLE}</a>):</p>
{_html_table(simulation[0][0], simulation[0][1], numeric_columns=(2, 3, 4))}
<p>The closed-loop scenarios with the force-only observer in the loop (file
<a href="{SIMULATION_TABLE}">{SIMULATION_TABLE}</a>; metrics over the last five cycles,
errors their maxima; time series in <code>simulations/NAME/timeseries.nc</code>, the tracking
animation in <a href="simulations/tracking/tracking.gif">simulations/tracking/tracking.gif</a>):</p>
{_html_table(simulation[1][0], simulation[1][1], numeric_columns=tuple(range(3, 10)))}
"""
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{_esc(TITLE)}</title>
<style>{_CSS}</style>
</head>
<body>
<h1>{_esc(TITLE)}</h1>
<p class="meta">Generated {_esc(generated)}{" (quick mode: coarse grids, reduced figure resolution)" if quick else ""}.<br>
Software: {versions}.</p>

<h2>1. Nominal orbit</h2>
<p>Period-{k} dribbling orbit of the 1-DoF vertical model, a fixed point of the
stroboscopic map at hand phase 0 (t = kT); its stability follows from the
multipliers, the eigenvalues of the map's Jacobian.</p>
{_orbit_section(data)}

<h2>2. Figures</h2>
{figs}

<h2>3. Orbit metrics</h2>
<p>Over one orbit period {k}T (file <a href="{METRICS_TABLE}">{METRICS_TABLE}</a>).</p>
{metric_table}

<h2>4. Parameters</h2>
<p>The resolved parameter set (file <a href="{PARAMETER_TABLE}">{PARAMETER_TABLE}</a>); the
provenance is the comment of the shipped defaults ("paper" = Haddadin et al., IROS 2011;
"assumed" = chosen by this project). The orbit itself is in
<a href="{ORBIT_DATA}">{ORBIT_DATA}</a>.</p>
{parameter_table}
{comparison_html}
{simulation_html}
</body>
</html>
"""


# --- figures --------------------------------------------------------------

def _figures(data: ReportData):
    """(file name, figure, alt text, caption) of every figure."""
    o = data.orbit
    p = data.params
    if data.series is not None:
        s = data.series
        fig = figures.plot_orbit_time_series(s["times"], s["z"], s["hand_height"],
                                             s["floor_force"], s["hand_force"],
                                             p.ball.radius, p.trajectory.period)
        caption = (f"Nominal orbit over two orbit periods ({o.status}). Top: ball centre height "
                   f"z_B, ball extent z_B ± r_B (r_B = {p.ball.radius:g} m) and finger-plane "
                   f"height z_H; the hand touches the ball while z_B + r_B > z_H, the floor "
                   f"while z_B − r_B < 0. Bottom: floor force F_F and magnitude of the hand "
                   f"force |F_H| (the fingers push down). Shading marks contact; dotted lines "
                   f"mark hand phase 0 at multiples of T = {p.trajectory.period:g} s.")
    else:
        fig = figures.plot_message("Nominal orbit: no time series", data.series_note)
        caption = f"No time series: {data.series_note}."
    out = [(ORBIT_FIGURE, fig, "time series of the nominal orbit", caption)]
    if o.is_orbit and o.multipliers.size:
        fig = figures.plot_multipliers(o.multipliers, o.status)
        caption = (f"Multipliers of the nominal orbit (eigenvalues of the stroboscopic map's "
                   f"Jacobian) and the unit circle; spectral radius ρ = "
                   f"{o.spectral_radius:.6g}, the orbit is {o.status}.")
    else:
        fig = figures.plot_message("Floquet multipliers: no orbit",
                                   f"{o.status}: {o.reason}", size=figures.MULTIPLIER_SIZE)
        caption = f"No multipliers: {o.status} ({o.reason})."
    out.append((MULTIPLIER_FIGURE, fig, "Floquet multipliers and unit circle", caption))
    return out


# --- stability regions ------------------------------------------------------

#: Region maps of the report: (file stem, x axis, y axis, full grid, quick grid).
REGION_MAPS = (
    ("region_A_z0", "trajectory.amplitude", (0.05, 0.35), "trajectory.offset", (0.3, 0.7)),
    ("region_A_T", "trajectory.amplitude", (0.05, 0.35), "trajectory.period", (0.25, 0.6)),
)
_REGION_GRID, _QUICK_REGION_GRID = (40, 32), (9, 7)


def _region_figures(params: ParameterSet, quick: bool, work_dir: Path):
    """Region maps with exact boundaries: (figures, data files).

    The sweeps run on two local processes; their row logs stay in ``work_dir``.
    """
    from analysis.boundaries import boundary_segments
    from analysis.regions import Axis, RegionSpec
    from analysis.sweep import boundary_points, run_region, status_counts
    from reports.region_plots import plot_region

    nx, ny = _QUICK_REGION_GRID if quick else _REGION_GRID
    out, data = [], []
    for stem, xkey, (x0, x1), ykey, (y0, y1) in REGION_MAPS:
        spec = RegionSpec(params, Axis(xkey, x0, x1, nx), Axis(ykey, y0, y1, ny))
        ds = run_region(spec, work_dir / stem, workers=2, progress=False)
        points = boundary_points(ds)
        fig = plot_region(ds, boundary_segments(points))
        counts = status_counts(ds)
        kinds = sorted({p.kind for p in points})
        worst = max((abs(p.condition) for p in points), default=float("nan"))
        caption = (f"Stability region of the period-1 orbit over {xkey} × {ykey} on a {nx}×{ny} "
                   f"grid (continuation along rows, orbits shared between rows). Colour: "
                   f"spectral radius of the best orbit; grey: no dribbling orbit. Lines: "
                   f"{len(points)} boundary points located exactly on the grid edges "
                   f"({', '.join(kinds) or 'none'}; largest residual of the boundary condition "
                   f"{worst:.1e}), joined cell by cell. Counts: "
                   + ", ".join(f"{k} {v}" for k, v in counts.items()) + ".")
        out.append((f"{stem}.png", fig, f"region map {xkey} vs {ykey}", caption))
        data.append((f"{stem}.nc", ds))
    return out, data


#: Bifurcation diagram of the report: parameter, range, values (full, quick).
BIFURCATION = ("trajectory.amplitude", (0.08, 0.40), 60, 14)


def _bifurcation_figure(params: ParameterSet, quick: bool):
    """Bifurcation diagram along the amplitude, period-1 and period-2 orbits."""
    from analysis.bifurcation import bifurcation_diagram, flip_values
    from reports.bifurcation_plots import plot_bifurcation

    key, (lo, hi), n_full, n_quick = BIFURCATION
    values = np.linspace(lo, hi, n_quick if quick else n_full)
    ds = bifurcation_diagram(params, key, values, period_multiples=(1, 2))
    flips = ", ".join(f"{v:.4g}" for v in flip_values(ds, 1)) or "none"
    caption = (f"Bifurcation diagram along {key} ({values.size} values, continuation with cold "
               f"searches where branches end). Top: apex height of the ball centre in each hand "
               f"period (period-2 orbits show two apexes); bottom: multiplier moduli |λ| with "
               f"|λ| = 1. Flip of the period-1 branch at {key} ≈ {flips} m, where the "
               f"period-doubled orbit is born.")
    return ("bifurcation.png", plot_bifurcation(ds), f"bifurcation diagram along {key}",
            caption), ("bifurcation.nc", ds)


def _stiffness_figures(params: ParameterSet, quick: bool):
    """The hand-stiffness study: stable regions and contact metrics against K_H."""
    from analysis.stiffness_study import StiffnessStudy, run_stiffness_study
    from reports.stiffness_plots import plot_stiffness_regions, plot_stiffness_trends

    if quick:
        study = StiffnessStudy.quick()
    else:
        # h from 0.4 mm to 10 mm: K_H from about 1/16 to 1000 times the default hand.
        study = StiffnessStudy(values=(0.4e-3, 0.63e-3, 1.0e-3, 2.0e-3, 4.0e-3, 10.0e-3),
                               n_amplitude=16, n_offset=12, n_period=12)
    ds = run_stiffness_study(params, study, workers=2)
    k = ds["hand_stiffness"].values
    frac = ", ".join(f"{a:.2f}" for a in ds["az_stable_fraction"].values)
    common = (f"Hand stiffness K_H = {k.min():.3g} to {k.max():.3g} N/m, changed through "
              f"{study.key} ({len(study.values)} values).")
    out = [
        ("stiffness_regions_A_z0.png", plot_stiffness_regions(ds, "az"),
         "stable (A, z0) regions against hand stiffness",
         f"Stable region in (A, z_0) for each hand stiffness. {common} Stable area fraction: "
         f"{frac}."),
        ("stiffness_regions_A_T.png", plot_stiffness_regions(ds, "at"),
         "stable (A, T) regions against hand stiffness",
         f"Stable region in (A, T) for each hand stiffness. {common}"),
        ("stiffness_trends.png", plot_stiffness_trends(ds), "stiffness trends",
         f"Against K_H: stable area fraction of both maps, and at the nominal point the hand "
         f"contact time, peak hand force and peak hand power. {common}"),
    ]
    return out, ("stiffness_study.nc", ds)


# --- optimal hand trajectories ----------------------------------------------

COMPARISON_TABLE = "comparison.csv"
COMPARISON_DATA = "comparison.json"


def _comparison_section(params: ParameterSet, quick: bool, out: Path, study):
    """The sinusoids against the optimal trajectories: (figures, data, table)."""
    from analysis.optimal.comparison import BasinSettings, RobustnessSettings, compare
    from reports import optimal_plots as plots
    from reports.optimal_figures import CODESIGN_FIGURE, COMPARISON_FIGURES, save_comparison_figures

    basin = BasinSettings(points=9, max_periods=200) if quick else BasinSettings()
    robust = RobustnessSettings(samples=40) if quick else RobustnessSettings()
    comparison = compare(params, out / "optima", basin=basin, robust=robust, workers=2)
    rows = comparison.rows + comparison.codesign_rows
    names = save_comparison_figures(comparison, out, params, study,
                                    dpi=_QUICK_DPI if quick else _DPI)
    task = comparison.task
    tail = (f" Task: period {task.period:g} s and apex {task.apex_height:.4g} m of the paper "
            f"orbit; hand limits {params.robot.hand_speed_limit:g} m/s and "
            f"{params.robot.hand_acceleration_limit:g} m/s².") if task else ""
    captions = {**COMPARISON_FIGURES,
                CODESIGN_FIGURE: "Co-designed hands (stars) on the axes of the hand-stiffness "
                                 "study: the study's stable share of both maps, and the paper "
                                 "trajectory's contact time and peak force, against K_H."}
    figs = [(n, None, n.replace(".png", "").replace("_", " "), captions[n] + tail) for n in names]
    header, body = plots.comparison_table(rows)
    data = json.dumps(_finite(comparison.to_json()), indent=2, allow_nan=False) + "\n"
    return figs, (header, body), data


SIMULATION_TABLE = "simulation.csv"
VALIDATION_TABLE = "validation.csv"
#: The optimum played back in the vertical validation (from the comparison).
VALIDATED_OPTIMUM = "peak-power.json"


def _simulation_section(params: ParameterSet, quick: bool, out: Path):
    """The 6-DoF scenarios, the filters and the validation of the 1-DoF
    analysis: (figures, validation table, scenario table)."""
    from analysis.validation import validate_decay, validate_orbit
    from reports import simulation_plots as sp
    from reports.simulation_figures import save_simulation
    from sim.parameters import load_parameters
    from sim.scenarios import SCENARIOS, closed_loop_for, simulate

    dpi = _QUICK_DPI if quick else _DPI
    figs = []
    rows = []
    checks = [("paper", validate_orbit(params))]
    optimum = out / "optima" / VALIDATED_OPTIMUM
    if optimum.exists():
        file_params = load_parameters(overrides={"trajectory.shape": "file",
                                                 "trajectory.file": str(optimum)})
        checks.append((optimum.stem + " optimum", validate_orbit(file_params, cycles=3)))
    validation_rows = []
    for name, check in checks:
        for r in check.rows:
            validation_rows.append((name, r["metric"], r["one_dof"], r["six_dof"],
                                    r["difference"], f"{r['tolerance']:g} ({r['kind']})",
                                    "yes" if r["passed"] else "NO", r["why"]))
    decay = validate_decay(params)
    fig = sp.decay_figure(decay)
    figs.append(("validation_decay.png", fig, "decay of a vertical perturbation",
                 f"A 5 mm height perturbation of the fixed point, per period: the 6-DoF "
                 f"simulation, the 1-DoF return map's iterates (largest difference "
                 f"{decay.map_error:.1e}) and the linear prediction; right: the decay against "
                 f"ρ^k (ρ = {decay.spectral_radius:.4f}, fitted on the slowest mode "
                 f"{decay.fitted_rate:.4f})."))
    results = []
    for name in SCENARIOS:
        result = simulate(params, name, progress=False)
        results.append(result)
        target = out / "simulations" / name
        files = save_simulation(result, target, dpi=dpi, animation=not quick or name == "tracking")
        m = result.metrics()
        rows.append((name, result.status, result.reason or "", f"{result.duration:g}",
                     m.get("realtime_factor"), m["apex_height"], m["period"],
                     m["peak_hand_force"], m["lateral_error"], m["observer_error"]))
        for fname, caption in files.items():
            if fname.endswith(".png") and fname != "observer_error.png":
                figs.append((f"simulations/{name}/{fname}", None, f"{name} {fname[:-4]}",
                             f"{name}: {caption}"))
    figs.append(("observer_error.png", sp.observer_error_figure(results), "observer error",
                 "Force-only observer: distance between its estimate and the ball in every "
                 "scenario; 5 mm dotted."))
    figs.append(("observer_filters.png", sp.bode_figure(closed_loop_for(params).observer),
                 "observer filters", "Bode plots of the PT2 on the wrench and the PT3 on the "
                 "estimate, continuous and discretised (Tustin, pre-warped) at the control "
                 "rate, from python-control."))
    return figs, validation_rows, rows


# --- entry point ----------------------------------------------------------

def build_report(params: ParameterSet, out_dir, quick: bool = False) -> Path:
    """Compute the nominal orbit and write the full report into a directory.

    Parameters
    ----------
    params : ParameterSet
        The resolved parameter set.
    out_dir : str or os.PathLike
        Output directory, created if missing; existing report files are
        overwritten.
    quick : bool, optional
        Quick mode for CI: coarse grids for the region maps (9×7), the
        bifurcation diagram (14 values) and the stiffness study (3 stiffnesses,
        7×6 maps), and figures at 100 instead of 200 dpi. The nominal orbit,
        its metrics and the tables are the same as in a full report.

    Returns
    -------
    pathlib.Path
        Path of ``index.html``.

    Notes
    -----
    A missing orbit (status ``no-orbit`` or ``failed``) is a result: the
    report still builds, says so, and every figure in the manifest is written
    (showing the reason instead of data).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    generated = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    data = compute_results(params, quick=quick)

    dpi = _QUICK_DPI if quick else _DPI
    captions = []
    region_figs, region_data = _region_figures(params, quick, out / "sweeps")
    bif_fig, bif_data = _bifurcation_figure(params, quick)
    region_figs.append(bif_fig)
    region_data.append(bif_data)
    stiff_figs, stiff_data = _stiffness_figures(params, quick)
    region_figs += stiff_figs
    region_data.append(stiff_data)
    for name, fig, alt, caption in _figures(data) + region_figs:
        figures.save_figure(fig, out / name, dpi=dpi)
        captions.append((name, alt, caption))
    compare_figs, compare_table, compare_json = _comparison_section(params, quick, out,
                                                                    stiff_data[1])
    captions += [(name, alt, caption) for name, _, alt, caption in compare_figs]
    sim_figs, validation_rows, simulation_rows = _simulation_section(params, quick, out)
    for name, fig, alt, caption in sim_figs:
        if fig is not None:
            figures.save_figure(fig, out / name, dpi=dpi)
        captions.append((name, alt, caption))
    validation_header = ("trajectory", "metric", "1-DoF", "6-DoF", "difference", "tolerance",
                         "passed", "why")
    simulation_header = ("scenario", "status", "reason", "duration [s]", "x real time",
                         "apex [m]", "period [s]", "peak finger force [N]", "lateral error [m]",
                         "observer error [m]")
    _write_csv(out / VALIDATION_TABLE, validation_header, validation_rows)
    _write_csv(out / SIMULATION_TABLE, simulation_header, simulation_rows)
    _write_csv(out / COMPARISON_TABLE, compare_table[0], compare_table[1])
    (out / COMPARISON_DATA).write_text(compare_json, encoding="utf-8")
    data_files = [ORBIT_DATA, COMPARISON_DATA]
    for name, ds in region_data:
        ds.to_netcdf(out / name, engine="scipy")
        data_files.append(name)

    _write_csv(out / METRICS_TABLE, ("metric", "value", "unit"),
               [row[:3] for row in _metric_rows(data.orbit)])
    _write_csv(out / PARAMETER_TABLE, ("key", "symbol", "value", "unit", "provenance"),
               _parameter_rows(params))
    (out / ORBIT_DATA).write_text(
        json.dumps(_finite(data.orbit.to_json(params)), indent=2, allow_nan=False) + "\n",
        encoding="utf-8")

    manifest = {"figures": [c[0] for c in captions],
                "tables": [METRICS_TABLE, PARAMETER_TABLE, COMPARISON_TABLE, VALIDATION_TABLE,
                           SIMULATION_TABLE],
                "data": data_files, "index": INDEX}
    (out / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    # The page last: its presence means that everything it links to exists.
    index = out / INDEX
    index.write_text(_render_index(data, captions, generated, quick, compare_table,
                                   ((validation_header, validation_rows),
                                    (simulation_header, simulation_rows))),
                     encoding="utf-8")
    return index
