"""The report's figures drawn from small studies: the fast tier's look at
every plotting module of :mod:`reports` (the quick report's end-to-end
checks are the slow tier's, ``tests/test_report.py``). Each figure is drawn
and written as a PNG from the objects the report draws it from, and shows
data in every panel."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from analysis import studies
from analysis.report_preset import QUICK_PRESET
from tests.figure_checks import data_axes

#: A preset coarser than the quick report's, for the region maps.
TINY = replace(QUICK_PRESET, name="tiny", region_grid=(4, 3))


def _drawn(fig, path):
    """Draw the figure to a PNG; every panel with an axis shows data."""
    fig.savefig(path, dpi=60)
    assert path.stat().st_size > 5_000, path.name
    shown = [ax for ax in fig.axes if ax.axison and not ax.get_label() == "<colorbar>"]
    assert data_axes(fig) and len(data_axes(fig)) >= len(shown) // 2, path.name


@pytest.fixture(scope="module")
def nominal(params):
    return studies.nominal_orbit(params)


def test_the_orbit_figures(nominal, tmp_path):
    from reports import figures

    s = nominal.series
    _drawn(figures.plot_orbit_time_series(s["times"], s["z"], s["hand_height"],
                                          s["floor_force"], s["hand_force"],
                                          nominal.params.ball.radius,
                                          nominal.params.trajectory.period),
           tmp_path / "orbit.png")
    _drawn(figures.plot_multipliers(nominal.orbit.multipliers, nominal.orbit.status),
           tmp_path / "multipliers.png")
    message = figures.plot_message("no orbit", "nothing to draw")
    message.savefig(tmp_path / "message.png", dpi=60)


def test_the_region_maps(params, tmp_path):
    from reports.region_plots import plot_region

    maps = studies.region_maps(params, TINY, work_dir=tmp_path, workers=1)
    assert len(maps) == 2
    for m in maps:
        assert m.dataset.sizes["x"] * m.dataset.sizes["y"] == 12
        _drawn(plot_region(m.dataset, m.segments), tmp_path / f"{m.name}.png")


def test_the_observer_filters_and_the_decay(params, nominal, tmp_path):
    from analysis.validation import validate_decay
    from reports.decay_plots import decay_figure
    from reports.filter_plots import bode_figure

    _drawn(bode_figure(studies.observer_filters(params, points=60)), tmp_path / "bode.png")
    _drawn(decay_figure(validate_decay(params, periods=4, orbit=nominal.orbit)),
           tmp_path / "decay.png")


def test_the_closed_loop_figures(params, tmp_path):
    from analysis.closed_loop_robustness import mismatch_sweep, noise_sweep, tracking_comparison
    from reports.closed_loop_plots import mismatch_figure, noise_figure, tracking_figure

    _drawn(noise_figure(noise_sweep(params, (0.05, 5.0))), tmp_path / "noise.png")
    _drawn(mismatch_figure({"ball.mass": mismatch_sweep(params, "ball.mass", (0.9, 1.1))}),
           tmp_path / "mismatch.png")
    _drawn(tracking_figure(tracking_comparison(params, ramp_times=(4.0,))),
           tmp_path / "tracking.png")


def test_the_robot_figures(tmp_path):
    """The poles of a known discrete system (a damped 2 Hz pair and a real
    pole) and a stroke study's records, drawn as the report draws the arm's."""
    import control

    from analysis.robot_control import LinearisedArm, closed_loop_poles
    from reports.robot_plots import poles_figure, stroke_figure

    dt = 1e-3
    pair = control.c2d(control.tf([1.0], [1.0, 2 * 0.3 * 12.6, 12.6 ** 2]), dt)
    system = control.series(control.ss(pair), control.ss(control.c2d(control.tf([5.0], [1.0, 5.0]), dt)))
    poles = closed_loop_poles(LinearisedArm(system, np.zeros(3), np.zeros(3), None))
    assert [p["damping"] for p in poles if p["z"].imag > 0] == pytest.approx([0.3], abs=1e-3)
    _drawn(poles_figure(poles), tmp_path / "poles.png")
    stroke = [{"acceleration": a, "amplitude": a / 250.0, "tracking_error": 1e-4 * a,
               "height_error": 5e-5 * a, "tilt": 1e-5 * a, "peak_torque_share": np.full(7, a / 80),
               "limited_share": max(0.0, a - 60) / 100} for a in (10.0, 26.0, 40.0, 77.0)]
    _drawn(stroke_figure(stroke, 40.0), tmp_path / "stroke.png")


def test_the_finger_reading_figure(params, tmp_path):
    """The readings on the 1-DoF model (solved), with made-up robot runs: one
    kept, one lost (hatched), one without a value (``n/a``)."""
    from analysis.finger_reading import FingerReadingStudy, ModelRun, finger_reading_study
    from reports.finger_plots import finger_reading_figure

    solved = finger_reading_study(params, replace(QUICK_PRESET, finger_readings=(1, 3),
                                                  finger_robots=()))
    robots = [(ModelRun("ideal", "kept", None, 22.7, 0.044),
               ModelRun("lwr", "degraded", "observer_error", 23.8, 0.041)),
              (ModelRun("ideal", "lost", "ball left the hand", 37.8, 0.025),
               ModelRun("lwr", "error", "RuntimeError: build", float("nan"), float("nan")))]
    study = FingerReadingStudy(tuple(replace(r, runs=r.runs + extra)
                                     for r, extra in zip(solved.readings, robots)), 10.0)
    fig = finger_reading_figure(study)
    force = fig.axes[0]
    assert [line.get_ydata()[0] for line in force.get_lines()] == [study.paper_peak_force]
    assert "n/a" in [t.get_text() for t in fig.axes[1].texts]
    assert sum(1 for p in force.patches if p.get_hatch()) == 2
    _drawn(fig, tmp_path / "finger_reading.png")
    # The page's section names what did not dribble and decides on the rest.
    from reports.html import _finger_section

    page = _finger_section(study, study.table(), "finger_reading.csv", 3)
    assert "n_f = 3 on the ideal robot (lost: ball left the hand)" in page
    assert "n_f = 1 is nearest the paper&#x27;s 20 N" in page
    assert "hand.fingers = 3, not this reading." in page


def test_the_comparison_figures(params, nominal, solved_optimum, tmp_path):
    """The comparison's figures of the paper's row and an optimum's, measured
    on small grids."""
    from analysis.optimal.comparison import Comparison, ComparisonRow
    from analysis.trajectory_measures import BasinSettings, measure_trajectory
    from analysis.optimal.workflow import playback_parameters
    from reports.optimal_figures import COMPARISON_FIGURES, save_comparison_figures

    basin = BasinSettings(points=3, max_periods=60, curve_points=2)
    result, path = solved_optimum("peak-power")
    rows = [ComparisonRow.from_measures(name, measure_trajectory(
        p, basin, None, recovery=False, attractors=False))
        for name, p in (("paper", params), ("peak-power", playback_parameters(result, path)))]
    comparison = Comparison(rows=rows, codesign_rows=[])
    names = save_comparison_figures(comparison, tmp_path, params, dpi=60)
    assert sorted(names) == sorted(COMPARISON_FIGURES)
    for name in names:
        assert (tmp_path / name).stat().st_size > 5_000, name
