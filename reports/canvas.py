"""Making figures: one factory for every figure of the report, and the look
the figures of a closed-loop run share.

:func:`new_figure` is the one place where a figure is made: a
:class:`~matplotlib.figure.Figure` on its own Agg canvas, without
:mod:`matplotlib.pyplot`, so that drawing switches no backend, opens no
window and leaves no global figure state behind. Most figures are laid out
by matplotlib's constrained layout; the figures of a run place their axes on
grids with margins fixed in inches (:func:`fixed_grid`) instead, since a
layout engine would draw every figure twice on saving.

The rest dresses the axes of the run figures (:mod:`reports.run_plots`,
:mod:`reports.animation`, :func:`reports.robot_plots.arm_figure`): their
colours, axes titles, legends outside the axes, shaded contacts and to-scale
views. Lengths in metres, figure sizes and margins in inches.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["new_figure", "grid_kw", "fixed_grid", "BALL_COLOUR", "HAND_COLOUR", "FINGER_COLOUR",
           "ESTIMATE_COLOUR", "SETPOINT_COLOUR", "FINGER_SHADE", "FLOOR_SHADE", "AXES_TITLE",
           "legend_right", "shade_spans", "ensure_span", "top_view_limits", "equal_axes"]

# Colours that stay apart for colour-blind readers (Okabe–Ito).
#: The ball's lines in the run figures.
BALL_COLOUR = "#0072B2"
#: The hand's lines (finger middle, finger plane); the ball's disc in the animation.
HAND_COLOUR = "#D55E00"
#: The fingers (clamp to tip) in the animation.
FINGER_COLOUR = "#009E73"
#: The observer's estimate.
ESTIMATE_COLOUR = "#CC79A7"
#: The set-point.
SETPOINT_COLOUR = "k"
#: Shading of the finger contacts.
FINGER_SHADE = "#E69F00"
#: Shading of the floor contacts.
FLOOR_SHADE = "#56B4E9"
#: Axes titles of the run figures: placed at the top (no tick labels there),
#: not found by measuring every tick label on each draw.
AXES_TITLE = {"fontsize": 10, "y": 1.0}


def new_figure(size, layout: str | None = "constrained") -> Figure:
    """A figure on its own Agg canvas (no pyplot, no GUI, no global state).

    Parameters
    ----------
    size : (float, float)
        Width and height [in].
    layout : str or None
        The layout engine (matplotlib's ``layout`` argument):
        ``"constrained"`` by default; None for a figure whose axes sit on
        :func:`fixed_grid` grids (a layout engine would draw it twice on
        saving, and drawing is most of the cost of a figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=size, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def grid_kw(fig, nrows: int, ncols: int, margins, gaps) -> dict:
    """Gridspec keywords for fixed margins and gaps in inches.

    Fixed in inches, the room for tick labels, axis labels and the legends
    outside the axes does not change with the figure's size.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (its size [in]).
    nrows, ncols : int
        Rows and columns of the grid [-].
    margins : (float, float, float, float)
        Left, right, bottom and top margins [in].
    gaps : (float, float)
        Gaps between columns and between rows [in].

    Returns
    -------
    dict
        ``left``, ``right``, ``bottom``, ``top`` (figure fractions) and
        ``wspace``, ``hspace`` (fractions of the mean axes width and height).
    """
    width, height = fig.get_size_inches()
    left, right, bottom, top = margins
    gap_w, gap_h = gaps
    mean_w = (width - left - right - gap_w * (ncols - 1)) / ncols
    mean_h = (height - bottom - top - gap_h * (nrows - 1)) / nrows
    return {"left": left / width, "right": 1 - right / width, "bottom": bottom / height,
            "top": 1 - top / height, "wspace": gap_w / mean_w, "hspace": gap_h / mean_h}


def fixed_grid(fig, nrows: int, ncols: int, margins, gaps, **ratios):
    """A gridspec of the figure with fixed margins and gaps [in] (:func:`grid_kw`).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (made with ``layout=None``).
    nrows, ncols : int
        Rows and columns of the grid [-].
    margins : (float, float, float, float)
        Left, right, bottom and top margins [in].
    gaps : (float, float)
        Gaps between columns and between rows [in].
    **ratios
        ``width_ratios`` and ``height_ratios`` of the gridspec.

    Returns
    -------
    matplotlib.gridspec.GridSpec
    """
    return fig.add_gridspec(nrows, ncols, **grid_kw(fig, nrows, ncols, margins, gaps), **ratios)


def legend_right(ax, **kw):
    """The axes' legend outside it, to the right (in the grid's right margin).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes whose legend it is.
    **kw
        Further keywords of :meth:`~matplotlib.axes.Axes.legend` (e.g. ``handles``).
    """
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                     fontsize=8, **kw)


def shade_spans(ax, intervals, window, color):
    """Shade the intervals that overlap a time window.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes, time [s] along x.
    intervals : list of (float, float)
        (start, end) of each span [s] (e.g. :func:`reports.run_log.contact_intervals`).
    window : (float, float)
        (start, end) of the time shown [s].
    color : str
        The shading's colour.
    """
    for a, b in intervals:
        if b >= window[0] and a <= window[1]:
            ax.axvspan(a, b, color=color, alpha=0.25, lw=0)


def ensure_span(ax, span: float):
    """Widen the y limits to at least ``span`` about their middle (a constant
    signal is not blown up into its rounding noise).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    span : float
        The smallest y range shown [the unit of the y axis].
    """
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)


def top_view_limits(points: np.ndarray, pad: float, min_span: float):
    """(x limits, y limits) around points: their box padded by ``pad`` and
    widened to at least ``min_span`` per axis.

    Parameters
    ----------
    points : numpy.ndarray
        (n, 2) points x, y [m].
    pad : float
        Margin around the points' box [m].
    min_span : float
        The smallest span of either axis [m].
    """
    lo, hi = points.min(axis=0) - pad, points.max(axis=0) + pad
    mid, half = 0.5 * (lo + hi), np.maximum(0.5 * (hi - lo), 0.5 * min_span)
    return (mid[0] - half[0], mid[0] + half[0]), (mid[1] - half[1], mid[1] + half[1])


def equal_axes(ax, xlim, ylim):
    """Show at least ``xlim`` × ``ylim`` to scale (equal aspect), the shorter
    span widened about its middle to fill the axes' box (placed by the grid),
    so that the box keeps its size.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes, placed on a :func:`fixed_grid`.
    xlim, ylim : (float, float)
        The ranges that must show [m].

    Returns
    -------
    ((float, float), (float, float))
        The x and y limits set [m].
    """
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
