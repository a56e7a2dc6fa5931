"""Parameter sets: typed groups, the shipped defaults, merging and validation.

A parameter set is one TOML file (schema: ``MODEL.md``, Section 2). The
defaults ship with the package in ``default_params.toml``; a user file is
merged over them and single keys can be overridden with ``--set KEY=VALUE``.
Everything is checked once, here, so that the models never see nonsense:
every violation raises :class:`ParameterError` naming the dotted key and the
allowed range.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from dataclasses import dataclass, field, fields
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Mapping

from controllers.trajectories import HandTrajectory, trajectory_for
from controllers.trajectory_file import TrajectoryFile, TrajectoryFileError, read_trajectory_file
from sim.contact import finger_stiffness

__all__ = [
    "ParameterError",
    "FrictionParams",
    "BallParams",
    "FloorParams",
    "HandParams",
    "TrajectoryParams",
    "RobotParams",
    "ImpedanceParams",
    "SensorParams",
    "ObserverParams",
    "LateralParams",
    "VerdictParams",
    "ParameterSet",
    "TRAJECTORY_SHAPES",
    "default_parameters",
    "load_parameters",
    "parse_assignment",
]

TRAJECTORY_SHAPES = ("paper", "sine", "file")
CENTRE_DIRECTIONS = ("normal", "force")
OBSERVER_METHODS = ("kalman", "sliding_mode")
COMPLIANCE_CENTRES = ("contact", "hand")


class ParameterError(ValueError):
    """A parameter key or value that is not allowed.

    Parameters
    ----------
    key : str
        Dotted key of the offending parameter (or the file name for a
        malformed file).
    message : str
        What is wrong and what is allowed; the exception's text is
        ``"{key}: {message}"``.

    Attributes
    ----------
    key : str
        The ``key`` given.
    """

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"{key}: {message}")


# --- field metadata -------------------------------------------------------

_POSITIVE = ("> 0", lambda x: x > 0)
_NON_NEGATIVE = (">= 0", lambda x: x >= 0)


def _param(symbol: str, unit: str, check: tuple[str, Callable[[Any], bool]] | None = None,
           kind: type = float):
    """Field metadata: paper symbol, SI unit, range check and value type."""
    return field(metadata={"symbol": symbol, "unit": unit, "check": check, "kind": kind})


@dataclass(frozen=True)
class FrictionParams:
    """Lumped LuGre friction of one contact (paper eq. 5-8, MODEL.md Section 4)."""

    sigma0: float = _param("σ0", "1/m", _POSITIVE)
    """σ0, bristle stiffness normalised by the normal force [1/m]."""
    sigma1: float = _param("σ1", "s/m", _NON_NEGATIVE)
    """σ1, bristle damping normalised by the normal force [s/m]."""
    sigma2: float = _param("σ2", "s/m", _NON_NEGATIVE)
    """σ2, viscous friction normalised by the normal force [s/m]."""
    mu_c: float = _param("μ_C", "-", _NON_NEGATIVE)
    """μ_C, Coulomb friction coefficient [-]."""
    mu_s: float = _param("μ_S", "-", _NON_NEGATIVE)
    """μ_S, static friction coefficient [-], at least μ_C."""
    v_s: float = _param("v_s", "m/s", _POSITIVE)
    """v_s, Stribeck velocity [m/s]."""
    alpha: float = _param("α", "-", _POSITIVE)
    """α, Stribeck exponent [-]."""


@dataclass(frozen=True)
class BallParams:
    """The ball (paper Sec. II-A)."""

    mass: float = _param("m_B", "kg", _POSITIVE)
    """m_B, ball mass [kg]."""
    radius: float = _param("r_B", "m", _POSITIVE)
    """r_B, ball radius [m]."""
    inertia_factor: float = _param("f_I", "-", ("in (0, 1]", lambda x: 0 < x <= 1))
    """f_I, inertia factor, I_B = f_I·m_B·r_B² [-] (2/3: thin shell)."""


@dataclass(frozen=True)
class FloorParams:
    """Floor contact: Hunt-Crossley normal law (eq. 4) and LuGre friction."""

    stiffness: float = _param("K_F", "N/m", _POSITIVE)
    """K_F, Hunt-Crossley stiffness [N/m]."""
    damping: float = _param("D_F", "N·s/m²", _NON_NEGATIVE)
    """D_F, Hunt-Crossley damping [N·s/m²]."""
    friction: FrictionParams = field(default_factory=FrictionParams)
    """Tangential LuGre friction of the floor."""


@dataclass(frozen=True)
class HandParams:
    """The elastic hand: spring-steel fingers as cantilevers (eq. 10-14)."""

    fingers: int = _param("n_f", "-", ("integer >= 1", lambda x: x >= 1), kind=int)
    """n_f, number of fingers acting in parallel [-]."""
    youngs_modulus: float = _param("E", "Pa", _POSITIVE)
    """E, Young's modulus of the finger material [Pa]."""
    finger_width: float = _param("b", "m", _POSITIVE)
    """b, finger width [m]."""
    finger_thickness: float = _param("h", "m", _POSITIVE)
    """h, finger thickness [m]."""
    finger_length: float = _param("L_f", "m", _POSITIVE)
    """L_f, free finger length from the clamp [m]."""
    contact_distance: float = _param("l", "m", _POSITIVE)
    """l, clamp-to-contact distance used by the 1-DoF model [m]."""
    plane_offset: float = _param("δ1", "m", _NON_NEGATIVE)
    """δ1, finger plane below the {EE} origin [m]."""
    finger_middle_offset: float = _param("Δ", "m", _NON_NEGATIVE)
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
    """Periodic vertical hand trajectory z_H(t) of the finger plane (MODEL.md Section 3)."""

    shape: str = _param("-", "-", (f"one of {', '.join(TRAJECTORY_SHAPES)}",
                                   lambda x: x in TRAJECTORY_SHAPES), kind=str)
    """Trajectory family: ``"paper"`` (eq. 22), ``"sine"`` or ``"file"`` (a
    trajectory file, INTERFACE.md)."""
    file: str = _param("-", "path", None, kind=str)
    """Trajectory file played back with shape ``"file"`` (empty otherwise)."""
    amplitude: float = _param("A", "m", _NON_NEGATIVE)
    """A, amplitude [m] (not used by a file trajectory)."""
    period: float = _param("T", "s", _POSITIVE)
    """T, period [s] (a file trajectory keeps its own)."""
    offset: float = _param("z_0", "m", _POSITIVE)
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
    """The arm that moves the hand (MODEL.md Section 6): its mounting, the
    limits that a hand trajectory must respect, and the full robot's flexible
    joints (``--robot lwr``)."""

    base_height: float = _param("h_0", "m", _POSITIVE)
    """h_0, height of the robot base frame {0} above the floor [m]."""
    hand_speed_limit: float = _param("v_max", "m/s", _POSITIVE)
    """v_max, largest vertical speed of the hand |dz_H/dt| the arm can follow [m/s]."""
    hand_acceleration_limit: float = _param("a_max", "m/s²", _POSITIVE)
    """a_max, largest vertical acceleration of the hand |d²z_H/dt²| [m/s²]."""
    hand_height_max: float = _param("z_H,max", "m", _POSITIVE)
    """z_H,max, highest finger-plane height the arm reaches with the hand pointing
    down [m]."""
    hand_clearance: float = _param("c_H", "m", _NON_NEGATIVE)
    """c_H, least height of the finger plane above the top of a ball lying on the
    floor [m]."""
    reach_min: float = _param("d_min", "m", _POSITIVE)
    """d_min, least horizontal distance d_B of the ball from the base axis that the
    hand can follow [m]."""
    reach_max: float = _param("d_max", "m", _POSITIVE)
    """d_max, largest horizontal distance d_B the hand can follow [m]."""
    # The flexible joints of the full robot (eq. 15-17), in three classes by
    # drive size: shoulder (joints 1-2), elbow (3-5), wrist (6-7); link-side
    # units. Not published for this arm: assumed (default_params.toml).
    joint_stiffness_shoulder: float = _param("K_J,1-2", "N·m/rad", _POSITIVE)
    """K_J,1-2, stiffness of joints 1-2 [N·m/rad]."""
    joint_stiffness_elbow: float = _param("K_J,3-5", "N·m/rad", _POSITIVE)
    """K_J,3-5, stiffness of joints 3-5 [N·m/rad]."""
    joint_stiffness_wrist: float = _param("K_J,6-7", "N·m/rad", _POSITIVE)
    """K_J,6-7, stiffness of joints 6-7 [N·m/rad]."""
    joint_damping_time: float = _param("β_J", "s", _NON_NEGATIVE)
    """β_J, joint damping per stiffness: D_J = β_J·K_J [s]."""
    gear_ratio: float = _param("N", "-", _POSITIVE)
    """N, gear ratio of every joint but the fifth [-]."""
    gear_ratio_joint5: float = _param("N_5", "-", _POSITIVE)
    """N_5, gear ratio of joint 5 [-]."""
    rotor_inertia_shoulder: float = _param("I_r,1-2", "kg·m²", _POSITIVE)
    """I_r,1-2, rotor inertia of the motors of joints 1-2, motor side: B = N²·I_r [kg·m²]."""
    rotor_inertia_elbow: float = _param("I_r,3-5", "kg·m²", _POSITIVE)
    """I_r,3-5, rotor inertia of the motors of joints 3-5 [kg·m²]."""
    rotor_inertia_wrist: float = _param("I_r,6-7", "kg·m²", _POSITIVE)
    """I_r,6-7, rotor inertia of the motors of joints 6-7 [kg·m²]."""
    motor_viscous_friction: float = _param("f_v", "N·m·s/rad", _NON_NEGATIVE)
    """f_v, viscous motor friction of every joint, link side [N·m·s/rad]."""
    motor_coulomb_friction: float = _param("f_c", "N·m", _NON_NEGATIVE)
    """f_c, Coulomb motor friction of every joint, link side [N·m]."""
    joint_stiffness_model_scale: float = _param("K̂_J/K_J", "-", _POSITIVE)
    """K̂_J/K_J, the joint stiffness the controller assumes, relative to the
    plant's [-] (1: it knows the arm)."""


_SHARE = ("in (0, 1]", lambda x: 0 < x <= 1)
_UNIT_INTERVAL = ("in [0, 1]", lambda x: 0 <= x <= 1)


@dataclass(frozen=True)
class ImpedanceParams:
    """The Cartesian impedance controller and its inner torque loop
    (MODEL.md Section 6, eq. 26; :mod:`controllers.impedance`)."""

    translational_stiffness: float = _param("K_x,t", "N/m", _POSITIVE)
    """K_x,t, K_x along x, y, z [N/m]."""
    rotational_stiffness: float = _param("K_x,r", "N·m/rad", _POSITIVE)
    """K_x,r, K_x about x, y, z [N·m/rad]."""
    damping_ratio: float = _param("ζ_x", "-", _POSITIVE)
    """ζ_x, damping ratio of D_x's design at the nominal pose [-]."""
    feedforward_share: float = _param("β", "-", _UNIT_INTERVAL)
    """β, share of the commanded hand acceleration fed forward through the
    Cartesian inertia [-] (0: eq. 26's velocity feed-forward alone)."""
    nullspace_stiffness: float = _param("k_n", "N·m/rad", _NON_NEGATIVE)
    """k_n, stiffness of the posture task in the null space [N·m/rad]."""
    nullspace_damping: float = _param("d_n", "N·m·s/rad", _NON_NEGATIVE)
    """d_n, damping of the posture task [N·m·s/rad]."""
    inertia_share: float = _param("B_θ/B", "-", _SHARE)
    """B_θ/B, the motor inertia that the joint-torque feedback leaves [-]."""
    torque_damping: float = _param("D_τ", "s", _NON_NEGATIVE)
    """D_τ, feedback of the joint-torque rate τ̇_J [s]."""
    command_bandwidth: float = _param("f_cmd", "Hz", _POSITIVE)
    """f_cmd, natural frequency of the critically damped shaper between the
    lateral laws and the arm [Hz]."""
    compliance_centre: str = _param("c", "-", (f"one of {', '.join(COMPLIANCE_CENTRES)}",
                                               lambda x: x in COMPLIANCE_CENTRES), kind=str)
    """c, where the impedance acts: ``"contact"`` (the ball's nominal contact
    point on the finger plane, fixed in the hand: the contact force then
    translates the hand without tilting it) or ``"hand"`` (the {EE} origin,
    eq. 26 as written)."""


@dataclass(frozen=True)
class SensorParams:
    """The wrist force/torque sensor (MODEL.md Section 6): sampling and noise."""

    rate: float = _param("f_s", "Hz", _POSITIVE)
    """f_s, sampling and control rate [Hz]."""
    force_noise: float = _param("σ_F", "N", _NON_NEGATIVE)
    """σ_F, standard deviation of the white noise on each force axis [N]."""
    torque_noise: float = _param("σ_M", "N·m", _NON_NEGATIVE)
    """σ_M, standard deviation of the white noise on each moment axis [N·m]."""
    seed: int = _param("-", "-", (">= 0", lambda x: x >= 0), kind=int)
    """Seed of the noise generator [-] (a run is reproducible)."""
    force_bias: float = _param("b_F", "N", None)
    """b_F, offset on each force axis left after taring [N]."""
    torque_bias: float = _param("b_M", "N·m", None)
    """b_M, offset on each moment axis left after taring [N·m]."""


@dataclass(frozen=True)
class ObserverParams:
    """The force-only ball observer (MODEL.md Section 7)."""

    wrench_cutoff: float = _param("f_PT2", "Hz", _POSITIVE)
    """f_PT2, natural frequency of the PT2 on the wrench [Hz]."""
    wrench_damping: float = _param("ζ_PT2", "-", _POSITIVE)
    """ζ_PT2, damping ratio of the PT2 [-]."""
    estimate_cutoff: float = _param("f_PT3", "Hz", _POSITIVE)
    """f_PT3, corner frequency of the three lags of the PT3 on the estimate [Hz]."""
    contact_threshold: float = _param("F_c", "N", _POSITIVE)
    """F_c, filtered force above which the ball counts as touching the fingers [N]."""
    method: str = _param("-", "-", (f"one of {', '.join(OBSERVER_METHODS)}",
                                    lambda x: x in OBSERVER_METHODS), kind=str)
    """How a contact corrects the estimate: ``"kalman"`` (injection gains of a
    Kalman filter per axis, the innovation limited to ±e_max) or
    ``"sliding_mode"`` (the paper's sliding-mode observer, fixed linear and
    switching gains)."""
    innovation_limit: float = _param("e_max", "m", _POSITIVE)
    """e_max, largest position innovation the Kalman correction takes in one
    sample [m] (a gate against a solidification at a tiny force)."""
    sliding_position_gain: float = _param("k_1", "m/s", _NON_NEGATIVE)
    """k_1, switching gain of the sliding-mode observer on the position, the
    rate ``k_1·sgn(e)`` [m/s]."""
    sliding_velocity_gain: float = _param("k_2", "m/s²", _NON_NEGATIVE)
    """k_2, switching gain on the velocity, ``k_2·sgn(e)`` [m/s²]."""
    linear_position_gain: float = _param("α_1", "1/s", _NON_NEGATIVE)
    """α_1, linear injection ``α_1·e`` into the position rate of the
    sliding-mode observer [1/s]."""
    linear_velocity_gain: float = _param("α_2", "1/s²", _NON_NEGATIVE)
    """α_2, linear injection ``α_2·e`` into the velocity rate [1/s²]."""
    prior_position: float = _param("σ_p0", "m", _POSITIVE)
    """σ_p0, deviation of the observer's first guess of the position [m]."""
    prior_velocity: float = _param("σ_v0", "m/s", _POSITIVE)
    """σ_v0, deviation of the observer's first guess of the velocity [m/s]."""
    velocity_diffusion: float = _param("σ_q", "m/(s·√s)", _NON_NEGATIVE)
    """σ_q, velocity random walk of what the observer's prediction leaves out
    [m/(s·√s)]."""
    model_uncertainty: float = _param("κ", "-", _NON_NEGATIVE)
    """κ, relative uncertainty of the velocity change the observer's model
    predicts (the measured force over the assumed ball mass, the assumed
    floor law) [-]: it widens the Kalman gains against a plant that differs
    from the model."""
    centre_direction: str = _param("-", "-", (f"one of {', '.join(CENTRE_DIRECTIONS)}",
                                              lambda x: x in CENTRE_DIRECTIONS), kind=str)
    """From the contact point to the ball centre along the plane normal
    (``"normal"``) or the measured force (``"force"``, as eq. 19 is written)."""
    model_mass_scale: float = _param("m̂_B/m_B", "-", _POSITIVE)
    """m̂_B/m_B, the ball mass the observer assumes, relative to the plant's
    ``ball.mass`` [-] (1: it knows the plant)."""
    model_floor_stiffness_scale: float = _param("K̂_F/K_F", "-", _POSITIVE)
    """K̂_F/K_F, the floor stiffness it assumes, relative to ``floor.stiffness`` [-]."""
    model_floor_damping_scale: float = _param("D̂_F/D_F", "-", _POSITIVE)
    """D̂_F/D_F, the floor damping it assumes, relative to ``floor.damping`` [-]."""
    load_residual: float = _param("σ_L", "N", _NON_NEGATIVE)
    """σ_L, what the hand's load compensation leaves on each force axis, which
    the observer adds to the sensor's noise (full robot only) [N]."""
    load_observer_gain: float = _param("k_O", "1/s", _POSITIVE)
    """k_O, rate of the joint-acceleration observer of eq. 20 that the hand's
    load compensation uses (full robot only) [1/s]."""


@dataclass(frozen=True)
class LateralParams:
    """Lateral control: set-point and the PID tilt laws (eq. 23-25)."""

    distance: float = _param("d_B,des", "m", _POSITIVE)
    """d_B,des, set-point of the ball's horizontal distance from the base axis [m]."""
    azimuth: float = _param("φ_B,des", "rad", None)
    """φ_B,des, set-point of the ball's azimuth [rad]."""
    kp_distance: float = _param("K_P,d", "rad/m", _NON_NEGATIVE)
    """K_P,d, tilt θ1 per metre of distance error [rad/m]."""
    ki_distance: float = _param("K_I,d", "rad/(m·s)", _NON_NEGATIVE)
    """K_I,d, integral gain of the distance law [rad/(m·s)]."""
    kd_distance: float = _param("K_D,d", "rad·s/m", _NON_NEGATIVE)
    """K_D,d, derivative gain of the distance law [rad·s/m]."""
    kp_azimuth: float = _param("K_P,φ", "rad/rad", _NON_NEGATIVE)
    """K_P,φ, tilt θ2 per radian of azimuth error [rad/rad]."""
    ki_azimuth: float = _param("K_I,φ", "1/s", _NON_NEGATIVE)
    """K_I,φ, integral gain of the azimuth law [1/s]."""
    kd_azimuth: float = _param("K_D,φ", "s", _NON_NEGATIVE)
    """K_D,φ, derivative gain of the azimuth law [s]."""
    max_tilt: float = _param("θ_max", "rad", ("in (0, 0.5]", lambda x: 0 < x <= 0.5))
    """θ_max, largest tilt of either law [rad]."""
    tilt_per_speed: float = _param("k_ff", "rad·s/m", _NON_NEGATIVE)
    """k_ff, set-point feed-forward: the tilt per m/s of the set-point's
    horizontal velocity that gives the ball that velocity in steady
    dribbling [rad·s/m] (0: the paper's PID laws alone)."""


@dataclass(frozen=True)
class VerdictParams:
    """When a run counts as ``kept`` (INTERFACE.md, ``dribble simulate``): the
    tolerances of its checks."""

    judged_cycles: int = _param("N_j", "-", (">= 1", lambda x: x >= 1), kind=int)
    """N_j, the last cycles on which the apex, the period and the lateral error
    are judged [-]."""
    apex_tolerance: float = _param("Δz_apex", "m", _POSITIVE)
    """Δz_apex, largest |apex − task apex| over the judged cycles [m]."""
    period_tolerance: float = _param("ΔT", "s", _POSITIVE)
    """ΔT, largest |touchdown interval − T| over the judged cycles [s]."""
    lateral_tolerance: float = _param("Δd_lat", "m", _POSITIVE)
    """Δd_lat, largest horizontal distance of the ball from the set-point at
    the apex over the judged cycles [m]."""
    observer_tolerance: float = _param("Δr_obs", "m", _POSITIVE)
    """Δr_obs, largest observer error over every cycle after the first [m]."""
    tracking_tolerance: float = _param("Δr_track", "m", _POSITIVE)
    """Δr_track, largest distance between the ball and the moving set-point
    during a set-point change (the ramp) [m]."""


@dataclass(frozen=True)
class ParameterSet:
    """A complete, validated parameter set (MODEL.md Section 2)."""

    gravity: float = _param("g", "m/s²", _POSITIVE)
    """g, gravitational acceleration along -z [m/s²]."""
    ball: BallParams = field(default_factory=BallParams)
    """The ball: mass, radius, inertia (``ball.*``)."""
    floor: FloorParams = field(default_factory=FloorParams)
    """Floor contact: Hunt-Crossley normal law and LuGre friction (``floor.*``)."""
    hand: HandParams = field(default_factory=HandParams)
    """The elastic hand: fingers, their geometry and friction (``hand.*``)."""
    trajectory: TrajectoryParams = field(default_factory=TrajectoryParams)
    """The periodic vertical hand trajectory z_H(t) (``trajectory.*``)."""
    robot: RobotParams = field(default_factory=RobotParams)
    """Mounting of the arm and the limits of the hand motion (``robot.*``)."""
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)
    """The full robot's Cartesian impedance controller (``impedance.*``)."""
    sensor: SensorParams = field(default_factory=SensorParams)
    """The wrist force/torque sensor: rate and noise (``sensor.*``)."""
    observer: ObserverParams = field(default_factory=ObserverParams)
    """The force-only ball observer: filters, contact correction and model (``observer.*``)."""
    lateral: LateralParams = field(default_factory=LateralParams)
    """Lateral set-point and PID tilt gains (``lateral.*``)."""
    verdict: VerdictParams = field(default_factory=VerdictParams)
    """Tolerances of a simulation run's checks (``verdict.*``)."""

    # --- access by dotted key ---------------------------------------------

    def get(self, key: str) -> Any:
        """Value of a dotted key, e.g. ``"trajectory.amplitude"``."""
        node: Any = self
        for part in key.split("."):
            if not dataclasses.is_dataclass(node) or part not in _field_names(node):
                raise ParameterError(key, f"unknown key; known keys: {', '.join(leaf_keys())}")
            node = getattr(node, part)
        if dataclasses.is_dataclass(node):
            raise ParameterError(key, "is a group, not a value")
        return node

    def replace(self, **dotted: Any) -> "ParameterSet":
        """A validated copy with dotted keys replaced, e.g.
        ``p.replace(**{"trajectory.amplitude": 0.1})``.

        Each new value is checked like a value of a file, and the constraints
        between keys are checked on the result (sweeps call this at every grid
        point, so it replaces along the dotted path instead of rebuilding)."""
        out = self
        for key, value in dotted.items():
            out = _replace_path(out, key.split("."), key, value)
        _check_cross_constraints(out)
        return out

    def to_dict(self) -> dict:
        """Nested plain dictionary, as in the TOML file."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, tree: Mapping[str, Any]) -> "ParameterSet":
        """Build and validate a complete set from a nested mapping.

        Parameters
        ----------
        tree : mapping
            Nested tables as in the TOML file; every key of the schema must be
            present, none other.

        Raises
        ------
        ParameterError
            For a missing or unknown key, a wrong type, a value out of range or
            a violated constraint between keys.
        """
        params = _build(cls, tree, prefix="")
        _check_cross_constraints(params)
        return params


def _field_names(obj) -> set[str]:
    return {f.name for f in fields(obj)}


def _build(cls, tree: Mapping[str, Any], prefix: str):
    if not isinstance(tree, Mapping):
        raise ParameterError(prefix.rstrip(".") or "<root>", "must be a table")
    known = {f.name: f for f in fields(cls)}
    for name in tree:
        if name not in known:
            key = prefix + name
            raise ParameterError(key, f"unknown key; allowed here: {', '.join(sorted(known))}")
    values = {}
    for name, f in known.items():
        key = prefix + name
        if name not in tree:
            raise ParameterError(key, "missing")
        value = tree[name]
        if dataclasses.is_dataclass(f.default_factory if f.default_factory is not dataclasses.MISSING else None):
            values[name] = _build(f.default_factory, value, key + ".")
        else:
            values[name] = _check_value(key, value, f.metadata)
    return cls(**values)


def _check_value(key: str, value: Any, meta: Mapping[str, Any]):
    kind = meta["kind"]
    unit = meta["unit"]
    if kind is str:
        if not isinstance(value, str):
            raise ParameterError(key, f"must be a string, got {value!r}")
    elif kind is int:
        if isinstance(value, bool) or not (isinstance(value, int) or
                                           (isinstance(value, float) and value.is_integer())):
            raise ParameterError(key, f"must be an integer, got {value!r}")
        value = int(value)
    else:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(key, f"must be a number [{unit}], got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(key, f"must be finite, got {value!r}")
    check = meta["check"]
    if check is not None and not check[1](value):
        unit_text = "" if unit == "-" else f" {unit}"
        raise ParameterError(key, f"got {value!r}; allowed: {check[0]}{unit_text}")
    return value


def _check_cross_constraints(p: ParameterSet) -> None:
    """Constraints that involve several keys."""
    for group in ("floor", "hand"):
        fr = getattr(p, group).friction
        if fr.mu_s < fr.mu_c:
            raise ParameterError(f"{group}.friction.mu_s",
                                 f"got {fr.mu_s!r}; allowed: >= {group}.friction.mu_c = {fr.mu_c!r}")
    if p.robot.reach_min >= p.robot.reach_max:
        raise ParameterError("robot.reach_min", f"got {p.robot.reach_min!r} m; allowed: < "
                                                f"robot.reach_max = {p.robot.reach_max!r} m")
    if not p.robot.reach_min < p.lateral.distance < p.robot.reach_max:
        raise ParameterError("lateral.distance",
                             f"got {p.lateral.distance!r} m; allowed: inside the reach "
                             f"({p.robot.reach_min!r}, {p.robot.reach_max!r}) m")
    if p.hand.contact_distance > p.hand.finger_length:
        raise ParameterError("hand.contact_distance",
                             f"got {p.hand.contact_distance!r} m; allowed: (0, hand.finger_length "
                             f"= {p.hand.finger_length!r}] m")
    traj = p.trajectory
    if traj.shape == "file":
        loaded = traj.loaded_file()
        if abs(traj.period - loaded.period) > 1e-12 * loaded.period:
            raise ParameterError("trajectory.period",
                                 f"got {traj.period!r} s; a file trajectory keeps its own period "
                                 f"({loaded.period!r} s in {loaded.path})")
    elif traj.file:
        raise ParameterError("trajectory.file",
                             f"set to {traj.file!r} but trajectory.shape is {traj.shape!r}; "
                             "play a file back with trajectory.shape=file")
    # The hand must never press the ball into the floor: its lowest point stays
    # above the top of a ball lying on the floor.
    clearance = 2.0 * p.ball.radius
    if traj.lowest_height <= clearance and traj.shape == "file":
        raise ParameterError("trajectory.file",
                             f"{traj.file}: the hand goes down to {traj.lowest_height:.4g} m, into "
                             f"the ball lying on the floor; allowed: above 2*ball.radius = "
                             f"{clearance!r} m")
    if traj.lowest_height <= clearance:
        dip = 0.25 if traj.shape == "paper" else 1.0
        a_max = (traj.offset - clearance) / dip
        if a_max > 0:
            raise ParameterError(
                "trajectory.amplitude",
                f"got {traj.amplitude!r} m, which drives the {traj.shape!r} hand down to "
                f"{traj.lowest_height:.4g} m, into the ball lying on the floor; allowed: "
                f"< {a_max:.4g} m for trajectory.offset = {traj.offset!r} m and ball.radius "
                f"= {p.ball.radius!r} m")
        raise ParameterError(
            "trajectory.offset",
            f"got {traj.offset!r} m; allowed: > 2*ball.radius = {clearance!r} m")


def _replace_path(node, parts: list[str], key: str, value: Any):
    """A copy of a parameter group with the value at ``parts`` replaced and checked."""
    if not dataclasses.is_dataclass(node) or parts[0] not in _field_names(node):
        raise ParameterError(key, f"unknown key; known keys: {', '.join(leaf_keys())}")
    f = next(f for f in fields(node) if f.name == parts[0])
    child = getattr(node, parts[0])
    if len(parts) == 1:
        if dataclasses.is_dataclass(child):
            raise ParameterError(key, "is a group, not a value")
        return dataclasses.replace(node, **{parts[0]: _check_value(key, value, f.metadata)})
    return dataclasses.replace(node, **{parts[0]: _replace_path(child, parts[1:], key, value)})


def _assign(tree: dict, key: str, value: Any) -> None:
    parts = key.split(".")
    node = tree
    for i, part in enumerate(parts[:-1]):
        child = node.get(part) if isinstance(node, dict) else None
        if not isinstance(child, dict):
            raise ParameterError(key, f"unknown key; known keys: {', '.join(leaf_keys())}")
        node = child
    if not isinstance(node, dict) or parts[-1] not in node:
        raise ParameterError(key, f"unknown key; known keys: {', '.join(leaf_keys())}")
    if isinstance(node[parts[-1]], dict):
        raise ParameterError(key, "is a group, not a value")
    node[parts[-1]] = value


def _merge(base: dict, override: Mapping[str, Any], prefix: str = "") -> None:
    for name, value in override.items():
        key = prefix + name
        if name not in base:
            raise ParameterError(key, f"unknown key; known keys: {', '.join(leaf_keys())}")
        if isinstance(base[name], dict):
            if not isinstance(value, Mapping):
                raise ParameterError(key, "must be a table of values")
            _merge(base[name], value, key + ".")
        else:
            if isinstance(value, Mapping):
                raise ParameterError(key, "is a value, not a table")
            base[name] = value


def _default_tree() -> dict:
    text = resources.files("sim").joinpath("default_params.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def leaf_keys(cls=ParameterSet, prefix: str = "") -> list[str]:
    """Every dotted value key of the schema, in file order."""
    keys = []
    for f in fields(cls):
        if f.default_factory is not dataclasses.MISSING and dataclasses.is_dataclass(f.default_factory):
            keys += leaf_keys(f.default_factory, prefix + f.name + ".")
        else:
            keys.append(prefix + f.name)
    return keys


def numeric_keys() -> list[str]:
    """Dotted keys whose values are numbers (the ones a sweep may vary)."""
    return [k for k in leaf_keys() if field_metadata(k)["kind"] in (int, float)]


@lru_cache(maxsize=None)
def field_metadata(key: str) -> Mapping[str, Any]:
    """Symbol, unit, range check and type of a dotted key."""
    cls: Any = ParameterSet
    parts = key.split(".")
    for i, part in enumerate(parts):
        known = {f.name: f for f in fields(cls)}
        if part not in known:
            raise ParameterError(key, f"unknown key; known keys: {', '.join(leaf_keys())}")
        f = known[part]
        if i < len(parts) - 1:
            if f.default_factory is dataclasses.MISSING or not dataclasses.is_dataclass(f.default_factory):
                raise ParameterError(key, f"unknown key; known keys: {', '.join(leaf_keys())}")
            cls = f.default_factory
        else:
            if f.default_factory is not dataclasses.MISSING and dataclasses.is_dataclass(f.default_factory):
                raise ParameterError(key, "is a group, not a value")
            return f.metadata
    raise ParameterError(key, "empty key")


def provenance() -> dict[str, str]:
    """The comment of every key in the shipped defaults: unit and source."""
    text = resources.files("sim").joinpath("default_params.toml").read_text(encoding="utf-8")
    out, section = {}, ""
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("["):
            section = stripped.split("]")[0].strip("[") + "."
            continue
        if "=" in stripped and not stripped.startswith("#"):
            name = stripped.split("=")[0].strip()
            comment = stripped.split("#", 1)[1].strip() if "#" in stripped else ""
            out[(section + name) if section else name] = comment
    return out


def parse_assignment(text: str) -> tuple[str, Any]:
    """Parse ``KEY=VALUE`` of ``--set``; the value is read as a TOML value,
    falling back to a bare string (so ``trajectory.shape=sine`` works).

    Parameters
    ----------
    text : str
        The assignment ``KEY=VALUE``; spaces around the key and the value are
        dropped. The key is not checked here.

    Returns
    -------
    tuple of (str, value)
        The dotted key and the parsed value.

    Raises
    ------
    ParameterError
        Without ``=`` or with an empty key.
    """
    if "=" not in text:
        raise ParameterError(text, "expected KEY=VALUE, e.g. trajectory.amplitude=0.1")
    key, raw = (s.strip() for s in text.split("=", 1))
    if not key:
        raise ParameterError(text, "expected KEY=VALUE with a non-empty key")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def default_parameters() -> ParameterSet:
    """The shipped default set (MODEL.md Section 2)."""
    return ParameterSet.from_dict(_default_tree())


def load_parameters(path: str | Path | None = None,
                    overrides: Mapping[str, Any] | None = None) -> ParameterSet:
    """Resolve a parameter set: defaults, then a partial TOML file, then overrides.

    Parameters
    ----------
    path : str or Path, optional
        TOML file merged over the defaults (it may name only some keys).
    overrides : mapping of dotted key to value, optional
        Single values applied last, as ``--set`` does.

    Raises
    ------
    ParameterError
        For a malformed file, an unknown key, a wrong type or a value out of range.
    """
    tree = _default_tree()
    explicit: set[str] = set(overrides or {})
    if path is not None:
        path = Path(path)
        try:
            user = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ParameterError(str(path), "parameter file not found") from None
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ParameterError(str(path), f"not a valid TOML file ({exc})") from None
        # A trajectory file named in a parameter file is relative to that file.
        named = user.get("trajectory", {}).get("file") if isinstance(user.get("trajectory"), Mapping) \
            else None
        if isinstance(named, str) and named and not os.path.isabs(named):
            user["trajectory"]["file"] = str(path.parent / named)
        _merge(tree, user)
        explicit |= set(_dotted_keys(user))
    for key, value in (overrides or {}).items():
        _assign(tree, key, value)
    _apply_trajectory_file(tree, explicit)
    return ParameterSet.from_dict(tree)


def _dotted_keys(tree: Mapping, prefix: str = "") -> list[str]:
    out = []
    for name, value in tree.items():
        if isinstance(value, Mapping):
            out += _dotted_keys(value, prefix + name + ".")
        else:
            out.append(prefix + name)
    return out


def _apply_trajectory_file(tree: dict, explicit: set[str]) -> None:
    """With trajectory.shape = "file": the file's period, and its co-designed
    finger parameters unless the user set them."""
    traj = tree.get("trajectory", {})
    if traj.get("shape") != "file" or not isinstance(traj.get("file"), str) or not traj["file"]:
        return
    try:
        loaded = read_trajectory_file(traj["file"])
    except TrajectoryFileError as exc:
        raise ParameterError("trajectory.file", str(exc)) from None
    traj["file"] = loaded.path
    if "trajectory.period" not in explicit:
        traj["period"] = loaded.period
    for key, value in (loaded.hand or {}).items():
        if f"hand.{key}" not in explicit:
            tree["hand"][key] = value
