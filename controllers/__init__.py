"""Hand motion and control: what the robot commands, from what it measures.

* :mod:`controllers.trajectories`, :mod:`controllers.trajectory_file` — the
  periodic vertical hand trajectories (paper eq. 22, sine, Fourier series of
  an optimum read from its file);
* :mod:`controllers.hand_pose` — the hand's Euler-angle convention;
* :mod:`controllers.lateral` — lateral following (eq. 23) and the PID tilt
  laws (eq. 24-25);
* :mod:`controllers.observer`, :mod:`controllers.filters` — the force-only
  ball observer and its PT2/PT3 filters (python-control);
* :mod:`controllers.impedance`, :mod:`controllers.load_compensation` — the
  arm's Cartesian impedance control and the load on its wrist sensor;
* :mod:`controllers.ports` — the named layouts of the vectors that cross
  between the loop's blocks.

The lowest layer: control laws take the plant's signals (the wrist wrench,
the hand's pose) as data and import none of the other packages; they are
written with CasADi operations so that the closed loop of
:mod:`sim.closed_loop` traces them into one compiled graph. The Cartesian
impedance controller of the full robot joins here. Every public name is
re-exported: ``from controllers import FourierTrajectory``.
"""

import lazy_loader

_EXPORTS = {
    "filters": [
        "DiscreteFilter", "pt2", "pt3", "group_delay", "filter_step", "unpack_coefficients",
        "coefficient_count", "tustin"
    ],
    "hand_pose": ["euler_rotation", "euler_angular_velocity", "euler_angles", "euler_rates",
                  "hand_coordinates_of"],
    "impedance": ["ImpedanceGains", "GAINS", "orientation_error", "static_link_positions",
                  "cartesian_damping", "centre_jacobian", "link_torque_functions",
                  "impedance_torque"],
    "load_compensation": ["measured_link_state", "acceleration_observer_step",
                          "hand_load_wrench"],
    "lateral": ["LateralGains", "TiltController", "ball_polar", "hand_coordinates", "wrap_angle",
                "radial_direction", "polar_position", "polar_coordinates"],
    "observer": [
        "ObserverSettings", "ObserverModel", "BallObserver", "solidify", "CENTRE_DIRECTIONS",
        "OBSERVER_METHODS", "OBSERVER_OUTPUTS", "CLAMP_SHARE"
    ],
    "ports": ["Layout", "LayoutError"],
    "trajectories": [
        "HandTrajectory", "PaperTrajectory", "SineTrajectory", "FourierTrajectory",
        "trajectory_for", "Piece"
    ],
    "trajectory_file": [
        "TrajectoryFile", "TrajectoryFileError", "read_trajectory_file",
        "write_trajectory_file", "MIN_SAMPLES", "REPRESENTATIONS", "HAND_KEYS"
    ],
}

# Public names load on first use (lazy_loader), so that ``import controllers``
# costs nothing until a name is needed.
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs=_EXPORTS)
