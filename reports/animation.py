"""The animation of a closed-loop run: a GIF of the top view and the side
view of the ball, the fingers and the set-point.

:func:`animation_figure` draws the figure and returns the function that
moves it to a log row; :func:`animate` writes the frames as a GIF (the
static parts drawn once, each frame redrawing only the moving artists).
What it reads from the log is :mod:`reports.run_log`'s. Lengths in metres.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from matplotlib.ticker import MaxNLocator

from controllers.lateral import radial_direction
from reports.canvas import (AXES_TITLE, FINGER_COLOUR, HAND_COLOUR, equal_axes, fixed_grid,
                            new_figure, top_view_limits)
from reports.run_log import (FINGER_CONTACT, FLOOR_CONTACT, contact_intervals, hand_points,
                             setpoint_xy)

__all__ = ["animation_figure", "frame_rows", "animate"]


def animation_figure(result, dpi: int = 100):
    """The figure of :func:`animate` and the function that moves it to a log row.

    Left: the top view x, y [m] with the base axis, the set-point's path, the
    ball (a disc of radius r), the fingers (clamp to tip) and the set-point;
    right: the side view in the vertical plane through the base axis at the
    set-point's azimuth φ_B,des, radial distance and z [m], with the floor
    (z < 0 grey). A legend below explains the symbols; a label gives the
    time and the set-point.

    Parameters
    ----------
    result : SimulationResult
        The run: its log (``ball_state``, ``hand_coordinates``), set-points
        and parameters (ball radius, finger length, plane offset δ1).
    dpi : int
        Resolution of the frames [dots per inch].

    Returns
    -------
    (matplotlib.figure.Figure, callable)
        The figure, and ``update(k)`` that moves its moving artists to log
        row ``k`` and returns them (for drawing them alone, blitting).
    """
    log = result.log
    t = log.time
    ball = log["ball_state"][:, 0:3]
    hand = hand_points(result)
    sp = result.setpoints
    target = setpoint_xy(result)
    r = result.params.ball.radius
    fig = new_figure((10.0, 5.0), layout=None)
    fig.set_dpi(dpi)
    grid = fixed_grid(fig, 1, 2, margins=(0.7, 0.2, 0.95, 0.6), gaps=(0.8, 0.0),
                      width_ratios=(1.0, 0.8))
    top, side = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    # Top view: everything the run visits, and the base axis.
    points = np.vstack([ball[:, 0:2], hand.clamp[:, 0:2], hand.tip[:, 0:2], target, [[0, 0]]])
    xlim, ylim = top_view_limits(points, pad=r + 0.03, min_span=0.3)
    equal_axes(top, xlim, ylim)
    top.plot(target[:, 0], target[:, 1], color="0.55", lw=1.0, ls=":")
    top.plot(0, 0, "k+", ms=12, mew=1.5)
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_title("top view", **AXES_TITLE)
    # Side view: distances along the set-point's radial direction.
    radial = radial_direction(sp[:, 1])
    along = lambda p: np.einsum("ij,ij->i", p[:, 0:2], radial)  # noqa: E731
    rad = np.concatenate([along(ball) - r, along(ball) + r, along(hand.clamp), along(hand.tip)])
    z_top = float(max(hand.clamp[:, 2].max(), hand.tip[:, 2].max(), ball[:, 2].max() + r))
    equal_axes(side, (float(rad.min()) - 0.05, float(rad.max()) + 0.05), (-0.08, z_top + 0.06))
    side.axhspan(-1.0, 0.0, color="0.85", lw=0)
    side.axhline(0.0, color="0.3", lw=1.2)
    side.set_xlabel("radial distance from the base axis [m]")
    side.set_ylabel("z [m]")
    side.set_title("side view, in the plane of φ_B,des", **AXES_TITLE)
    for ax in (top, side):
        ax.grid(alpha=0.3)
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.yaxis.set_major_locator(MaxNLocator(5))
    ball_top = Circle((0, 0), r, color=HAND_COLOUR, alpha=0.9)
    ball_side = Circle((0, 0), r, color=HAND_COLOUR, alpha=0.9)
    top.add_patch(ball_top)
    side.add_patch(ball_side)
    (fingers_top,) = top.plot([], [], color=FINGER_COLOUR, lw=5, solid_capstyle="butt")
    (fingers_side,) = side.plot([], [], color=FINGER_COLOUR, lw=3, solid_capstyle="butt")
    (target_top,) = top.plot([], [], "x", color="k", ms=9, mew=2)
    (target_side,) = side.plot([], [], "x", color="k", ms=9, mew=2)
    label = top.text(0.03, 0.03, "", transform=top.transAxes, fontsize=9, va="bottom",
                     family="monospace", bbox=dict(fc="white", ec="0.7", alpha=0.9))
    handles = [Line2D([], [], marker="o", ls="", color=HAND_COLOUR, ms=10, label="ball"),
               Line2D([], [], color=FINGER_COLOUR, lw=4, label="fingers (clamp to tip)"),
               Line2D([], [], marker="x", ls="", color="k", ms=8, mew=2,
                      label="set-point (d_B,des, φ_B,des)"),
               Line2D([], [], color="0.55", ls=":", label="set-point path"),
               Line2D([], [], marker="+", ls="", color="k", ms=10, mew=1.5, label="base axis"),
               Patch(color="0.85", label="floor (z < 0)")]
    fig.legend(handles=handles, loc="lower center", ncol=6, fontsize=8,
               bbox_to_anchor=(0.5, 0.01))
    fig.suptitle(f"{result.scenario.name}: the ball, the fingers and the set-point",
                 fontsize=11)

    def update(k):
        ball_top.center = (ball[k, 0], ball[k, 1])
        fingers_top.set_data([hand.clamp[k, 0], hand.tip[k, 0]],
                             [hand.clamp[k, 1], hand.tip[k, 1]])
        target_top.set_data([target[k, 0]], [target[k, 1]])
        u = radial[k]
        ball_side.center = (float(ball[k, 0:2] @ u), ball[k, 2])
        fingers_side.set_data([hand.clamp[k, 0:2] @ u, hand.tip[k, 0:2] @ u],
                              [hand.clamp[k, 2], hand.tip[k, 2]])
        target_side.set_data([sp[k, 0]], [0.0])
        label.set_text(f"t = {t[k]:5.2f} s\nd_B,des = {sp[k, 0]:.3f} m\n"
                       f"φ_B,des = {math.degrees(sp[k, 1]):5.1f}°")
        return ball_top, ball_side, fingers_top, fingers_side, target_top, target_side, label

    return fig, update


def frame_rows(result, step: float) -> np.ndarray:
    """Log rows of the frames: one every ``step`` [s], the nearest moved onto
    the middle of each finger and floor contact.

    A frame step that divides the period (0.08 s of 0.4 s) would show the
    same phases every cycle and could miss every ~25 ms contact.

    Parameters
    ----------
    result : SimulationResult
        The run (its log times and contact events).
    step : float
        Run time between frames [s].
    """
    t = result.log.time
    times = np.arange(0.0, t[-1], step)
    contacts = contact_intervals(result, FINGER_CONTACT) + contact_intervals(result, FLOOR_CONTACT)
    for a, b in contacts:
        j = int(round(0.5 * (a + b) / step))
        if j < times.size:
            times[j] = 0.5 * (a + b)
    return np.unique(np.searchsorted(t, np.sort(times)).clip(0, t.size - 1))


def animate(result, path, fps: int = 12, speed: float = 1.0, dpi: int = 100) -> str:
    """A GIF of a run (:func:`animation_figure`): top view and side view of
    the ball, the fingers and the set-point, at ``speed`` times real time.

    The static parts are drawn once; each frame redraws only the moving
    artists and is mapped onto one palette made from the first frame. A GIF
    counts frame delays in hundredths of a second, so the frames are 1/fps
    rounded to that apart (12 fps plays as 12.5 fps), the run time between
    them ``speed`` times that; the frame nearest each contact shows its middle.

    Parameters
    ----------
    result : SimulationResult
        The run: its log (``ball_state``, ``hand_coordinates``), set-points
        and parameters (ball radius, finger length, plane offset δ1).
    path : path
        The GIF file to write.
    fps : int
        Frames per second of the GIF [1/s].
    speed : float
        Playback speed, run time per real time [-].
    dpi : int
        Resolution of the frames [dots per inch].

    Returns
    -------
    str
        ``path``.
    """
    from PIL import Image

    delay = 10 * max(2, round(100 / fps))  # [ms]; browsers slow delays under 20 ms
    rows = frame_rows(result, speed * delay / 1000)
    fig, update = animation_figure(result, dpi=dpi)
    canvas = fig.canvas
    for artist in update(int(rows[0])):
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images, palette = [], None
    for k in rows:
        canvas.restore_region(background)
        for artist in update(int(k)):
            fig.draw_artist(artist)
        frame = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
        if palette is None:
            # One palette for all frames: 0.6 ms a frame, against 24 ms to quantize
            # each frame anew.
            palette = frame.quantize(colors=48, method=Image.Quantize.MEDIANCUT)
        images.append(frame.quantize(palette=palette, dither=Image.Dither.NONE))
    images[0].save(str(path), save_all=True, append_images=images[1:], duration=delay,
                   loop=0)
    return str(path)
