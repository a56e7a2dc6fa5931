"""The figure of the finger reading (:func:`analysis.finger_reading.finger_reading_study`).

Like :mod:`reports.figures`, it only draws the study it is given and returns a
:class:`matplotlib.figure.Figure` on an explicit Agg canvas. Symbols follow the
paper: n_f beams of width b in parallel, K_H hand stiffness, F_H finger force,
t_H finger contact time; SI units (the contact time in ms on the axis).
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from analysis.finger_reading import FINGER_MODELS, FingerReadingStudy
from reports.canvas import new_figure

__all__ = ["FINGER_FIGURE_SIZE", "finger_reading_figure"]

#: Size of the figure [in].
FINGER_FIGURE_SIZE = (9.0, 3.8)

# Okabe–Ito, one colour per model.
_COLOURS = {"one_dof": "#0072B2", "ideal": "#009E73", "lwr": "#D55E00"}
_PAPER = "k"


def _bars(ax, study: FingerReadingStudy, value, unit_scale: float, fmt: str) -> None:
    """One group of bars per reading, one bar per model; a hatched bar is a
    run that did not dribble, a missing value is written ``n/a``."""
    models = study.models
    width = 0.8 / max(len(models), 1)
    for j, model in enumerate(models):
        for i, reading in enumerate(study.readings):
            run = reading.run(model)
            if run is None:
                continue
            x = i + (j - (len(models) - 1) / 2) * width
            v = value(run)
            shown = v * unit_scale if math.isfinite(v) else 0.0
            ax.bar(x, shown, width * 0.92, color=_COLOURS[model],
                   hatch=None if run.dribbles else "//", edgecolor="white" if run.dribbles
                   else "k", linewidth=0.5)
            ax.text(x, shown, (fmt.format(shown) if math.isfinite(v) else "n/a"),
                    ha="center", va="bottom", fontsize=7)
    ax.set_xticks(np.arange(len(study.readings)),
                  [f"$n_f$ = {r.fingers}\n$K_H$ = {r.hand_stiffness:.0f} N/m"
                   for r in study.readings])
    ax.set_xlabel("reading: beams of width b in parallel")
    ax.grid(axis="y", alpha=0.3)


def finger_reading_figure(study: FingerReadingStudy) -> Figure:
    """Peak finger force and contact time of each reading on each model.

    Left: the peak finger force max |F_H| [N], with the paper's peak on the
    full robot (paper Fig. 14, :attr:`~analysis.finger_reading.FingerReadingStudy.paper_peak_force`)
    as a dashed line; right: the finger contact time t_H [ms]. A hatched bar
    is a run that did not dribble (:attr:`~analysis.finger_reading.ModelRun.dribbles`).

    Parameters
    ----------
    study : analysis.finger_reading.FingerReadingStudy
        The readings.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure(FINGER_FIGURE_SIZE)
    force, contact = fig.subplots(1, 2)
    _bars(force, study, lambda r: r.peak_hand_force, 1.0, "{:.1f}")
    force.axhline(study.paper_peak_force, color=_PAPER, linestyle="--", linewidth=1.2, zorder=3)
    force.set_ylabel(r"peak finger force max $|F_H|$ [N]")
    force.set_title("peak finger force", fontsize=10)
    _bars(contact, study, lambda r: r.hand_contact_time, 1e3, "{:.0f}")
    contact.set_ylabel(r"finger contact time $t_H$ [ms]")
    contact.set_title("finger contact time per cycle", fontsize=10)
    handles = [Patch(color=_COLOURS[m], label=FINGER_MODELS[m]) for m in study.models]
    handles.append(force.get_lines()[0])
    handles[-1].set_label(f"paper, full robot (paper Fig. 14): ≈ {study.paper_peak_force:g} N")
    handles.append(Patch(facecolor="white", edgecolor="k", hatch="//",
                         label="did not dribble"))
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    return fig
