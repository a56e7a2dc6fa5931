"""The files of a report directory (every one is listed in ``manifest.json``).

::

    index.html            self-contained page (inline CSS, figures referenced by name)
    orbit.png, multipliers.png, region_*.png, bifurcation.png, stiffness_*.png,
    compare_*.png, validation_decay.png, observer_*.png    figures
    metrics.csv           metric, value, unit of the nominal orbit
    parameters.csv        key, symbol, value, unit, provenance
    comparison.csv        the optima against the sinusoids
    validation.csv        the 6-DoF cycle against the 1-DoF orbit
    simulation.csv        the closed-loop scenarios
    noise_sweep.csv, mismatch.csv, tracking.csv   the closed-loop studies
    recovery.csv          each comparison row's 6-DoF replay, start by start
    robot_columns.csv, robot_poles.csv, robot_stroke.csv, robot_trajectories.csv,
    robot_robustness.csv  the full robot: 1-DoF / ideal / arm, the impedance loop's
                          poles, the stroke it follows, the trajectories, the disturbances
    orbit.json            Orbit.to_json(params) (the dribble fixed-point object)
    comparison.json       Comparison.to_json() (the dribble compare object)
    region_*.nc, bifurcation.nc, stiffness_study.nc,
    noise_sweep.nc, mismatch_*.nc                          datasets (NetCDF)
    optima/               the optima's trajectory files
    simulations/NAME/     each scenario's time series and figures
    sweeps/               the region sweeps' row logs
    manifest.json         {"figures": [...], "tables": [...], "data": [...], "index": ...}
"""

__all__ = ["TITLE", "ORBIT_FIGURE", "MULTIPLIER_FIGURE", "METRICS_TABLE", "PARAMETER_TABLE",
           "COMPARISON_TABLE", "VALIDATION_TABLE", "SIMULATION_TABLE", "ORBIT_DATA",
           "COMPARISON_DATA", "MANIFEST", "INDEX", "OPTIMA_DIR", "SIMULATIONS_DIR", "SWEEPS_DIR",
           "VALIDATED_OPTIMUM", "NOISE_TABLE", "MISMATCH_TABLE",
           "TRACKING_TABLE", "NOISE_DATA", "RECOVERY_TABLE", "ROBOT_COLUMNS_TABLE",
           "ROBOT_POLES_TABLE", "ROBOT_STROKE_TABLE", "ROBOT_TRAJECTORIES_TABLE",
           "ROBOT_ROBUSTNESS_TABLE", "ROBOT_POSTURE_TABLE"]

TITLE = "elastic-dribbling report"

ORBIT_FIGURE = "orbit.png"
MULTIPLIER_FIGURE = "multipliers.png"
METRICS_TABLE = "metrics.csv"
PARAMETER_TABLE = "parameters.csv"
COMPARISON_TABLE = "comparison.csv"
VALIDATION_TABLE = "validation.csv"
SIMULATION_TABLE = "simulation.csv"
NOISE_TABLE = "noise_sweep.csv"
MISMATCH_TABLE = "mismatch.csv"
TRACKING_TABLE = "tracking.csv"
NOISE_DATA = "noise_sweep.nc"
RECOVERY_TABLE = "recovery.csv"
ROBOT_COLUMNS_TABLE = "robot_columns.csv"
ROBOT_POLES_TABLE = "robot_poles.csv"
ROBOT_STROKE_TABLE = "robot_stroke.csv"
ROBOT_TRAJECTORIES_TABLE = "robot_trajectories.csv"
ROBOT_ROBUSTNESS_TABLE = "robot_robustness.csv"
ROBOT_POSTURE_TABLE = "robot_posture.csv"
ORBIT_DATA = "orbit.json"
COMPARISON_DATA = "comparison.json"
MANIFEST = "manifest.json"
INDEX = "index.html"
OPTIMA_DIR = "optima"
SIMULATIONS_DIR = "simulations"
SWEEPS_DIR = "sweeps"
#: The optimum played back in the vertical validation (from the comparison).
VALIDATED_OPTIMUM = "peak-power.json"
