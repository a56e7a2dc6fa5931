"""Figures of the closed-loop simulations (paper Fig. 12–15), the observer's
filters and the validation against the 1-DoF analysis.

Every function takes result objects (:class:`sim.results.SimulationResult`,
:class:`analysis.validation.DecayComparison`, the filters' frequency
responses) and returns a :class:`matplotlib.figure.Figure`; :func:`animate`
writes a GIF. Figures are made without :mod:`matplotlib.pyplot` (a
:class:`~matplotlib.figure.Figure` on its own Agg canvas), so that drawing
switches no backend and leaves no global figure state behind.

Symbols follow the paper: d_B and φ_B the ball's distance from the base axis
and its azimuth (φ_B = atan2(−x, y)), r the ball radius, the finger middle the
{EE} origin − δ1 along the hand's z plus Δ along its y (the fingers). Forces
are in the hand frame (x_H across the fingers, y_H along them, z_H the plane
normal, up) for the fingers and in the world frame for the floor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from matplotlib.ticker import LogLocator, MaxNLocator, NullFormatter

__all__ = ["time_series_figure", "lateral_figure", "forces_figure", "observer_error_figure",
           "arm_figure",
           "bode_figure", "decay_figure", "contact_window", "animation_figure", "animate"]

# Colours that stay apart for colour-blind readers (Okabe–Ito).
_BALL = "#0072B2"
_HAND = "#D55E00"
_FLOOR = "#009E73"
_ESTIMATE = "#CC79A7"
_SETPOINT = "k"
_FINGER_SHADE = "#E69F00"
_FLOOR_SHADE = "#56B4E9"
#: Detail column of :func:`time_series_figure`: this many cycles.
_DETAIL_CYCLES = 3
#: Axes titles: placed at the top (no tick labels there), not found by
#: measuring every tick label on each draw.
_TITLE = {"fontsize": 10, "y": 1.0}
#: Whole-run lines keep every this many log rows (and every contact row).
_THIN_STEP = 10


def _new_figure(size) -> Figure:
    """A figure on its own Agg canvas, without a layout engine: the grids of
    :func:`_grid` place the axes (a layout engine would draw every figure
    twice on saving, and drawing is most of the cost of a figure)."""
    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig


def _grid_kw(fig, nrows: int, ncols: int, margins, gaps) -> dict:
    """Gridspec keywords for fixed margins (left, right, bottom, top) and gaps
    (between columns, between rows) in inches.

    Fixed in inches, the room for tick labels, axis labels and the legends
    outside the axes does not change with the figure's size.
    """
    width, height = fig.get_size_inches()
    left, right, bottom, top = margins
    gap_w, gap_h = gaps
    # wspace and hspace are fractions of the mean axes width and height.
    mean_w = (width - left - right - gap_w * (ncols - 1)) / ncols
    mean_h = (height - bottom - top - gap_h * (nrows - 1)) / nrows
    return {"left": left / width, "right": 1 - right / width, "bottom": bottom / height,
            "top": 1 - top / height, "wspace": gap_w / mean_w, "hspace": gap_h / mean_h}


def _grid(fig, nrows: int, ncols: int, margins, gaps, **ratios):
    """A gridspec of the figure with fixed margins and gaps [in] (:func:`_grid_kw`)."""
    return fig.add_gridspec(nrows, ncols, **_grid_kw(fig, nrows, ncols, margins, gaps),
                            **ratios)


# --- geometry from the log --------------------------------------------------

@lru_cache(maxsize=1)
def _rotation_function():
    """:func:`controllers.hand_pose.euler_rotation` as a CasADi function of
    (ψ, θ1, θ2), R flattened column by column."""
    import casadi as ca

    from controllers.hand_pose import euler_rotation

    psi, th1, th2 = (ca.SX.sym(s) for s in ("psi", "theta1", "theta2"))
    return ca.Function("rotation", [psi, th1, th2],
                       [ca.reshape(euler_rotation(psi, th1, th2), 9, 1)])


def _rotations(angles: np.ndarray) -> np.ndarray:
    """(n, 3, 3) hand orientations R = Rz(ψ)·Rx(θ1)·Ry(θ2) of (n, 3) Euler angles.

    The CasADi function mapped over all rows at once: a call per row would
    cost ~0.1 s per 1000 rows.
    """
    n = angles.shape[0]
    flat = np.asarray(_rotation_function().map(n)(angles[:, 0], angles[:, 1], angles[:, 2]))
    # CasADi reshapes column-major: rows 0:3 are R's first column (hand x).
    return flat.T.reshape(n, 3, 3).transpose(0, 2, 1)


@dataclass
class _Hand:
    """The hand's points and axes per log row, world frame [m]."""

    axes: np.ndarray
    """(n, 3, 3): R's columns, hand x, y (along the fingers), z (plane normal)."""
    clamp: np.ndarray
    """(n, 3): the finger root, the {EE} origin − δ1 along hand z."""
    middle: np.ndarray
    """(n, 3): the finger middle, the clamp + Δ along hand y."""
    tip: np.ndarray
    """(n, 3): the finger tip, the clamp + the finger length along hand y."""


def _hand(result, rows=slice(None)) -> _Hand:
    h = result.params.hand
    coords = result.log["hand_coordinates"][rows]
    rot = _rotations(coords[:, 3:6])
    clamp = coords[:, 0:3] - h.plane_offset * rot[:, :, 2]
    return _Hand(rot, clamp, clamp + h.finger_middle_offset * rot[:, :, 1],
                 clamp + h.finger_length * rot[:, :, 1])


def _plane_height(hand: _Hand, xy: np.ndarray) -> np.ndarray:
    """Height of the (undeformed) finger plane above the points ``xy`` (n, 2)."""
    n = hand.axes[:, :, 2]
    off = xy - hand.clamp[:, 0:2]
    return hand.clamp[:, 2] - (n[:, 0] * off[:, 0] + n[:, 1] * off[:, 1]) / n[:, 2]


def _polar(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """d_B [m] and φ_B [rad] of points (n, 2 or more)."""
    return np.hypot(xy[:, 0], xy[:, 1]), np.arctan2(-xy[:, 0], xy[:, 1])


def _setpoint_xy(result) -> np.ndarray:
    sp = result.setpoints
    return np.column_stack([-sp[:, 0] * np.sin(sp[:, 1]), sp[:, 0] * np.cos(sp[:, 1])])


def _intervals(result, code: int) -> list[tuple[float, float]]:
    """(start, end) of each contact of a kind (1 floor, 2 fingers) [s]; a
    contact open at either end of the log is cut there."""
    t = result.log.time
    out, start = [], None
    for time, c in result.events:
        if c == code:
            start = time
        elif c == -code:
            out.append((t[0] if start is None else start, time))
            start = None
    if start is not None:
        out.append((start, t[-1]))
    return out


def _rows(t: np.ndarray, window) -> np.ndarray:
    """Row indices inside a time window, with one row beyond each end so the
    lines reach the axes' edges."""
    lo = max(int(np.searchsorted(t, window[0])) - 1, 0)
    hi = min(int(np.searchsorted(t, window[1], side="right")) + 1, t.size)
    return np.arange(lo, hi)


def _thin(result, step: int = _THIN_STEP) -> np.ndarray:
    """Row indices for whole-run lines: every ``step``-th row, every row in a
    contact and its neighbours (the corners of the bounce), and the last."""
    mode = result.log["mode"][:, 0]
    keep = np.zeros(mode.size, dtype=bool)
    keep[::step] = True
    contact = mode != 0
    keep |= contact | np.r_[contact[1:], False] | np.r_[False, contact[:-1]]
    keep[-1] = True
    return np.flatnonzero(keep)


def contact_window(result, cycles: int = 2) -> tuple[float, float]:
    """The time window of the last complete cycles, for the contact figures.

    From a little before the touchdown that starts the first of the last
    ``cycles`` complete cycles to a little after the touchdown that ends the
    last one, so that every floor and finger contact in it is whole.

    Parameters
    ----------
    result : SimulationResult
        The run: its events (floor touchdowns) and period.
    cycles : int
        How many complete cycles (touchdown to touchdown) to span [-].

    Returns
    -------
    (float, float)
        (start, end) [s]; the whole run when it has fewer complete cycles.
    """
    t = result.log.time
    spans = result.cycles()
    if len(spans) < cycles:
        return float(t[0]), float(t[-1])
    margin = 0.1 * result.period
    return (max(float(spans[-cycles][0]) - margin, float(t[0])),
            min(float(spans[-1][1]) + margin, float(t[-1])))


def _shade(ax, intervals, window, color):
    """Shade the contact intervals that overlap the window."""
    for a, b in intervals:
        if b >= window[0] and a <= window[1]:
            ax.axvspan(a, b, color=color, alpha=0.25, lw=0)


def _min_span(ax, span: float):
    """Widen the y limits to at least ``span`` about their middle (a constant
    signal is not blown up into its rounding noise)."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)


def _legend_right(ax, **kw):
    """The axes' legend outside it, to the right (in the grid's right margin)."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                     fontsize=8, **kw)


# --- time series (Fig. 12/13) -------------------------------------------------

def time_series_figure(result, window: tuple[float, float] | None = None):
    """Ball and hand over time: distance d_B, azimuth φ_B and height (Fig. 12/13).

    Two columns: a detail window (three cycles from the start, or from the
    start of the first set-point ramp, or ``window``) at the full 1 kHz log,
    and the whole run (thinned to every tenth row plus every contact row).
    Rows: d_B [m] of the ball, of the finger middle, of the observer's
    estimate (dashed) and, with lateral control, of the set-point (dotted);
    φ_B [deg] the same (not for the planar ball); z [m]: the ball from its
    bottom z − r to its top z + r (band), its centre, the estimate's centre,
    the undeformed finger plane above the ball and the floor z = 0. The ball
    touches the fingers where its top meets the plane (it rises above it
    while the fingers bend) and the floor where its bottom meets z = 0;
    finger and floor contacts are shaded in the detail.

    Parameters
    ----------
    result : SimulationResult
        The run: its log (``ball_state``, ``estimated_position``,
        ``hand_coordinates``), events, set-points, parameters and scenario.
    window : (float, float), optional
        (start, end) of the detail column [s]; by default three cycles from
        the start of the run or of its first set-point ramp.
    """
    log = result.log
    t = log.time
    r = result.params.ball.radius
    if window is None:
        # Where the transient is: the start, or the first set-point ramp's start.
        ramps = [ramp for ramp in result.scenario.ramps if ramp[0] < t[-1]]
        start = float(ramps[0][0]) if ramps else float(t[0])
        window = (start, min(start + _DETAIL_CYCLES * result.period, float(t[-1])))
    polar = not result.scenario.planar
    n_rows = 3 if polar else 2
    fig = _new_figure((12.0, 2.2 * n_rows + 0.9))
    grid = _grid(fig, n_rows, 2, margins=(0.75, 2.35, 0.5, 0.55), gaps=(0.75, 0.15),
                 width_ratios=(1.0, 1.6))
    columns = [(_rows(t, window), window, f"detail: t = {window[0]:.2f}–{window[1]:.2f} s"),
               (_thin(result), (float(t[0]), float(t[-1])), "whole run")]
    finger_contacts, floor_contacts = _intervals(result, 2), _intervals(result, 1)
    lateral = result.scenario.lateral
    hand = _hand(result)
    middle, plane = hand.middle, _plane_height(hand, log["ball_state"][:, 0:2])
    axes = np.empty((n_rows, 2), dtype=object)
    for col, (idx, span, title) in enumerate(columns):
        ball = log["ball_state"][idx, 0:3]
        est = log["estimated_position"][idx]
        tt = t[idx]
        for row in range(n_rows):
            axes[row, col] = ax = fig.add_subplot(grid[row, col],
                                                  sharex=axes[0, col] if row else None)
            ax.grid(alpha=0.3)
            ax.yaxis.set_major_locator(MaxNLocator(5))
            if row < n_rows - 1:
                ax.tick_params(labelbottom=False)
        # d_B and φ_B: the ball, the hand, the estimate, the set-point.
        d, phi = zip(*(_polar(p) for p in (ball, middle[idx], est)))
        quantities = [(axes[0, col], *d, result.setpoints[idx, 0], "d_B [m]", 0.02)]
        if polar:
            quantities.append((axes[1, col], *np.degrees(phi),
                               np.degrees(result.setpoints[idx, 1]), "φ_B [deg]", 2.0))
        for ax, ball_q, hand_q, est_q, sp_q, ylabel, span_y in quantities:
            ax.plot(tt, ball_q, color=_BALL, lw=1.4, label="ball", zorder=3)  # on top
            ax.plot(tt, hand_q, color=_HAND, lw=1.0, label="finger middle (hand)")
            ax.plot(tt, est_q, color=_ESTIMATE, lw=0.9, ls="--", label="observer estimate")
            if lateral:
                ax.plot(tt, sp_q, color=_SETPOINT, lw=1.0, ls=":", label="set-point")
            ax.set_ylabel(ylabel)
            _min_span(ax, span_y)
        # z: the ball as its extent z ± r, so that contacts are where it meets
        # the finger plane (top) or the floor (bottom).
        ax_z = axes[-1, col]
        z = ball[:, 2]
        ax_z.fill_between(tt, z - r, z + r, color=_BALL, alpha=0.2, lw=0)
        if col == 0:  # the edges where they can be told apart
            ax_z.plot(tt, z + r, color=_BALL, lw=0.8)
            ax_z.plot(tt, z - r, color=_BALL, lw=0.8)
        ax_z.plot(tt, z, color=_BALL, lw=1.0, ls=(0, (6, 2)))
        ax_z.plot(tt, est[:, 2], color=_ESTIMATE, lw=0.8, ls="--")
        ax_z.plot(tt, plane[idx], color=_HAND, lw=1.4)
        ax_z.axhspan(-1.0, 0.0, color="0.85", lw=0)
        ax_z.axhline(0.0, color="0.25", lw=1.2)
        if col == 0:
            for ax in axes[:, 0]:
                _shade(ax, finger_contacts, span, _FINGER_SHADE)
                _shade(ax, floor_contacts, span, _FLOOR_SHADE)
        ax_z.set_xlim(*span)
        ax_z.set_xlabel("time [s]")
        ax_z.set_ylabel("z [m]")
        axes[0, col].set_title(title, **_TITLE)
    for ax in axes[-1]:
        ax.set_ylim(-0.05, float(plane.max()) + 0.05)
    _legend_right(axes[0, 1])
    z_handles = [Patch(color=_BALL, alpha=0.35, label="ball, bottom to top (z ± r)"),
                 Line2D([], [], color=_BALL, lw=1.0, ls=(0, (6, 2)), label="ball centre"),
                 Line2D([], [], color=_ESTIMATE, lw=0.8, ls="--", label="observer estimate"),
                 Line2D([], [], color=_HAND, lw=1.4, label="finger plane above the ball"),
                 Line2D([], [], color="0.25", lw=1.2, label="floor (z = 0)"),
                 Patch(color=_FINGER_SHADE, alpha=0.35, label="finger contact (detail)"),
                 Patch(color=_FLOOR_SHADE, alpha=0.35, label="floor contact (detail)")]
    _legend_right(axes[-1, 1], handles=z_handles)
    fig.suptitle(f"{result.scenario.name}: ball and hand over time ({result.status})")
    return fig


# --- lateral coordinates and top view (Fig. 15) -------------------------------

def _top_view_limits(points: np.ndarray, pad: float, min_span: float):
    """(x limits, y limits) around points (n, 2): their box padded by ``pad``
    and widened to at least ``min_span`` per axis [m]."""
    lo, hi = points.min(axis=0) - pad, points.max(axis=0) + pad
    mid, half = 0.5 * (lo + hi), np.maximum(0.5 * (hi - lo), 0.5 * min_span)
    return (mid[0] - half[0], mid[0] + half[0]), (mid[1] - half[1], mid[1] + half[1])


def _equal_axes(ax, xlim, ylim):
    """Show at least ``xlim`` × ``ylim`` [m] to scale (equal aspect), the
    shorter span widened about its middle to fill the axes' box (placed by
    the grid), so that the box keeps its size."""
    fig_w, fig_h = ax.figure.get_size_inches()
    box = ax.get_position()
    ratio = (box.height * fig_h) / (box.width * fig_w)
    (x0, x1), (y0, y1) = xlim, ylim
    if (y1 - y0) < ratio * (x1 - x0):
        mid, half = 0.5 * (y0 + y1), 0.5 * ratio * (x1 - x0)
        y0, y1 = mid - half, mid + half
    else:
        mid, half = 0.5 * (x0 + x1), 0.5 * (y1 - y0) / ratio
        x0, x1 = mid - half, mid + half
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    return (x0, x1), (y0, y1)


def lateral_figure(result):
    """Ball distance d_B and azimuth φ_B against their set-points, the
    lateral error, and the top view of the paths (Fig. 15).

    Left, over time [s]: d_B [m] and φ_B [deg] of the ball, of the PT3-filtered
    estimate the controllers use (dashed) and of the set-point (dotted), and
    the horizontal distance between the ball and the set-point [mm]. Right:
    the top view x, y [m] (equal aspect) of the paths of the ball, the finger
    middle and the set-point, with their start and end marked; the base axis
    (x = y = 0) is drawn, with rays to the set-point's start and end, when
    the paths come near it, else an arrow points to it.

    Parameters
    ----------
    result : SimulationResult
        The run: its log (``ball_state``, ``filtered_position``,
        ``hand_coordinates``) and its set-points (d_B,des [m], φ_B,des [rad]).
    """
    log = result.log
    idx = _thin(result)
    tt = log.time[idx]
    ball = log["ball_state"][idx, 0:3]
    est = log["filtered_position"][idx]
    hand = _hand(result, idx)
    d, phi = _polar(ball)
    d_est, phi_est = _polar(est)
    sp = result.setpoints[idx]
    target = _setpoint_xy(result)[idx]
    error = np.hypot(*(ball[:, 0:2] - target).T) * 1e3
    fig = _new_figure((11.0, 6.4))
    grid = _grid(fig, 3, 2, margins=(0.8, 0.25, 1.15, 0.55), gaps=(0.9, 0.15),
                 width_ratios=(1.3, 1.0), height_ratios=(1.0, 1.0, 0.8))
    ax_d = fig.add_subplot(grid[0, 0])
    ax_p = fig.add_subplot(grid[1, 0], sharex=ax_d)
    ax_e = fig.add_subplot(grid[2, 0], sharex=ax_d)
    ax_d.plot(tt, d, color=_BALL, lw=1.4, label="ball")
    ax_d.plot(tt, d_est, color=_ESTIMATE, lw=0.9, ls="--", label="estimate (PT3, fed back)")
    ax_d.plot(tt, sp[:, 0], color=_SETPOINT, lw=1.0, ls=":", label="set-point")
    ax_p.plot(tt, np.degrees(phi), color=_BALL, lw=1.4)
    ax_p.plot(tt, np.degrees(phi_est), color=_ESTIMATE, lw=0.9, ls="--")
    ax_p.plot(tt, np.degrees(sp[:, 1]), color=_SETPOINT, lw=1.0, ls=":")
    ax_e.plot(tt, error, color=_BALL, lw=1.0)
    ax_d.set_ylabel("d_B [m]")
    ax_p.set_ylabel("φ_B [deg]")
    ax_e.set_ylabel("lateral error [mm]")
    ax_e.set_xlabel("time [s]")
    ax_e.set_xlim(tt[0], tt[-1])
    ax_e.set_ylim(bottom=0.0)
    for ax in (ax_d, ax_p, ax_e):
        ax.grid(alpha=0.3)
        ax.yaxis.set_major_locator(MaxNLocator(5))
    for ax in (ax_d, ax_p):
        ax.tick_params(labelbottom=False)
    _min_span(ax_d, 0.02)
    _min_span(ax_p, 2.0)
    ax_d.set_title("distance, azimuth and lateral error", **_TITLE)
    ax_e.legend(*ax_d.get_legend_handles_labels(), loc="upper center",
                bbox_to_anchor=(0.5, -0.4), ncol=3, fontsize=8)

    top = fig.add_subplot(grid[:, 1])
    top.plot(target[:, 0], target[:, 1], color=_SETPOINT, lw=1.2, ls=":", label="set-point path")
    top.plot(hand.middle[:, 0], hand.middle[:, 1], color=_HAND, lw=0.8, alpha=0.8,
             label="finger middle")
    top.plot(ball[:, 0], ball[:, 1], color=_BALL, lw=1.1, label="ball")
    top.plot(*target[0], "x", color=_SETPOINT, ms=9, mew=1.5, label="set-point start, end")
    top.plot(*target[-1], "x", color=_SETPOINT, ms=9, mew=1.5)
    top.plot(*ball[0, 0:2], "o", color=_BALL, mfc="white", ms=7, label="ball start")
    top.plot(*ball[-1, 0:2], "s", color=_BALL, ms=6, label="ball end")
    points = np.vstack([ball[:, 0:2], target, hand.middle[:, 0:2]])
    span = float(np.ptp(points, axis=0).max())
    near_base = span > 0.3 * float(np.min(np.hypot(points[:, 0], points[:, 1])))
    if near_base:
        points = np.vstack([points, [[0.0, 0.0]]])
        top.plot(0, 0, "k+", ms=12, mew=1.5, label="base axis")
        for k in (0, -1):
            top.plot([0, target[k, 0]], [0, target[k, 1]], color="0.6", lw=0.6)
    xlim, ylim = _top_view_limits(points, pad=max(0.1 * span, 0.005), min_span=0.04)
    xlim, ylim = _equal_axes(top, xlim, ylim)
    if not near_base:
        # The base is far outside the view: an arrow towards it, in the
        # corner farthest from the paths.
        mid = np.array([np.mean(xlim), np.mean(ylim)])
        towards = -mid / np.linalg.norm(mid)
        fraction = (points - [xlim[0], ylim[0]]) / [xlim[1] - xlim[0], ylim[1] - ylim[0]]
        corners = np.array([[0.15, 0.78], [0.85, 0.78], [0.15, 0.12], [0.85, 0.12]])
        clearance = [np.min(np.hypot(*(fraction - c).T)) for c in corners + 0.06 * towards]
        tail = corners[int(np.argmax(clearance))]
        top.annotate(f"to the base axis\n({np.linalg.norm(mid):.2f} m)",
                     xy=tail + 0.12 * towards, xytext=tail, xycoords="axes fraction",
                     textcoords="axes fraction", fontsize=8, ha="center", va="bottom",
                     color="0.3", arrowprops=dict(arrowstyle="->", color="0.3"))
    top.xaxis.set_major_locator(MaxNLocator(5))
    top.yaxis.set_major_locator(MaxNLocator(6))
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.grid(alpha=0.3)
    top.set_title("top view", **_TITLE)
    top.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8)
    fig.suptitle(f"{result.scenario.name}: lateral coordinates against the set-point")
    return fig


# --- contact forces (Fig. 14/15) -----------------------------------------------

def _zoom_on(intervals, window, t_end):
    """The last contact lying wholly inside the window, or None."""
    inside = [iv for iv in intervals if iv[0] >= window[0] and iv[1] <= min(window[1], t_end)]
    return inside[-1] if inside else None


#: Forces below this are rounding noise [N].
_ZERO_FORCE = 1e-9


def _force_unit(values: np.ndarray) -> tuple[float, str]:
    """(scale, unit) showing forces of this size with few digits: N, mN or µN
    (a tangential force may be a millionth of the normal one); N for zero."""
    peak = float(np.max(np.abs(values), initial=0.0))
    for scale, unit in ((1.0, "N"), (1e3, "mN"), (1e6, "µN")):
        if peak * scale >= 1.0:
            return scale, unit
    return (1e6, "µN") if peak >= _ZERO_FORCE else (1.0, "N")


def forces_figure(result, window: tuple[float, float] | None = None):
    """Finger force on the hand (hand frame) and floor force on the ball
    (world frame) over a few cycles, and zoomed on one contact of each (Fig. 14).

    Left column, over the window [s]: the fingers' force on the hand, normal
    F_z (positive: the ball pushes the hand up, along the plane normal z_H)
    and tangential F_x (across the fingers), F_y (along them); the floor's
    force on the ball, normal F_z and tangential F_x, F_y; finger and floor
    contacts shaded. Right column: the same rows over the last finger
    contact and the last floor contact of the window, against the time since
    that contact began [ms], each logged sample marked (the log samples the
    forces at the 1 kHz control ticks). Each row's unit (N, mN, µN) suits its
    size.

    Parameters
    ----------
    result : SimulationResult
        The run: its log (``hand_force`` of the fingers on the ball in the
        hand frame, ``floor_force`` in the world frame) and its events.
    window : (float, float), optional
        (start, end) of the time shown [s]; the last two complete cycles
        (:func:`contact_window`) by default.
    """
    log = result.log
    t = log.time
    if window is None:
        window = contact_window(result)
    idx = _rows(t, window)
    hand_force = -log["hand_force"]  # on the hand: the reaction to the force on the ball
    floor_force = log["floor_force"]
    fingers, floor = _intervals(result, 2), _intervals(result, 1)
    fig = _new_figure((11.0, 8.0))
    # Row 2 of the grid is a spacer between the fingers' rows and the floor's
    # (room for the zoom's time label and title).
    grid = _grid(fig, 5, 2, margins=(1.0, 0.2, 0.55, 0.6), gaps=(0.2, 0.15),
                 width_ratios=(1.7, 1.0), height_ratios=(1.0, 1.0, 0.45, 1.0, 1.0))
    cell = (0, 1, 3, 4)
    rows = (("fingers on the hand,\nnormal F_z", hand_force, (2,), ("F_z",)),
            ("fingers on the hand,\ntangential", hand_force, (0, 1),
             ("F_x (across the fingers)", "F_y (along the fingers)")),
            ("floor on the ball,\nnormal F_z", floor_force, (2,), ("F_z",)),
            ("floor on the ball,\ntangential", floor_force, (0, 1), ("F_x", "F_y")))
    colors = {0: _BALL, 1: _HAND, 2: "k"}
    left, scales = [], []
    for k, (ylabel, force, comps, names) in enumerate(rows):
        ax = fig.add_subplot(grid[cell[k], 0], sharex=left[0] if left else None)
        left.append(ax)
        scale, unit = _force_unit(force[np.ix_(idx, comps)])
        scales.append(scale)
        for c, name in zip(comps, names):
            ax.plot(t[idx], scale * force[idx, c], color=colors[c], lw=1.1, label=name)
        _shade(ax, fingers, window, _FINGER_SHADE)
        _shade(ax, floor, window, _FLOOR_SHADE)
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylabel(f"{ylabel} [{unit}]")
        ax.grid(alpha=0.3)
        ax.yaxis.set_major_locator(MaxNLocator(4))
        if np.max(np.abs(force[np.ix_(idx, comps)]), initial=0.0) < _ZERO_FORCE:
            # Rounding noise only (e.g. the symmetric vertical run): say so.
            ax.set_ylim(-1.0, 1.0)
            ax.text(0.01, 0.9, f"zero: |F| < {_ZERO_FORCE * 1e9:g} nN throughout", fontsize=8,
                    transform=ax.transAxes, va="top", color="0.3")
        if k < 3:
            ax.tick_params(labelbottom=False)
    left[0].set_xlim(*window)
    left[-1].set_xlabel("time [s]")
    left[0].set_title(f"last cycles: t = {window[0]:.2f}–{window[1]:.2f} s", **_TITLE)
    # Zooms: one finger contact (rows 0–1), one floor contact (rows 2–3).
    for first, contacts, what, shade in ((0, fingers, "finger", _FINGER_SHADE),
                                         (2, floor, "floor", _FLOOR_SHADE)):
        contact = _zoom_on(contacts, window, float(t[-1]))
        upper = None
        for k in (first, first + 1):
            ylabel, force, comps, names = rows[k]
            ax = fig.add_subplot(grid[cell[k], 1], sharex=upper, sharey=left[k])
            upper = upper or ax
            ax.grid(alpha=0.3)
            ax.tick_params(labelleft=False)
            if contact is None:
                ax.text(0.5, 0.5, f"no whole {what} contact in the window", ha="center",
                        va="center", transform=ax.transAxes, fontsize=9)
                continue
            t0, t1 = contact
            margin = max(0.3 * (t1 - t0), 0.003)
            zidx = _rows(t, (t0 - margin, t1 + margin))
            ms = (t[zidx] - t0) * 1e3
            ax.axvspan(0.0, (t1 - t0) * 1e3, color=shade, alpha=0.25, lw=0)
            ax.axhline(0.0, color="0.5", lw=0.6)
            for c, name in zip(comps, names):
                ax.plot(ms, scales[k] * force[zidx, c], ".-", color=colors[c], lw=1.0, ms=4,
                        label=name)
            ax.set_xlim(-margin * 1e3, (t1 - t0 + margin) * 1e3)
            if k == first:
                ax.tick_params(labelbottom=False)
                ax.set_title(f"{what} contact at t = {t0:.3f} s, lasting "
                             f"{(t1 - t0) * 1e3:.1f} ms", **_TITLE)
            else:
                ax.set_xlabel(f"time since the {what} contact began [ms]")
    # One legend for all rows, in the spacer row: it hides no data. Filled
    # column by column: the forces in its first row, the contacts in its second.
    spacer = grid[2, 0].get_position(fig)
    fig.legend(handles=[Line2D([], [], color=colors[2], label="F_z, normal"),
                        Patch(color=_FINGER_SHADE, alpha=0.35, label="finger contact"),
                        Line2D([], [], color=colors[0],
                               label="F_x, across the fingers (floor: world x)"),
                        Patch(color=_FLOOR_SHADE, alpha=0.35, label="floor contact"),
                        Line2D([], [], color=colors[1],
                               label="F_y, along the fingers (floor: world y)")],
               loc="center", bbox_to_anchor=(0.5 * (spacer.x0 + spacer.x1),
                                             0.5 * (spacer.y0 + spacer.y1)),
               ncol=3, fontsize=8, frameon=False)
    fig.suptitle(f"{result.scenario.name}: contact forces, of the fingers on the hand "
                 "(hand frame) and of the floor on the ball (world frame)")
    return fig


# --- observer and validation ----------------------------------------------------

def observer_error_figure(results: list):
    """|estimate − ball| over time for several runs, with the 5 mm line.

    The distance between the observer's ``estimated_position`` and the ball
    centre [mm] (log scale, 0.01 to 100 mm) over time [s].

    Parameters
    ----------
    results : list of SimulationResult
        The runs, each a line labelled with its scenario's name.
    """
    fig = _new_figure((8.0, 3.5))
    ax = fig.add_subplot(_grid(fig, 1, 1, margins=(0.75, 1.35, 0.5, 0.35), gaps=(0, 0))[0, 0])
    for r in results:
        idx = _thin(r, step=5)
        err = np.linalg.norm(r.log["estimated_position"][idx] - r.log["ball_state"][idx, 0:3],
                             axis=1)
        ax.semilogy(r.log.time[idx], np.maximum(err, 1e-6) * 1e3, lw=0.8, label=r.scenario.name)
    ax.axhline(5.0, color="k", ls=":", label="5 mm")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("observer error [mm]")
    ax.set_ylim(1e-2, 1e2)
    # Minor ticks at 2 and 5 only: each tick is an artist to build and draw.
    ax.yaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
    ax.yaxis.set_minor_formatter(NullFormatter())
    _legend_right(ax)
    ax.grid(alpha=0.3, which="both")
    ax.set_title("force-only observer: position error", **_TITLE)
    return fig


def arm_figure(result, window: tuple[float, float] | None = None):
    """The full robot over the last two cycles: the hand's height against the
    impedance controller's command, the motor torques against their limits,
    and the wrist sensor's vertical force before and after the hand's own
    load is taken out (eq. 20-21), with the ball's true contact force.

    Parameters
    ----------
    result : SimulationResult
        A run of robot ``lwr`` (its log carries the arm's fields).
    window : (float, float), optional
        The time window [s] (default: :func:`contact_window`).
    """
    from sim.robot.arm import arm_model

    window = contact_window(result) if window is None else window
    log = result.log
    rows = _rows(log.time, window)
    t = log.time[rows]
    fig = _new_figure((9.0, 8.0))
    axes = _grid(fig, 3, 1, margins=(0.85, 1.7, 0.5, 0.4), gaps=(0, 0.55))
    ax = fig.add_subplot(axes[0, 0])
    hand = _intervals(result, 2)
    ax.plot(t, log["commanded_hand"][rows, 2], "k:", lw=1.2, label="command")
    ax.plot(t, log["hand_coordinates"][rows, 2], color="C0", lw=1.0, label="hand")
    _shade(ax, hand, window, "C1")
    ax.set_ylabel("{EE} height z [m]")
    ax.set_title("hand against the impedance set-point (finger contacts shaded)", **_TITLE)
    _legend_right(ax)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(axes[1, 0], sharex=ax)
    limits = arm_model().limits.torque
    share = log["motor_torque"][rows] / limits
    for j in range(share.shape[1]):
        ax.plot(t, share[:, j], lw=0.9, label=f"joint {j + 1} ({limits[j]:g} N·m)")
    for level in (-1.0, 1.0):
        ax.axhline(level, color="k", ls="--", lw=0.8)
    ax.set_ylim(-1.15, 1.15)
    ax.set_ylabel("τ_m / τ_max [-]")
    ax.set_title("motor torques against their limits", **_TITLE)
    _legend_right(ax)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(axes[2, 0], sharex=ax)
    raw = log["wrench"][rows, 2] + log["true_load"][rows, 2]
    ax.plot(t, raw, color="0.6", lw=1.0, label="sensor")
    ax.plot(t, log["measured_wrench"][rows, 2], color="C3", lw=1.0,
            label="compensated")
    ax.plot(t, log["wrench"][rows, 2], "k:", lw=1.2, label="true contact")
    _shade(ax, hand, window, "C1")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force f_z in {H} [N]")
    ax.set_title("wrist sensor: the hand's own load taken out", **_TITLE)
    _legend_right(ax)
    ax.grid(alpha=0.3)
    ax.set_xlim(*window)
    return fig


def bode_figure(responses):
    """Bode plots of the observer's PT2 (wrench) and PT3 (estimate), continuous
    and as discretised at the control rate (Fig. of the observer's filters).

    Parameters
    ----------
    responses : list
        The filters' frequency responses (:func:`analysis.studies.observer_filters`),
        each with ``name``, ``frequencies`` [Hz], ``continuous`` and
        ``discrete`` (complex) and ``sample_time`` [s].
    """
    fig = _new_figure((7.0, 5.5))
    axes = fig.subplots(2, 1, sharex=True, gridspec_kw=_grid_kw(fig, 2, 1, margins=(
        0.8, 0.2, 0.5, 0.35), gaps=(0.0, 0.15)))
    for response, color in zip(responses, ("C0", "C1")):
        for values, ls, tag in ((response.continuous, "-", "continuous"),
                                (response.discrete, "--",
                                 f"Tustin, {1 / response.sample_time:g} Hz")):
            mag = np.abs(values)
            phase = np.unwrap(np.angle(values))
            axes[0].semilogx(response.frequencies, 20 * np.log10(mag), color=color, ls=ls,
                             label=f"{response.name} {tag}")
            axes[1].semilogx(response.frequencies, np.degrees(phase), color=color, ls=ls)
    axes[0].set_ylabel("gain [dB]")
    axes[0].set_ylim(-80, 5)
    axes[0].legend(fontsize=8)
    axes[1].set_ylabel("phase [deg]")
    axes[1].set_xlabel("frequency [Hz]")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    axes[0].set_title("observer filters", **_TITLE)
    return fig


def decay_figure(decay):
    """A vertical perturbation of the fixed point, per period: the 6-DoF run,
    the 1-DoF map's iterates and the linear prediction M^k·δ.

    Left and middle: z − z* [mm] and v − v* [mm/s] at the strobe times kT;
    right: the 6-DoF deviation's amplitude along the slowest eigenvector of
    M, normalised, against ρ^k and the fitted rate^k (log scale).

    Parameters
    ----------
    decay : DecayComparison
        The deviations per period (:class:`analysis.validation.DecayComparison`).
    """
    k = decay.periods
    fig = _new_figure((12.0, 3.6))
    axes = fig.subplots(1, 3, gridspec_kw=_grid_kw(fig, 1, 3, margins=(0.8, 0.2, 0.55, 0.5),
                                                   gaps=(0.8, 0.0)))
    for i, (name, unit, scale) in enumerate((("z − z*", "mm", 1e3), ("v − v*", "mm/s", 1e3))):
        ax = axes[i]
        ax.plot(k, decay.simulated[:, i] * scale, "o", ms=6, mfc="none", label="6-DoF simulation")
        ax.plot(k, decay.iterated[:, i] * scale, "x", ms=6, label="1-DoF return map")
        ax.plot(k, decay.linear[:, i] * scale, "-", lw=0.8, color="0.4", label="M^k·δ")
        ax.set_xlabel("period k [-]")
        ax.set_ylabel(f"{name} at kT [{unit}]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    amp = decay.modal_amplitude
    ax = axes[2]
    ax.semilogy(k, amp / amp[0], "o", mfc="none", label="6-DoF, slowest modal amplitude")
    ax.semilogy(k, decay.spectral_radius ** k, "-", color="k",
                label=f"ρ^k, ρ = {decay.spectral_radius:.4f}")
    ax.semilogy(k, decay.fitted_rate ** k, "--", color="C3",
                label=f"fitted (slowest mode) {decay.fitted_rate:.4f}")
    ax.set_xlabel("period k [-]")
    ax.set_ylabel("normalised amplitude [-]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.suptitle("vertical perturbation: 6-DoF decay against the 1-DoF multipliers")
    return fig


# --- animation --------------------------------------------------------------------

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
    hand = _hand(result)
    sp = result.setpoints
    target = _setpoint_xy(result)
    r = result.params.ball.radius
    fig = _new_figure((10.0, 5.0))
    fig.set_dpi(dpi)
    grid = _grid(fig, 1, 2, margins=(0.7, 0.2, 0.95, 0.6), gaps=(0.8, 0.0),
                 width_ratios=(1.0, 0.8))
    top, side = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    # Top view: everything the run visits, and the base axis.
    points = np.vstack([ball[:, 0:2], hand.clamp[:, 0:2], hand.tip[:, 0:2], target, [[0, 0]]])
    xlim, ylim = _top_view_limits(points, pad=r + 0.03, min_span=0.3)
    _equal_axes(top, xlim, ylim)
    top.plot(target[:, 0], target[:, 1], color="0.55", lw=1.0, ls=":")
    top.plot(0, 0, "k+", ms=12, mew=1.5)
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_title("top view", **_TITLE)
    # Side view: distances along the set-point's radial direction.
    radial = np.column_stack([-np.sin(sp[:, 1]), np.cos(sp[:, 1])])
    along = lambda p: np.einsum("ij,ij->i", p[:, 0:2], radial)  # noqa: E731
    rad = np.concatenate([along(ball) - r, along(ball) + r, along(hand.clamp), along(hand.tip)])
    z_top = float(max(hand.clamp[:, 2].max(), hand.tip[:, 2].max(), ball[:, 2].max() + r))
    _equal_axes(side, (float(rad.min()) - 0.05, float(rad.max()) + 0.05), (-0.08, z_top + 0.06))
    side.axhspan(-1.0, 0.0, color="0.85", lw=0)
    side.axhline(0.0, color="0.3", lw=1.2)
    side.set_xlabel("radial distance from the base axis [m]")
    side.set_ylabel("z [m]")
    side.set_title("side view, in the plane of φ_B,des", **_TITLE)
    for ax in (top, side):
        ax.grid(alpha=0.3)
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.yaxis.set_major_locator(MaxNLocator(5))
    ball_top = Circle((0, 0), r, color=_HAND, alpha=0.9)
    ball_side = Circle((0, 0), r, color=_HAND, alpha=0.9)
    top.add_patch(ball_top)
    side.add_patch(ball_side)
    (fingers_top,) = top.plot([], [], color=_FLOOR, lw=5, solid_capstyle="butt")
    (fingers_side,) = side.plot([], [], color=_FLOOR, lw=3, solid_capstyle="butt")
    (target_top,) = top.plot([], [], "x", color="k", ms=9, mew=2)
    (target_side,) = side.plot([], [], "x", color="k", ms=9, mew=2)
    label = top.text(0.03, 0.03, "", transform=top.transAxes, fontsize=9, va="bottom",
                     family="monospace", bbox=dict(fc="white", ec="0.7", alpha=0.9))
    handles = [Line2D([], [], marker="o", ls="", color=_HAND, ms=10, label="ball"),
               Line2D([], [], color=_FLOOR, lw=4, label="fingers (clamp to tip)"),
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


def _frame_rows(result, step: float) -> np.ndarray:
    """Log rows of the frames: one every ``step`` [s], the nearest moved onto
    the middle of each finger and floor contact.

    A frame step that divides the period (0.08 s of 0.4 s) would show the
    same phases every cycle and could miss every ~25 ms contact.
    """
    t = result.log.time
    times = np.arange(0.0, t[-1], step)
    for a, b in _intervals(result, 2) + _intervals(result, 1):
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
    rows = _frame_rows(result, speed * delay / 1000)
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
