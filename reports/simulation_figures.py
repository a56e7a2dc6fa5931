"""Writing the outputs of a simulation run (for ``dribble simulate`` and the report)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from reports import simulation_plots as plots

__all__ = ["TIMESERIES_FILE", "save_simulation", "SIMULATION_FIGURES"]

TIMESERIES_FILE = "timeseries.nc"
#: File name pattern and caption of every figure of a run.
SIMULATION_FIGURES = {
    "time_series.png": "Ball (solid), observer estimate (dashed), set-point (dotted) and finger "
                       "plane over time, per axis.",
    "lateral.png": "Ball distance and azimuth against their set-points, and the top view.",
    "forces.png": "Finger force on the ball in the hand frame and the floor force.",
    "observer_error.png": "Distance between the observer's estimate and the ball.",
}


def save_simulation(result, out_dir, dpi: int = 120, animation: bool = True) -> dict:
    """Write ``DIR/timeseries.nc`` (INTERFACE.md), the figures and, for
    ``tracking``, ``DIR/tracking.gif``. Returns {file name: caption}.

    Parameters
    ----------
    result : SimulationResult
        The run (:class:`sim.scenarios.SimulationResult`); ``lateral.png`` only
        for a scenario with lateral control.
    out_dir : path
        DIR, the folder to write (created).
    dpi : int
        Resolution of the PNG figures [dots per inch].
    animation : bool
        Write the GIF of a ``tracking`` run (:func:`~reports.simulation_plots.animate`).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result.to_dataset().to_netcdf(out / TIMESERIES_FILE)
    files = {TIMESERIES_FILE: "The time series (xarray/NetCDF)."}
    figures = {"time_series.png": plots.time_series_figure(result),
               "forces.png": plots.forces_figure(result),
               "observer_error.png": plots.observer_error_figure([result])}
    if result.scenario.lateral:
        figures["lateral.png"] = plots.lateral_figure(result)
    for name, fig in figures.items():
        fig.savefig(out / name, dpi=dpi)
        plt.close(fig)
        files[name] = SIMULATION_FIGURES[name]
    if animation and result.scenario.name == "tracking":
        plots.animate(result, out / "tracking.gif")
        files["tracking.gif"] = "Animation of the tracking run (top and side view)."
    return files
