"""Figures of the hand-stiffness study (:func:`analysis.stiffness_study.run_stiffness_study`).

Like :mod:`reports.figures`, these functions only draw the dataset they are
given and return :class:`matplotlib.figure.Figure` objects on an explicit Agg
canvas (no pyplot, no window, no global figure state).

Symbols follow the paper: A amplitude, z_0 offset and T period of the hand
trajectory, K_H hand stiffness, F_H hand (finger) force, z_H finger-plane
height, t_H hand contact time, ρ spectral radius of the return-map Jacobian
(stable iff ρ < 1). All quantities are in SI units.
"""

from __future__ import annotations

import json

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from reports.canvas import new_figure

__all__ = ["plot_stiffness_regions", "plot_stiffness_trends", "format_stiffness"]

# Colour-blind safe (Okabe-Ito), distinguishable in grey-scale print.
_AZ = "#0072B2"
_AT = "#D55E00"
_TIME = "#009E73"
_FORCE = "#CC79A7"
_POWER = "#E69F00"
_UNSTABLE = "0.45"   # an orbit exists but is unstable
_NO_ORBIT = "0.85"   # no dribbling orbit
_FAILED = "#000000"  # numerics failed

_MAP_LABELS = {
    "az": ("offset", r"offset $z_0$ [m]", r"$(A, z_0)$", "nominal_offset"),
    "at": ("period", r"period $T$ [s]", r"$(A, T)$", "nominal_period"),
}


def format_stiffness(k: float) -> str:
    """Mathtext of a stiffness, e.g. ``$K_H = 2.73\\times10^{3}$ N/m``, for
    ``k`` = K_H > 0 [N/m]: three significant digits, written plainly from
    0.1 to just under 1000 and in powers of ten outside."""
    exponent = int(np.floor(np.log10(k)))
    mantissa = k / 10.0**exponent
    if mantissa >= 9.995:
        mantissa, exponent = mantissa / 10.0, exponent + 1
    if -1 <= exponent <= 2:
        return f"$K_H = {k:.3g}$ N/m"
    return f"$K_H = {mantissa:.3g}\\times10^{{{exponent}}}$ N/m"


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around grid points (midpoints, half a step outside the ends)."""
    c = np.asarray(centres, dtype=float)
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def _status_codes(ds) -> dict[str, int]:
    names = json.loads(ds.attrs["status_names"])
    return {n: k for k, n in enumerate(names)}


def plot_stiffness_regions(ds, map: str = "az", ncols: int | None = None,
                           panel_size: tuple[float, float] = (2.1, 2.0)) -> Figure:
    """Stable regions of one map, one small panel per hand stiffness.

    Parameters
    ----------
    ds : xarray.Dataset
        Result of :func:`analysis.stiffness_study.run_stiffness_study`.
    map : {"az", "at"}
        ``"az"``: amplitude A [m] against offset z_0 [m]; ``"at"``: amplitude
        A [m] against period T [s].
    ncols : int, optional
        Panels per row (default: all in one row).
    panel_size : (float, float), optional
        Width and height of one panel [in].

    Returns
    -------
    matplotlib.figure.Figure
        Panels ordered by increasing K_H, each titled with K_H in N/m. Stable
        grid points are coloured by the spectral radius ρ of the best orbit
        (shared colour bar, 0 to 1); unstable orbits are dark grey, points
        without a dribbling orbit light grey, failed points black. A white
        cross marks the nominal point (the base parameters' A and z_0 or T).
    """
    if map not in _MAP_LABELS:
        raise ValueError(f"map: got {map!r}; allowed: {', '.join(_MAP_LABELS)}")
    y_dim, y_label, title, nominal_attr = _MAP_LABELS[map]
    status = ds[f"{map}_status"]
    radius = ds[f"{map}_spectral_radius"]
    codes = _status_codes(ds)
    order = np.argsort(ds["hand_stiffness"].values, kind="stable")
    n = order.size
    ncols = n if ncols is None else max(1, min(int(ncols), n))
    nrows = int(np.ceil(n / ncols))
    fig = new_figure((panel_size[0] * ncols + 1.1, panel_size[1] * nrows + 0.9))
    axes = np.atleast_1d(fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False)).ravel()

    x = ds["amplitude"].values
    y = ds[y_dim].values
    xe, ye = _edges(x), _edges(y)
    background = ListedColormap([_UNSTABLE, _NO_ORBIT, _FAILED])
    cmap = "viridis"
    mesh = None
    for slot, ax in enumerate(axes):
        if slot >= n:
            ax.set_visible(False)
            continue
        i = int(order[slot])
        st = status.isel(stiffness=i).transpose(y_dim, "amplitude").values
        rho = radius.isel(stiffness=i).transpose(y_dim, "amplitude").values
        # Background classes: 0 unstable orbit, 1 no orbit, 2 failed.
        cls = np.where(st == codes["failed"], 2, np.where(st == codes["no-orbit"], 1, 0))
        ax.pcolormesh(xe, ye, np.ma.masked_where(st == codes["stable"], cls), cmap=background,
                      vmin=-0.5, vmax=2.5, shading="flat", rasterized=True)
        mesh = ax.pcolormesh(xe, ye, np.ma.masked_where(st != codes["stable"], rho), cmap=cmap,
                             vmin=0.0, vmax=1.0, shading="flat", rasterized=True)
        nominal = (ds.attrs.get("nominal_amplitude"), ds.attrs.get(nominal_attr))
        if None not in nominal:
            ax.plot(*nominal, marker="x", ms=7, mew=2.0, color="white", ls="none")
            ax.plot(*nominal, marker="x", ms=5, mew=1.0, color="black", ls="none")
        frac = float(ds[f"{map}_stable_fraction"].values[i])
        ax.set_title(format_stiffness(float(ds["hand_stiffness"].values[i])), fontsize="medium")
        ax.text(0.03, 0.97, f"stable {100 * frac:.0f}%", transform=ax.transAxes, ha="left",
                va="top", fontsize="small",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        ax.tick_params(labelsize="small")
        if slot % ncols == 0:
            ax.set_ylabel(y_label)
        if slot // ncols == nrows - 1 or slot + ncols >= n:
            ax.set_xlabel(r"amplitude $A$ [m]")
            ax.xaxis.set_tick_params(labelbottom=True)
    bar = fig.colorbar(mesh, ax=[a for a in axes if a.get_visible()], shrink=0.9, pad=0.02)
    bar.set_label(r"spectral radius $\rho$ (stable)")
    handles = [Patch(color=_UNSTABLE, label=r"unstable orbit ($\rho \geq 1$)"),
               Patch(color=_NO_ORBIT, label="no dribbling orbit")]
    if np.any(status.values == codes["failed"]):
        handles.append(Patch(color=_FAILED, label="failed"))
    handles.append(Line2D([], [], marker="x", color="black", ls="none", label="nominal point"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize="small",
               frameon=False)
    fig.suptitle(f"Stable region in {title} against the hand stiffness $K_H$", fontsize="medium")
    return fig


def _series(ax, k, values, stable, colour, label, marker="o"):
    """A line through all finite values; filled markers where the orbit is stable,
    hollow ones where it is unstable."""
    finite = np.isfinite(values)
    ax.plot(k[finite], values[finite], color=colour, lw=1.5, label=label)
    s, u = finite & stable, finite & ~stable
    ax.plot(k[s], values[s], ls="none", marker=marker, ms=5, color=colour)
    ax.plot(k[u], values[u], ls="none", marker=marker, ms=5, mfc="white", mec=colour)


def plot_stiffness_trends(ds) -> Figure:
    """Stable area, contact time, peak force and peak power against K_H.

    Parameters
    ----------
    ds : xarray.Dataset
        Result of :func:`analysis.stiffness_study.run_stiffness_study`.

    Returns
    -------
    matplotlib.figure.Figure
        Four panels sharing a logarithmic K_H [N/m] axis: (a) the stable area
        fraction of the (A, z_0) and (A, T) maps; (b) the hand contact time
        t_H [s] at the nominal point with the spring reference π·sqrt(m_B/K_H);
        (c) the peak hand force max|F_H| [N] and (d) the peak hand power
        max|F_H·dz_H/dt| [W] at the nominal point. Filled markers: stable
        nominal orbit; hollow: unstable; no marker: no orbit (noted below the
        panels). A dotted line marks the base hand.
    """
    order = np.argsort(ds["hand_stiffness"].values, kind="stable")
    k = ds["hand_stiffness"].values[order]
    codes = _status_codes(ds)
    status = ds["nominal_status"].values[order]
    stable = status == codes["stable"]
    nominal = lambda name: ds[f"nominal_{name}"].values[order].astype(float)  # noqa: E731
    all_stable = np.ones(k.size, dtype=bool)

    fig = new_figure((7.2, 5.6))
    (ax_a, ax_t), (ax_f, ax_p) = fig.subplots(2, 2, sharex=True)
    _series(ax_a, k, ds["az_stable_fraction"].values[order], all_stable, _AZ,
            r"$(A, z_0)$ map at fixed $T$")
    _series(ax_a, k, ds["at_stable_fraction"].values[order], all_stable, _AT,
            r"$(A, T)$ map at fixed $z_0$", marker="s")
    ax_a.set_ylabel("stable area fraction [-]")
    top = np.nanmax(np.concatenate([ds["az_stable_fraction"].values, ds["at_stable_fraction"].values]))
    ax_a.set_ylim(0.0, min(1.0, 1.25 * top + 0.02) if np.isfinite(top) else 1.0)
    ax_a.legend(fontsize="small", loc="lower center")
    ax_a.set_title("(a) stable region", fontsize="medium", loc="left")

    _series(ax_t, k, nominal("hand_contact_time"), stable, _TIME, r"hand contact $t_H$")
    ax_t.plot(k, ds["spring_half_period"].values[order], color="0.3", lw=1.0, ls="--",
              label=r"$\pi\sqrt{m_B/K_H}$")
    ax_t.set_ylabel(r"contact time $t_H$ [s]")
    ax_t.legend(fontsize="small")
    ax_t.set_title("(b) hand contact time", fontsize="medium", loc="left")

    _series(ax_f, k, nominal("peak_hand_force"), stable, _FORCE, r"$\max|F_H|$")
    ax_f.set_ylabel(r"peak hand force $\max|F_H|$ [N]")
    ax_f.set_title("(c) peak hand force", fontsize="medium", loc="left")

    _series(ax_p, k, nominal("peak_hand_power"), stable, _POWER, r"$\max|F_H\,\dot z_H|$")
    ax_p.set_ylabel(r"peak hand power $\max|F_H\,\dot z_H|$ [W]")
    ax_p.set_title("(d) peak hand power", fontsize="medium", loc="left")

    base = ds.attrs.get("base_hand_stiffness")
    for ax in (ax_a, ax_t, ax_f, ax_p):
        ax.set_xscale("log")
        ax.grid(True, which="major", color="0.9")
        if base:
            ax.axvline(float(base), color="0.5", lw=0.8, ls=":", zorder=0)
    for ax, name in ((ax_t, "hand_contact_time"), (ax_f, "peak_hand_force"),
                     (ax_p, "peak_hand_power")):
        values = nominal(name)
        if np.any(values > 0):
            ax.set_yscale("log")
    for ax in (ax_f, ax_p):
        ax.set_xlabel(r"hand stiffness $K_H$ [N/m]")

    a, z0, t = (ds.attrs.get(n) for n in ("nominal_amplitude", "nominal_offset", "nominal_period"))
    note = "(b)-(d): best orbit at the nominal point"
    if None not in (a, z0, t):
        note += f" $A = {a:.3g}$ m, $z_0 = {z0:.3g}$ m, $T = {t:.3g}$ s"
    note += "; filled: stable, hollow: unstable; dotted: base hand"
    missing = [format_stiffness(kk) for kk, s in zip(k, status) if s >= codes["no-orbit"]]
    if missing:
        note += "\nno nominal orbit at " + ", ".join(missing)
    fig.text(0.5, 0.0, note, ha="center", va="bottom", fontsize="small", color="0.25")
    bottom = 0.07 if missing else 0.045  # room for the note [figure fraction]
    fig.get_layout_engine().set(rect=(0.0, bottom, 1.0, 1.0 - bottom))
    return fig
