"""Figures of the closed-loop studies (:func:`analysis.studies.closed_loop`):
the verdict and the errors against the sensor noise and against a plant
unlike the observer's model, and the paper's tracking with and without the
set-point feed-forward.

Every function takes the study's objects and returns a
:class:`matplotlib.figure.Figure` (no pyplot state).
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from reports.canvas import new_figure

__all__ = ["STATUS_COLOURS", "noise_figure", "mismatch_figure", "tracking_figure"]

#: Marker colour of each verdict.
STATUS_COLOURS = {"kept": "#2ca02c", "degraded": "#ff7f0e", "lost": "#d62728", "failed": "k"}
_METHOD_STYLE = {"kalman": ("C0", "-", "Kalman-weighted"),
                 "sliding_mode": ("C4", "--", "sliding mode (paper)")}


def _legends(fig, methods):
    """The observer methods' lines and the verdicts' markers, below the axes,
    so that they hide no data."""
    lines = [Line2D([], [], color=_METHOD_STYLE.get(str(m), ("C7", "-", str(m)))[0],
                    ls=_METHOD_STYLE.get(str(m), ("C7", "-", str(m)))[1],
                    label=_METHOD_STYLE.get(str(m), ("C7", "-", str(m)))[2]) for m in methods]
    markers = [Line2D([], [], ls="", marker="o", color=c, label=s)
               for s, c in STATUS_COLOURS.items()]
    fig.legend(handles=lines + markers, loc="outside lower center", ncol=len(lines + markers),
               fontsize=8, title="observer (lines) and verdict (markers)", title_fontsize=8)


def _error_panel(ax, x, ds, variable, worst_status, label, tolerance):
    """One error against x per observer method: median line over the seeds,
    min–max band, markers coloured by the worst verdict."""
    for method in ds["observer"].values:
        colour, ls, name = _METHOD_STYLE.get(str(method), ("C7", "-", str(method)))
        values = ds[variable].sel(observer=method)
        if "seed" in values.dims:
            lo, mid, hi = (values.min("seed"), values.median("seed"), values.max("seed"))
            ax.fill_between(x, lo, hi, color=colour, alpha=0.15, lw=0)
        else:
            mid = values
        ax.plot(x, mid, color=colour, ls=ls, lw=1.2)
        for xi, yi, status in zip(x, mid.values, worst_status.sel(observer=method).values):
            if math.isfinite(yi):
                ax.plot(xi, yi, "o", color=STATUS_COLOURS[str(status)], ms=5, zorder=3)
    if tolerance is not None:
        ax.axhline(tolerance, color="0.4", ls=":", lw=0.9)
        ax.annotate("tolerance", (x[0], tolerance), xytext=(2, 2), textcoords="offset points",
                    fontsize=7, color="0.3")
    ax.set_ylabel(label)
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")


def _worst_status(ds):
    order = ["kept", "degraded", "lost", "failed"]
    severity = ds["severity"].max("seed") if "seed" in ds["severity"].dims else ds["severity"]
    return severity.copy(data=np.array(order, dtype=object)[severity.values])


def noise_figure(ds, tolerances: dict | None = None) -> Figure:
    """The verdict and the errors of ``regulation`` against the force noise σ_F.

    Two panels over σ_F [N] (log): the observer error after the first cycle
    and the lateral error over the judged cycles [m], per observer method
    (median over the seeds, band from the best to the worst seed), markers
    coloured by the worst verdict over the seeds; the default noise dashed.

    Parameters
    ----------
    ds : xarray.Dataset
        :func:`analysis.closed_loop_robustness.noise_sweep`.
    tolerances : dict, optional
        ``observer`` and ``lateral`` tolerances [m] drawn dotted.
    """
    tolerances = tolerances or {}
    fig = new_figure((9, 6.4))
    axes = fig.subplots(2, 1, sharex=True)
    x = ds["noise"].values
    worst = _worst_status(ds)
    _error_panel(axes[0], x, ds, "observer_error", worst,
                 "observer error after cycle 1 [m]", tolerances.get("observer"))
    _error_panel(axes[1], x, ds, "lateral_error", worst, "lateral error, last cycles [m]",
                 tolerances.get("lateral"))
    for ax in axes:
        ax.set_xscale("log")
        ax.axvline(ds.attrs.get("default_force_noise", np.nan), color="0.5", ls="--", lw=0.8)
    _legends(fig, ds["observer"].values)
    axes[1].set_xlabel("force noise σ_F per axis [N] (torque noise 0.04 m × σ_F)")
    seeds = ds.sizes.get("seed", 1)
    fig.suptitle(f"{ds.attrs.get('scenario', '')}: verdict against the sensor noise "
                 f"({seeds} noise seed{'s' if seeds > 1 else ''} a point, band: best to worst "
                 f"seed; dashed: default σ_F)", fontsize=10)
    return fig


def mismatch_figure(datasets: dict, tolerance: float | None = None) -> Figure:
    """The observer error against the plant differing from the observer's model.

    One panel per quantity (the plant's value over the model's, factor 1:
    the observer knows the plant), per observer method, markers coloured by
    the verdict; for the floor damping the plant's restitution on a second
    axis.

    Parameters
    ----------
    datasets : dict
        Plant key → :func:`analysis.closed_loop_robustness.mismatch_sweep`.
    tolerance : float, optional
        The observer tolerance [m], drawn dotted.
    """
    fig = new_figure((9.5, 3.4 * len(datasets)))
    axes = np.atleast_1d(fig.subplots(len(datasets), 1))
    names = {"ball.mass": "ball mass m_B", "floor.damping": "floor damping D_F",
             "floor.stiffness": "floor stiffness K_F"}
    for ax, (key, ds) in zip(axes, datasets.items()):
        x = ds["factor"].values
        _error_panel(ax, x, ds, "observer_error", _worst_status(ds),
                     "observer error after cycle 1 [m]", tolerance)
        ax.axvline(1.0, color="0.5", ls="--", lw=0.8)
        ax.set_xlabel(f"plant's {names.get(key, key)} over the observer's model [-]")
        if key == "floor.damping" and "restitution" in ds:
            twin = ax.twinx()
            twin.plot(x, ds["restitution"].values, color="0.45", lw=0.9, ls="-.",
                      label="plant's floor restitution")
            twin.set_ylabel("plant's floor restitution e [-] (dash-dot)")
    _legends(fig, next(iter(datasets.values()))["observer"].values)
    fig.suptitle("The observer against a ball and a floor it does not know "
                 "(regulation, 10 s; factor 1: it knows the plant)", fontsize=10)
    return fig


def tracking_figure(runs, tolerance: float | None = None) -> Figure:
    """The paper's tracking (Fig. 15): ball against the moving set-point, with
    the PID laws alone and with the feed-forward, per ramp time.

    Top: the azimuth φ_B [deg] of the ball and the set-point over time [s];
    middle: the distance d_B [m]; bottom: the distance between the ball and
    the moving set-point [m], with the tolerance.

    Parameters
    ----------
    runs : list of TrackingRun
        :func:`analysis.closed_loop_robustness.tracking_comparison`.
    tolerance : float, optional
        The tracking tolerance [m], drawn dotted.
    """
    fig = new_figure((8.5, 8.5))
    axes = fig.subplots(3, 1, sharex=True)
    ramps = sorted({run.ramp_time for run in runs}, reverse=True)
    palette = ["C0", "C3", "C2", "C4"]
    drawn_ramps = set()
    for run in runs:
        colour = palette[ramps.index(run.ramp_time) % len(palette)]
        r = run.result
        t = r.log.time
        ball = r.log["ball_state"][:, 0:2]
        d = np.hypot(ball[:, 0], ball[:, 1])
        phi = np.degrees(np.unwrap(np.arctan2(-ball[:, 0], ball[:, 1])))
        sp = r.setpoints
        step = max(1, t.size // 2000)
        ls = "-" if run.feedforward else "--"
        peak = run.metrics["peak_tracking_error"]
        label = f"{run.label}: peak {100 * peak:.1f} cm, {r.status}" if peak is not None \
            else f"{run.label} ({r.status})"
        axes[0].plot(t[::step], phi[::step], color=colour, ls=ls, lw=1.1, label=label)
        axes[1].plot(t[::step], d[::step], color=colour, ls=ls, lw=1.1)
        target = r.schedule.position(t)
        axes[2].plot(t[::step], np.linalg.norm(ball - target, axis=1)[::step], color=colour,
                     ls=ls, lw=1.1)
        if run.ramp_time not in drawn_ramps:
            drawn_ramps.add(run.ramp_time)
            axes[0].plot(t[::step], np.degrees(sp[::step, 1]), color=colour, lw=0.8, ls=":",
                         label=f"set-point, {run.ramp_time:g} s ramp")
            axes[1].plot(t[::step], sp[::step, 0], color=colour, lw=0.8, ls=":")
    axes[0].set_ylabel("azimuth φ_B [deg]")
    axes[1].set_ylabel("distance d_B [m]")
    axes[2].set_ylabel("|ball − set-point| [m]")
    axes[2].set_yscale("log")
    axes[2].set_ylim(1e-4, 0.5)
    if tolerance is not None:
        axes[2].axhline(tolerance, color="0.4", ls=":", lw=0.9)
        axes[2].annotate("tolerance", (0.0, tolerance), xytext=(2, 2),
                         textcoords="offset points", fontsize=7, color="0.3")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.legend(loc="outside lower center", ncol=2, fontsize=8)
    fig.suptitle("Tracking (paper Fig. 15): 45° in φ_B and 7 cm in d_B at once\nsolid: with the "
                 "set-point feed-forward; dashed: the PID laws alone; dotted: set-points",
                 fontsize=10)
    return fig
