"""Plot of a bifurcation diagram (:func:`analysis.bifurcation.bifurcation_diagram`).

Only draws what the dataset holds; nothing is solved here. The figure is
made by :func:`reports.canvas.new_figure`: a :class:`~matplotlib.figure.Figure`
on its own Agg canvas (no :mod:`matplotlib.pyplot`, no window, no global
state).

Symbols follow the paper: z_B ball centre height, λ multipliers of the return
map DP_S^k, T hand period. All quantities are in SI units.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from analysis.bifurcation import flip_values
from analysis.fixed_points import STATUSES
from reports.canvas import new_figure

__all__ = ["plot_bifurcation", "BIFURCATION_SIZE"]

#: Figure size [in]: a full-width figure of a two-column paper.
BIFURCATION_SIZE = (7.0, 6.2)

# Colour-blind-safe (Okabe–Ito) colours and markers that stay distinct in grey print.
_COLOURS = {1: "#0072B2", 2: "#D55E00", 4: "#009E73"}
_MARKERS = {1: "o", 2: "s", 4: "^"}
_OTHER_COLOURS = ("#CC79A7", "#E69F00", "#56B4E9", "#000000")
_STABLE = STATUSES.index("stable")


def _style(k: int, index: int) -> tuple[str, str]:
    colour = _COLOURS.get(k, _OTHER_COLOURS[index % len(_OTHER_COLOURS)])
    return colour, _MARKERS.get(k, "D")


def _draw_series(ax, x, y, status, branch, colour, marker, size, z=2.0) -> None:
    """Markers of one series (filled: stable, hollow: unstable) and thin lines
    between neighbouring values of the same continued branch (solid between
    stable orbits, dashed otherwise)."""
    present = (status >= 0) & np.isfinite(y)
    stable = present & (status == _STABLE)
    unstable = present & ~stable
    solid, dashed = [], []
    for i in range(x.size - 1):
        if present[i] and present[i + 1] and branch[i] == branch[i + 1]:
            seg = [(x[i], y[i]), (x[i + 1], y[i + 1])]
            (solid if stable[i] and stable[i + 1] else dashed).append(seg)
    if solid:
        ax.add_collection(LineCollection(solid, colors=colour, linewidths=1.0, zorder=z))
    if dashed:
        ax.add_collection(LineCollection(dashed, colors=colour, linewidths=0.9,
                                         linestyles=(0, (3, 2)), zorder=z))
    ax.plot(x[stable], y[stable], ls="none", marker=marker, ms=size, color=colour,
            mec=colour, zorder=z + 1)
    ax.plot(x[unstable], y[unstable], ls="none", marker=marker, ms=size, mfc="white",
            mec=colour, mew=1.1, zorder=z + 1)


def _axis_label(ds: xr.Dataset) -> str:
    attrs = ds["value"].attrs
    key = attrs.get("parameter", "parameter")
    symbol = attrs.get("symbol")
    unit = attrs.get("units", "-")
    sym = f", ${symbol}$" if symbol else ""
    return f"{key}{sym} [{unit}]"


def plot_bifurcation(ds: xr.Dataset) -> Figure:
    """Bifurcation diagram: apex heights and multiplier moduli against a parameter.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`analysis.bifurcation.bifurcation_diagram`.

    Returns
    -------
    matplotlib.figure.Figure
        Two stacked axes sharing the parameter axis. Top: apex height z_apex of
        the ball centre [m] of every orbit (a period-k orbit contributes its k
        bounces). Bottom: the moduli |λ_1| ≥ |λ_2| of the multipliers of DP_S^k
        with the stability boundary |λ| = 1. Filled markers are stable orbits,
        hollow ones unstable; each period multiple has its own colour and
        marker; thin lines join neighbouring values of one continued branch.
        Dotted vertical lines mark the flips (a real multiplier crossing −1)
        of the branches, where period-2k orbits are born.
    """
    fig = new_figure(BIFURCATION_SIZE)
    ax_z, ax_l = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    x = np.asarray(ds["value"].values, dtype=float)
    ks = [int(k) for k in ds["period_multiple"].values]
    handles: list = []
    max_modulus = 0.0
    any_orbit = False

    for index, k in enumerate(ks):
        sub = ds.sel(period_multiple=k)
        colour, marker = _style(k, index)
        status = sub["orbit_status"].values  # (value, orbit)
        branch = sub["branch"].values
        apex = sub["apex_height"].values  # (value, orbit, bounce)
        moduli = sub["multiplier_modulus"].values  # (value, orbit, multiplier)
        if np.any(status >= 0):
            any_orbit = True
            max_modulus = max(max_modulus, float(np.nanmax(moduli)))
        for j in range(status.shape[1]):
            for n in range(min(k, apex.shape[2])):
                _draw_series(ax_z, x, apex[:, j, n], status[:, j], branch[:, j], colour, marker,
                             5.5 if k == 1 else 4.5)
            for m, size in ((0, 5.0), (1, 3.0)):
                _draw_series(ax_l, x, moduli[:, j, m], status[:, j], branch[:, j], colour, marker,
                             size if k == 1 else size - 0.8)
        name = "period 1 (T)" if k == 1 else f"period {k} ({k}T)"
        if k > 1:
            name += ", all bounces"
        if np.any(status == _STABLE):
            handles.append(Line2D([], [], ls="-", lw=1.0, marker=marker, ms=5, color=colour,
                                  label=f"{name}: stable"))
        if np.any((status >= 0) & (status != _STABLE)):
            handles.append(Line2D([], [], ls=(0, (3, 2)), lw=0.9, marker=marker, ms=5,
                                  color=colour, mfc="white", mew=1.1, label=f"{name}: unstable"))
        if not np.any(status >= 0):
            handles.append(Line2D([], [], ls="none", marker=marker, ms=5, color=colour, alpha=0.35,
                                  label=f"period {k} ({k}T): no orbit in this range"))

    # Flips of every branch: where the period-2k orbits branch off.
    flips = sorted({(v, k) for k in ks for v in flip_values(ds, k)})
    symbol = ds["value"].attrs.get("symbol")
    unit = ds["value"].attrs.get("units", "")
    where = f"${symbol}$" if symbol else "at"
    for v, k in flips:
        for ax in (ax_z, ax_l):
            ax.axvline(v, color="0.35", lw=0.9, ls=":", zorder=1)
        ax_z.annotate(f"flip of period {k}\n{where} = {v:.4g} {unit}",
                      (v, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -3),
                      textcoords="offset points", ha="left", va="top", fontsize="x-small",
                      color="0.25")
    if flips:
        handles.append(Line2D([], [], ls=":", lw=0.9, color="0.35",
                              label=r"flip: real $\lambda$ crosses $-1$"))

    # Bottom panel: the stability boundary and the stable band.
    ax_l.axhline(1.0, color="0.15", lw=1.2, zorder=1.5)
    handles.append(Line2D([], [], color="0.15", lw=1.2, label=r"$|\lambda| = 1$"))
    log = max_modulus > 5.0
    if log:
        ax_l.set_yscale("log")
        ax_l.set_ylim(top=max_modulus * 1.6)
    else:
        ax_l.set_ylim(0.0, max(1.15, 1.08 * max_modulus))
    lo, hi = ax_l.get_ylim()
    ax_l.axhspan(lo if log else 0.0, 1.0, color=_COLOURS[4], alpha=0.07, lw=0, zorder=0)
    handles.append(Line2D([], [], color="0.5", ls="none", marker="o", ms=5,
                          label=r"$|\lambda_1|$ (large marker)"))
    handles.append(Line2D([], [], color="0.5", ls="none", marker="o", ms=3,
                          label=r"$|\lambda_2|$ (small marker)"))

    if not any_orbit:
        ax_z.text(0.5, 0.5, "no dribbling orbit found in this range", ha="center", va="center",
                  transform=ax_z.transAxes, color="0.3")
    ax_z.set_ylabel(r"apex height of the ball centre $z_{\mathrm{apex}}$ [m]")
    ax_l.set_ylabel(r"multiplier moduli $|\lambda|$ of $DP_S^k$ [-]")
    ax_l.set_xlabel(_axis_label(ds))
    if x.size > 1:
        pad = 0.02 * (x[-1] - x[0])
        ax_l.set_xlim(x[0] - pad, x[-1] + pad)
    ax_z.autoscale_view()
    for ax in (ax_z, ax_l):
        ax.grid(True, color="0.92", lw=0.8)
        ax.set_axisbelow(True)
    fig.legend(handles=handles, loc="outside upper center", ncols=3, fontsize="small",
               frameon=False)
    return fig
