"""Figures of the full robot's study (:func:`analysis.studies.full_robot`):
the linearised impedance loop's poles, and the stroke the arm can follow.

Every function takes the study's objects and returns a
:class:`matplotlib.figure.Figure` (no pyplot state).
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["poles_figure", "stroke_figure"]


def _figure(size) -> Figure:
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def poles_figure(poles: list[dict]) -> Figure:
    """The poles of the linearised loop: damping ratio against natural
    frequency (log), one marker per pole pair or real pole, coloured by |z|.

    Parameters
    ----------
    poles : :func:`analysis.robot_control.closed_loop_poles` of the loop.
    """
    fig = _figure((7.0, 4.0))
    ax = fig.add_subplot()
    shown = [p for p in poles if p["z"].imag >= 0]
    f = np.array([max(p["natural_frequency"], 1e-3) for p in shown])
    zeta = np.array([p["damping"] for p in shown])
    mag = np.array([p["magnitude"] for p in shown])
    dots = ax.scatter(f, zeta, c=mag, cmap="viridis", s=22, zorder=3)
    fig.colorbar(dots, ax=ax, label="|z| of the discrete pole [-]")
    ax.set_xscale("log")
    ax.set_xlabel("natural frequency |s|/2π [Hz]")
    ax.set_ylabel("damping ratio ζ [-]")
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_ylim(min(-0.05, zeta.min() - 0.05), 1.08)
    ax.grid(alpha=0.3, which="both")
    ax.set_title(f"{len(poles)} poles, largest |z| = {mag.max():.4f}", fontsize=9)
    return fig


def stroke_figure(stroke: list[dict], limit: float) -> Figure:
    """The arm on a vertical sine stroke without the ball, against the
    stroke's peak acceleration: the hand's tracking error and the largest
    joint torque share.

    Parameters
    ----------
    stroke : :func:`analysis.robot_control.stroke_tracking` records.
    limit : the hand acceleration limit the optimiser assumes [m/s²] (marked).
    """
    fig = _figure((7.0, 5.0))
    top, bottom = fig.subplots(2, 1, sharex=True)
    a = np.array([s["acceleration"] for s in stroke])
    top.plot(a, [1e3 * s["tracking_error"] for s in stroke], "o-", color="C0",
             label="|p_E − p_d|")
    top.plot(a, [1e3 * s["height_error"] for s in stroke], "s--", color="C1",
             label="|z_E − z_d|")
    top.set_yscale("log")
    top.set_ylabel("tracking error, last cycle [mm]")
    top.legend(fontsize=8, loc="upper left")
    share = np.array([s["peak_torque_share"] for s in stroke])
    # The most loaded joints over all strokes (at the largest, every joint may be at its limit).
    for j in np.argsort(share.mean(axis=0))[::-1][:3]:
        bottom.plot(a, share[:, j], "o-", label=f"joint {j + 1}")
    bottom.plot(a, [s["limited_share"] for s in stroke], "k:", label="ticks at a limit (share)")
    bottom.axhline(1.0, color="0.4", lw=0.8)
    bottom.set_ylabel("max |τ_m| / τ_max [-]")
    bottom.set_xlabel("peak hand acceleration A·ω² [m/s²]")
    bottom.set_ylim(0, 1.1)
    bottom.legend(fontsize=8, loc="upper left")
    for ax in (top, bottom):
        ax.axvline(limit, color="C3", ls="--", lw=0.9)
        ax.grid(alpha=0.3, which="both")
    top.annotate(f"optimiser's limit {limit:g} m/s²", (limit, 1), xycoords=("data", "axes fraction"),
                 xytext=(3, -12), textcoords="offset points", fontsize=8, color="C3")
    return fig
