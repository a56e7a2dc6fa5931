"""Figures of region maps: the map coloured by spectral radius with the
exactly located boundary curves drawn over it by type."""

from __future__ import annotations

import json

import numpy as np
from matplotlib import colors
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from reports.canvas import new_figure

__all__ = ["plot_region", "BOUNDARY_STYLE", "axis_label"]

#: Colour and line style of each boundary type.
BOUNDARY_STYLE = {
    "fold": ("#d62728", "-"),
    "flip": ("#1f77b4", "-"),
    "neimark-sacker": ("#9467bd", "--"),
    "grazing": ("#2ca02c", ":"),
}

_SYMBOLS = {
    "trajectory.amplitude": "A", "trajectory.offset": "z_0", "trajectory.period": "T",
    "hand.contact_distance": "l", "hand.finger_thickness": "h", "floor.stiffness": "K_F",
    "floor.damping": "D_F", "ball.mass": "m_B", "ball.radius": "r_B",
}


def axis_label(coord) -> str:
    """'symbol [unit]' of a dataset coordinate (paper symbols where known).

    Parameters
    ----------
    coord : xarray.DataArray
        A coordinate of a region map; its ``parameter`` attribute (else its
        name) is the parameter key, its ``units`` attribute the unit (left out
        when empty or ``-``).
    """
    key = coord.attrs.get("parameter", coord.name)
    unit = coord.attrs.get("units", "")
    symbol = _SYMBOLS.get(key)
    name = f"${symbol}$ ({key})" if symbol else key
    return f"{name} [{unit}]" if unit and unit != "-" else name


def plot_region(ds, segments: dict | None = None, title: str | None = None) -> Figure:
    """Region map: spectral radius ρ of the best orbit, stable (ρ < 1) in a
    sequential scale, unstable ones in a second scale, no orbit in grey; the
    boundary curves (``segments`` from :func:`analysis.boundaries.boundary_segments`)
    over it, coloured by type.

    The nominal point of the dataset's parameters is starred when it lies in
    the map.

    Parameters
    ----------
    ds : xarray.Dataset
        A region map (:mod:`analysis.sweep`): ``status`` and
        ``spectral_radius`` (orbit 0, the best, drawn) on the coordinates
        ``x`` and ``y`` (at least two values each), and the attributes
        ``status_names``, ``params``, ``x_key``, ``y_key`` and
        ``period_multiple``.
    segments : dict, optional
        Boundary type (:data:`BOUNDARY_STYLE`) → line pieces in (x, y).
    title : str, optional
        The title; by default the period multiple and the grid size.
    """
    fig = new_figure((7.0, 5.2))
    ax = fig.add_subplot()
    names = json.loads(ds.attrs["status_names"])
    status = ds["status"].values
    rho = ds["spectral_radius"].isel(orbit=0).values
    x, y = ds["x"].values, ds["y"].values
    stable = status == names.index("stable")
    has_orbit = np.isin(status, [names.index(s) for s in ("stable", "unstable", "flip",
                                                          "complex-unstable")])
    ax.pcolormesh(x, y, np.where(has_orbit, np.nan, 1.0), cmap=colors.ListedColormap(["#d9d9d9"]),
                  shading="nearest", vmin=0, vmax=1)
    stable_mesh = ax.pcolormesh(x, y, np.where(stable, rho, np.nan), cmap="viridis",
                                shading="nearest", vmin=0.0, vmax=1.0)
    unstable_rho = np.where(has_orbit & ~stable, rho, np.nan)
    if np.any(np.isfinite(unstable_rho)):
        top = max(float(np.nanmax(unstable_rho)), 1.01)
        unstable_mesh = ax.pcolormesh(x, y, unstable_rho, cmap="Oranges", shading="nearest",
                                      norm=colors.LogNorm(vmin=1.0, vmax=top))
        fig.colorbar(unstable_mesh, ax=ax, label=r"unstable: $\rho$ (log)", pad=0.01)
    fig.colorbar(stable_mesh, ax=ax, label=r"stable: spectral radius $\rho$", pad=0.01)
    handles = [Patch(color="#d9d9d9", label="no dribbling orbit")]
    for kind, pieces in (segments or {}).items():
        if not pieces:
            continue
        colour, style = BOUNDARY_STYLE[kind]
        ax.add_collection(LineCollection(pieces, colors=colour, linestyles=style, linewidths=2.2))
        handles.append(Line2D([], [], color=colour, linestyle=style, linewidth=2.2,
                              label=f"{kind} boundary"))
    params = json.loads(ds.attrs["params"])
    nominal = [params[k.split(".")[0]][k.split(".")[1]] if "." in k else params[k]
               for k in (ds.attrs["x_key"], ds.attrs["y_key"])]
    if x[0] <= nominal[0] <= x[-1] and y[0] <= nominal[1] <= y[-1]:
        ax.plot(*nominal, marker="*", color="white", markeredgecolor="black", markersize=13,
                linestyle="none")
        handles.append(Line2D([], [], marker="*", color="white", markeredgecolor="black",
                              markersize=11, linestyle="none", label="nominal point"))
    ax.set_xlabel(axis_label(ds["x"]))
    ax.set_ylabel(axis_label(ds["y"]))
    ax.set_xlim(x[0] - 0.5 * (x[1] - x[0]), x[-1] + 0.5 * (x[1] - x[0]))
    ax.set_ylim(y[0] - 0.5 * (y[1] - y[0]), y[-1] + 0.5 * (y[1] - y[0]))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3,
              fontsize=8, frameon=False)
    hand = ", the arm's hand (arm-aware model)" if ds.attrs.get("robot") == "lwr" else ""
    ax.set_title(title or f"Period-{ds.attrs['period_multiple']} dribbling orbits{hand} "
                          f"({ds.sizes['x']}×{ds.sizes['y']} grid)")
    return fig
