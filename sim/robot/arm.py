"""The rigid-body model of the arm: the KUKA LWR 4 with its hand, from the URDF
shipped in this package (``lwr4.urdf``; docs/model.rst, "The robot").

The URDF holds the kinematics (standard DH), the identified link dynamics
and the hand (sensor, mounting, fingers) as one rigid body at the flange,
with the source of every value. adam-robotics turns it into CasADi
expressions of the mass matrix M(q), the Coriolis and gravity torques, the
hand's pose, its geometric Jacobian J(q) and J̇(q, q̇)·q̇; Pinocchio checks
them in the tests. adam's model is floating-base: the base is fixed here by
passing its constant pose and zero base velocity and taking the joint block.

Frames: the world frame has its origin on the floor below the base and z up;
the base {0} hangs at ``robot.base_height`` with its z-axis down (the arm is
mounted upside down, so that the hand points down at the dribbling height);
the hand frame {H} (URDF link ``hand_ee``) is the {EE} frame of
:mod:`sim.hand`: origin at the {EE} origin, y_H along the fingers, z_H away
from the fingers' contact side. Jacobians are in the mixed representation:
the linear velocity of the {EE} origin and the angular velocity, both in the
world frame.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from functools import cached_property, lru_cache
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

__all__ = ["URDF_PATH", "TOOLBOX_URDF_PATH", "JOINT_NAMES", "JOINTS", "HAND_FRAME", "JointLimits", "HandBody",
           "ArmKinematics", "ArmModel", "arm_model", "base_transform"]

#: The URDF of the LWR 4 and its hand, shipped with the package.
URDF_PATH = Path(str(resources.files("sim.robot") / "lwr4.urdf"))
#: The same arm with the Robotics Toolbox link dynamics (``lwr4_toolbox.urdf``),
#: kept for comparison: ``ArmModel(TOOLBOX_URDF_PATH)``
#: (:func:`analysis.robot_control.link_dynamics_comparison`); the loop
#: always runs :data:`URDF_PATH`.
TOOLBOX_URDF_PATH = Path(str(resources.files("sim.robot") / "lwr4_toolbox.urdf"))
#: The seven revolute joints, base to wrist.
JOINT_NAMES = tuple(f"lwr_joint_{i}" for i in range(1, 8))
#: Number of joints n.
JOINTS = len(JOINT_NAMES)
#: The hand's {EE} frame (URDF link).
HAND_FRAME = "hand_ee"


@dataclass(frozen=True)
class JointLimits:
    """The joints' limits as the URDF gives them (KUKA LWR 4 data sheet).
    The motors' own torque bound is not here: it is ``robot.motor_torque_limit_*``."""

    position: np.ndarray
    """(n,) largest |q_i| [rad]."""
    velocity: np.ndarray
    """(n,) q̇_max, the joint speed limits, largest |q̇_i|: the real arm stops
    there (a safety stop), the simulation reports them [rad/s]."""
    torque: np.ndarray
    """(n,) τ_J,max, the rated joint torques: the bound on the joint torque
    τ_J that the joints' torque sensors measure, not on the motor torque τ_m [N·m]."""


@dataclass(frozen=True)
class HandBody:
    """The hand as one rigid body (sensor's tool side, mounting, fingers), in {H}."""

    mass: float
    """m_h, its mass [kg]."""
    centre: np.ndarray
    """(3,) r_c, its centre of mass from the {EE} origin, in {H} [m]."""
    inertia: np.ndarray
    """(3, 3) I_c, its inertia about the centre of mass, in {H} [kg·m²]."""


def base_transform(base_height):
    """The base's pose in the world frame: 0 m, 0 m, h_0 up, turned by π about x
    (z-axis down). A 4×4 homogeneous matrix (CasADi, of the argument's type).

    Parameters
    ----------
    base_height : h_0, height of {0} above the floor [m] (``robot.base_height``).
    """
    return ca.vertcat(ca.horzcat(1, 0, 0, 0), ca.horzcat(0, -1, 0, 0),
                      ca.horzcat(0, 0, -1, base_height), ca.horzcat(0, 0, 0, 1))


def _read_limits(root) -> JointLimits:
    joints = {j.get("name"): j for j in root.iter("joint")}
    pos, vel, tau = [], [], []
    for name in JOINT_NAMES:
        limit = joints[name].find("limit")
        pos.append(max(abs(float(limit.get("lower"))), abs(float(limit.get("upper")))))
        vel.append(float(limit.get("velocity")))
        tau.append(float(limit.get("effort")))
    return JointLimits(np.array(pos), np.array(vel), np.array(tau))


def _origin(element) -> np.ndarray:
    """4×4 transform of a URDF ``<origin xyz rpy>`` (identity when absent)."""
    out = np.eye(4)
    if element is None:
        return out
    x, y, z = (float(v) for v in element.get("xyz", "0 0 0").split())
    r, p, w = (float(v) for v in element.get("rpy", "0 0 0").split())
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(w), -np.sin(w), 0], [np.sin(w), np.cos(w), 0], [0, 0, 1]])
    out[:3, :3] = rz @ ry @ rx
    out[:3, 3] = [x, y, z]
    return out


def _fixed_transform(root, parent: str, child: str) -> np.ndarray:
    """Transform parent → child through fixed joints only."""
    by_child = {j.find("child").get("link"): j for j in root.iter("joint")}
    chain = []
    link = child
    while link != parent:
        joint = by_child[link]
        if joint.get("type") != "fixed":
            raise ValueError(f"{URDF_PATH.name}: {child} is not rigidly attached to {parent}")
        chain.append(_origin(joint.find("origin")))
        link = joint.find("parent").get("link")
    out = np.eye(4)
    for t in reversed(chain):
        out = out @ t
    return out


def _read_hand(root) -> HandBody:
    links = {link.get("name"): link for link in root.iter("link")}
    inertial = links["hand"].find("inertial")
    mass = float(inertial.find("mass").get("value"))
    i = inertial.find("inertia")
    tensor = np.array([[i.get("ixx"), i.get("ixy"), i.get("ixz")],
                       [i.get("ixy"), i.get("iyy"), i.get("iyz")],
                       [i.get("ixz"), i.get("iyz"), i.get("izz")]], dtype=float)
    com = _origin(inertial.find("origin"))
    # hand link → {H}: both hang rigidly on the flange.
    flange_hand = _fixed_transform(root, "lwr_flange", "hand")
    flange_ee = _fixed_transform(root, "lwr_flange", HAND_FRAME)
    hand_in_ee = np.linalg.inv(flange_ee) @ flange_hand @ com
    rot = hand_in_ee[:3, :3]
    return HandBody(mass, hand_in_ee[:3, 3].copy(), rot @ tensor @ rot.T)


@dataclass
class ArmKinematics:
    """Kinematic quantities of the hand at one configuration (CasADi expressions)."""

    position: ca.SX
    """(3,) p_E, the {EE} origin in the world frame [m]."""
    rotation: ca.SX
    """(3, 3) R, the hand frame {H} in the world frame."""
    jacobian: ca.SX
    """(6, n) J, [linear; angular] velocity of {H} per joint rate, world frame."""


class ArmModel:
    """The arm's rigid-body model from a URDF (CasADi expressions via adam).

    Parameters
    ----------
    urdf : path of the URDF (default: the shipped ``lwr4.urdf``).
    """

    def __init__(self, urdf: Path = URDF_PATH):
        self.urdf = Path(urdf)
        root = ElementTree.parse(self.urdf).getroot()
        self.limits = _read_limits(root)
        self.hand = _read_hand(root)

    @cached_property
    def _kinematics(self):
        from adam.casadi import KinDynComputations

        return KinDynComputations(str(self.urdf), list(JOINT_NAMES))

    # --- symbolic expressions --------------------------------------------

    def mass_matrix(self, q, base_height):
        """M(q), the joint-space inertia matrix (n×n) [kg·m²].

        Parameters
        ----------
        q : (n,) link-side joint positions [rad] (SX).
        base_height : h_0 [m] (it does not change M; the base pose is passed on).
        """
        full = self._kinematics.mass_matrix(base_transform(base_height), q)
        return full[6:, 6:]

    def bias_torques(self, q, dq, base_height, gravity):
        """n(q, q̇) = C(q, q̇)·q̇ + g(q), the Coriolis, centrifugal and gravity
        torques (n,) [N·m] for a gravitational acceleration ``gravity`` along −z.

        Parameters
        ----------
        q, dq : (n,) joint positions [rad] and rates [rad/s] (SX).
        base_height : h_0 [m].
        gravity : g [m/s²] (may be symbolic).
        """
        g = ca.vertcat(0, 0, -gravity, 0, 0, 0)
        full = self._kinematics.rbdalgos.rnea(base_transform(base_height), q, ca.SX.zeros(6),
                                              dq, g).array
        return full[6:]

    def gravity_torques(self, q, base_height, gravity):
        """g(q), the gravity torques (n,) [N·m].

        Parameters
        ----------
        q : (n,) joint positions [rad] (SX).
        base_height : h_0 [m].
        gravity : g [m/s²] along −z.
        """
        return self.bias_torques(q, ca.SX.zeros(JOINTS), base_height, gravity)

    def kinematics(self, q, base_height) -> ArmKinematics:
        """Pose and Jacobian of the hand frame {H} at ``q``.

        Parameters
        ----------
        q : (n,) joint positions [rad] (SX).
        base_height : h_0 [m].
        """
        kd = self._kinematics
        base = base_transform(base_height)
        pose = kd.forward_kinematics(HAND_FRAME, base, q)
        jac = kd.jacobian(HAND_FRAME, base, q)[:, 6:]
        return ArmKinematics(pose[0:3, 3], pose[0:3, 0:3], jac)

    def jacobian_rate_product(self, q, dq, base_height):
        """J̇(q, q̇)·q̇ (6,), the hand's acceleration at q̈ = 0 [m/s², rad/s²]
        (eq. 21 without the J·q̈ term).

        Parameters
        ----------
        q, dq : (n,) joint positions [rad] and rates [rad/s] (SX).
        base_height : h_0 [m].
        """
        kd = self._kinematics
        jdot = kd.jacobian_dot(HAND_FRAME, base_transform(base_height), q, ca.SX.zeros(6), dq)
        return ca.mtimes(jdot[:, 6:], dq)

    # --- numeric functions (set-up, tests) ----------------------------------

    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        """Numeric CasADi functions of (q, q̇, h_0, g): ``dynamics`` → (M, n),
        ``kinematics`` → (p_E, R, J), ``acceleration_bias`` → J̇q̇."""
        q = ca.SX.sym("q", JOINTS)
        dq = ca.SX.sym("dq", JOINTS)
        h0 = ca.SX.sym("h0")
        g = ca.SX.sym("g")
        kin = self.kinematics(q, h0)
        return {
            "dynamics": ca.Function("arm_dynamics", [q, dq, h0, g],
                                    [self.mass_matrix(q, h0), self.bias_torques(q, dq, h0, g)]),
            "kinematics": ca.Function("arm_kinematics", [q, h0],
                                      [kin.position, kin.rotation, kin.jacobian]),
            "acceleration_bias": ca.Function("arm_jdot_qdot", [q, dq, h0],
                                             [self.jacobian_rate_product(q, dq, h0)]),
        }


@lru_cache(maxsize=None)
def arm_model() -> ArmModel:
    """The shipped LWR 4 model (one instance, shared)."""
    return ArmModel()
