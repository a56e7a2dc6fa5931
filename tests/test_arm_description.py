"""The arm description ``sim/robot/lwr4.urdf`` (KUKA LWR 4 with the rigid hand):
its values are physically consistent, its limits are the specified ones, its
kinematics is the standard-DH table it documents, and the two rigid-body
libraries that read it, Pinocchio and adam-robotics (CasADi), agree on every
dynamic and kinematic quantity the simulation uses.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest

URDF = Path(__file__).resolve().parents[1] / "sim" / "robot" / "lwr4.urdf"
JOINTS = [f"lwr_joint_{i}" for i in range(1, 8)]
LINKS = [f"lwr_link_{i}" for i in range(1, 8)]

#: Standard DH table of the LWR 4: a_i = 0, theta offsets 0.
DH_ALPHA = np.array([np.pi / 2, -np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, 0.0])
DH_D = np.array([0.31, 0.0, 0.40, 0.0, 0.39, 0.0, 0.078])

POSITION_LIMIT_DEG = [170, 120, 170, 120, 170, 120, 170]
EFFORT_LIMIT = [176, 176, 100, 100, 100, 38, 38]
VELOCITY_LIMIT_DEG = [110, 110, 128, 128, 204, 184, 184]

#: The test's gravity, set explicitly in both libraries (adam 0.5.0's default
#: is 9.80665 m/s², Pinocchio's 9.81 m/s²).
GRAVITY = 9.81
TOL = 1e-10


# --------------------------------------------------------------------------- helpers


def _root():
    return ElementTree.parse(URDF).getroot()


def _floats(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _homogeneous(rotation=np.eye(3), translation=np.zeros(3)):
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = translation
    return T


def _dh(q):
    """Standard-DH forward kinematics: the frames 0..7 (T_0 = I), each
    T_i = T_{i-1} Rz(q_i) Tz(d_i) Tx(0) Rx(alpha_i)."""
    frames = [np.eye(4)]
    for qi, d, alpha in zip(q, DH_D, DH_ALPHA):
        step = _homogeneous(_rot_z(qi)) @ _homogeneous(translation=[0, 0, d]) @ _homogeneous(_rot_x(alpha))
        frames.append(frames[-1] @ step)
    return frames


def _inertials():
    """{link name: (mass, CoM (3,), inertia about the CoM in the link frame (3, 3))}."""
    out = {}
    for link in _root().iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        assert origin is None or np.allclose(_floats(origin.get("rpy", "0 0 0")), 0), \
            "inertia axes are the link axes (rpy 0) throughout"
        I = inertial.find("inertia")
        g = {k: float(I.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        tensor = np.array([[g["ixx"], g["ixy"], g["ixz"]],
                           [g["ixy"], g["iyy"], g["iyz"]],
                           [g["ixz"], g["iyz"], g["izz"]]])
        com = _floats(origin.get("xyz")) if origin is not None else np.zeros(3)
        out[link.get("name")] = (float(inertial.find("mass").get("value")), com, tensor)
    return out


def _random_configurations(n, seed):
    limits = np.deg2rad(POSITION_LIMIT_DEG)
    return np.random.default_rng(seed).uniform(-limits, limits, size=(n, 7))


# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def pinocchio_model():
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromUrdf(str(URDF))
    model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
    return model


@pytest.fixture(scope="module")
def adam_functions():
    """adam's CasADi functions of the URDF, floating base, mixed representation."""
    adam = pytest.importorskip("adam")
    from adam.casadi import KinDynComputations

    kin_dyn = KinDynComputations(str(URDF), JOINTS, gravity=np.array([0, 0, -GRAVITY, 0, 0, 0]))
    kin_dyn.set_frame_velocity_representation(adam.Representations.MIXED_REPRESENTATION)
    return {
        "M": kin_dyn.mass_matrix_fun(),
        "h": kin_dyn.bias_force_fun(),
        "g": kin_dyn.gravity_term_fun(),
        "J": kin_dyn.jacobian_fun("hand_ee"),
        "Jdot": kin_dyn.jacobian_dot_fun("hand_ee"),
        "H": kin_dyn.forward_kinematics_fun("hand_ee"),
    }


# --------------------------------------------------------------------------- the file itself


def test_names_and_chain():
    """The names other code is written against exist, and the tree is the
    serial chain lwr_base → lwr_link_1 … lwr_link_7 → lwr_flange → hand →
    hand_ee with revolute arm joints and fixed hand joints."""
    root = _root()
    links = {link.get("name") for link in root.iter("link")}
    assert links == {"lwr_base", *LINKS, "lwr_flange", "hand", "hand_ee"}
    chain = ["lwr_base", *LINKS, "lwr_flange", "hand", "hand_ee"]
    joints = {j.find("child").get("link"): j for j in root.iter("joint")}
    for parent, child in zip(chain, chain[1:]):
        joint = joints[child]
        assert joint.find("parent").get("link") == parent
        expected = "revolute" if child.startswith("lwr_link_") else "fixed"
        assert joint.get("type") == expected, child
    assert [joints[l].get("name") for l in LINKS] == JOINTS
    assert root.find(".//gazebo") is None and root.find(".//transmission") is None


def test_inertias_physically_consistent():
    """Every body has a positive mass and a symmetric, positive-definite
    inertia about its CoM whose principal moments satisfy the triangle
    inequality (I_a + I_b ≥ I_c): the conditions for a real rigid body,
    which the published sources do not all meet."""
    inertials = _inertials()
    assert set(inertials) == {*LINKS, "hand"}
    for name, (mass, _, tensor) in inertials.items():
        assert mass > 0, name
        assert np.array_equal(tensor, tensor.T), name
        moments = np.linalg.eigvalsh(tensor)
        assert moments.min() > 0, name
        for k in range(3):
            assert moments.sum() - moments[k] >= moments[k], (name, moments)


#: The identified link masses [kg] and centres of mass [m] of Gaz, Flacco,
#: De Luca, ICRA 2016 (public copy: FloBaRoID, model/kuka_lwr4_gaz.urdf), as
#: published, in their DH frames.
IDENTIFIED_MASS = [4.1948152162, 4.2996847737, 3.658530333, 2.3846673548,
                   1.7035567183, 0.4000713156, 0.6501439811]
IDENTIFIED_COM = [(-0.0216387515, 0.01, -0.0376881829), (0.0003284751, -0.0041132249, 0.0823647642),
                  (0.0002593328, 0.1137431845, -0.000100257), (-0.0014648843, -0.0000461, 0.148580959),
                  (-0.0003791484, -0.0553526131, -0.0101255137), (0.0020739022, 0.0586184696, -0.044799983),
                  (-0.0004601303, 0.0014789221, 0.0715608282)]


def test_masses_and_centres_are_the_identified_ones():
    """The link masses and CoMs are the identification's, converted as the
    header states: their DH frames 1-6 are ours, their frame 7 sits at the
    wrist centre (d_7 = 0), 0.078 m before ours; the hand's total lies in
    the intended 0.4–0.6 kg."""
    inertials = _inertials()
    for i, link in enumerate(LINKS):
        mass, com, _ = inertials[link]
        expected = np.array(IDENTIFIED_COM[i]) - (np.array([0, 0, DH_D[6]]) if i == 6 else 0)
        assert mass == pytest.approx(IDENTIFIED_MASS[i], abs=1e-9), link
        np.testing.assert_allclose(com, expected, rtol=0, atol=1e-9, err_msg=link)
    assert 0.4 <= inertials["hand"][0] <= 0.6


def test_identified_inertia_entries_kept():
    """The identified entries that are not placeholders stay (links 1-5, 7:
    link 4 whole; link 6 alone is replaced by its nearest consistent tensor)."""
    entries = {  # link: {entry: identified value}
        1: {"iyy": 0.0018932828},
        2: {"ixx": 0.0474108647, "ixy": -0.00000621, "ixz": 0.0001166457, "iyz": -0.0009141575,
            "izz": 0.001601901},
        3: {"ixx": 0.0469510749, "ixy": -0.000271431, "ixz": 4.09e-8, "iyy": 0.0008344566,
            "iyz": -0.000577228},
        4: {"ixx": 0.0124233226, "ixy": 0.000000225, "ixz": -0.0005187982, "iyy": 0.0072708907,
            "iyz": -0.0005484476, "izz": 0.0099884782},
        5: {"ixx": 0.006322648, "ixy": -0.0002163196, "ixz": 0.00000652, "iyy": 0.0012020203,
            "izz": 0.0070806218},
        7: {"ixy": -0.000000577, "iyy": 0.0000323, "izz": 0.0001187527},
    }
    index = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2), "izz": (2, 2)}
    inertials = _inertials()
    for i, values in entries.items():
        tensor = inertials[f"lwr_link_{i}"][2]
        for key, value in values.items():
            assert tensor[index[key]] == pytest.approx(value, abs=1e-12), (i, key)


def test_toolbox_set_loads_and_differs():
    """The Robotics Toolbox set stays for comparison: lwr4_toolbox.urdf has
    the same joints and hand and its own link masses (17.5 kg in all)."""
    from sim.robot.arm import TOOLBOX_URDF_PATH, URDF_PATH, ArmModel

    assert URDF_PATH.resolve() == URDF.resolve()
    toolbox, shipped = ArmModel(TOOLBOX_URDF_PATH), ArmModel(URDF_PATH)
    masses = [float(link.find("inertial/mass").get("value"))
              for link in ElementTree.parse(TOOLBOX_URDF_PATH).getroot().iter("link")
              if link.get("name") in LINKS]
    assert masses == [4.0, 4.0, 3.0, 2.7, 1.7, 1.8, 0.3]
    np.testing.assert_array_equal(toolbox.limits.torque, shipped.limits.torque)
    for field in ("mass", "centre", "inertia"):
        np.testing.assert_array_equal(getattr(toolbox.hand, field), getattr(shipped.hand, field))
    q = np.deg2rad([10, 40, -20, -60, 15, 30, 5])
    m_toolbox, _ = toolbox.functions["dynamics"](q, np.zeros(7), 1.3, GRAVITY)
    m_shipped, _ = shipped.functions["dynamics"](q, np.zeros(7), 1.3, GRAVITY)
    assert np.max(np.abs(np.array(m_toolbox) - np.array(m_shipped))) > 0.05
    np.testing.assert_allclose(np.array(toolbox.functions["kinematics"](q, 1.3)[0]),
                               np.array(shipped.functions["kinematics"](q, 1.3)[0]), atol=1e-12)


def test_link_dynamics_comparison():
    """The comparison of the two sets: the effective vertical mass at the hand
    at the task's posture (measured: 3.150 kg toolbox, 3.331 kg identified:
    the identified set has its mass nearer the hand, links 3 and 5 with CoMs
    by the elbow and the wrist), and the paper's stroke peaking at 77 m/s²,
    whose shoulder and elbow torques exceed their static gravity share."""
    from analysis.robot_control import link_dynamics_comparison
    from sim.parameters import default_parameters
    from sim.robot.arm import TOOLBOX_URDF_PATH, ArmModel, arm_model

    result = link_dynamics_comparison(default_parameters(), ArmModel(TOOLBOX_URDF_PATH), arm_model(),
                                      samples=40)
    assert result.effective_mass == pytest.approx((3.150, 3.331), abs=0.005)
    assert result.peak_acceleration == pytest.approx(77.1, abs=0.1)
    assert result.peak_link_torque.shape == (2, 7)
    assert np.all(result.peak_link_torque[:, [1, 3]] > 60.0)


def test_centres_of_mass_inside_links():
    """Each link's CoM (URDF link frame = DH frame i) lies within 0.08 m (about
    the LWR's link radius plus margin) of the link's axis segment: from
    DH frame i−1 to DH frame i, or, where they coincide (d_i = 0), from the
    joint along the next link. Guards the frame transformation of the
    published CoMs (taken literally, links 1 and 3 would fail)."""
    inertials = _inertials()
    for i, link in enumerate(LINKS):
        # origin of DH frame i-1 expressed in DH frame i
        start = _rot_x(DH_ALPHA[i]).T @ np.array([0.0, 0.0, -DH_D[i]])
        if DH_D[i] == 0.0:
            start = np.array([0.0, 0.0, DH_D[i + 1] / 2 if i + 1 < 7 else 0.0])
        com = inertials[link][1]
        t = np.clip(com @ start / max(start @ start, 1e-12), 0.0, 1.0)
        assert np.linalg.norm(com - t * start) <= 0.08, (link, com)


def test_joint_limits():
    """Position, effort and velocity limits are the specified LWR 4+ values
    (velocities given in deg/s, stored in rad/s)."""
    joints = {j.get("name"): j for j in _root().iter("joint")}
    for name, pos, effort, vel in zip(JOINTS, POSITION_LIMIT_DEG, EFFORT_LIMIT, VELOCITY_LIMIT_DEG):
        limit = joints[name].find("limit")
        assert float(limit.get("lower")) == pytest.approx(-np.deg2rad(pos), abs=1e-12)
        assert float(limit.get("upper")) == pytest.approx(np.deg2rad(pos), abs=1e-12)
        assert float(limit.get("effort")) == effort
        assert float(limit.get("velocity")) == pytest.approx(np.deg2rad(vel), abs=1e-12)


def test_hand_inertial_from_its_parts():
    """The hand's <inertial> is the composite of the parts listed in its
    comment (sensor tool side, aluminium plate, clamp, three spring-steel
    fingers), by the parallel-axis theorem: catches an edit of one without
    the other."""

    def box(m, a, b, c):
        return m * np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) / 12

    def cylinder(m, r, h):
        return m * np.diag([(3 * r * r + h * h) / 12, (3 * r * r + h * h) / 12, r * r / 2])

    finger = 7850 * 0.150 * 0.030 * 0.001
    plate = 2700 * 0.080 * 0.080 * 0.008
    clamp = 2700 * 0.105 * 0.015 * 0.030
    parts = [(0.20, [0, 0, 0.021], cylinder(0.20, 0.040, 0.026)),
             (plate, [0, 0, 0.004], box(plate, 0.080, 0.080, 0.008)),
             (clamp, [0, -0.0075, -0.015], box(clamp, 0.105, 0.015, 0.030))]
    parts += [(finger, [x, 0.075, -0.020], box(finger, 0.030, 0.150, 0.001)) for x in (-0.035, 0, 0.035)]
    mass = sum(m for m, _, _ in parts)
    com = sum(m * np.array(c) for m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, own in parts:
        d = np.array(c) - com
        inertia += own + m * (d @ d * np.eye(3) - np.outer(d, d))
    urdf_mass, urdf_com, urdf_inertia = _inertials()["hand"]
    assert urdf_mass == pytest.approx(mass, abs=1e-12)
    np.testing.assert_allclose(urdf_com, com, atol=1e-9)
    np.testing.assert_allclose(urdf_inertia, inertia, atol=1e-9)


def test_hand_frame_placement(pinocchio_model):
    """hand_ee (and the hand link) sit 0.06 m out along the flange's z,
    turned by π about the flange's y: z_ee = −z_flange, y_ee = y_flange."""
    pin = pytest.importorskip("pinocchio")
    data = pinocchio_model.createData()
    q = _random_configurations(1, seed=3)[0]
    pin.forwardKinematics(pinocchio_model, data, q)
    pin.updateFramePlacements(pinocchio_model, data)
    flange = data.oMf[pinocchio_model.getFrameId("lwr_flange")].homogeneous
    expected = flange @ _homogeneous(_rot_y(np.pi), [0, 0, 0.06])
    for frame in ("hand", "hand_ee"):
        np.testing.assert_allclose(data.oMf[pinocchio_model.getFrameId(frame)].homogeneous, expected, atol=1e-12)
    ee = expected[:3, :3]
    np.testing.assert_allclose(ee[:, 2], -flange[:3, 2], atol=1e-12)
    np.testing.assert_allclose(ee[:, 1], flange[:3, 1], atol=1e-12)


# --------------------------------------------------------------------------- kinematics


def test_forward_kinematics_is_the_dh_product(pinocchio_model):
    """At 20 random configurations, the URDF's lwr_flange pose (Pinocchio)
    equals the standard-DH product T_0^7 to 1e-12, and every lwr_link_i
    frame is DH frame i (so the inertial values are in DH frames)."""
    pin = pytest.importorskip("pinocchio")
    data = pinocchio_model.createData()
    rng = np.random.default_rng(1)
    for q in rng.uniform(-np.pi, np.pi, size=(20, 7)):
        pin.forwardKinematics(pinocchio_model, data, q)
        pin.updateFramePlacements(pinocchio_model, data)
        frames = _dh(q)
        np.testing.assert_allclose(data.oMf[pinocchio_model.getFrameId("lwr_flange")].homogeneous,
                                   frames[7], rtol=0, atol=1e-12)
        for i, link in enumerate(LINKS, start=1):
            np.testing.assert_allclose(data.oMf[pinocchio_model.getFrameId(link)].homogeneous,
                                       frames[i], rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- adam against Pinocchio


@pytest.fixture(scope="module")
def cases(pinocchio_model, adam_functions):
    """10 random (q, q̇) within the limits with Pinocchio's and adam's values
    of M, g, C q̇ + g, J, J̇ q̇ and the hand_ee pose."""
    pin = pytest.importorskip("pinocchio")
    model, data = pinocchio_model, pinocchio_model.createData()
    frame = model.getFrameId("hand_ee")
    f = adam_functions
    base, zero_twist = np.eye(4), np.zeros(6)
    rng = np.random.default_rng(2)
    out = []
    for q in _random_configurations(10, seed=2):
        dq = rng.uniform(-1, 1, 7) * np.deg2rad(VELOCITY_LIMIT_DEG)
        pin.crba(model, data, q)
        M = np.triu(data.M) + np.triu(data.M, 1).T
        g = pin.computeGeneralizedGravity(model, data, q).copy()
        h = pin.rnea(model, data, q, dq, np.zeros(7)).copy()
        pin.forwardKinematics(model, data, q, dq, np.zeros(7))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
        Jdot_dq = pin.getFrameClassicalAcceleration(model, data, frame, pin.LOCAL_WORLD_ALIGNED).vector
        pose = data.oMf[frame].homogeneous
        adam = {
            "M": np.array(f["M"](base, q))[6:, 6:],
            "g": np.array(f["g"](base, q)).ravel()[6:],
            "h": np.array(f["h"](base, q, zero_twist, dq)).ravel()[6:],
            "J": np.array(f["J"](base, q))[:, 6:],
            "Jdot_dq": np.array(f["Jdot"](base, q, zero_twist, dq))[:, 6:] @ dq,
            "pose": np.array(f["H"](base, q)),
        }
        out.append(({"M": M, "g": g, "h": h, "J": J, "Jdot_dq": Jdot_dq, "pose": pose}, adam))
    return out


def test_mass_matrix_agrees(cases):
    """adam's joint block M[6:, 6:] of the floating-base mass matrix, at the
    identity base pose, is Pinocchio's fixed-base M(q) to 1e-10; and it is
    symmetric positive definite."""
    for pin_values, adam_values in cases:
        np.testing.assert_allclose(adam_values["M"], pin_values["M"], rtol=0, atol=TOL)
        assert np.linalg.eigvalsh(pin_values["M"]).min() > 0


def test_gravity_agrees(cases):
    """adam's gravity term (joint rows) is Pinocchio's g(q) for the same
    g = 9.81 m/s² along −z of lwr_base, to 1e-10."""
    for pin_values, adam_values in cases:
        np.testing.assert_allclose(adam_values["g"], pin_values["g"], rtol=0, atol=TOL)


def test_bias_forces_agree(cases):
    """adam's bias force (joint rows, zero base twist) is Pinocchio's
    RNEA(q, q̇, 0) = C(q, q̇) q̇ + g(q), to 1e-10."""
    for pin_values, adam_values in cases:
        np.testing.assert_allclose(adam_values["h"], pin_values["h"], rtol=0, atol=TOL)


def test_jacobian_agrees(cases):
    """adam's hand_ee Jacobian in mixed representation (joint columns) is
    Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian (rows: linear velocity
    of the hand_ee origin, then angular velocity, world axes), to 1e-10."""
    for pin_values, adam_values in cases:
        np.testing.assert_allclose(adam_values["J"], pin_values["J"], rtol=0, atol=TOL)


def test_jacobian_derivative_agrees(cases):
    """adam's J̇(q, q̇) q̇ of hand_ee (mixed) is Pinocchio's classical
    acceleration of the frame at q̈ = 0 in LOCAL_WORLD_ALIGNED (the time
    derivative of [ṗ; ω]), to 1e-10 — the drift term of the hand's
    acceleration, p̈ = J q̈ + J̇ q̇."""
    for pin_values, adam_values in cases:
        np.testing.assert_allclose(adam_values["Jdot_dq"], pin_values["Jdot_dq"], rtol=0, atol=TOL)


def test_hand_pose_agrees(cases):
    """adam's forward kinematics of hand_ee at the identity base pose is
    Pinocchio's, to 1e-10."""
    for pin_values, adam_values in cases:
        np.testing.assert_allclose(adam_values["pose"], pin_values["pose"], rtol=0, atol=TOL)
