"""The parameter groups: one frozen dataclass per table of the parameter file.

Each group is a table of the TOML file (``[ball]``, ``[floor]``,
``[floor.friction]``, …) and each of its value fields is declared with its
paper symbol, SI unit, allowed range and type (:func:`sim.parameters.fields.parameter`);
the documentation's key table and every check are generated from these
declarations. :class:`sim.ParameterSet` holds one of each.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from controllers.trajectories import HandTrajectory, trajectory_for
from controllers.trajectory_file import TrajectoryFile, TrajectoryFileError, read_trajectory_file
from sim.contact import finger_stiffness
from sim.parameters.fields import (NON_NEGATIVE, POSITIVE, SHARE, UNIT_INTERVAL, ParameterError,
                                   one_of, parameter)

__all__ = ["TRAJECTORY_SHAPES", "FrictionParams", "BallParams", "FloorParams", "HandParams",
           "TrajectoryParams", "RobotParams", "ImpedanceParams", "SensorParams", "ObserverParams",
           "LateralParams", "VerdictParams"]

TRAJECTORY_SHAPES = ("paper", "sine", "file")
CENTRE_DIRECTIONS = ("normal", "force")
OBSERVER_METHODS = ("kalman", "sliding_mode")
COMPLIANCE_CENTRES = ("contact", "hand")


@dataclass(frozen=True)
class FrictionParams:
    """Lumped LuGre friction of one contact (paper eq. 5-8, docs/model.rst, "The 6-DoF ball")."""

    sigma0: float = parameter("σ0", "1/m", POSITIVE)
    """σ0, bristle stiffness normalised by the normal force [1/m]."""
    sigma1: float = parameter("σ1", "s/m", NON_NEGATIVE)
    """σ1, bristle damping normalised by the normal force [s/m]."""
    sigma2: float = parameter("σ2", "s/m", NON_NEGATIVE)
    """σ2, viscous friction normalised by the normal force [s/m]."""
    mu_c: float = parameter("μ_C", "-", NON_NEGATIVE)
    """μ_C, Coulomb friction coefficient [-]."""
    mu_s: float = parameter("μ_S", "-", NON_NEGATIVE)
    """μ_S, static friction coefficient [-], at least μ_C."""
    v_s: float = parameter("v_s", "m/s", POSITIVE)
    """v_s, Stribeck velocity [m/s]."""
    alpha: float = parameter("α", "-", POSITIVE)
    """α, Stribeck exponent [-]."""


@dataclass(frozen=True)
class BallParams:
    """The ball (paper Sec. II-A)."""

    mass: float = parameter("m_B", "kg", POSITIVE)
    """m_B, ball mass [kg]."""
    radius: float = parameter("r_B", "m", POSITIVE)
    """r_B, ball radius [m]."""
    inertia_factor: float = parameter("f_I", "-", SHARE)
    """f_I, inertia factor, I_B = f_I·m_B·r_B² [-] (2/3: thin shell)."""


@dataclass(frozen=True)
class FloorParams:
    """Floor contact: Hunt-Crossley normal law (eq. 4) and LuGre friction."""

    stiffness: float = parameter("K_F", "N/m", POSITIVE)
    """K_F, Hunt-Crossley stiffness [N/m]."""
    damping: float = parameter("D_F", "N·s/m²", NON_NEGATIVE)
    """D_F, Hunt-Crossley damping [N·s/m²]."""
    friction: FrictionParams = field(default_factory=FrictionParams)
    """Tangential LuGre friction of the floor."""


@dataclass(frozen=True)
class HandParams:
    """The elastic hand: spring-steel fingers as cantilevers (eq. 10-14)."""

    fingers: int = parameter("n_f", "-", ("integer >= 1", lambda x: x >= 1), kind=int)
    """n_f, beams of width b acting in parallel under the ball, in K_H [-]."""
    youngs_modulus: float = parameter("E", "Pa", POSITIVE)
    """E, Young's modulus of the finger material [Pa]."""
    finger_width: float = parameter("b", "m", POSITIVE)
    """b, finger width [m]."""
    plane_width: float = parameter("w", "m", POSITIVE)
    """w, width of the finger plane across the fingers, where the ball can
    touch it (the contact guard) [m]."""
    finger_thickness: float = parameter("h", "m", POSITIVE)
    """h, finger thickness [m]."""
    finger_length: float = parameter("L_f", "m", POSITIVE)
    """L_f, free finger length from the clamp [m]."""
    contact_distance: float = parameter("l", "m", POSITIVE)
    """l, clamp-to-contact distance used by the 1-DoF model [m]."""
    plane_offset: float = parameter("δ1", "m", NON_NEGATIVE)
    """δ1, finger plane below the {EE} origin [m]."""
    finger_middle_offset: float = parameter("Δ", "m", NON_NEGATIVE)
    """Δ, {EE} origin to the finger middle (eq. 23) [m]."""
    friction: FrictionParams = field(default_factory=FrictionParams)
    """Tangential LuGre friction of the fingers."""

    @property
    def stiffness(self) -> float:
        """K_H(l) = n_f·3·E·I_y/l³ with I_y = b·h³/12, the hand stiffness at the
        contact distance [N/m] (:func:`sim.contact.finger_stiffness`)."""
        return finger_stiffness(self.fingers, self.youngs_modulus, self.finger_width,
                                self.finger_thickness, self.contact_distance)


@dataclass(frozen=True)
class TrajectoryParams:
    """Periodic vertical hand trajectory z_H(t) of the finger plane (docs/model.rst, "The 1-DoF hybrid system")."""

    shape: str = parameter("-", "-", one_of(TRAJECTORY_SHAPES), kind=str)
    """Trajectory family: ``"paper"`` (eq. 22), ``"sine"`` or ``"file"`` (a
    trajectory file, docs/outputs.rst)."""
    file: str = parameter("-", "path", None, kind=str)
    """Trajectory file played back with shape ``"file"`` (empty otherwise)."""
    amplitude: float = parameter("A", "m", NON_NEGATIVE)
    """A, amplitude [m] (not used by a file trajectory)."""
    period: float = parameter("T", "s", POSITIVE)
    """T, period [s] (a file trajectory keeps its own)."""
    offset: float = parameter("z_0", "m", POSITIVE)
    """z_0, mean height of the finger plane above the floor [m] (not used by a
    file trajectory)."""

    def loaded_file(self) -> TrajectoryFile:
        """The trajectory file of shape ``"file"`` (read and checked, cached)."""
        if not self.file:
            raise ParameterError("trajectory.file", "missing: trajectory.shape = 'file' needs "
                                                    "the path of a trajectory file")
        try:
            return read_trajectory_file(self.file)
        except TrajectoryFileError as exc:
            raise ParameterError("trajectory.file", str(exc)) from None

    def hand_trajectory(self) -> HandTrajectory:
        """The hand motion: the built-in shape, or the exact representation of
        the trajectory file of shape ``"file"``."""
        return self.loaded_file().trajectory if self.shape == "file" else trajectory_for(self.shape)

    @property
    def lowest_height(self) -> float:
        """Lowest finger-plane height over a period [m]."""
        if self.shape == "file":
            return self.loaded_file().height_range()[0]
        dip = self.amplitude / 4.0 if self.shape == "paper" else self.amplitude
        return self.offset - dip

    @property
    def highest_height(self) -> float:
        """Highest finger-plane height over a period [m]."""
        if self.shape == "file":
            return self.loaded_file().height_range()[1]
        return self.offset + self.amplitude


@dataclass(frozen=True)
class RobotParams:
    """The arm that moves the hand (docs/model.rst, "The robot"): its mounting, the
    limits that a hand trajectory must respect, and the full robot's flexible
    joints (``--robot lwr``)."""

    base_height: float = parameter("h_0", "m", POSITIVE)
    """h_0, height of the robot base frame {0} above the floor [m]."""
    hand_speed_limit: float = parameter("v_max", "m/s", POSITIVE)
    """v_max, largest vertical speed of the hand |dz_H/dt| the arm can follow [m/s]."""
    hand_acceleration_limit: float = parameter("a_max", "m/s²", POSITIVE)
    """a_max, largest vertical acceleration of the hand |d²z_H/dt²| [m/s²]."""
    hand_height_max: float = parameter("z_H,max", "m", POSITIVE)
    """z_H,max, highest finger-plane height the arm reaches with the hand pointing
    down [m]."""
    hand_clearance: float = parameter("c_H", "m", NON_NEGATIVE)
    """c_H, least height of the finger plane above the top of a ball lying on the
    floor [m]."""
    reach_min: float = parameter("d_min", "m", POSITIVE)
    """d_min, least horizontal distance d_B of the ball from the base axis that the
    hand can follow [m]."""
    reach_max: float = parameter("d_max", "m", POSITIVE)
    """d_max, largest horizontal distance d_B the hand can follow [m]."""
    # The flexible joints of the full robot (eq. 15-17), in three classes by
    # drive size: shoulder (joints 1-2), elbow (3-5), wrist (6-7); link-side
    # units. Not published for this arm: assumed (default_params.toml).
    joint_stiffness_shoulder: float = parameter("K_J,1-2", "N·m/rad", POSITIVE)
    """K_J,1-2, stiffness of joints 1-2 [N·m/rad]."""
    joint_stiffness_elbow: float = parameter("K_J,3-5", "N·m/rad", POSITIVE)
    """K_J,3-5, stiffness of joints 3-5 [N·m/rad]."""
    joint_stiffness_wrist: float = parameter("K_J,6-7", "N·m/rad", POSITIVE)
    """K_J,6-7, stiffness of joints 6-7 [N·m/rad]."""
    joint_damping_time: float = parameter("β_J", "s", NON_NEGATIVE)
    """β_J, joint damping per stiffness: D_J = β_J·K_J [s]."""
    gear_ratio: float = parameter("N", "-", POSITIVE)
    """N, gear ratio of every joint but the fifth [-]."""
    gear_ratio_joint5: float = parameter("N_5", "-", POSITIVE)
    """N_5, gear ratio of joint 5 [-]."""
    rotor_inertia_shoulder: float = parameter("I_r,1-2", "kg·m²", POSITIVE)
    """I_r,1-2, rotor inertia of the motors of joints 1-2, motor side: B = N²·I_r [kg·m²]."""
    rotor_inertia_elbow: float = parameter("I_r,3-5", "kg·m²", POSITIVE)
    """I_r,3-5, rotor inertia of the motors of joints 3-5 [kg·m²]."""
    rotor_inertia_wrist: float = parameter("I_r,6-7", "kg·m²", POSITIVE)
    """I_r,6-7, rotor inertia of the motors of joints 6-7 [kg·m²]."""
    motor_viscous_friction: float = parameter("f_v", "N·m·s/rad", NON_NEGATIVE)
    """f_v, viscous motor friction of every joint, link side [N·m·s/rad]."""
    motor_coulomb_friction: float = parameter("f_c", "N·m", NON_NEGATIVE)
    """f_c, Coulomb motor friction of every joint, link side [N·m]."""
    joint_stiffness_model_scale: float = parameter("K̂_J/K_J", "-", POSITIVE)
    """K̂_J/K_J, the joint stiffness the controller assumes, relative to the
    plant's [-] (1: it knows the arm)."""
    # The motors' own bound on τ_m, link side (the rated joint torques, which
    # bound τ_J, are the URDF's), per drive class as the rotor inertia.
    motor_torque_limit_shoulder: float = parameter("τ_m,max,1-2", "N·m", POSITIVE)
    """τ_m,max,1-2, peak motor torque of joints 1-2 through the gear, link side [N·m]."""
    motor_torque_limit_elbow: float = parameter("τ_m,max,3-5", "N·m", POSITIVE)
    """τ_m,max,3-5, peak motor torque of joints 3-5 through the gear, link side [N·m]."""
    motor_torque_limit_wrist: float = parameter("τ_m,max,6-7", "N·m", POSITIVE)
    """τ_m,max,6-7, peak motor torque of joints 6-7 through the gear, link side [N·m]."""


@dataclass(frozen=True)
class ImpedanceParams:
    """The Cartesian impedance controller and its inner torque loop
    (docs/model.rst, "The robot", eq. 26; :mod:`controllers.impedance`)."""

    translational_stiffness: float = parameter("K_x,t", "N/m", POSITIVE)
    """K_x,t, K_x along x, y, z [N/m]."""
    rotational_stiffness: float = parameter("K_x,r", "N·m/rad", POSITIVE)
    """K_x,r, K_x about x, y, z [N·m/rad]."""
    damping_ratio: float = parameter("ζ_x", "-", POSITIVE)
    """ζ_x, damping ratio of D_x's design at the nominal pose [-]."""
    feedforward_share: float = parameter("β", "-", UNIT_INTERVAL)
    """β, share of the commanded hand acceleration fed forward through the
    Cartesian inertia [-] (0: eq. 26's velocity feed-forward alone)."""
    nullspace_stiffness: float = parameter("k_n", "N·m/rad", NON_NEGATIVE)
    """k_n, stiffness of the posture task in the null space [N·m/rad]."""
    nullspace_damping: float = parameter("d_n", "N·m·s/rad", NON_NEGATIVE)
    """d_n, damping of the posture task [N·m·s/rad]."""
    inertia_share: float = parameter("B_θ/B", "-", SHARE)
    """B_θ/B, the motor inertia that the joint-torque feedback leaves [-]."""
    torque_damping: float = parameter("D_τ", "s", NON_NEGATIVE)
    """D_τ, feedback of the joint-torque rate τ̇_J [s]."""
    command_bandwidth: float = parameter("f_cmd", "Hz", POSITIVE)
    """f_cmd, natural frequency of the critically damped shaper between the
    lateral laws and the arm [Hz]."""
    compliance_centre: str = parameter("c", "-", one_of(COMPLIANCE_CENTRES), kind=str)
    """c, where the impedance acts: ``"contact"`` (the ball's nominal contact
    point on the finger plane, fixed in the hand: the contact force then
    translates the hand without tilting it) or ``"hand"`` (the {EE} origin,
    eq. 26 as written)."""


@dataclass(frozen=True)
class SensorParams:
    """The wrist force/torque sensor (docs/model.rst, "The robot"): sampling and noise."""

    rate: float = parameter("f_s", "Hz", POSITIVE)
    """f_s, sampling and control rate [Hz]."""
    force_noise: float = parameter("σ_F", "N", NON_NEGATIVE)
    """σ_F, standard deviation of the white noise on each force axis [N]."""
    torque_noise: float = parameter("σ_M", "N·m", NON_NEGATIVE)
    """σ_M, standard deviation of the white noise on each moment axis [N·m]."""
    seed: int = parameter("-", "-", (">= 0", lambda x: x >= 0), kind=int)
    """Seed of the noise generator [-] (a run is reproducible)."""
    force_bias: float = parameter("b_F", "N", None)
    """b_F, offset on each force axis left after taring [N]."""
    torque_bias: float = parameter("b_M", "N·m", None)
    """b_M, offset on each moment axis left after taring [N·m]."""


@dataclass(frozen=True)
class ObserverParams:
    """The force-only ball observer (docs/model.rst, "The sensor and the force-only observer")."""

    wrench_cutoff: float = parameter("f_PT2", "Hz", POSITIVE)
    """f_PT2, natural frequency of the PT2 on the wrench [Hz]."""
    wrench_damping: float = parameter("ζ_PT2", "-", POSITIVE)
    """ζ_PT2, damping ratio of the PT2 [-]."""
    estimate_cutoff: float = parameter("f_PT3", "Hz", POSITIVE)
    """f_PT3, corner frequency of the three lags of the PT3 on the estimate [Hz]."""
    contact_threshold: float = parameter("F_c", "N", POSITIVE)
    """F_c, filtered force above which the ball counts as touching the fingers [N]."""
    method: str = parameter("-", "-", one_of(OBSERVER_METHODS), kind=str)
    """How a contact corrects the estimate: ``"kalman"`` (injection gains of a
    Kalman filter per axis, the innovation limited to ±e_max) or
    ``"sliding_mode"`` (the paper's sliding-mode observer, fixed linear and
    switching gains)."""
    innovation_limit: float = parameter("e_max", "m", POSITIVE)
    """e_max, largest position innovation the Kalman correction takes in one
    sample [m] (a gate against a solidification at a tiny force)."""
    sliding_position_gain: float = parameter("k_1", "m/s", NON_NEGATIVE)
    """k_1, switching gain of the sliding-mode observer on the position, the
    rate ``k_1·sgn(e)`` [m/s]."""
    sliding_velocity_gain: float = parameter("k_2", "m/s²", NON_NEGATIVE)
    """k_2, switching gain on the velocity, ``k_2·sgn(e)`` [m/s²]."""
    linear_position_gain: float = parameter("α_1", "1/s", NON_NEGATIVE)
    """α_1, linear injection ``α_1·e`` into the position rate of the
    sliding-mode observer [1/s]."""
    linear_velocity_gain: float = parameter("α_2", "1/s²", NON_NEGATIVE)
    """α_2, linear injection ``α_2·e`` into the velocity rate [1/s²]."""
    prior_position: float = parameter("σ_p0", "m", POSITIVE)
    """σ_p0, deviation of the observer's first guess of the position [m]."""
    prior_velocity: float = parameter("σ_v0", "m/s", POSITIVE)
    """σ_v0, deviation of the observer's first guess of the velocity [m/s]."""
    velocity_diffusion: float = parameter("σ_q", "m/(s·√s)", NON_NEGATIVE)
    """σ_q, velocity random walk of what the observer's prediction leaves out
    [m/(s·√s)]."""
    model_uncertainty: float = parameter("κ", "-", NON_NEGATIVE)
    """κ, relative uncertainty of the velocity change the observer's model
    predicts (the measured force over the assumed ball mass, the assumed
    floor law) [-]: it widens the Kalman gains against a plant that differs
    from the model."""
    centre_direction: str = parameter("-", "-", one_of(CENTRE_DIRECTIONS), kind=str)
    """From the contact point to the ball centre along the plane normal
    (``"normal"``) or the measured force (``"force"``, as eq. 19 is written)."""
    model_mass_scale: float = parameter("m̂_B/m_B", "-", POSITIVE)
    """m̂_B/m_B, the ball mass the observer assumes, relative to the plant's
    ``ball.mass`` [-] (1: it knows the plant)."""
    model_floor_stiffness_scale: float = parameter("K̂_F/K_F", "-", POSITIVE)
    """K̂_F/K_F, the floor stiffness it assumes, relative to ``floor.stiffness`` [-]."""
    model_floor_damping_scale: float = parameter("D̂_F/D_F", "-", POSITIVE)
    """D̂_F/D_F, the floor damping it assumes, relative to ``floor.damping`` [-]."""
    load_residual: float = parameter("σ_L", "N", NON_NEGATIVE)
    """σ_L, what the hand's load compensation leaves on each force axis, which
    the observer adds to the sensor's noise (full robot only) [N]."""
    load_observer_gain: float = parameter("k_O", "1/s", POSITIVE)
    """k_O, rate of the joint-acceleration observer of eq. 20 that the hand's
    load compensation uses (full robot only) [1/s]."""


@dataclass(frozen=True)
class LateralParams:
    """Lateral control: set-point and the PID tilt laws (eq. 23-25)."""

    distance: float = parameter("d_B,des", "m", POSITIVE)
    """d_B,des, set-point of the ball's horizontal distance from the base axis [m]."""
    azimuth: float = parameter("φ_B,des", "rad", None)
    """φ_B,des, set-point of the ball's azimuth [rad]."""
    kp_distance: float = parameter("K_P,d", "rad/m", NON_NEGATIVE)
    """K_P,d, tilt θ1 per metre of distance error [rad/m]."""
    ki_distance: float = parameter("K_I,d", "rad/(m·s)", NON_NEGATIVE)
    """K_I,d, integral gain of the distance law [rad/(m·s)]."""
    kd_distance: float = parameter("K_D,d", "rad·s/m", NON_NEGATIVE)
    """K_D,d, derivative gain of the distance law [rad·s/m]."""
    kp_azimuth: float = parameter("K_P,φ", "rad/rad", NON_NEGATIVE)
    """K_P,φ, tilt θ2 per radian of azimuth error [rad/rad]."""
    ki_azimuth: float = parameter("K_I,φ", "1/s", NON_NEGATIVE)
    """K_I,φ, integral gain of the azimuth law [1/s]."""
    kd_azimuth: float = parameter("K_D,φ", "s", NON_NEGATIVE)
    """K_D,φ, derivative gain of the azimuth law [s]."""
    max_tilt: float = parameter("θ_max", "rad", ("in (0, 0.5]", lambda x: 0 < x <= 0.5))
    """θ_max, largest tilt of either law [rad]."""
    tilt_per_speed: float = parameter("k_ff", "rad·s/m", NON_NEGATIVE)
    """k_ff, set-point feed-forward: the tilt per m/s of the set-point's
    horizontal velocity that gives the ball that velocity in steady
    dribbling [rad·s/m] (0: the paper's PID laws alone)."""


@dataclass(frozen=True)
class VerdictParams:
    """When a run counts as ``kept`` (docs/cli.rst, ``dribble simulate``): the
    tolerances of its checks."""

    judged_cycles: int = parameter("N_j", "-", (">= 1", lambda x: x >= 1), kind=int)
    """N_j, the last cycles on which the apex, the period and the lateral error
    are judged [-]."""
    apex_tolerance: float = parameter("Δz_apex", "m", POSITIVE)
    """Δz_apex, largest |apex − task apex| over the judged cycles [m]."""
    period_tolerance: float = parameter("ΔT", "s", POSITIVE)
    """ΔT, largest |touchdown interval − T| over the judged cycles [s]."""
    lateral_tolerance: float = parameter("Δd_lat", "m", POSITIVE)
    """Δd_lat, largest horizontal distance of the ball from the set-point at
    the apex over the judged cycles [m]."""
    observer_tolerance: float = parameter("Δr_obs", "m", POSITIVE)
    """Δr_obs, largest observer error over every cycle after the first [m]."""
    tracking_tolerance: float = parameter("Δr_track", "m", POSITIVE)
    """Δr_track, largest distance between the ball and the moving set-point
    during a set-point change (the ramp) [m]."""
