"""Writing the figures of a comparison (for ``dribble compare`` and the report)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from analysis.optimal.problem import HandLimits
from reports import optimal_plots as plots

__all__ = ["COMPARISON_FIGURES", "save_comparison_figures", "OPTIMUM_FIGURES",
           "save_optimum_figures"]

#: File name and caption of the figures ``dribble optimize`` writes beside
#: its trajectory file.
OPTIMUM_FIGURES = {
    "trajectory.png": "The optimum's hand height, velocity and acceleration (with the robot's "
                      "limits) and the ball's height over one cycle, from the floor touchdown, "
                      "against the paper's sinusoid; both played back on the 1-DoF engine.",
    "forces.png": "Hand and floor contact forces over that cycle.",
}


@dataclass(frozen=True)
class _Drawn:
    """What the comparison's plots read of a row: its name, legend label
    and whether its fingers are co-designed (dashed)."""

    name: str
    label: str
    codesign: bool = False

#: File name and caption of every comparison figure.
COMPARISON_FIGURES = {
    "compare_trajectories.png": "Hand height, velocity and acceleration (with the robot's limits) "
                                "and the ball's height over one cycle, from the floor touchdown.",
    "compare_forces.png": "Hand and floor contact forces over one cycle.",
    "compare_power.png": "Hand power |F_H dz_H/dt| over one cycle.",
    "compare_multipliers.png": "Multipliers of every cycle in the unit circle.",
    "compare_basins.png": "Basins of attraction on a grid of perturbed touchdowns (time and speed).",
    "compare_basin_curves.png": "Basin curves: the share of perturbed touchdowns that converge "
                                "against the size of the perturbation box (each start iterated "
                                "until it converged or provably left).",
}
CODESIGN_FIGURE = "compare_codesign.png"


def save_comparison_figures(comparison, out_dir, params, study=None, dpi: int = 150) -> list[str]:
    """Draw and save the figures of a :class:`analysis.optimal.comparison.Comparison`
    (each row's cycle, multipliers and basin); with a stiffness study also the
    co-designed hands on its axes. Returns the file names.

    Parameters
    ----------
    comparison : Comparison
        The rows and co-design rows to draw (each with its ``cycle`` series).
    out_dir : path
        An existing folder; the files of :data:`COMPARISON_FIGURES` (and
        ``compare_codesign.png`` with a study) are written there.
    params : ParameterSet
        The parameter point, for the robot's hand limits drawn on the hand
        velocity and acceleration (:meth:`HandLimits.of`).
    study : xarray.Dataset, optional
        A hand-stiffness study (:mod:`analysis.stiffness_study`); with it the
        ``paper`` row and the co-design rows are drawn on its axes.
    dpi : int
        Resolution of the PNG files [dots per inch].
    """
    out_dir = Path(out_dir)
    rows = comparison.rows + comparison.codesign_rows
    series = [row.cycle for row in rows]
    figures = {
        "compare_trajectories.png": plots.plot_hand_trajectories(rows, series, HandLimits.of(params)),
        "compare_forces.png": plots.plot_contact_forces(rows, series),
        "compare_power.png": plots.plot_hand_power(rows, series),
        "compare_multipliers.png": plots.plot_comparison_multipliers(rows),
        "compare_basins.png": plots.plot_basins(rows),
        "compare_basin_curves.png": plots.plot_basin_curves(rows),
    }
    if study is not None:
        figures[CODESIGN_FIGURE] = plots.plot_codesign(study, [r for r in rows if r.name == "paper"]
                                                       + comparison.codesign_rows)
    for name, fig in figures.items():
        fig.savefig(out_dir / name, dpi=dpi)
    return list(figures)


def save_optimum_figures(objective: str, codesign: bool, series: dict, paper_series: dict | None,
                         params, out_dir, dpi: int = 150) -> list[str]:
    """Draw and save one optimum's cycle beside its trajectory file, the
    paper's sinusoid for reference (:data:`OPTIMUM_FIGURES`). Returns the
    file names.

    Parameters
    ----------
    objective : str
        The optimum's objective (its colour and legend).
    codesign : bool
        Its fingers are co-designed (drawn dashed).
    series : dict
        Its played-back cycle (:func:`~analysis.trajectory_measures.cycle_series`).
    paper_series : dict or None
        The paper sinusoid's cycle, or None to leave it out.
    params : ParameterSet
        The parameter point, for the robot's hand limits (:meth:`HandLimits.of`).
    out_dir : path
        An existing folder.
    dpi : int
        Resolution of the PNG files [dots per inch].
    """
    rows = [_Drawn(objective, f"{objective} (co-design)" if codesign else objective, codesign)]
    drawn = [series]
    if paper_series is not None:
        rows.insert(0, _Drawn("paper", "paper sinusoid"))
        drawn.insert(0, paper_series)
    figures = {"trajectory.png": plots.plot_hand_trajectories(rows, drawn, HandLimits.of(params)),
               "forces.png": plots.plot_contact_forces(rows, drawn)}
    for name, fig in figures.items():
        fig.savefig(Path(out_dir) / name, dpi=dpi)
    return list(figures)
