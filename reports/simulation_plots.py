"""Figures of the closed-loop simulations (paper Fig. 12, 13, 15), the
observer's filters and the validation against the 1-DoF analysis.

Every function takes result objects (:class:`sim.scenarios.SimulationResult`,
:class:`analysis.validation.DecayComparison`, the filters' frequency
responses) and returns a matplotlib figure; :func:`animate` writes a GIF.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from controllers.hand_pose import euler_rotation  # noqa: E402

__all__ = ["time_series_figure", "lateral_figure", "forces_figure", "observer_error_figure",
           "bode_figure", "decay_figure", "animate"]


def _finger_plane_height(result) -> np.ndarray:
    """Height of the finger plane below the {EE} origin (level hand: z_E − δ1)."""
    return result.log["hand_coordinates"][:, 2] - result.params.hand.plane_offset


def time_series_figure(result, window: tuple[float, float] | None = None):
    """Ball, finger plane and observer estimate over time, per axis (Fig. 12/13).

    Three panels x, y, z [m] over time [s]: the ball centre, the observer's
    estimate (dashed), for a lateral scenario the set-point (dotted), and on
    z the finger plane z_E − δ1 (exact for a level hand) and the ball radius.

    Parameters
    ----------
    result : SimulationResult
        The run: its log (``ball_state``, ``estimated_position``,
        ``hand_coordinates``), set-points and scenario.
    window : (float, float), optional
        (start, end) of the time shown [s]; the whole run by default.
    """
    log = result.log
    t = log.time
    sel = slice(None) if window is None else (t >= window[0]) & (t <= window[1])
    ball = log["ball_state"][:, 0:3]
    est = log["estimated_position"]
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    labels = ("x [m]", "y [m]", "z [m]")
    sp = result.setpoints
    target = np.column_stack([-sp[:, 0] * np.sin(sp[:, 1]), sp[:, 0] * np.cos(sp[:, 1])])
    for i, ax in enumerate(axes):
        ax.plot(t[sel], ball[sel, i], color="C0", lw=1.2, label="ball")
        ax.plot(t[sel], est[sel, i], color="C3", lw=0.9, ls="--", label="observer estimate")
        if i < 2 and result.scenario.lateral:
            ax.plot(t[sel], target[sel, i], color="k", lw=0.8, ls=":", label="set-point")
        if i == 2:
            ax.plot(t[sel], _finger_plane_height(result)[sel], color="C2", lw=1.0,
                    label="finger plane (z_E − δ1)")
            ax.axhline(result.params.ball.radius, color="0.6", lw=0.6)
        ax.set_ylabel(labels[i])
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8, ncol=2)
    axes[2].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(f"{result.scenario.name}: ball, hand and observer ({result.status})")
    fig.tight_layout()
    return fig


def lateral_figure(result):
    """Ball distance d_B and azimuth φ_B against their set-points, and the
    top view of the ball's path (Fig. 15).

    Left: d_B [m] and φ_B [deg] over time [s], of the ball, of the PT3-filtered
    estimate (dashed) and of the set-point (dotted); right: the top view of
    the ball, the set-point and the {EE} origin [m].

    Parameters
    ----------
    result : SimulationResult
        The run: its log (``ball_state``, ``filtered_position``,
        ``hand_coordinates``) and its set-points (d_B,des [m], φ_B,des [rad]).
    """
    log = result.log
    t = log.time
    ball = log["ball_state"]
    est = log["filtered_position"]
    d = np.hypot(ball[:, 0], ball[:, 1])
    phi = np.arctan2(-ball[:, 0], ball[:, 1])
    d_est = np.hypot(est[:, 0], est[:, 1])
    phi_est = np.arctan2(-est[:, 0], est[:, 1])
    sp = result.setpoints
    fig = plt.figure(figsize=(10, 5))
    ax1 = fig.add_subplot(2, 2, 1)
    ax1.plot(t, d, label="ball")
    ax1.plot(t, d_est, ls="--", lw=0.8, label="estimate (PT3)")
    ax1.plot(t, sp[:, 0], color="k", ls=":", label="set-point")
    ax1.set_ylabel("d_B [m]")
    ax1.legend(fontsize=8)
    ax1.grid(alpha=0.3)
    ax2 = fig.add_subplot(2, 2, 3, sharex=ax1)
    ax2.plot(t, np.degrees(phi))
    ax2.plot(t, np.degrees(phi_est), ls="--", lw=0.8)
    ax2.plot(t, np.degrees(sp[:, 1]), color="k", ls=":")
    ax2.set_ylabel("φ_B [deg]")
    ax2.set_xlabel("time [s]")
    ax2.grid(alpha=0.3)
    ax3 = fig.add_subplot(1, 2, 2)
    ax3.plot(ball[:, 0], ball[:, 1], lw=0.8, label="ball")
    target = np.column_stack([-sp[:, 0] * np.sin(sp[:, 1]), sp[:, 0] * np.cos(sp[:, 1])])
    ax3.plot(target[:, 0], target[:, 1], color="k", ls=":", label="set-point")
    hand = log["hand_coordinates"]
    ax3.plot(hand[:, 0], hand[:, 1], color="C2", lw=0.6, alpha=0.7, label="{EE} origin")
    ax3.plot(0, 0, "k+", ms=10)
    ax3.set_aspect("equal")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.legend(fontsize=8)
    ax3.grid(alpha=0.3)
    ax3.set_title("top view (base axis at +)")
    fig.suptitle(f"{result.scenario.name}: lateral coordinates")
    fig.tight_layout()
    return fig


def forces_figure(result, window: tuple[float, float] | None = None):
    """Finger force on the ball in the hand frame, and the floor's normal force.

    Top: the finger force's x_H, y_H and z_H components [N]; bottom: the floor
    force's normal component and the modulus of its tangential part [N]; over
    time [s], as sampled at the control ticks.

    Parameters
    ----------
    result : SimulationResult
        The run: its log (``hand_force`` in the hand frame, ``floor_force``).
    window : (float, float), optional
        (start, end) of the time shown [s]; the whole run by default.
    """
    log = result.log
    t = log.time
    sel = slice(None) if window is None else (t >= window[0]) & (t <= window[1])
    hf = log["hand_force"]
    ff = log["floor_force"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for i, name in enumerate(("x_H (across)", "y_H (along the fingers)", "z_H (normal)")):
        axes[0].plot(t[sel], hf[sel, i], lw=1.0, label=name)
    axes[0].set_ylabel("finger force [N]")
    axes[0].legend(fontsize=8)
    axes[0].grid(alpha=0.3)
    axes[1].plot(t[sel], ff[sel, 2], color="C4", label="normal")
    axes[1].plot(t[sel], np.hypot(ff[sel, 0], ff[sel, 1]), color="C5", label="|tangential|")
    axes[1].set_ylabel("floor force [N]")
    axes[1].set_xlabel("time [s]")
    axes[1].legend(fontsize=8)
    axes[1].grid(alpha=0.3)
    axes[0].set_title(f"{result.scenario.name}: contact forces on the ball "
                      "(sampled at the control ticks)")
    fig.tight_layout()
    return fig


def observer_error_figure(results: list):
    """|estimate − ball| over time for several runs, with the 5 mm line.

    The distance between the observer's ``estimated_position`` and the ball
    centre [mm] (log scale, 0.01 to 100 mm) over time [s].

    Parameters
    ----------
    results : list of SimulationResult
        The runs, each a line labelled with its scenario's name.
    """
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for r in results:
        err = np.linalg.norm(r.log["estimated_position"] - r.log["ball_state"][:, 0:3], axis=1)
        ax.semilogy(r.log.time, np.maximum(err, 1e-6) * 1e3, lw=0.8, label=r.scenario.name)
    ax.axhline(5.0, color="k", ls=":", label="5 mm")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("observer error [mm]")
    ax.set_ylim(1e-2, 1e2)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    ax.set_title("force-only observer: position error")
    fig.tight_layout()
    return fig


def bode_figure(responses):
    """Bode plots of the observer's PT2 (wrench) and PT3 (estimate), continuous
    and as discretised at the control rate, from their frequency responses
    (:func:`analysis.studies.observer_filters`)."""
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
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
    axes[0].set_title("observer filters")
    fig.tight_layout()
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
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for i, (name, unit, scale) in enumerate((("z − z*", "mm", 1e3), ("v − v*", "mm/s", 1e3))):
        ax = axes[i]
        ax.plot(k, decay.simulated[:, i] * scale, "o", ms=6, mfc="none", label="6-DoF simulation")
        ax.plot(k, decay.iterated[:, i] * scale, "x", ms=6, label="1-DoF return map")
        ax.plot(k, decay.linear[:, i] * scale, "-", lw=0.8, color="0.4", label="M^k·δ")
        ax.set_xlabel("period k")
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
    ax.set_xlabel("period k")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.suptitle("vertical perturbation: 6-DoF decay against the 1-DoF multipliers")
    fig.tight_layout()
    return fig


def animate(result, path, fps: int = 25, speed: float = 1.0, dpi: int = 72) -> str:
    """A GIF of a run: top view and side view of the ball, the fingers and the
    set-point, at ``speed`` times real time.

    The side view is the vertical plane through the base axis at the
    set-point's azimuth φ_B,des.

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

    log = result.log
    t = log.time
    frames = np.arange(0.0, t[-1], speed / fps)
    idx = np.searchsorted(t, frames)
    ball = log["ball_state"][:, 0:3]
    hand = log["hand_coordinates"]
    sp = result.setpoints
    h = result.params.hand
    r = result.params.ball.radius
    fig, (top, side) = plt.subplots(1, 2, figsize=(9, 4.2))
    lim_xy = max(0.9, float(np.max(np.abs(ball[:, 0:2]))) + 0.1)
    top.set_xlim(-lim_xy, lim_xy)
    top.set_ylim(-0.2, lim_xy)
    top.set_aspect("equal")
    top.set_title("top view")
    top.plot(0, 0, "k+")
    side.set_xlim(0.2, lim_xy)
    side.set_ylim(0, 0.9)
    side.set_aspect("equal")
    side.set_title("side view (radial plane)")
    ball_top = plt.Circle((0, 0), r, color="C1")
    ball_side = plt.Circle((0, 0), r, color="C1")
    top.add_patch(ball_top)
    side.add_patch(ball_side)
    (fingers_top,) = top.plot([], [], color="C2", lw=4, solid_capstyle="butt")
    (fingers_side,) = side.plot([], [], color="C2", lw=3)
    (target_top,) = top.plot([], [], "kx")
    side.axhline(0, color="0.3")
    label = top.text(-lim_xy + 0.05, lim_xy - 0.08, "", fontsize=9)

    def draw(j):
        k = idx[j]
        rot = np.array(euler_rotation(*hand[k, 3:6]), dtype=float)
        clamp = hand[k, 0:3] - h.plane_offset * rot[:, 2]
        tip = clamp + h.finger_length * rot[:, 1]
        ball_top.center = (ball[k, 0], ball[k, 1])
        fingers_top.set_data([clamp[0], tip[0]], [clamp[1], tip[1]])
        target_top.set_data([-sp[k, 0] * math.sin(sp[k, 1])], [sp[k, 0] * math.cos(sp[k, 1])])
        # Side view: the plane through the base axis and the ball.
        radial = np.array([-math.sin(sp[k, 1]), math.cos(sp[k, 1]), 0.0])
        ball_side.center = (float(ball[k] @ radial), ball[k, 2])
        fingers_side.set_data([clamp @ radial, tip @ radial], [clamp[2], tip[2]])
        label.set_text(f"t = {t[k]:5.2f} s")
        return ball_top, ball_side, fingers_top, fingers_side, target_top, label

    # Blitting by hand: the axes are drawn once, each frame redraws only the
    # moving artists (matplotlib's writers redraw the whole figure twice).
    fig.set_dpi(dpi)
    canvas = fig.canvas
    animated = draw(0)
    for artist in animated:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    for j in range(len(idx)):
        canvas.restore_region(background)
        for artist in draw(j):
            fig.draw_artist(artist)
        rgb = np.asarray(canvas.buffer_rgba())[..., :3]
        images.append(Image.fromarray(rgb).quantize(colors=64))
    plt.close(fig)
    images[0].save(str(path), save_all=True, append_images=images[1:],
                   duration=round(1000 / fps), loop=0)
    return str(path)
