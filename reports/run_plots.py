"""Figures of a closed-loop run over time (paper Fig. 12–15): the ball and
the hand, the lateral coordinates against the set-point with the top view,
the contact forces, and the observer's error.

Every function takes a :class:`sim.results.SimulationResult` (or several)
and returns a :class:`matplotlib.figure.Figure` made by
:func:`reports.canvas.new_figure`; what it reads from the log is
:mod:`reports.run_log`'s.

Symbols follow the paper: d_B and φ_B the ball's distance from the base axis
and its azimuth (φ_B = atan2(−x, y)), r the ball radius, the finger middle the
{EE} origin − δ1 along the hand's z plus Δ along its y (the fingers). Forces
are in the hand frame (x_H across the fingers, y_H along them, z_H the plane
normal, up) for the fingers and in the world frame for the floor.
"""

from __future__ import annotations

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import LogLocator, MaxNLocator, NullFormatter

from controllers.lateral import polar_coordinates
from reports.canvas import (AXES_TITLE, BALL_COLOUR, ESTIMATE_COLOUR, FINGER_SHADE, FLOOR_SHADE,
                            HAND_COLOUR, SETPOINT_COLOUR, ensure_span, equal_axes, fixed_grid,
                            legend_right, new_figure, shade_spans, top_view_limits)
from reports.run_log import (FINGER_CONTACT, FLOOR_CONTACT, contact_intervals, contact_window,
                             hand_points, plane_height, setpoint_xy,
                             thinned_rows, window_rows)

__all__ = ["time_series_figure", "lateral_figure", "forces_figure", "observer_error_figure"]

#: Detail column of :func:`time_series_figure`: this many cycles.
_DETAIL_CYCLES = 3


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
    fig = new_figure((12.0, 2.2 * n_rows + 0.9), layout=None)
    grid = fixed_grid(fig, n_rows, 2, margins=(0.75, 2.35, 0.5, 0.55), gaps=(0.75, 0.15),
                      width_ratios=(1.0, 1.6))
    columns = [(window_rows(t, window), window, f"detail: t = {window[0]:.2f}–{window[1]:.2f} s"),
               (thinned_rows(result), (float(t[0]), float(t[-1])), "whole run")]
    finger_contacts = contact_intervals(result, FINGER_CONTACT)
    floor_contacts = contact_intervals(result, FLOOR_CONTACT)
    lateral = result.scenario.lateral
    hand = hand_points(result)
    middle, plane = hand.middle, plane_height(hand, log["ball_state"][:, 0:2])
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
        d, phi = zip(*(polar_coordinates(p) for p in (ball, middle[idx], est)))
        quantities = [(axes[0, col], *d, result.setpoints[idx, 0], "d_B [m]", 0.02)]
        if polar:
            quantities.append((axes[1, col], *np.degrees(phi),
                               np.degrees(result.setpoints[idx, 1]), "φ_B [deg]", 2.0))
        for ax, ball_q, hand_q, est_q, sp_q, ylabel, span_y in quantities:
            ax.plot(tt, ball_q, color=BALL_COLOUR, lw=1.4, label="ball", zorder=3)  # on top
            ax.plot(tt, hand_q, color=HAND_COLOUR, lw=1.0, label="finger middle (hand)")
            ax.plot(tt, est_q, color=ESTIMATE_COLOUR, lw=0.9, ls="--", label="observer estimate")
            if lateral:
                ax.plot(tt, sp_q, color=SETPOINT_COLOUR, lw=1.0, ls=":", label="set-point")
            ax.set_ylabel(ylabel)
            ensure_span(ax, span_y)
        # z: the ball as its extent z ± r, so that contacts are where it meets
        # the finger plane (top) or the floor (bottom).
        ax_z = axes[-1, col]
        z = ball[:, 2]
        ax_z.fill_between(tt, z - r, z + r, color=BALL_COLOUR, alpha=0.2, lw=0)
        if col == 0:  # the edges where they can be told apart
            ax_z.plot(tt, z + r, color=BALL_COLOUR, lw=0.8)
            ax_z.plot(tt, z - r, color=BALL_COLOUR, lw=0.8)
        ax_z.plot(tt, z, color=BALL_COLOUR, lw=1.0, ls=(0, (6, 2)))
        ax_z.plot(tt, est[:, 2], color=ESTIMATE_COLOUR, lw=0.8, ls="--")
        ax_z.plot(tt, plane[idx], color=HAND_COLOUR, lw=1.4)
        ax_z.axhspan(-1.0, 0.0, color="0.85", lw=0)
        ax_z.axhline(0.0, color="0.25", lw=1.2)
        if col == 0:
            for ax in axes[:, 0]:
                shade_spans(ax, finger_contacts, span, FINGER_SHADE)
                shade_spans(ax, floor_contacts, span, FLOOR_SHADE)
        ax_z.set_xlim(*span)
        ax_z.set_xlabel("time [s]")
        ax_z.set_ylabel("z [m]")
        axes[0, col].set_title(title, **AXES_TITLE)
    for ax in axes[-1]:
        ax.set_ylim(-0.05, float(plane.max()) + 0.05)
    legend_right(axes[0, 1])
    z_handles = [Patch(color=BALL_COLOUR, alpha=0.35, label="ball, bottom to top (z ± r)"),
                 Line2D([], [], color=BALL_COLOUR, lw=1.0, ls=(0, (6, 2)), label="ball centre"),
                 Line2D([], [], color=ESTIMATE_COLOUR, lw=0.8, ls="--", label="observer estimate"),
                 Line2D([], [], color=HAND_COLOUR, lw=1.4, label="finger plane above the ball"),
                 Line2D([], [], color="0.25", lw=1.2, label="floor (z = 0)"),
                 Patch(color=FINGER_SHADE, alpha=0.35, label="finger contact (detail)"),
                 Patch(color=FLOOR_SHADE, alpha=0.35, label="floor contact (detail)")]
    legend_right(axes[-1, 1], handles=z_handles)
    fig.suptitle(f"{result.scenario.name}: ball and hand over time ({result.status})")
    return fig


# --- lateral coordinates and top view (Fig. 15) -------------------------------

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
    idx = thinned_rows(result)
    tt = log.time[idx]
    ball = log["ball_state"][idx, 0:3]
    est = log["filtered_position"][idx]
    hand = hand_points(result, idx)
    d, phi = polar_coordinates(ball)
    d_est, phi_est = polar_coordinates(est)
    sp = result.setpoints[idx]
    target = setpoint_xy(result)[idx]
    error = np.hypot(*(ball[:, 0:2] - target).T) * 1e3
    fig = new_figure((11.0, 6.4), layout=None)
    grid = fixed_grid(fig, 3, 2, margins=(0.8, 0.25, 1.15, 0.55), gaps=(0.9, 0.15),
                      width_ratios=(1.3, 1.0), height_ratios=(1.0, 1.0, 0.8))
    ax_d = fig.add_subplot(grid[0, 0])
    ax_p = fig.add_subplot(grid[1, 0], sharex=ax_d)
    ax_e = fig.add_subplot(grid[2, 0], sharex=ax_d)
    ax_d.plot(tt, d, color=BALL_COLOUR, lw=1.4, label="ball")
    ax_d.plot(tt, d_est, color=ESTIMATE_COLOUR, lw=0.9, ls="--", label="estimate (PT3, fed back)")
    ax_d.plot(tt, sp[:, 0], color=SETPOINT_COLOUR, lw=1.0, ls=":", label="set-point")
    ax_p.plot(tt, np.degrees(phi), color=BALL_COLOUR, lw=1.4)
    ax_p.plot(tt, np.degrees(phi_est), color=ESTIMATE_COLOUR, lw=0.9, ls="--")
    ax_p.plot(tt, np.degrees(sp[:, 1]), color=SETPOINT_COLOUR, lw=1.0, ls=":")
    ax_e.plot(tt, error, color=BALL_COLOUR, lw=1.0)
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
    ensure_span(ax_d, 0.02)
    ensure_span(ax_p, 2.0)
    ax_d.set_title("distance, azimuth and lateral error", **AXES_TITLE)
    ax_e.legend(*ax_d.get_legend_handles_labels(), loc="upper center",
                bbox_to_anchor=(0.5, -0.4), ncol=3, fontsize=8)

    top = fig.add_subplot(grid[:, 1])
    top.plot(target[:, 0], target[:, 1], color=SETPOINT_COLOUR, lw=1.2, ls=":",
             label="set-point path")
    top.plot(hand.middle[:, 0], hand.middle[:, 1], color=HAND_COLOUR, lw=0.8, alpha=0.8,
             label="finger middle")
    top.plot(ball[:, 0], ball[:, 1], color=BALL_COLOUR, lw=1.1, label="ball")
    top.plot(*target[0], "x", color=SETPOINT_COLOUR, ms=9, mew=1.5, label="set-point start, end")
    top.plot(*target[-1], "x", color=SETPOINT_COLOUR, ms=9, mew=1.5)
    top.plot(*ball[0, 0:2], "o", color=BALL_COLOUR, mfc="white", ms=7, label="ball start")
    top.plot(*ball[-1, 0:2], "s", color=BALL_COLOUR, ms=6, label="ball end")
    points = np.vstack([ball[:, 0:2], target, hand.middle[:, 0:2]])
    span = float(np.ptp(points, axis=0).max())
    near_base = span > 0.3 * float(np.min(np.hypot(points[:, 0], points[:, 1])))
    if near_base:
        points = np.vstack([points, [[0.0, 0.0]]])
        top.plot(0, 0, "k+", ms=12, mew=1.5, label="base axis")
        for k in (0, -1):
            top.plot([0, target[k, 0]], [0, target[k, 1]], color="0.6", lw=0.6)
    xlim, ylim = top_view_limits(points, pad=max(0.1 * span, 0.005), min_span=0.04)
    xlim, ylim = equal_axes(top, xlim, ylim)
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
    top.set_title("top view", **AXES_TITLE)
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
        (:func:`reports.run_log.contact_window`) by default.
    """
    log = result.log
    t = log.time
    if window is None:
        window = contact_window(result)
    idx = window_rows(t, window)
    hand_force = -log["hand_force"]  # on the hand: the reaction to the force on the ball
    floor_force = log["floor_force"]
    fingers = contact_intervals(result, FINGER_CONTACT)
    floor = contact_intervals(result, FLOOR_CONTACT)
    fig = new_figure((11.0, 8.0), layout=None)
    # Row 2 of the grid is a spacer between the fingers' rows and the floor's
    # (room for the zoom's time label and title).
    grid = fixed_grid(fig, 5, 2, margins=(1.0, 0.2, 0.55, 0.6), gaps=(0.2, 0.15),
                      width_ratios=(1.7, 1.0), height_ratios=(1.0, 1.0, 0.45, 1.0, 1.0))
    cell = (0, 1, 3, 4)
    rows = (("fingers on the hand,\nnormal F_z", hand_force, (2,), ("F_z",)),
            ("fingers on the hand,\ntangential", hand_force, (0, 1),
             ("F_x (across the fingers)", "F_y (along the fingers)")),
            ("floor on the ball,\nnormal F_z", floor_force, (2,), ("F_z",)),
            ("floor on the ball,\ntangential", floor_force, (0, 1), ("F_x", "F_y")))
    colors = {0: BALL_COLOUR, 1: HAND_COLOUR, 2: "k"}
    left, scales = [], []
    for k, (ylabel, force, comps, names) in enumerate(rows):
        ax = fig.add_subplot(grid[cell[k], 0], sharex=left[0] if left else None)
        left.append(ax)
        scale, unit = _force_unit(force[np.ix_(idx, comps)])
        scales.append(scale)
        for c, name in zip(comps, names):
            ax.plot(t[idx], scale * force[idx, c], color=colors[c], lw=1.1, label=name)
        shade_spans(ax, fingers, window, FINGER_SHADE)
        shade_spans(ax, floor, window, FLOOR_SHADE)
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
    left[0].set_title(f"last cycles: t = {window[0]:.2f}–{window[1]:.2f} s", **AXES_TITLE)
    # Zooms: one finger contact (rows 0–1), one floor contact (rows 2–3).
    for first, contacts, what, shade in ((0, fingers, "finger", FINGER_SHADE),
                                         (2, floor, "floor", FLOOR_SHADE)):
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
            zidx = window_rows(t, (t0 - margin, t1 + margin))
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
                             f"{(t1 - t0) * 1e3:.1f} ms", **AXES_TITLE)
            else:
                ax.set_xlabel(f"time since the {what} contact began [ms]")
    # One legend for all rows, in the spacer row: it hides no data. Filled
    # column by column: the forces in its first row, the contacts in its second.
    spacer = grid[2, 0].get_position(fig)
    fig.legend(handles=[Line2D([], [], color=colors[2], label="F_z, normal"),
                        Patch(color=FINGER_SHADE, alpha=0.35, label="finger contact"),
                        Line2D([], [], color=colors[0],
                               label="F_x, across the fingers (floor: world x)"),
                        Patch(color=FLOOR_SHADE, alpha=0.35, label="floor contact"),
                        Line2D([], [], color=colors[1],
                               label="F_y, along the fingers (floor: world y)")],
               loc="center", bbox_to_anchor=(0.5 * (spacer.x0 + spacer.x1),
                                             0.5 * (spacer.y0 + spacer.y1)),
               ncol=3, fontsize=8, frameon=False)
    fig.suptitle(f"{result.scenario.name}: contact forces, of the fingers on the hand "
                 "(hand frame) and of the floor on the ball (world frame)")
    return fig


# --- the observer's error --------------------------------------------------------

def observer_error_figure(results: list):
    """|estimate − ball| over time for several runs, with the 5 mm line.

    The distance between the observer's ``estimated_position`` and the ball
    centre [mm] (log scale, 0.01 to 100 mm) over time [s].

    Parameters
    ----------
    results : list of SimulationResult
        The runs, each a line labelled with its scenario's name.
    """
    fig = new_figure((8.0, 3.5), layout=None)
    ax = fig.add_subplot(fixed_grid(fig, 1, 1, margins=(0.75, 1.35, 0.5, 0.35), gaps=(0, 0))[0, 0])
    for r in results:
        idx = thinned_rows(r, step=5)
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
    legend_right(ax)
    ax.grid(alpha=0.3, which="both")
    ax.set_title("force-only observer: position error", **AXES_TITLE)
    return fig
