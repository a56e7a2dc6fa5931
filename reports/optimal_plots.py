"""Figures of the comparison of hand trajectories (:mod:`analysis.optimal.comparison`).

Like the other figure modules these only draw what they are given (rows with
their cycle series, basins and multipliers) and return
:class:`matplotlib.figure.Figure` objects on an explicit Agg canvas. Every
cycle is drawn from its floor touchdown (t = 0), the one event all
trajectories share. SI units throughout.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure

from reports.canvas import new_figure

__all__ = ["plot_hand_trajectories", "plot_contact_forces", "plot_hand_power",
           "plot_comparison_multipliers", "plot_basins", "plot_basin_curves", "plot_codesign"]

# Okabe-Ito, colour-blind safe; the sinusoids in grey and black.
_COLOURS = {"paper": "#000000", "sine": "#7F7F7F", "energy": "#0072B2", "peak-power": "#E69F00",
            "peak-force": "#009E73", "stability": "#D55E00"}
_STYLE = {False: "-", True: "--"}


def _draw(rows, series, key, ax, labels=True, width=None):
    for row, s in zip(rows, series):
        if s is None:
            continue
        lw = width or (1.4 if row.name in ("paper", "sine") else 1.1)
        ax.plot(s["time"] * 1e3, s[key], _STYLE[row.codesign],
                color=_COLOURS.get(row.name, "#CC79A7"), lw=lw,
                label=row.label if labels else None)


def plot_hand_trajectories(rows, series, limits) -> Figure:
    """Finger-plane height, velocity and acceleration over one cycle, with the
    robot's limits.

    Three panels over the time after the floor touchdown [ms]: z_H (thick)
    with the ball centre's height z_B (thin) [m], dz_H/dt [m/s] and
    d²z_H/dt² [m/s²], the speed and acceleration limits dotted at ±limit.

    Parameters
    ----------
    rows : sequence of ComparisonRow
        The trajectories (name and label for colour and legend, co-design
        dashed).
    series : sequence of dict or None
        Each row's :func:`~analysis.trajectory_measures.cycle_series`, in the
        order of ``rows``; a row with None is left out.
    limits : HandLimits
        The robot's limits (``speed`` [m/s], ``acceleration`` [m/s²]).
    """
    fig = new_figure((7.0, 7.0))
    axes = fig.subplots(3, 1, sharex=True)
    _draw(rows, series, "hand_height", axes[0])
    _draw(rows, series, "height", axes[0], labels=False, width=0.7)
    axes[0].set_ylabel("z_H (thick), z_B (thin) [m]")
    axes[0].set_title("hand (finger plane) and ball over one cycle, from the touchdown")
    _draw(rows, series, "hand_velocity", axes[1])
    _draw(rows, series, "hand_acceleration", axes[2])
    for ax, lim, name in ((axes[1], limits.speed, "dz_H/dt [m/s]"),
                          (axes[2], limits.acceleration, "d²z_H/dt² [m/s²]")):
        for sign in (1, -1):
            ax.axhline(sign * lim, color="#999999", lw=0.8, ls=":")
        ax.set_ylabel(name)
    axes[2].set_xlabel("time after the floor touchdown [ms]")
    axes[0].legend(fontsize=7, ncol=2)
    return fig


def plot_contact_forces(rows, series) -> Figure:
    """Hand and floor contact forces over one cycle: |F_H| [N] (top) and F_F [N]
    (bottom) over the time after the floor touchdown [ms].

    Parameters
    ----------
    rows : sequence of ComparisonRow
        The trajectories (colour, legend, co-design dashed).
    series : sequence of dict or None
        Each row's :func:`~analysis.trajectory_measures.cycle_series`, in the
        order of ``rows``; a row with None is left out.
    """
    fig = new_figure((7.0, 5.0))
    axes = fig.subplots(2, 1, sharex=True)
    _draw(rows, series, "hand_force", axes[0])
    axes[0].set_ylabel("|F_H| [N]")
    axes[0].set_title("contact forces over one cycle")
    _draw(rows, series, "floor_force", axes[1])
    axes[1].set_ylabel("F_F [N]")
    axes[1].set_xlabel("time after the floor touchdown [ms]")
    axes[0].legend(fontsize=7, ncol=2)
    return fig


def plot_hand_power(rows, series) -> Figure:
    """|F_H·dz_H/dt| over one cycle: the hand power [W] over the time after the
    floor touchdown [ms].

    Parameters
    ----------
    rows : sequence of ComparisonRow
        The trajectories (colour, legend, co-design dashed).
    series : sequence of dict or None
        Each row's :func:`~analysis.trajectory_measures.cycle_series`, in the
        order of ``rows``; a row with None is left out.
    """
    fig = new_figure((7.0, 4.0))
    ax = fig.subplots()
    _draw(rows, series, "hand_power", ax)
    ax.set_xlabel("time after the floor touchdown [ms]")
    ax.set_ylabel("|F_H dz_H/dt| [W]")
    ax.set_title("hand power")
    ax.legend(fontsize=7, ncol=2)
    return fig


def plot_comparison_multipliers(rows) -> Figure:
    """Multipliers of every cycle in the unit circle: each row's multipliers λ
    in the complex plane (Re λ, Im λ), its ρ in the legend.

    Parameters
    ----------
    rows : sequence of ComparisonRow
        The trajectories; a row whose orbit has no multipliers draws none.
    """
    fig = new_figure((5.0, 5.0))
    ax = fig.subplots()
    angle = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(angle), np.sin(angle), color="#999999", lw=0.8)
    markers = "os^vD<>p"
    for k, row in enumerate(rows):
        m = row.orbit.multipliers
        if m.size:
            ax.plot(m.real, m.imag, markers[k % len(markers)], ls="none", mfc="none",
                    color=_COLOURS.get(row.name, "#CC79A7"),
                    label=f"{row.label}: ρ = {row.orbit.spectral_radius:.4f}")
    ax.set_aspect("equal")
    ax.set_xlabel("Re λ")
    ax.set_ylabel("Im λ")
    ax.set_title("multipliers of the cycles")
    ax.legend(fontsize=7, loc="upper right")
    return fig


def plot_basins(rows) -> Figure:
    """The basin of each cycle on its grid of perturbed touchdowns: one panel
    per row, Δ touchdown speed [m/s] across, Δ touchdown time [ms] up, the
    converging starts in blue, the cycle's own touchdown at +, the share
    converging in the title.

    Parameters
    ----------
    rows : sequence of ComparisonRow
        The trajectories; rows without a :class:`~analysis.trajectory_measures.Basin`
        are left out (four panels a line).
    """
    shown = [r for r in rows if r.basin is not None]
    cols = min(4, max(1, len(shown)))
    nrows = int(np.ceil(len(shown) / cols)) or 1
    fig = new_figure((2.4 * cols, 2.4 * nrows + 0.4))
    axes = np.atleast_1d(fig.subplots(nrows, cols, squeeze=False)).ravel()
    cmap = ListedColormap(["#F0F0F0", "#0072B2"])
    for ax, row in zip(axes, shown):
        b = row.basin
        ax.pcolormesh(b.speeds, b.times * 1e3, b.converged.astype(float), cmap=cmap, vmin=0,
                      vmax=1, shading="nearest")
        ax.plot(0, 0, "+", color="#D55E00")
        ax.set_title(f"{row.label}: {100 * b.share:.0f} %", fontsize=8)
        ax.set_xlabel("Δ touchdown speed [m/s]", fontsize=7)
        ax.set_ylabel("Δ touchdown time [ms]", fontsize=7)
        ax.tick_params(labelsize=6)
    for ax in axes[len(shown):]:
        ax.set_visible(False)
    fig.suptitle("basins of attraction (blue: converges to the cycle)", fontsize=9)
    return fig


def plot_basin_curves(rows) -> Figure:
    """How far each cycle forgives: the share of perturbed touchdowns that
    converge against the size of the perturbation box.

    One line per row over the box scale (log; 1 = the default box of ±40 ms
    in touchdown time and ±1 m/s in touchdown speed, the top axis in ms): the
    robust optima solid with open markers, the sinusoids black and grey, the
    plain optima dashed, the co-designed hands dash-dotted.

    Parameters
    ----------
    rows : sequence of ComparisonRow
        The trajectories; rows without a basin curve are left out.
    """
    shown = [r for r in rows if r.basin is not None and r.basin.curve]
    fig = new_figure((7.5, 4.6))
    ax = fig.subplots()
    # Grey (C7) is the sine's: the other rows take the rest of the cycle and a
    # dark red; robust rows solid with their own markers (their curves can
    # coincide), co-designed hands dash-dotted, the plain optima dashed.
    palette = [f"C{k}" for k in (0, 1, 2, 3, 4, 5, 6, 8, 9)] + ["#7f0000"]
    robust_markers = "sD^vP"
    others = robust_rows = 0
    for row in shown:
        scales = [s for s, _ in row.basin.curve]
        shares = [100 * v for _, v in row.basin.curve]
        style = {"paper": ("k", "-", 2.0, "o"), "sine": ("0.55", "-", 2.0, "o")}.get(row.name)
        if style is None:
            if row.name.endswith("-robust"):
                style = (palette[others % len(palette)], "-", 1.3,
                         robust_markers[robust_rows % len(robust_markers)])
                robust_rows += 1
            else:
                style = (palette[others % len(palette)], "-." if row.codesign else "--", 1.3,
                         "o")
            others += 1
        ax.plot(scales, shares, marker=style[3], ms=4, color=style[0], ls=style[1],
                lw=style[2], label=row.label, markerfacecolor="none" if style[3] != "o"
                else style[0])
    ax.set_xscale("log")
    ax.set_xlabel("size of the perturbation box [-] (1: ±40 ms, ±1 m/s)")
    ax.set_ylabel("starts that converge to the cycle [%]")
    ax.set_ylim(-3, 103)
    ax.grid(alpha=0.3, which="both")
    top = ax.secondary_xaxis("top", functions=(lambda x: 40 * x, lambda x: x / 40))
    top.set_xlabel("half width in touchdown time [ms]")
    fig.legend(loc="outside right upper", fontsize=7.5)
    return fig


def plot_codesign(study, rows) -> Figure:
    """The co-designed hands on the axes of the hand-stiffness study: stable
    share of the maps, hand contact time and peak hand force against K_H.

    Three panels over K_H [N/m] (log): the stable share of the study's
    (A, z0) and (A, T) maps, the hand contact time t_H [ms] and the peak hand
    force max |F_H| [N] of the paper trajectory in the study; each row is
    marked at its own K_H (a vertical line on the top panel).

    Parameters
    ----------
    study : xarray.Dataset
        A hand-stiffness study (:mod:`analysis.stiffness_study`), with
        ``hand_stiffness``, ``az_stable_fraction``, ``at_stable_fraction``,
        ``nominal_hand_contact_time`` and ``nominal_peak_hand_force``.
    rows : sequence of ComparisonRow
        The hands to mark (K_H from their parameters, t_H and max |F_H| from
        their orbits); rows without an orbit are left out.
    """
    fig = new_figure((7.0, 6.0))
    axes = fig.subplots(3, 1, sharex=True)
    order = np.argsort(study["hand_stiffness"].values, kind="stable")
    k = study["hand_stiffness"].values[order]
    for name, label in (("az_stable_fraction", "(A, z0) map"), ("at_stable_fraction", "(A, T) map")):
        axes[0].semilogx(k, study[name].values[order], "o-", ms=3, label=label)
    axes[1].semilogx(k, study["nominal_hand_contact_time"].values[order] * 1e3, "o-", ms=3,
                     color="#009E73", label="paper trajectory (study)")
    axes[2].semilogx(k, study["nominal_peak_hand_force"].values[order], "o-", ms=3,
                     color="#CC79A7", label="paper trajectory (study)")
    for row in rows:
        if not row.orbit.is_orbit:
            continue
        kh = row.params.hand.stiffness
        m = row.orbit.metrics
        colour = _COLOURS.get(row.name, "#CC79A7")
        style = dict(marker="*" if row.codesign else "x", ms=11, ls="none", color=colour,
                     label=row.label)
        axes[1].plot(kh, m.hand_contact_time * 1e3, **style)
        axes[2].plot(kh, m.peak_hand_force, **style)
        axes[0].axvline(kh, color=colour, lw=0.8, ls="--" if row.codesign else ":")
    axes[0].set_ylabel("stable share")
    axes[1].set_ylabel("t_H [ms]")
    axes[2].set_ylabel("max |F_H| [N]")
    axes[2].set_yscale("log")
    axes[2].set_xlabel("hand stiffness K_H [N/m]")
    axes[0].set_title("co-designed hands on the axes of the hand-stiffness study")
    axes[0].legend(fontsize=7)
    axes[2].legend(fontsize=7, ncol=2)
    return fig
