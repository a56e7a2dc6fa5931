"""Models and their integration: the shared simulation layer.

Layers of the toolkit (each imports only those below it)::

    cli → reports → analysis → sim → controllers

``sim`` holds the parameter sets, the contact laws and the models: the 1-DoF
hybrid model with Taylor-series steps and events located in the CasADi
graph (:mod:`sim.vertical`), and the 6-DoF ball with its tick integrator,
the wrist sensor, the closed loop and the scenarios. It uses
:mod:`controllers` for the hand motion and, in :mod:`sim.closed_loop`, for
the control laws it runs in its loop; it knows nothing of :mod:`analysis`.

* :mod:`sim.parameters` — typed parameter sets (TOML), validation
  (``fields``, ``groups``, ``parameter_set``, ``loading``);
* :mod:`sim.contact` — Hunt-Crossley floor, cantilever fingers, LuGre
  friction: each law once, for both models; :mod:`sim.contact_metrics` —
  the orbit metrics of a contact step (peaks, work, dissipation), for the
  engine and the optimiser alike;
* :mod:`sim.vertical` — the 1-DoF model (``steps``, ``model``, ``records``, and
  ``arm_hand``, the arm's hand behind its impedance);
  :mod:`sim.taylor`, :mod:`sim.events`, :mod:`sim.compiled`,
  :mod:`sim.fastcall` — its Taylor series, event location, C compilation and
  fast calls (infrastructure, not re-exported);
* :mod:`sim.ball`, :mod:`sim.hand` — the 6-DoF ball (17 states) and the finger
  plane; :mod:`sim.integrator` — the ball over one control tick;
  :mod:`sim.sensor` — the wrist wrench; :mod:`sim.closed_loop` — sensor →
  observer → controllers → robot → ball at 1 kHz, the blocks meeting through
  named layouts; :mod:`sim.lateral_command` — the observer and the lateral
  laws of a tick; :mod:`sim.scenarios` — the paper's scenarios and
  ``dribble simulate`` in stages; :mod:`sim.results` — a run's record and
  metrics; :mod:`sim.verdict` — kept, degraded, lost or failed;
* :mod:`sim.robot` — the robots behind one interface (``interface``): the
  ideal velocity source (``ideal``) and the LWR 4 in the loop
  (``lwr_robot``), with the arm from its URDF (``arm``), the elastic joints
  (``joints``) and a run's set-up (``lwr``).

The 1-DoF model and the 6-DoF ball share every contact law: the first is the
second restricted to the hand's axis. Every public name of these modules is
re-exported here: ``from sim import ParameterSet, VerticalModel``.
"""

import lazy_loader

_EXPORTS = {
    "ball": [
        "BALL_KEYS", "STATE_SIZE", "POSITION", "VELOCITY", "QUATERNION", "OMEGA",
        "FLOOR_BRISTLE", "HAND_BRISTLE", "ENERGY_SIZE", "ball_symbols", "quaternion_product",
        "ContactForces", "contact_forces", "ball_derivatives", "ball_parameter_vector"
    ],
    "closed_loop": ["ClosedLoop", "LoopConfig", "LoopLog", "INPUTS", "STROKE_ORDER",
                    "LOG_FIELDS", "log_layout"],
    "contact": [
        "hunt_crossley_force", "hunt_crossley_polynomial", "hunt_crossley_rates",
        "hunt_crossley_restitution", "finger_stiffness", "finger_thickness", "spring_force", "stribeck_coefficient",
        "slip_speed", "lugre_bristle_rate", "lugre_force", "SLIP_SPEED_REGULARISATION"
    ],
    "contact_metrics": [
        "derivative_coefficients", "hand_power", "hand_power_at",
        "floor_force_at", "hand_work", "floor_dissipation", "hand_step_metrics",
        "floor_step_metrics"
    ],
    "hand": [
        "HandPose", "euler_rotation", "euler_angular_velocity", "FingerContact",
        "finger_contact"
    ],
    "integrator": [
        "IntegratorSettings", "BallIntegrator", "HAND_COORDINATES", "HAND_COEFFICIENTS",
        "FULL_STATE", "WRENCH_IMPULSE", "TICK_STATUS", "EVENT_NAMES", "hand_coordinates_at"
    ],
    "lateral_command": ["hand_command"],
    # The package's own re-exports of its modules (fields, groups,
    # parameter_set, loading), so that sim.parameters.NAME stays the name's
    # module-qualified spelling.
    "parameters": [
        "ParameterError", "FrictionParams", "BallParams", "FloorParams", "HandParams",
        "TrajectoryParams", "RobotParams", "ImpedanceParams", "SensorParams", "ObserverParams",
        "LateralParams", "VerdictParams", "ParameterSet", "TRAJECTORY_SHAPES",
        "default_parameters", "load_parameters", "parse_assignment", "SHIPPED_PARAMETER_FILES",
        "parameter_file"
    ],
    "results": ["SimulationResult", "contact_events"],
    "scenarios": [
        "SCENARIOS", "Scenario", "simulate", "scenario", "SetpointSchedule", "closed_loop_for",
        "stroke_samples", "LoopInputs", "loop_inputs", "LoopStart", "loop_start", "LoopRun",
        "run_loop", "judge_run"
    ],
    "sensor": ["contact_wrench", "wrench_on_hand", "sensor_noise", "wrist_load"],
    "robot.arm": ["URDF_PATH", "TOOLBOX_URDF_PATH", "JOINT_NAMES", "JOINTS", "HAND_FRAME", "JointLimits", "HandBody",
                  "ArmKinematics", "ArmModel", "arm_model", "base_transform"],
    "robot.ideal": ["IdealRobot"],
    "robot.catalogue": ["robots", "robot_named"],
    "robot.interface": ["Robot", "HandStart", "RobotStart", "TickSignals", "RobotMotion",
                        "ALONE_INPUTS"],
    "robot.joints": ["ARM_STATE", "ARM_STATE_SIZE", "ARM_SUBSTEPS", "FRICTION_SPEED", "JointParameters", "joint_torque",
                     "motor_friction", "arm_derivatives", "arm_tick", "joint_sensors", "arm_step"],
    "robot.lwr": ["TASK_FILE", "task_parameters", "compliance_centre", "joint_parameters",
                  "motor_torque_limits",
                  "controller_stiffness", "impedance_gains",
                  "cartesian_inertia", "inverse_kinematics", "ArmStart", "arm_start", "IKError",
                  "static_hand_load", "VerticalImpedance", "vertical_impedance",
                  "stroke_effective_masses", "regulation_hand"],
    "robot.lwr_robot": ["LwrRobot", "ArmSetup"],
    "verdict": ["Check", "STATUS_ORDER", "judge", "tracking_metrics", "severity", "lost_reason",
                "CLAMP_SHARE"],
    "vertical.arm_hand": ["ARM_KEYS", "arm_contact_expansion", "free_deflection"],
    "vertical.model": ["VerticalModel", "model_of"],
    "vertical.records": [
        "IntegrationFailure", "Segment", "Sensitivity", "HybridTrajectory", "BatchResult"
    ],
    "vertical.steps": [
        "MODEL_KEYS", "HAND_MODELS", "STATE_NAMES", "CONTACTS", "FLOOR", "HAND", "SUMMARY",
        "TaylorSettings", "StepBuilder",
        "parameter_symbols", "hand_stiffness", "contact_step_limit", "contact_expansion"
    ],
}

# Public names load on first use (lazy_loader), so that ``import sim``
# costs nothing until a name is needed.
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs=_EXPORTS)
