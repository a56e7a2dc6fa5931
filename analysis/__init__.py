"""Analysis of the dribbling cycle on the models of :mod:`sim`.

* :mod:`analysis.return_maps` — stroboscopic and floor-touchdown maps, exact Jacobians;
* :mod:`analysis.fixed_points` — Newton's method from a guess, multipliers,
  classification; :mod:`analysis.orbit_search` — every orbit of a parameter
  point in a stated box (:func:`search_orbits`, :func:`best_orbit`), and the
  orbit that the 6-DoF runs start on (:func:`dribbling_orbit`);
* :mod:`analysis.metrics` — orbit metrics, and every metric's unit and names;
* :mod:`analysis.continuation` — orbits followed from one parameter value to
  the next, for :mod:`analysis.regions` (region maps, run by
  :mod:`analysis.sweep` serially, on processes or on Dask, resumable, stored
  as NetCDF) and :mod:`analysis.bifurcation` (bifurcation diagrams);
* :mod:`analysis.boundaries` — exact flip, fold, Neimark–Sacker and grazing boundaries;
* :mod:`analysis.stiffness_study` — how the hand stiffness shapes regions and contact;
  :mod:`analysis.finger_reading` — one, two or three finger beams against the
  paper's 20 N, on the 1-DoF model, the ideal robot and the arm;
* :mod:`analysis.optimal` — optimal hand trajectories, co-design and the comparison;
* :mod:`analysis.trajectory_measures` — how far the cycle of any trajectory
  forgives: basin of attraction, robustness, other attractors, 6-DoF recovery;
* :mod:`analysis.validation` — the 1-DoF orbit and its decay on the 6-DoF simulation;
* :mod:`analysis.robot_control` — the full robot's impedance loop linearised
  (python-control): its poles and the step it predicts; the stroke it follows;
* :mod:`analysis.full_robot` — the analysis on the arm: 1-DoF, ideal robot and
  arm side by side, the trajectories commanded to it, its disturbances;
* :mod:`analysis.arm_assumptions` — the arm's assumed values with their
  stated ranges, and its ``regulation`` verdict at each end;
* :mod:`analysis.studies` — every study of the report, one function each
  (kept as a namespace: ``studies.region_maps(params)``);
  :mod:`analysis.report_preset` — the report's grids and settings as one
  object: the full and the quick preset, and a user's own from a TOML file;
* :mod:`analysis.solver_output` — what a solver prints, captured off the
  terminal, counted and logged once;
* :mod:`analysis.scipy_baseline`, :mod:`analysis.benchmark` — the plain scipy
  implementation used as baseline and cross-check, and the benchmarks (tools,
  not re-exported).

Every public name of the other modules is re-exported here:
``from analysis import FixedPointSolver, best_orbit``.
"""

import lazy_loader

_EXPORTS = {
    "bifurcation": ["FLIP_PERTURBATIONS", "bifurcation_diagram", "flip_values"],
    "boundaries": [
        "BOUNDARY_TYPES", "BoundaryPoint", "EdgeResult", "trace_boundaries", "second_compound",
        "boundary_segments", "hand_penetration_maxima"
    ],
    "robot_control": ["LinkDynamicsComparison", "link_dynamics_comparison", "StrokeDemand", "stroke_demand", "RobotAlone", "robot_alone", "LinearisedArm", "linearised_arm", "closed_loop_poles",
                      "joint_modes", "stroke_tracking"],
    "arm_aware": ["ArmAwareResult", "arm_aware_solver", "arm_aware_orbits", "arm_aware_decay",
                  "lifted_point", "arm_aware_search"],
    "full_robot": ["COLUMN_METRICS", "DECAY_PERTURBATION", "DECAY_CYCLES", "ROBUSTNESS_CASES", "PUSH",
                   "CHANGE_KINDS", "decay_rate", "one_dof_decay", "three_columns", "ArmTrajectoryRun",
                   "trajectories_on_arm", "ArmCase", "disturbed_parameters", "arm_robustness",
                   "POSTURE_HEIGHTS", "POSTURE_SCENARIOS", "PostureCase", "posture_sweep"],
    "arm_assumptions": ["AssumedValue", "ARM_ASSUMPTIONS", "NOT_ARM_ASSUMPTIONS", "ENDS",
                        "AssumptionRun", "assumption_sweep"],
    "closed_loop_robustness": [
        "MODEL_SCALE_KEYS", "MismatchCase", "TrackingRun", "noise_sweep", "mismatch_sweep",
        "mismatched_plant", "mismatch_cases", "tracking_comparison", "touchdown_restitution"
    ],
    "continuation": [
        "COLD_SEARCH_SPACING", "PREDICTOR_JUMP", "Start", "ContinuationStep",
        "secant_predictor", "continue_orbits", "no_fallbacks"
    ],
    "finger_reading": ["PAPER_PEAK_FORCE", "FINGER_MODELS", "ModelRun", "FingerReading",
                       "FingerReadingStudy", "hand_stiffness", "run_reading",
                       "finger_reading_study"],
    "fixed_points": [
        "STATUSES", "STATUS_CODES", "Orbit", "FixedPointSolver", "NewtonFailure", "classify",
        "same_orbit"
    ],
    "metrics": ["OrbitMetrics", "MetricLabel", "METRIC_LABELS", "orbit_metrics",
                "polynomial_maximum", "period_apexes"],
    "optimal.ablation": ["ABLATIONS", "robust_ablation"],
    "optimal.arm_limits": ["ArmLimitSettings", "StrokePath", "stroke_path", "ArmLimits",
                           "arm_limits_of", "arm_limit_constraints", "ArmDemand", "arm_demand",
                           "played_arm_demand", "series_derivatives"],
    "optimal.comparison": ["OptimumRecord", "ComparisonRow", "Comparison", "compare"],
    "optimal.constraints": ["hand_limits", "jury_conditions", "characteristic_coefficients",
                            "bilinear_coefficients", "hurwitz_conditions", "corner_cycles",
                            "CodesignDecisions",
                            "codesign_box", "codesign_constraints"],
    "optimal.initial_guess": ["baseline_guess", "sine_for_task"],
    "optimal.objectives": ["OBJECTIVE_SCALES", "spectral_radius_bound", "objective_cost",
                           "regularised"],
    "optimal.problem": [
        "OBJECTIVES", "PHASES", "DribblingTask", "HandLimits", "CodesignBounds",
        "OptimalControlProblem", "ObjectiveError", "RobustSettings", "ROBUST_CORNERS", "ROBOTS"
    ],
    "optimal.shooting": ["fourier_series", "hand_motion_function", "contact_step_function",
                         "flight_function", "model_symbols", "CycleFunctions", "CycleDecisions", "Cycle", "periodic_cycle"],
    "optimal.transcription": ["Discretisation", "OptimalResult", "solve", "Transcription"],
    "optimal.workflow": [
        "optimize", "write_optimum", "verify", "Verification", "playback_parameters",
        "STATE_TOLERANCE", "MONODROMY_TOLERANCE"
    ],
    "orbit_search": [
        "SearchBox", "SearchResult", "search_box", "search_orbits", "best_orbit",
        "NoOrbitError", "dribbling_orbit", "SPEED_MARGIN", "PREDICTION_REACH",
        "floor_restitution", "hand_reach_speed"
    ],
    "regions": [
        "GridError", "Axis", "RegionSpec", "METRIC_NAMES", "solve_point", "solve_row",
        "read_row_log", "row_log_path", "point_record", "augment_from_neighbours"
    ],
    "report_preset": ["FINGER_ROBOTS", "ReportPreset", "FULL_PRESET", "QUICK_PRESET", "REPORT_PRESETS",
                      "load_preset"],
    "return_maps": [
        "MapEvaluation", "ReturnMap", "StroboscopicMap", "TouchdownMap", "SectionError",
        "make_map"
    ],
    "stiffness_study": [
        "STIFFNESS_KEYS", "MAPS", "NOMINAL_METRICS", "StiffnessStudy", "run_stiffness_study",
        "thickness_for_stiffness"
    ],
    "solver_output": ["SolverOutput", "captured_solver_output"],
    "sweep": [
        "SweepError", "run_region", "records_to_dataset", "sweep_in_memory", "status_counts",
        "DATASET_NAME"
    ],
    "trajectory_measures": [
        "BasinSettings", "RobustnessSettings", "Basin", "Robustness", "Recovery",
        "RECOVERY_STARTS", "TrajectoryMeasures", "basin_of_attraction", "robustness",
        "recovery_6dof", "ArmReplay", "arm_replay", "other_attractors", "cycle_series",
        "measure_trajectory", "with_trajectory_file"
    ],
    "validation": [
        "TOLERANCES", "OrbitComparison", "DecayComparison", "orbit_start", "task_apex",
        "validate_orbit", "validate_decay", "vertical_state_at", "fitted_rate"
    ],
}

# Public names load on first use (lazy_loader), so that ``import analysis``
# costs nothing until a name is needed.
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs=_EXPORTS)
