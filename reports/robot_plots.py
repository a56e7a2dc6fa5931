"""Figures of the full robot: the linearised impedance loop's poles and the
stroke the arm can follow (:func:`analysis.studies.full_robot`), and a run
on the arm (:func:`arm_figure`: the hand, the joint and motor torques
against their bounds, the wrist sensor).

Every function takes the study's objects or a run and returns a
:class:`matplotlib.figure.Figure` made by :func:`reports.canvas.new_figure`.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from reports.canvas import AXES_TITLE, fixed_grid, legend_right, new_figure, shade_spans
from reports.run_log import FINGER_CONTACT, contact_intervals, contact_window, window_rows

__all__ = ["poles_figure", "stroke_figure", "arm_figure"]


def poles_figure(poles: list[dict]) -> Figure:
    """The poles of the linearised loop: damping ratio against natural
    frequency (log), one marker per pole pair or real pole, coloured by |z|.

    Parameters
    ----------
    poles : :func:`analysis.robot_control.closed_loop_poles` of the loop.
    """
    fig = new_figure((7.0, 4.0))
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
    torque shares (per joint the larger of |τ_J|/τ_J,max and |τ_m|/τ_m,max).

    Parameters
    ----------
    stroke : :func:`analysis.robot_control.stroke_tracking` records.
    limit : the hand acceleration limit the optimiser assumes [m/s²] (marked).
    """
    fig = new_figure((7.0, 5.0))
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
    bottom.set_ylabel("max |τ| / its bound [-]")
    bottom.set_xlabel("peak hand acceleration A·ω² [m/s²]")
    bottom.set_ylim(0, 1.1)
    bottom.legend(fontsize=8, loc="upper left")
    for ax in (top, bottom):
        ax.axvline(limit, color="C3", ls="--", lw=0.9)
        ax.grid(alpha=0.3, which="both")
    top.annotate(f"optimiser's limit {limit:g} m/s²", (limit, 1), xycoords=("data", "axes fraction"),
                 xytext=(3, -12), textcoords="offset points", fontsize=8, color="C3")
    return fig


def arm_figure(result, window: tuple[float, float] | None = None):
    """The full robot over the last two cycles: the hand's height against the
    impedance controller's command, the joint torques τ_J against the rated
    joint torques, the motor torques τ_m against the motors' bound, and the
    wrist sensor's vertical force before and after the hand's own load is
    taken out (eq. 20-21), with the ball's true contact force.

    Parameters
    ----------
    result : SimulationResult
        A run of robot ``lwr`` (its log carries the arm's fields).
    window : (float, float), optional
        The time window [s] (default: :func:`reports.run_log.contact_window`).
    """
    from sim.robot.arm import arm_model

    window = contact_window(result) if window is None else window
    log = result.log
    rows = window_rows(log.time, window)
    t = log.time[rows]
    fig = new_figure((9.0, 10.0), layout=None)
    axes = fixed_grid(fig, 4, 1, margins=(0.85, 1.7, 0.5, 0.4), gaps=(0, 0.55))
    ax = fig.add_subplot(axes[0, 0])
    hand = contact_intervals(result, FINGER_CONTACT)
    ax.plot(t, log["commanded_hand"][rows, 2], "k:", lw=1.2, label="command")
    ax.plot(t, log["hand_coordinates"][rows, 2], color="C0", lw=1.0, label="hand")
    shade_spans(ax, hand, window, "C1")
    ax.set_ylabel("{EE} height z [m]")
    ax.set_title("hand against the impedance set-point (finger contacts shaded)", **AXES_TITLE)
    legend_right(ax)
    ax.grid(alpha=0.3)
    rated = arm_model().limits.torque
    motor = np.max(log["motor_torque_limit"][rows], axis=0)
    for k, (field, bounds, symbol, what) in enumerate((
            ("joint_torque", rated, "τ_J", "joint torques against the rated joint torques"),
            ("motor_torque", motor, "τ_m", "motor torques against the motors' bound"))):
        ax = fig.add_subplot(axes[1 + k, 0], sharex=ax)
        share = log[field][rows] / bounds
        for j in range(share.shape[1]):
            ax.plot(t, share[:, j], lw=0.9, label=f"joint {j + 1} ({bounds[j]:g} N·m)")
        for level in (-1.0, 1.0):
            ax.axhline(level, color="k", ls="--", lw=0.8)
        ax.set_ylim(-1.15, 1.15)
        ax.set_ylabel(f"{symbol} / {symbol},max [-]")
        ax.set_title(what, **AXES_TITLE)
        legend_right(ax)
        ax.grid(alpha=0.3)
    ax = fig.add_subplot(axes[3, 0], sharex=ax)
    raw = log["wrench"][rows, 2] + log["true_load"][rows, 2]
    ax.plot(t, raw, color="0.6", lw=1.0, label="sensor")
    # The sample of row k is compensated at the next tick: row k+1's reading.
    ax.plot(t[:-1], log["measured_wrench"][rows, 2][1:], color="C3", lw=1.0,
            label="compensated")
    ax.plot(t, log["wrench"][rows, 2], "k:", lw=1.2, label="true contact")
    shade_spans(ax, hand, window, "C1")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force f_z in {H} [N]")
    ax.set_title("wrist sensor: the hand's own load taken out", **AXES_TITLE)
    legend_right(ax)
    ax.grid(alpha=0.3)
    ax.set_xlim(*window)
    return fig
