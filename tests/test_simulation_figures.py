"""The figures of ``dribble simulate`` read as the paper's Fig. 12–15: every
panel says what it shows and in which unit, legends and tick labels hide
nothing, the top view is to scale, the forces are those on the hand over a
few cycles, and the tracking GIF is large enough, explained and shows the
contacts.

Short runs (2 s, tracking 4 s), each simulated once per module.
"""

from __future__ import annotations


import numpy as np
import pytest
from matplotlib.figure import Figure

from analysis.validation import orbit_start
from reports import animation, canvas, run_log, run_plots
from reports.simulation_figures import SIMULATION_FIGURES, run_figures, save_simulation
from sim import default_parameters
from sim.scenarios import simulate
from tests.figure_checks import check_readable, legends

DURATIONS = {"regulation": 2.0, "planar": 2.0, "tracking": 4.0}


@pytest.fixture(scope="module")
def runs():
    params = default_parameters()
    start = orbit_start(params)
    return {name: simulate(params, name, start, duration=duration, progress=False)
            for name, duration in DURATIONS.items()}


@pytest.fixture(scope="module")
def figures(runs):
    """{(scenario, file name): drawn figure} of every scenario."""
    out = {}
    for name, result in runs.items():
        for file, fig in run_figures(result).items():
            fig.canvas.draw()
            out[name, file] = fig
    return out


@pytest.mark.parametrize("scenario", list(DURATIONS))
def test_every_figure_is_labelled_with_units_and_hides_nothing(figures, scenario):
    names = [file for name, file in figures if name == scenario]
    # arm.png is the full robot's (tests/test_full_robot.py).
    assert set(names) == set(SIMULATION_FIGURES) - {"arm.png"}
    for file in names:
        check_readable(figures[scenario, file], f"{scenario}/{file}")


@pytest.mark.parametrize("scenario", list(DURATIONS))
def test_the_top_view_is_to_scale_and_not_a_sliver(figures, scenario):
    fig = figures[scenario, "lateral.png"]
    (top,) = [ax for ax in fig.axes if ax.get_xlabel() == "x [m]"]
    assert top.get_aspect() == 1.0
    box = top.get_window_extent()
    assert 0.5 < box.width / box.height < 2.0
    # The axis limits hold the whole path of the ball.
    ball = [line for line in top.get_lines() if line.get_label() == "ball"][0]
    x, y = ball.get_xdata(), ball.get_ydata()
    (x0, x1), (y0, y1) = top.get_xlim(), top.get_ylim()
    assert x0 < x.min() and x.max() < x1 and y0 < y.min() and y.max() < y1


@pytest.mark.parametrize("scenario", list(DURATIONS))
def test_the_forces_are_on_the_hand_over_two_to_three_cycles(runs, figures, scenario):
    result = runs[scenario]
    window = run_log.contact_window(result)
    assert 2.0 <= (window[1] - window[0]) / result.period <= 3.0
    fig = figures[scenario, "forces.png"]
    normal = [ax for ax in fig.axes if ax.get_ylabel().startswith("fingers on the hand,\nnormal")]
    assert normal and normal[0].get_xlim() == pytest.approx(window)
    (line,) = [line for line in normal[0].get_lines() if line.get_label() == "F_z"]
    t, force = line.get_xdata(), line.get_ydata()
    mode = np.interp(t, result.log.time, result.log["mode"][:, 0])
    in_hand = np.isin(mode, (2, 3))
    assert in_hand.any()
    # The ball pushes the hand up, along the plane normal: a positive force.
    assert force[in_hand].max() > 10.0 and force[in_hand].min() > -0.5
    # The window holds whole finger and floor contacts, each zoomed on.
    titles = " ".join(ax.get_title() for ax in fig.axes)
    assert "finger contact at" in titles and "floor contact at" in titles


def test_a_given_window_sets_the_detail_of_the_time_series_and_the_forces(runs):
    result = runs["regulation"]
    fig = run_plots.time_series_figure(result, window=(0.5, 1.1))
    assert fig.axes[0].get_xlim() == pytest.approx((0.5, 1.1))
    assert fig.axes[-1].get_xlim() == pytest.approx((0.0, result.duration))
    fig = run_plots.forces_figure(result, window=(0.3, 1.2))
    assert fig.axes[0].get_xlim() == pytest.approx((0.3, 1.2))


def test_the_time_series_shows_the_ball_touching_the_fingers(runs):
    """In a finger contact the ball's top (z + r) is at the finger plane,
    give or take the fingers' bending; in flight it is below. The bending is
    at most the run's peak finger force over K_H at the finger middle
    (l = 0.12 m, where the ball is held): 26.0 N / 911 N/m = 28.5 mm with the
    default one-beam hand (43.4 N / 2734 N/m = 15.9 mm with three beams, when
    the bound was a fixed 2 cm); the largest gap drawn is 23.9 mm (13.2 mm)."""
    result = runs["regulation"]
    fig = run_plots.time_series_figure(result)
    z_axes = fig.axes[2]
    assert z_axes.get_ylabel() == "z [m]" and z_axes.get_ylim()[0] < 0.0
    lines = {line.get_color(): line for line in z_axes.get_lines()}
    plane = lines[canvas.HAND_COLOUR].get_ydata()
    top = [line for line in z_axes.get_lines()
           if line.get_color() == canvas.BALL_COLOUR][0].get_ydata()
    t = lines[canvas.HAND_COLOUR].get_xdata()
    mode = np.interp(t, result.log.time, result.log["mode"][:, 0])
    gap = top - plane
    bending = (np.linalg.norm(result.log["hand_force"], axis=1).max()
               / default_parameters().hand.stiffness)
    assert np.abs(gap[mode >= 2]).max() < bending
    assert gap[mode == 0].max() < 0.0


def test_the_animation_frames_are_explained(runs):
    result = runs["tracking"]
    fig, update = animation.animation_figure(result)
    assert fig.get_size_inches()[0] * fig.dpi >= 900
    for k in (0, result.log.time.size // 2, result.log.time.size - 1):
        moved = update(k)
        fig.canvas.draw()
        check_readable(fig, f"animation frame at row {k}")
        (label,) = [a for a in moved if hasattr(a, "get_text")]
        assert f"t = {result.log.time[k]:5.2f} s" in label.get_text()
    labels = " ".join(t.get_text() for legend in legends(fig) for t in legend.get_texts())
    for thing in ("ball", "fingers", "set-point", "base axis", "floor"):
        assert thing in labels
    side = [ax for ax in fig.axes if ax.get_ylabel() == "z [m]"][0]
    assert side.get_ylim()[0] < 0.0  # the floor is inside the axes, not on their edge


def test_the_animation_shows_every_finger_contact(runs):
    result = runs["tracking"]
    rows = animation.frame_rows(result, 0.08)
    shown = result.log.time[rows]
    for start, end in run_log.contact_intervals(result, run_log.FINGER_CONTACT):
        assert np.any((shown >= start) & (shown <= end)), (start, end)


@pytest.mark.slow
def test_save_simulation_writes_the_figures_and_a_large_gif(runs, tmp_path):
    from PIL import Image

    files = save_simulation(runs["tracking"], tmp_path, dpi=100)
    assert set(files) == {*SIMULATION_FIGURES, "timeseries.nc", "tracking.gif"} - {"arm.png"}
    for name in files:
        assert (tmp_path / name).stat().st_size > 0
    with Image.open(tmp_path / "tracking.gif") as gif:
        assert gif.width >= 900 and gif.height >= 450
        # 12 fps play as 12.5 fps (80 ms) at real time: ~12.5 frames per second run.
        assert gif.n_frames == pytest.approx(12.5 * DURATIONS["tracking"], abs=3)
        assert gif.info["duration"] == 80
    with Image.open(tmp_path / "time_series.png") as png:
        assert png.width >= 1000
    files = save_simulation(runs["regulation"], tmp_path / "regulation", animation=False)
    assert "tracking.gif" not in files and "lateral.png" in files


def test_figures_use_no_pyplot_state():
    from reports import decay_plots, filter_plots, robot_plots

    for module in (run_plots, animation, filter_plots, decay_plots, robot_plots, canvas):
        assert not hasattr(module, "plt"), module.__name__
    fig = run_plots.observer_error_figure([])
    assert isinstance(fig, Figure) and fig.canvas is not None
