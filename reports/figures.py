"""Plotting functions of the report: results in, :class:`matplotlib.figure.Figure` out.

Every function here only draws what it is given; nothing is simulated or
solved (that is the job of :mod:`analysis`, called by :mod:`reports.builder`).
Figures are made by :func:`reports.canvas.new_figure`, a
:class:`~matplotlib.figure.Figure` on its own Agg canvas rather than
:mod:`matplotlib.pyplot`, so that building a report never opens a window,
never depends on the selected backend and leaves no global figure state
behind.

Symbols follow the paper: z_B ball centre height, r_B ball radius, z_H
finger-plane height, F_F floor force, F_H hand (finger) force, T hand period.
All quantities are in SI units.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from reports.canvas import new_figure

__all__ = ["plot_orbit_time_series", "plot_multipliers", "plot_message", "save_figure"]

#: Single-column-friendly figure sizes [in].
TIME_SERIES_SIZE = (7.0, 5.2)
MULTIPLIER_SIZE = (5.5, 5.5)

# Colours that stay distinguishable in grey-scale print and for colour-blind readers.
_BALL = "#0072B2"
_HAND = "#D55E00"
_FLOOR = "#009E73"


def _intervals(mask: np.ndarray, times: np.ndarray) -> list[tuple[float, float]]:
    """Start and end times of the runs where ``mask`` is true."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return []
    edges = np.diff(np.concatenate([[0], mask.view(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    # Widen each run to the neighbouring samples: segment ends coincide with the
    # located contact switches, where the force is exactly zero.
    return [(times[max(s - 1, 0)], times[min(e + 1, times.size - 1)]) for s, e in zip(starts, ends)]


def plot_orbit_time_series(times, z, hand_height, floor_force, hand_force, radius, period) -> Figure:
    """Ball height, finger plane and contact forces of an orbit over time.

    Parameters
    ----------
    times : array_like, shape (n,)
        Sample times t [s], increasing.
    z : array_like, shape (n,)
        Ball centre height z_B [m].
    hand_height : array_like, shape (n,)
        Finger-plane height z_H [m].
    floor_force : array_like, shape (n,)
        Floor force F_F [N], upward positive (zero out of contact).
    hand_force : array_like, shape (n,)
        Hand force F_H [N], negative when the fingers push the ball down.
    radius : float
        Ball radius r_B [m].
    period : float
        Hand period T [s]; dashed lines mark hand phase 0 at t = kT.

    Returns
    -------
    matplotlib.figure.Figure
        Two stacked axes sharing the time axis: heights (top) and contact
        forces (bottom). Intervals of hand and floor contact are shaded.
    """
    t = np.asarray(times, dtype=float)
    z = np.asarray(z, dtype=float)
    z_h = np.asarray(hand_height, dtype=float)
    f_floor = np.asarray(floor_force, dtype=float)
    f_hand = np.abs(np.asarray(hand_force, dtype=float))  # magnitude: the sign is stated in the label

    fig = new_figure(TIME_SERIES_SIZE)
    ax_z, ax_f = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))

    hand_contact = _intervals(f_hand > 0, t)
    floor_contact = _intervals(f_floor > 0, t)
    for ax in (ax_z, ax_f):
        for i, (a, b) in enumerate(hand_contact):
            ax.axvspan(a, b, color=_HAND, alpha=0.12, lw=0,
                       label="hand contact" if (ax is ax_f and i == 0) else None)
        for i, (a, b) in enumerate(floor_contact):
            ax.axvspan(a, b, color=_FLOOR, alpha=0.15, lw=0,
                       label="floor contact" if (ax is ax_f and i == 0) else None)

    ax_z.fill_between(t, z - radius, z + radius, color=_BALL, alpha=0.15, lw=0,
                      label=r"ball extent $z_B \pm r_B$")
    ax_z.plot(t, z + radius, color=_BALL, lw=0.8, ls="--", label=r"ball top $z_B + r_B$")
    ax_z.plot(t, z, color=_BALL, lw=1.8, label=r"ball centre $z_B$")
    ax_z.plot(t, z_h, color=_HAND, lw=1.8, label=r"finger plane $z_H$")
    ax_z.axhline(0.0, color="0.3", lw=1.0)  # the floor
    ax_z.set_ylabel("height [m]")
    ax_z.set_ylim(bottom=-0.02, top=max(np.max(z + radius), np.max(z_h)) * 1.28)
    ax_z.legend(loc="upper left", ncols=2, fontsize="small", frameon=True, framealpha=0.9)

    ax_f.plot(t, f_floor, color=_FLOOR, lw=1.6, label=r"floor force $F_F$")
    ax_f.plot(t, f_hand, color=_HAND, lw=1.6, label=r"hand force $|F_H|$")
    ax_f.set_ylabel("force [N]")
    ax_f.set_xlabel("time $t$ [s]")
    ax_f.set_ylim(bottom=0.0, top=max(np.max(f_floor), np.max(f_hand), 1.0) * 1.15)
    ax_f.legend(loc="upper left", ncols=2, fontsize="small", frameon=True, framealpha=0.9)

    # Phase-0 lines: the stroboscopic section on which the orbit is a fixed point.
    k_lo, k_hi = np.ceil(t[0] / period - 1e-9), np.floor(t[-1] / period + 1e-9)
    for k in np.arange(k_lo, k_hi + 1):
        for ax in (ax_z, ax_f):
            ax.axvline(k * period, color="0.5", lw=0.8, ls=":", zorder=0)
    ax_z.set_xlim(t[0], t[-1])
    ticks = np.arange(k_lo, k_hi + 1) * period
    secondary = ax_z.secondary_xaxis("top")
    secondary.set_xticks(ticks, [f"{int(k)}T" if k else "0" for k in np.arange(k_lo, k_hi + 1)])
    secondary.tick_params(labelsize="small")
    for ax in (ax_z, ax_f):
        ax.grid(True, axis="y", color="0.9")
    return fig


def _multiplier_text(i: int, m: complex) -> str:
    """Mathtext label of multiplier i (a real one without its zero imaginary part)."""
    if abs(m.imag) <= 1e-12 * max(abs(m), 1e-300):
        return f"$\\lambda_{{{i + 1}}} = {m.real:.3f}$"
    sign = "+" if m.imag >= 0 else "-"
    return f"$\\lambda_{{{i + 1}}} = {m.real:.3f} {sign} {abs(m.imag):.3f}\\,i$"


def _draw_multipliers(ax, mult: np.ndarray, extent: float, legend: bool) -> None:
    """Unit circle, stable disk and multipliers on one equal-aspect axes of half-width extent."""
    phi = np.linspace(0.0, 2.0 * np.pi, 721)
    ax.fill(np.cos(phi), np.sin(phi), color=_FLOOR, alpha=0.08, lw=0,
            label=r"stable region $|\lambda| < 1$" if legend else None)
    ax.plot(np.cos(phi), np.sin(phi), color="0.3", lw=1.2,
            label=r"unit circle $|\lambda| = 1$" if legend else None)
    ax.axhline(0.0, color="0.75", lw=0.8, zorder=0)
    ax.axvline(0.0, color="0.75", lw=0.8, zorder=0)
    ax.plot(mult.real, mult.imag, ls="none", marker="x", ms=11, mew=2.2, color=_BALL,
            label=r"multipliers $\lambda_i$" if legend else None)
    for i, m in enumerate(mult):
        if max(abs(m.real), abs(m.imag)) > extent:
            continue  # outside this panel
        # Label above a multiplier in the upper half plane, below otherwise,
        # so that a complex-conjugate pair gets two non-overlapping labels.
        up = m.imag >= 0
        # Near a side of the panel, align the label inwards so that it stays inside.
        ha = "right" if m.real > 0.5 * extent else "left" if m.real < -0.5 * extent else "center"
        ax.annotate(_multiplier_text(i, m), (m.real, m.imag), xytext=(0, 12 if up else -12),
                    textcoords="offset points", ha=ha, va="bottom" if up else "top",
                    fontsize="small",
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.8})
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)
    ax.set_aspect("equal")
    ax.set_xlabel(r"Re $\lambda$ [-]")
    ax.set_ylabel(r"Im $\lambda$ [-]")
    ax.grid(True, color="0.92")


def plot_multipliers(multipliers, status: str) -> Figure:
    """Floquet multipliers of an orbit in the complex plane with the unit circle.

    Parameters
    ----------
    multipliers : array_like of complex
        Eigenvalues of the return-map Jacobian DP^k at the fixed point.
    status : str
        Stability class of the orbit (``"stable"``, ``"flip"``, ...), shown in
        the title.

    Returns
    -------
    matplotlib.figure.Figure
        Equal-aspect axes Re(λ), Im(λ); the title gives the spectral radius
        ρ = max |λ| (stable iff ρ < 1). When ρ > 2 a second panel shows all
        multipliers and the first one zooms on the unit circle, which would
        otherwise shrink to a dot.
    """
    mult = np.atleast_1d(np.asarray(multipliers, dtype=complex))
    rho = float(np.max(np.abs(mult))) if mult.size else float("nan")
    zoom = 1.25  # the whole unit circle with a margin
    full = 1.15 * max(float(np.max(np.abs(mult.real))), float(np.max(np.abs(mult.imag)))) \
        if mult.size else zoom
    two_panels = full > 2.0 * zoom
    size = (MULTIPLIER_SIZE[0] * 1.8, MULTIPLIER_SIZE[1] * 0.95) if two_panels else MULTIPLIER_SIZE
    fig = new_figure(size)
    if two_panels:
        ax_zoom, ax_full = fig.subplots(1, 2)
        _draw_multipliers(ax_zoom, mult, zoom, legend=True)
        _draw_multipliers(ax_full, mult, full, legend=False)
        ax_zoom.set_title("near the unit circle", fontsize="medium")
        ax_full.set_title("all multipliers", fontsize="medium")
        fig.suptitle(f"Multipliers ({status}): spectral radius $\\rho = {rho:.4f}$",
                     fontsize="medium")
        fig.get_layout_engine().set(h_pad=0.1)  # keep the suptitle clear of the panel titles
    else:
        ax = fig.subplots()
        _draw_multipliers(ax, mult, max(zoom, full), legend=True)
        ax.set_title(f"Multipliers ({status}): spectral radius $\\rho = {rho:.4f}$",
                     fontsize="medium")
    # Outside the axes, so that no entry can cover a multiplier or the circle.
    fig.legend(loc="outside lower center", ncols=3, fontsize="small", frameon=False)
    return fig


def plot_message(title: str, message: str, size=TIME_SERIES_SIZE) -> Figure:
    """A placeholder figure that states why there is no data to plot.

    Used when the orbit does not exist or could not be computed, so that every
    figure promised by the report manifest is still written.

    Parameters
    ----------
    title : str
        What the figure would have shown.
    message : str
        The reason (e.g. the solver's ``Orbit.reason``).
    size : tuple of float, optional
        Figure size [in].

    Returns
    -------
    matplotlib.figure.Figure
    """
    import textwrap

    fig = new_figure(size)
    ax = fig.subplots()
    ax.set_axis_off()
    ax.text(0.5, 0.58, title, ha="center", va="center", fontsize="large", weight="bold",
            transform=ax.transAxes)
    ax.text(0.5, 0.46, textwrap.fill(message, width=int(9 * size[0])), ha="center", va="center",
            fontsize="medium", color="0.25", transform=ax.transAxes)
    return fig


def save_figure(fig: Figure, path, dpi: int = 200) -> None:
    """Write a figure as PNG.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or os.PathLike
        Output file (``.png``).
    dpi : int, optional
        Resolution [dots per inch]; 200 is enough for print at column width.
    """
    fig.savefig(path, format="png", dpi=dpi)
