"""Build the report: run the studies of :mod:`analysis.studies`, render what they return.

The report computes nothing itself: every number comes from a study
function (the same objects a user gets from Python in one call), and this
module only decides what the report shows: which figure of which study,
with which caption, and which tables. Drawing is in the figure modules
(:mod:`reports.figures`, :mod:`reports.region_plots` ...), the tables in
:mod:`reports.tables`, the page in :mod:`reports.html`, the directory's
files in :mod:`reports.layout`.
"""

from __future__ import annotations

import datetime as _dt
import json
import time as _time
from pathlib import Path

from analysis import studies
from analysis.arm_assumptions import assumption_sweep
from analysis.finger_reading import FingerReadingStudy, finger_reading_study
from analysis.report_preset import FULL_PRESET, ReportPreset
from reports import figures, layout
from reports import tables
from reports.bifurcation_plots import plot_bifurcation
from reports.closed_loop_plots import mismatch_figure, noise_figure, tracking_figure
from reports.decay_plots import decay_figure
from reports.filter_plots import bode_figure
from reports.finger_plots import finger_reading_figure
from reports.html import render_index
from reports.optimal_figures import CODESIGN_FIGURE, COMPARISON_FIGURES, save_comparison_figures
from reports.region_plots import plot_region
from reports.robot_plots import poles_figure, stroke_figure
from reports.run_plots import observer_error_figure
from reports.simulation_figures import save_simulation
from reports.stiffness_plots import plot_stiffness_regions, plot_stiffness_trends
from sim import ParameterSet

__all__ = ["build_report"]

#: The finger readings' figure and table (:func:`_finger_figure`).
FINGER_FIGURE = "finger_reading.png"
FINGER_TABLE = "finger_reading.csv"


# --- figures of each study (file name, figure, alt text, caption) ----------------

def _orbit_figures(nominal: studies.NominalOrbit) -> list[tuple]:
    o = nominal.orbit
    p = nominal.params
    if nominal.series is not None:
        s = nominal.series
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
        fig = figures.plot_message("Nominal orbit: no time series", nominal.series_note)
        caption = f"No time series: {nominal.series_note}."
    out = [(layout.ORBIT_FIGURE, fig, "time series of the nominal orbit", caption)]
    if o.is_orbit and o.multipliers.size:
        fig = figures.plot_multipliers(o.multipliers, o.status)
        caption = (f"Multipliers of the nominal orbit (eigenvalues of the stroboscopic map's "
                   f"Jacobian) and the unit circle; spectral radius ρ = "
                   f"{o.spectral_radius:.6g}, the orbit is {o.status}.")
    else:
        fig = figures.plot_message("Floquet multipliers: no orbit",
                                   f"{o.status}: {o.reason}", size=figures.MULTIPLIER_SIZE)
        caption = f"No multipliers: {o.status} ({o.reason})."
    out.append((layout.MULTIPLIER_FIGURE, fig, "Floquet multipliers and unit circle", caption))
    return out


def _region_figures(maps: list[studies.RegionMap]) -> list[tuple]:
    out = []
    for m in maps:
        x, y = m.spec.x, m.spec.y
        caption = (f"Stability region of the period-1 orbit over {x.key} × {y.key} on a "
                   f"{x.n}×{y.n} grid (continuation along rows, orbits shared between rows). "
                   f"Colour: spectral radius of the best orbit; grey: no dribbling orbit. Lines: "
                   f"{len(m.points)} boundary points located exactly on the grid edges "
                   f"({', '.join(m.kinds) or 'none'}; largest residual of the boundary condition "
                   f"{m.worst_residual:.1e}), joined cell by cell. Counts: "
                   + ", ".join(f"{k} {v}" for k, v in m.counts.items()) + ".")
        out.append((f"{m.name}.png", plot_region(m.dataset, m.segments),
                    f"region map {x.key} vs {y.key}", caption))
    return out


def _bifurcation_figure(diagram: studies.BifurcationDiagram) -> tuple:
    key = diagram.key
    flips = ", ".join(f"{v:.4g}" for v in diagram.flips) or "none"
    caption = (f"Bifurcation diagram along {key} ({diagram.values.size} values, continuation "
               f"with cold searches where branches end). Top: apex height of the ball centre in "
               f"each hand period (period-2 orbits show two apexes); bottom: multiplier moduli "
               f"|λ| with |λ| = 1. Flip of the period-1 branch at {key} ≈ {flips} m, where the "
               f"period-doubled orbit is born.")
    return ("bifurcation.png", plot_bifurcation(diagram.dataset),
            f"bifurcation diagram along {key}", caption)


def _stiffness_figures(ds) -> list[tuple]:
    k = ds["hand_stiffness"].values
    frac = ", ".join(f"{a:.2f}" for a in ds["az_stable_fraction"].values)
    common = (f"Hand stiffness K_H = {k.min():.3g} to {k.max():.3g} N/m, changed through "
              f"{ds.attrs['stiffness_key']} ({ds.sizes['stiffness']} values).")
    return [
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


def _comparison_figures(comparison, params: ParameterSet, out: Path, study, dpi: int) -> list[tuple]:
    names = save_comparison_figures(comparison, out, params, study, dpi=dpi)
    task = comparison.task
    tail = (f" Task: period {task.period:g} s and apex {task.apex_height:.4g} m of the paper "
            f"orbit; hand limits {params.robot.hand_speed_limit:g} m/s and "
            f"{params.robot.hand_acceleration_limit:g} m/s².") if task else ""
    captions = {**COMPARISON_FIGURES,
                CODESIGN_FIGURE: "Co-designed hands (stars) on the axes of the hand-stiffness "
                                 "study: the study's stable share of both maps, and the paper "
                                 "trajectory's contact time and peak force, against K_H."}
    return [(n, None, n.replace(".png", "").replace("_", " "), captions[n] + tail) for n in names]


def _simulation_figures(validation: studies.Validation, results, filters, out: Path,
                        dpi: int) -> list[tuple]:
    decay = validation.decay
    figs = [("validation_decay.png", decay_figure(decay), "decay of a vertical perturbation",
             f"A 5 mm height perturbation of the fixed point, per period: the 6-DoF "
             f"simulation, the 1-DoF return map's iterates (largest difference "
             f"{decay.map_error:.1e}) and the linear prediction; right: the decay against "
             f"ρ^k (ρ = {decay.spectral_radius:.4f}, fitted on the slowest mode "
             f"{decay.fitted_rate:.4f}).")]
    for result in results:
        name = result.scenario.name
        files = save_simulation(result, out / layout.SIMULATIONS_DIR / name, dpi=dpi)
        for fname, caption in files.items():
            if fname.endswith(".png") and fname != "observer_error.png":
                figs.append((f"{layout.SIMULATIONS_DIR}/{name}/{fname}", None,
                             f"{name} {fname[:-4]}", f"{name}: {caption}"))
    figs.append(("observer_error.png", observer_error_figure(results), "observer error",
                 "Force-only observer: distance between its estimate and the ball in every "
                 "scenario; 5 mm dotted."))
    figs.append(("observer_filters.png", bode_figure(filters), "observer filters",
                 "Bode plots of the PT2 on the wrench and the PT3 on the estimate, continuous "
                 "and discretised (Tustin, pre-warped) at the control rate, from python-control."))
    return figs


def _closed_loop_figures(study: studies.ClosedLoopStudy, params: ParameterSet) -> list[tuple]:
    v = params.verdict
    noise = study.noise
    levels = ", ".join(f"{n:g}" for n in noise["noise"].values)
    kappa = params.observer.model_uncertainty
    return [
        ("closed_loop_noise.png",
         noise_figure(noise, {"observer": v.observer_tolerance, "lateral": v.lateral_tolerance}),
         "verdict against the sensor noise",
         f"regulation (10 s) against the force noise σ_F = {levels} N per axis (torque noise "
         f"in proportion), {noise.sizes['seed']} noise seed(s) a point, for the Kalman-weighted "
         f"observer and the paper's sliding-mode observer. Top: the observer error after the "
         f"first cycle; bottom: the lateral error over the last {v.judged_cycles} cycles (for "
         f"a lost run, until it was lost). Markers: the worst verdict over the seeds, which "
         f"never improves as the noise grows. Dotted: the verdict's tolerances."),
        ("closed_loop_mismatch.png", mismatch_figure(study.mismatch, v.observer_tolerance),
         "observer against an unknown plant",
         f"The plant's ball mass and floor damping differ from the observer's model by the "
         f"factor on the x-axis (the observer keeps the nominal values). The Kalman-weighted "
         f"observer widens its gains by the model uncertainty κ = {kappa:g}; the sliding-mode "
         f"observer's fixed gains trust the model. A floor that differs is unobservable "
         f"between the floor bounce and the next hand contact (no force is measured there): "
         f"the vertical estimate errs by centimetres, while the lateral control, which uses the "
         f"horizontal estimate, keeps the ball within a millimetre (table below)."),
        ("closed_loop_tracking.png", tracking_figure(study.tracking, v.tracking_tolerance),
         "tracking with and without the feed-forward",
         "The paper's tracking task (paper Fig. 15): the set-point turns by 45° and moves out by "
         "7 cm at once along a 4 s and a 2 s smoothstep ramp. With the PID laws alone the ball "
         "chases the set-point; the feed-forward tilts the hand for the set-point's own velocity "
         f"(k_ff = {params.lateral.tilt_per_speed:g} rad·s/m). On the 2 s ramp the needed "
         f"lateral speed asks for more tilt than θ_max = {params.lateral.max_tilt:g} rad, and "
         f"the ball falls behind either way."),
    ]


def _robot_figures(study: studies.FullRobotStudy, out: Path, dpi: int) -> list[tuple]:
    """The full robot's figures: its runs (Fig. 13-15 with the arm), the
    poles of its impedance loop and the stroke it follows."""
    figs = []
    runs = [(r, "arm", "arm's task") for r in study.scenarios]
    runs += [(r, "arm_paper", "the paper's setting, no task file") for r in study.paper_runs]
    for result, prefix, setting in runs:
        name = f"{prefix}_{result.scenario.name}"
        files = save_simulation(result, out / layout.SIMULATIONS_DIR / name, dpi=dpi,
                                animation=False)
        for fname, caption in files.items():
            if fname.endswith(".png") and fname != "observer_error.png":
                figs.append((f"{layout.SIMULATIONS_DIR}/{name}/{fname}", None,
                             f"LWR 4 {result.scenario.name} {fname[:-4]} ({setting})",
                             f"{result.scenario.name} on the LWR 4 ({setting}, "
                             f"{result.status}): {caption}"))
    worst = max(p["magnitude"] for p in study.poles)
    figs.append(("robot_poles.png", poles_figure(study.poles), "poles of the impedance loop",
                 f"The arm under its impedance controller, linearised at the regulation pose "
                 f"at rest (python-control, discrete at the control rate): damping ratio "
                 f"against natural frequency of every pole (pairs once), coloured by |z|; "
                 f"every |z| < 1 (largest {worst:.4f}). The elastic joints' modes (link side, "
                 f"motors held) span {study.joint_modes.min():.0f}–"
                 f"{study.joint_modes.max():.0f} rad/s."))
    limit = study.params.robot.hand_acceleration_limit
    figs.append(("robot_stroke.png", stroke_figure(study.stroke, limit),
                 "the stroke the arm follows",
                 f"The LWR 4 without the ball on a vertical sine stroke of period "
                 f"{study.params.trajectory.period:g} s, against its peak acceleration A·ω²: "
                 f"top, the hand's largest position and height errors over the last of three "
                 f"cycles; bottom, the largest motor torques over their limits (the three "
                 f"most loaded joints) and the share of ticks with a joint at its limit. "
                 f"Dashed: the {limit:g} m/s² the optimiser assumes."))
    return figs


def _finger_figure(study: FingerReadingStudy) -> tuple:
    models = ", ".join(study.models)
    return (FINGER_FIGURE, finger_reading_figure(study),
            "peak finger force and contact time of one, two and three finger beams",
            f"The finger reading: n_f beams of width b = 30 mm, h = 1 mm in parallel "
            f"(hand.fingers), K_H = n_f·3·E·I_y/l³, each on the models that ran ({models}; "
            f"6-DoF: regulation, {study.duration:g} s, means over the last five cycles; the "
            f"arm on its task, sim/robot/lwr_task.toml). Left: peak finger force, dashed the "
            f"paper's ≈ {study.paper_peak_force:g} N on the full robot (paper Fig. 14); right: "
            f"finger contact time per cycle. Hatched: a run that did not dribble.")


# --- entry point ----------------------------------------------------------

def build_report(params: ParameterSet, out_dir, preset: ReportPreset = FULL_PRESET,
                 progress=None) -> Path:
    """Run every study and write the full report into a directory.

    Parameters
    ----------
    params : ParameterSet
        The resolved parameter set.
    out_dir : str or os.PathLike
        Output directory, created if missing; existing report files are
        overwritten.
    preset : ReportPreset, optional
        The grids and settings (:mod:`analysis.report_preset`): the full
        report by default; :data:`~analysis.report_preset.QUICK_PRESET` for
        CI has coarse grids for the region maps (9×7), the bifurcation
        diagram (14 values), the stiffness study (3 stiffnesses, 7×6 maps),
        the comparison's basins and robustness and the closed-loop and
        stroke sweeps, figures at 100 instead of 200 dpi. The nominal orbit,
        its metrics and the tables are the same under every preset.
    progress : callable, optional
        Called with one line as each stage starts (and for each row of the
        comparison), with the time since the build began.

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
    started = _time.perf_counter()

    def say(stage: str) -> None:
        if progress is not None:
            minutes, seconds = divmod(int(_time.perf_counter() - started), 60)
            progress(f"[{minutes:2d}:{seconds:02d}] {stage}")

    generated = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    dpi = preset.dpi

    say("the nominal orbit")
    nominal = studies.nominal_orbit(params)
    say("region maps")
    maps = studies.region_maps(params, preset, work_dir=out / layout.SWEEPS_DIR)
    say("the bifurcation diagram")
    diagram = studies.bifurcation(params, preset)
    say("the hand-stiffness study")
    stiffness = studies.stiffness(params, preset)
    captions = []
    for name, fig, alt, caption in (_orbit_figures(nominal) + _region_figures(maps)
                                    + [_bifurcation_figure(diagram)]
                                    + _stiffness_figures(stiffness)):
        figures.save_figure(fig, out / name, dpi=dpi)
        captions.append((name, alt, caption))

    say("the comparison of the optima")
    comparison = studies.comparison(params, out / layout.OPTIMA_DIR, preset,
                                    progress=lambda row: say(f"  comparison: {row}"))
    captions += [(name, alt, caption) for name, _, alt, caption
                 in _comparison_figures(comparison, params, out, stiffness, dpi)]
    compare_table = tables.comparison_table(comparison.rows + comparison.codesign_rows)
    recovery_table = (tables.RECOVERY_HEADER,
                      tables.recovery_rows(comparison.rows + comparison.codesign_rows))
    tables.write_csv(out / layout.RECOVERY_TABLE, *recovery_table)

    optimum = out / layout.OPTIMA_DIR / layout.VALIDATED_OPTIMUM
    say("the 1-DoF orbit on the 6-DoF layer")
    validation = studies.validation(params, optimum if optimum.exists() else None,
                                    orbit=nominal.orbit)
    say("the scenarios")
    results = studies.scenarios(params, orbit=nominal.orbit)
    for name, fig, alt, caption in _simulation_figures(validation, results,
                                                       studies.observer_filters(params),
                                                       out, dpi):
        if fig is not None:
            figures.save_figure(fig, out / name, dpi=dpi)
        captions.append((name, alt, caption))

    say("the full robot")
    robot = studies.full_robot(params, comparison.rows + comparison.codesign_rows, preset)
    for name, fig, alt, caption in _robot_figures(robot, out, dpi):
        if fig is not None:
            figures.save_figure(fig, out / name, dpi=dpi)
        captions.append((name, alt, caption))
    robot_tables = ((tables.COLUMNS_HEADER, tables.column_rows(robot.columns)),
                    (tables.POLES_HEADER, tables.pole_rows(robot.poles)),
                    (tables.STROKE_HEADER, tables.stroke_rows(robot.stroke)),
                    (tables.ARM_TRAJECTORY_HEADER, tables.arm_trajectory_rows(robot.trajectories)),
                    (tables.ARM_ROBUSTNESS_HEADER, tables.arm_robustness_rows(robot.robustness)),
                    (tables.POSTURE_HEADER, tables.posture_rows(robot.postures)))
    robot_files = (layout.ROBOT_COLUMNS_TABLE, layout.ROBOT_POLES_TABLE, layout.ROBOT_STROKE_TABLE,
                   layout.ROBOT_TRAJECTORIES_TABLE, layout.ROBOT_ROBUSTNESS_TABLE,
                   layout.ROBOT_POSTURE_TABLE)
    for path, (header, rows) in zip(robot_files, robot_tables):
        tables.write_csv(out / path, header, rows)
    # The arm's assumed values at the ends of their ranges: on the arm's task,
    # and at the paper's setting (the report's own parameters), which the arm
    # plays at the edge of its ratings.
    say("the arm's assumed values at the ends of their ranges")
    assumption_settings = []
    for setting, sweep_params, orbit, file_name in (
            ("on the arm's task", robot.params, robot.columns["orbit"],
             tables.ARM_ASSUMPTIONS_TABLE),
            ("at the paper's setting (the report's own parameters, no task file)", params,
             nominal.orbit, tables.ARM_ASSUMPTIONS_PAPER_TABLE)):
        table = (tables.ARM_ASSUMPTIONS_HEADER, tables.arm_assumption_rows(
            assumption_sweep(sweep_params, duration=preset.assumption_duration, orbit=orbit)))
        tables.write_csv(out / file_name, *table)
        assumption_settings.append((table, preset.assumption_duration, setting, file_name))

    say("the finger reading")
    fingers = finger_reading_study(params, preset)
    name, fig, alt, caption = _finger_figure(fingers)
    figures.save_figure(fig, out / name, dpi=dpi)
    captions.append((name, alt, caption))
    finger_table = fingers.table()
    tables.write_csv(out / FINGER_TABLE, *finger_table)

    say("the closed loop under noise and model error")
    closed = studies.closed_loop(params, preset)
    for name, fig, alt, caption in _closed_loop_figures(closed, params):
        figures.save_figure(fig, out / name, dpi=dpi)
        captions.append((name, alt, caption))
    closed_tables = ((tables.NOISE_HEADER, tables.noise_rows(closed.noise)),
                     (tables.MISMATCH_HEADER, tables.mismatch_rows(closed.cases)),
                     (tables.TRACKING_HEADER, tables.tracking_rows(closed.tracking)))
    for path, (header, rows) in zip((layout.NOISE_TABLE, layout.MISMATCH_TABLE,
                                     layout.TRACKING_TABLE), closed_tables):
        tables.write_csv(out / path, header, rows)

    say("tables, data and the page")
    validation_rows = tables.validation_rows(validation)
    simulation_rows = tables.simulation_rows(results)
    tables.write_csv(out / layout.VALIDATION_TABLE, tables.VALIDATION_HEADER, validation_rows)
    tables.write_csv(out / layout.SIMULATION_TABLE, tables.SIMULATION_HEADER, simulation_rows)
    tables.write_csv(out / layout.COMPARISON_TABLE, *compare_table)
    (out / layout.COMPARISON_DATA).write_text(
        json.dumps(tables.finite(comparison.to_json()), indent=2, allow_nan=False) + "\n",
        encoding="utf-8")
    data_files = [layout.ORBIT_DATA, layout.COMPARISON_DATA]
    for name, ds in ([(f"{m.name}.nc", m.dataset) for m in maps]
                     + [("bifurcation.nc", diagram.dataset), ("stiffness_study.nc", stiffness),
                        (layout.NOISE_DATA, closed.noise)]
                     + [(f"mismatch_{key.replace('.', '_')}.nc", ds)
                        for key, ds in closed.mismatch.items()]):
        ds.to_netcdf(out / name, engine="scipy")
        data_files.append(name)
    tables.write_csv(out / layout.METRICS_TABLE, tables.METRIC_HEADER[:3],
                     [row[:3] for row in tables.metric_rows(nominal.orbit)])
    tables.write_csv(out / layout.PARAMETER_TABLE, tables.PARAMETER_HEADER,
                     tables.parameter_rows(params))
    (out / layout.ORBIT_DATA).write_text(
        json.dumps(tables.finite(nominal.orbit.to_json(params)), indent=2, allow_nan=False) + "\n",
        encoding="utf-8")

    manifest = {"figures": [c[0] for c in captions],
                "tables": [layout.METRICS_TABLE, layout.PARAMETER_TABLE, layout.COMPARISON_TABLE,
                           layout.VALIDATION_TABLE, layout.SIMULATION_TABLE, layout.NOISE_TABLE,
                           layout.RECOVERY_TABLE,
                           layout.MISMATCH_TABLE, layout.TRACKING_TABLE, *robot_files,
                           tables.ARM_ASSUMPTIONS_TABLE, tables.ARM_ASSUMPTIONS_PAPER_TABLE,
                           FINGER_TABLE],
                "data": data_files, "index": layout.INDEX}
    (out / layout.MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    # The page last: its presence means that everything it links to exists.
    index = out / layout.INDEX
    index.write_text(render_index(nominal, captions, generated, preset, compare_table,
                                  ((tables.VALIDATION_HEADER, validation_rows),
                                   (tables.SIMULATION_HEADER, simulation_rows)),
                                  closed_tables, recovery_table, (robot, robot_tables),
                                  assumption_settings,
                                  (fingers, finger_table, FINGER_TABLE)),
                     encoding="utf-8")
    return index
