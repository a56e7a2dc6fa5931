"""Reports: figures and tables of the results (``dribble report``).

The top layer below the command line: reports call :mod:`analysis` (its
studies, :mod:`analysis.studies`) and read results of :mod:`sim` and
:mod:`controllers`, and turn them into PNG figures, CSV/HTML tables and JSON
data; they compute nothing themselves.

* :mod:`reports.builder` — runs the studies and writes the report directory
  (:mod:`reports.layout` names its files);
* :mod:`reports.tables`, :mod:`reports.html` — the tables and the page;
* :mod:`reports.figures`, :mod:`reports.region_plots`,
  :mod:`reports.bifurcation_plots`, :mod:`reports.stiffness_plots`,
  :mod:`reports.optimal_plots`, :mod:`reports.closed_loop_plots`,
  :mod:`reports.robot_plots`, :mod:`reports.finger_plots` — drawing: results
  in, matplotlib figures out;
* :mod:`reports.run_plots` (a closed-loop run over time),
  :mod:`reports.animation` (its GIF), :mod:`reports.filter_plots` (the
  observer's filters), :mod:`reports.decay_plots` (the decay against the
  1-DoF analysis) — the figures of the 6-DoF simulation, reading a run's log
  through :mod:`reports.run_log`;
* :mod:`reports.canvas` — every figure's factory (:func:`new_figure`), the
  fixed-inch grids and the look of the run figures;
* :mod:`reports.optimal_figures` and :mod:`reports.simulation_figures` write
  a study's figures to files.
"""

import lazy_loader

_EXPORTS = {
    "bifurcation_plots": ["plot_bifurcation", "BIFURCATION_SIZE"],
    "canvas": ["new_figure", "grid_kw", "fixed_grid", "BALL_COLOUR", "HAND_COLOUR",
               "FINGER_COLOUR", "ESTIMATE_COLOUR", "SETPOINT_COLOUR", "FINGER_SHADE",
               "FLOOR_SHADE", "AXES_TITLE", "legend_right", "shade_spans", "ensure_span",
               "top_view_limits", "equal_axes"],
    "builder": ["build_report"],
    "closed_loop_plots": ["STATUS_COLOURS", "noise_figure", "mismatch_figure", "tracking_figure"],
    "robot_plots": ["poles_figure", "stroke_figure", "arm_figure"],
    "figures": ["plot_orbit_time_series", "plot_multipliers", "plot_message", "save_figure"],
    "html": ["render_index"],
    "optimal_figures": ["COMPARISON_FIGURES", "save_comparison_figures", "OPTIMUM_FIGURES",
                        "save_optimum_figures"],
    "optimal_plots": [
        "plot_hand_trajectories", "plot_contact_forces", "plot_hand_power",
        "plot_comparison_multipliers", "plot_basins", "plot_basin_curves", "plot_codesign"
    ],
    "region_plots": ["plot_region", "BOUNDARY_STYLE", "axis_label"],
    "simulation_figures": ["TIMESERIES_FILE", "save_simulation", "SIMULATION_FIGURES",
                           "run_figures"],
    "run_plots": ["time_series_figure", "lateral_figure", "forces_figure",
                  "observer_error_figure"],
    "run_log": ["hand_rotations", "HandPoints", "hand_points", "plane_height",
                "setpoint_xy", "FLOOR_CONTACT", "FINGER_CONTACT",
                "contact_intervals", "window_rows", "thinned_rows", "contact_window"],
    "animation": ["animation_figure", "frame_rows", "animate"],
    "filter_plots": ["bode_figure"],
    "finger_plots": ["FINGER_FIGURE_SIZE", "finger_reading_figure"],
    "decay_plots": ["decay_figure"],
    "stiffness_plots": ["plot_stiffness_regions", "plot_stiffness_trends", "format_stiffness"],
    "tables": [
        "METRIC_HEADER", "PARAMETER_HEADER", "VALIDATION_HEADER",
        "SIMULATION_HEADER", "metric_rows", "parameter_rows", "comparison_table",
        "validation_rows", "simulation_rows", "write_csv", "finite", "NOISE_HEADER",
        "MISMATCH_HEADER", "TRACKING_HEADER", "noise_rows", "mismatch_rows", "tracking_rows",
        "RECOVERY_HEADER", "recovery_rows", "COLUMNS_HEADER", "column_rows", "POLES_HEADER",
        "pole_rows", "STROKE_HEADER", "stroke_rows", "ARM_TRAJECTORY_HEADER",
        "arm_trajectory_rows", "ARM_ROBUSTNESS_HEADER", "arm_robustness_rows", "POSTURE_HEADER",
        "posture_rows",
        "ARM_ASSUMPTIONS_TABLE", "ARM_ASSUMPTIONS_PAPER_TABLE", "ARM_ASSUMPTIONS_HEADER",
        "arm_assumption_rows"
    ],
}

# Public names load on first use (lazy_loader), so that ``import reports``
# costs nothing until a name is needed.
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs=_EXPORTS)
