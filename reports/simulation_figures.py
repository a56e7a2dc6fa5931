"""Writing the outputs of a simulation run (for ``dribble simulate`` and the report)."""

from __future__ import annotations

from pathlib import Path

from reports.animation import animate
from reports.robot_plots import arm_figure
from reports.run_plots import (forces_figure, lateral_figure, observer_error_figure,
                               time_series_figure)

__all__ = ["TIMESERIES_FILE", "save_simulation", "SIMULATION_FIGURES", "run_figures"]

TIMESERIES_FILE = "timeseries.nc"
#: File name pattern and caption of every figure of a run.
SIMULATION_FIGURES = {
    "time_series.png": "Distance d_B, azimuth φ_B and height z over time, of the ball (its "
                       "bottom-to-top band in z), the hand (finger middle, finger plane), the "
                       "observer's estimate (dashed) and the set-point (dotted): the first "
                       "cycles in detail with the contacts shaded, and the whole run.",
    "lateral.png": "Ball distance and azimuth against their set-points, the ball's distance "
                   "from the set-point, and the top view of the paths.",
    "forces.png": "Contact forces over the last two cycles: the fingers' force on the hand "
                  "(hand frame, normal and tangential) and the floor's force on the ball "
                  "(normal and tangential), with one finger and one floor contact zoomed.",
    "observer_error.png": "Distance between the observer's estimate and the ball.",
    "arm.png": "The full robot (robot lwr) over the last two cycles: the hand's height "
               "against the impedance set-point, the motor torques against their limits, "
               "and the wrist sensor's vertical force before and after the hand's own load "
               "is taken out, with the ball's true contact force.",
}
#: Caption of the GIF of a ``tracking`` run.
_ANIMATION_CAPTION = ("Animation of the tracking run: top view and side view of the ball, the "
                     "fingers and the moving set-point, in real time.")


def run_figures(result) -> dict:
    """The figures of a run, by the file name :func:`save_simulation` gives them.

    Parameters
    ----------
    result : SimulationResult
        The run (:class:`sim.results.SimulationResult`); ``lateral.png`` only
        for a scenario with lateral control, ``arm.png`` only for the full robot.

    Returns
    -------
    dict
        {file name: :class:`matplotlib.figure.Figure`}, the keys of
        :data:`SIMULATION_FIGURES`.
    """
    figures = {"time_series.png": time_series_figure(result),
               "forces.png": forces_figure(result),
               "observer_error.png": observer_error_figure([result])}
    if result.scenario.lateral:
        figures["lateral.png"] = lateral_figure(result)
    if "motor_torque" in result.log:
        figures["arm.png"] = arm_figure(result)
    return figures


def save_simulation(result, out_dir, dpi: int = 120, animation: bool = True) -> dict:
    """Write ``DIR/timeseries.nc`` (docs/cli.rst), the figures and, for
    ``tracking``, ``DIR/tracking.gif``. Returns {file name: caption}.

    Parameters
    ----------
    result : SimulationResult
        The run (:class:`sim.results.SimulationResult`); ``lateral.png`` only
        for a scenario with lateral control.
    out_dir : path
        DIR, the folder to write (created).
    dpi : int
        Resolution of the PNG figures [dots per inch].
    animation : bool
        Write the GIF of a ``tracking`` run (:func:`~reports.animation.animate`).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result.to_dataset().to_netcdf(out / TIMESERIES_FILE)
    files = {TIMESERIES_FILE: "The time series (xarray/NetCDF)."}
    for name, fig in run_figures(result).items():
        fig.savefig(out / name, dpi=dpi)
        files[name] = SIMULATION_FIGURES[name]
    if animation and result.scenario.name == "tracking":
        animate(result, out / "tracking.gif")
        files["tracking.gif"] = _ANIMATION_CAPTION
    return files
