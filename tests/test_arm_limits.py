"""The arm's limits where the hardware has them: the rated joint torques
bound the commanded joint torque u (τ_J), the motors' own bound clips τ_m,
the joint speed limits are reported (:mod:`controllers.impedance`,
:meth:`sim.robot.lwr_robot.LwrRobot.metrics`)."""

import casadi as ca
import numpy as np
import pytest

from controllers.impedance import impedance_torque
from sim.parameters import ParameterError, default_parameters, load_parameters
from sim.robot.arm import arm_model
from sim.robot.lwr import arm_start, controller_stiffness, impedance_gains, joint_parameters
from sim.robot.lwr_robot import LwrRobot


def _one_tick(joint_limit, motor_limit, lift=0.0, acceleration=0.0, sensed_torque=None):
    """One tick of the law at the start pose of a hand 0.47 m high, the arm at
    rest: the command ``lift`` above the hand and accelerating upward at
    ``acceleration`` [m/s²]; the joint-torque sensors at ``sensed_torque``
    (the motors at the links' positions), or by default at the start's own
    torques (the motors where those torques put them). Returns the law's
    outputs as numbers, the torque loop's b and the sensed τ_J."""
    params = default_parameters()
    arm = arm_model()
    hand = np.zeros(12)
    hand[0:3] = [0.0, 0.48, 0.47]
    start = arm_start(params, hand)
    posture = start.posture
    h0 = params.robot.base_height
    kin = arm.kinematics(ca.DM(posture), h0)
    if sensed_torque is None:
        theta, tau_j = start.state[14:21], start.joint_torque
    else:
        theta, tau_j = posture, np.full(posture.size, sensed_torque)
    measured = {"theta": ca.DM(theta), "dtheta": ca.DM.zeros(posture.size),
                "tau_j": ca.DM(tau_j), "dtau_j": ca.DM.zeros(posture.size)}
    command = {"position": kin.position + ca.DM([0.0, 0.0, lift]), "rotation": kin.rotation,
               "velocity": ca.DM.zeros(6),
               "acceleration": ca.DM([0.0, 0.0, acceleration, 0.0, 0.0, 0.0])}
    gains = impedance_gains(params, posture)
    out = impedance_torque(arm, measured, command, gains.vector(), controller_stiffness(params),
                           joint_parameters(params).motor_inertia, posture,
                           ca.DM(joint_limit), ca.DM(motor_limit), h0, params.gravity)
    numbers = {k: np.array(ca.evalf(v), dtype=float).ravel() for k, v in out.items()}
    return numbers, gains.inertia_share, tau_j


def _law(joint_limit, motor_limit, lift=0.5):
    """One tick at rest, the command ``lift`` above the hand (K_x = 1500 N/m
    asks for 750 N at 0.5 m), the joint-torque sensors at 40 N·m."""
    return _one_tick(joint_limit, motor_limit, lift=lift, sensed_torque=40.0)


def test_the_joint_torque_command_is_limited_at_the_rated_torques():
    """A command 0.5 m away asks the shoulder for more than its rated 176 N·m:
    u is limited there (elsewhere it passes), the torque loop turns the
    limited u into τ_m (τ_m = u/b + (1 − 1/b)·τ_J), and with a motor bound
    out of reach τ_m is that demand."""
    rated = arm_model().limits.torque
    law, b, tau_j = _law(rated, np.full(7, 1e6))
    u = law["joint_torque_demand"]
    over = np.abs(u) > rated
    assert over.any() and not over.all()
    assert np.allclose(law["joint_torque_command"][over], np.sign(u[over]) * rated[over])
    assert np.allclose(law["joint_torque_command"][~over], u[~over])
    expected = law["joint_torque_command"] / b + (1 - 1 / b) * tau_j
    assert np.allclose(law["demand"], expected)
    assert np.allclose(law["motor_torque"], law["demand"])


def _moving_law(joint_limit, acceleration):
    """One tick at rest, the command on the hand accelerating upward at
    ``acceleration`` [m/s²], the motors' bound out of reach."""
    law, _, _ = _one_tick(joint_limit, np.full(7, 1e6), acceleration=acceleration)
    return law


def test_a_motion_asking_too_much_is_slowed_as_a_whole_not_clipped_joint_by_joint():
    """A commanded hand acceleration of 150 m/s² asks some joint for more
    than its rating: the feed-forward of every joint is scaled by one share
    s < 1, so the command is u − (1 − s)·τ_ff (the feedback and gravity
    whole), its worst joint exactly at its rating and every other within;
    the command's change is along τ_ff (the direction of the commanded
    motion kept). At 10 m/s² nothing is over and s = 1."""
    rated = arm_model().limits.torque
    law = _moving_law(rated, 150.0)
    s, ff, u = law["feedforward_scale"][0], law["feedforward"], law["joint_torque_demand"]
    assert np.any(np.abs(u) > rated) and 0.0 < s < 1.0
    command = law["joint_torque_command"]
    np.testing.assert_allclose(command, u - (1 - s) * ff, rtol=0, atol=1e-9)
    shares = np.abs(command) / rated
    assert shares.max() == pytest.approx(1.0, abs=1e-9)
    assert np.all(shares <= 1.0 + 1e-9)
    gentle = _moving_law(rated, 10.0)
    assert gentle["feedforward_scale"][0] == 1.0
    np.testing.assert_allclose(gentle["joint_torque_command"], gentle["joint_torque_demand"],
                               atol=1e-9)


def test_the_motor_torque_is_clipped_at_the_motors_bound():
    """With the rated torques out of reach u passes whole; a motor bound at
    half the demand of joints 1-4 and twice that of joints 5-7 clips the
    first four to it and leaves the others."""
    free, b, tau_j = _law(np.full(7, 1e6), np.full(7, 1e6))
    assert np.allclose(free["joint_torque_command"], free["joint_torque_demand"])
    assert np.allclose(free["demand"], free["joint_torque_demand"] / b + (1 - 1 / b) * tau_j)
    bound = np.abs(free["demand"]) * np.array([0.5] * 4 + [2.0] * 3)
    law, _, _ = _law(np.full(7, 1e6), bound)
    assert np.allclose(law["demand"], free["demand"])
    assert np.allclose(law["motor_torque"][:4], 0.5 * free["demand"][:4])
    assert np.allclose(law["motor_torque"][4:], free["demand"][4:])


def _synthetic_log():
    """Four rows (the first, the start's, is left out of the metrics) of a
    run on the arm: one joint of interest at each bound once."""
    rated = arm_model().limits.torque
    speed = arm_model().limits.velocity
    n, rows = 7, 4
    motor_bound = np.tile([266.0, 266.0, 151.0, 151.0, 151.0, 51.0, 51.0], (rows, 1))
    motor_bound[0] = 0.0  # the start's row carries no bound
    log = {"hand_coordinates": np.zeros((rows, 6)), "commanded_hand": np.zeros((rows, 6)),
           "true_load": np.zeros((rows, 6)), "load_estimate": np.zeros((rows, 6)),
           "joint_torque": np.zeros((rows, n)), "joint_torque_demand": np.zeros((rows, n)),
           "motor_torque": np.zeros((rows, n)), "torque_demand": np.zeros((rows, n)),
           "motor_torque_limit": motor_bound, "joint_velocities": np.zeros((rows, n)),
           "feedforward_scale": np.ones((rows, 1))}
    log["hand_coordinates"][1:, 2] = [0.001, -0.003, 0.002]
    log["true_load"][1:, 0] = [1.0, -1.0, 2.0]
    # A tick's sample is compensated at the next tick: row k's load against
    # row k+1's estimate (rows 1-2 against 2-3; the last row's has no estimate).
    log["load_estimate"][2:, 0] = [0.0, -3.0]
    # Joint 2: τ_J reaches 88 N·m; its command is limited at row 2 (asked 200).
    log["joint_torque"][1:, 1] = [50.0, -88.0, 20.0]
    log["joint_torque_demand"][1:, 1] = [60.0, -200.0, 20.0]
    # Joint 2's motor at its bound at rows 2 and 3 (asked 300 and −270).
    log["motor_torque"][1:, 1] = [100.0, 266.0, -266.0]
    log["torque_demand"][1:, 1] = [100.0, 300.0, -270.0]
    # Joint 6: τ_m 25.5 of 51 N·m, never at its bound.
    log["motor_torque"][1:, 5] = [25.5, -10.0, 0.0]
    log["torque_demand"][1:, 5] = [25.5, -10.0, 0.0]
    # Joint 1 over its speed limit at row 3, at half of it at row 1.
    log["joint_velocities"][1:, 0] = [0.5 * speed[0], 0.0, -1.25 * speed[0]]
    # A huge value in the start's row must not count.
    log["joint_torque"][0, 2] = log["motor_torque"][0, 2] = 1e4
    return log, rated, speed


def test_the_metrics_give_each_joints_peaks_and_shares_against_its_bounds():
    """Hand-computed from the synthetic log."""
    log, rated, speed = _synthetic_log()
    m = LwrRobot().metrics(log)
    assert m["hand_tracking_error"] == pytest.approx(0.003)
    assert m["hand_height_error"] == pytest.approx(0.003)
    assert m["load_residual"] == pytest.approx([np.sqrt((1.0 + 4.0) / 2), 0.0, 0.0])
    assert m["joint_torque_limit"] == pytest.approx(rated)
    assert m["peak_joint_torque"] == pytest.approx([0, 88.0, 0, 0, 0, 0, 0])
    assert m["peak_joint_torque_share"] == pytest.approx([0, 88.0 / 176.0, 0, 0, 0, 0, 0])
    assert m["joint_torque_limited_share"] == pytest.approx([0, 1 / 3, 0, 0, 0, 0, 0])
    assert m["motor_torque_limit"] == pytest.approx([266, 266, 151, 151, 151, 51, 51])
    assert m["peak_motor_torque"] == pytest.approx([0, 266.0, 0, 0, 0, 25.5, 0])
    assert m["peak_motor_torque_share"] == pytest.approx([0, 1.0, 0, 0, 0, 0.5, 0])
    assert m["motor_torque_limited_share"] == pytest.approx([0, 2 / 3, 0, 0, 0, 0, 0])
    assert m["joint_speed_limit"] == pytest.approx(speed)
    assert m["peak_joint_speed"] == pytest.approx([1.25 * speed[0], 0, 0, 0, 0, 0, 0])
    assert m["peak_joint_speed_share"] == pytest.approx([1.25, 0, 0, 0, 0, 0, 0])
    assert m["joint_speed_exceeded_share"] == pytest.approx([1 / 3, 0, 0, 0, 0, 0, 0])
    # The larger torque share per joint; a tick with some joint at a torque bound.
    assert m["peak_torque_share"] == pytest.approx([0, 1.0, 0, 0, 0, 0.5, 0])
    assert m["torque_limited_share"] == pytest.approx(2 / 3)


@pytest.mark.parametrize("key", ["robot.motor_torque_limit_shoulder",
                                 "robot.motor_torque_limit_elbow",
                                 "robot.motor_torque_limit_wrist"])
def test_a_negative_motor_bound_is_rejected_naming_the_key(key):
    with pytest.raises(ParameterError) as info:
        default_parameters().replace(**{key: -10.0})
    assert info.value.key == key


def test_the_motor_bound_reaches_the_arm_per_drive_class():
    """The configuration carries the rated torques and the motors' bound of
    each joint by its drive class."""
    params = default_parameters().replace(**{"robot.motor_torque_limit_elbow": 140.0})
    hand = np.zeros(12)
    hand[0:3] = [0.0, 0.48, 0.47]
    robot = LwrRobot()
    from sim.robot.lwr_robot import ArmSetup

    setup = ArmSetup(arm_start(params, hand).posture, (0.0, 0.0, 0.0))
    config = robot.config.split(robot.config_vector(params, setup))
    r = params.robot
    assert config["motor_torque_limit"] == pytest.approx(
        [r.motor_torque_limit_shoulder] * 2 + [140.0] * 3 + [r.motor_torque_limit_wrist] * 2)
    assert config["joint_torque_limit"] == pytest.approx(arm_model().limits.torque)


@pytest.mark.slow
def test_a_regulation_run_on_the_arm_reports_each_joint_against_its_bounds():
    """The defaults' ``regulation`` on the arm for 1.2 s: every per-joint
    figure is there for the seven joints, the motor torque never exceeds its
    bound nor the command the rated torques, and the shares are shares."""
    from analysis.validation import orbit_start
    from sim.scenarios import simulate

    params = default_parameters()
    run = simulate(params, "regulation", orbit_start(params), duration=1.2, robot="lwr",
                   progress=False)
    m = run.robot_metrics()
    for key in ("joint_torque_limit", "peak_joint_torque", "peak_joint_torque_share",
                "joint_torque_limited_share", "motor_torque_limit", "peak_motor_torque",
                "peak_motor_torque_share", "motor_torque_limited_share", "joint_speed_limit",
                "peak_joint_speed", "peak_joint_speed_share", "joint_speed_exceeded_share",
                "peak_torque_share"):
        assert len(m[key]) == 7, key
    r = params.robot
    assert m["motor_torque_limit"] == pytest.approx(
        [r.motor_torque_limit_shoulder] * 2 + [r.motor_torque_limit_elbow] * 3
        + [r.motor_torque_limit_wrist] * 2)
    assert np.all(np.array(m["peak_motor_torque"]) <= np.array(m["motor_torque_limit"]) + 1e-9)
    command = np.abs(run.log["joint_torque_command"][1:])
    assert np.all(command <= arm_model().limits.torque + 1e-9)
    for key in ("joint_torque_limited_share", "motor_torque_limited_share",
                "joint_speed_exceeded_share"):
        assert all(0.0 <= v <= 1.0 for v in m[key]), key
    assert 0.0 <= m["torque_limited_share"] <= 1.0


def test_the_stroke_demand_is_the_rigid_arms_own_motion():
    """:func:`analysis.robot_control.stroke_demand` against independent
    computations: the forward kinematics of q(t) put the hand on the commanded
    stroke, level (to 1e-9 m); q̇ is q's time derivative (central differences,
    to 1 % of its peak); and the torques balance the power,
    Σ (τ_J − g(q))·q̇ = d/dt (½·q̇ᵀ·M(q)·q̇) (central differences of the
    kinetic energy, to 1 % of the peak power, measured 0.4 %, away from the
    stroke's joins): what M·q̈ + n carries is the kinetic energy's rate,
    whatever the inverse dynamics' own arithmetic."""
    from analysis.robot_control import stroke_demand
    from sim.robot.lwr import regulation_hand
    from controllers.hand_pose import euler_rotation
    from controllers.trajectories import trajectory_for

    params = default_parameters()
    arm = arm_model()
    h0, g = params.robot.base_height, params.gravity
    demand = stroke_demand(params, samples=200)
    traj = params.trajectory
    stroke = trajectory_for(traj.shape).derivatives(demand.times, traj.amplitude, traj.period,
                                                    traj.offset, 3)
    heights = stroke[0]
    hand = regulation_hand(params)
    level = np.array(euler_rotation(*hand[3:6]), dtype=float)
    for q, z in zip(demand.joint_positions[::20], heights[::20]):
        p, r, _ = (np.array(v) for v in arm.functions["kinematics"](q, h0))
        np.testing.assert_allclose(p.ravel(), [hand[0], hand[1], z + params.hand.plane_offset],
                                   atol=1e-9)
        np.testing.assert_allclose(r, level, atol=1e-9)
    dt = demand.times[1] - demand.times[0]
    q, dq, tau = demand.joint_positions, demand.joint_velocities, demand.joint_torques
    rates = (q[2:] - q[:-2]) / (2 * dt)
    assert np.max(np.abs(rates - dq[1:-1])) <= 0.01 * np.max(np.abs(dq))
    kinetic, gravity = [], []
    for qk, dqk in zip(q, dq):
        mass, _ = arm.functions["dynamics"](qk, dqk, h0, g)
        kinetic.append(0.5 * dqk @ np.array(mass) @ dqk)
        gravity.append(np.array(ca.evalf(arm.gravity_torques(ca.DM(qk), h0, g))).ravel())
    power = np.sum((tau - np.array(gravity)) * dq, axis=1)
    kinetic_rate = (np.array(kinetic)[2:] - np.array(kinetic)[:-2]) / (2 * dt)
    # Across a join of the paper's stroke the jerk jumps, and the central
    # difference is only first order there: those samples are left out.
    jerk = stroke[3]
    smooth = np.abs(jerk[2:] - jerk[:-2]) < 0.2 * np.max(np.abs(jerk))
    assert np.count_nonzero(~smooth) <= 10
    error = np.abs(kinetic_rate - power[1:-1])[smooth]
    assert np.max(error) <= 0.01 * np.max(np.abs(power))


def test_the_papers_stroke_asks_joint_4_for_more_than_its_rated_torque():
    """The finding the report's posture table carries (measured: the paper's
    stroke, 77 m/s² at its peak, asks joint 4 for 1.14 times its rated
    100 N·m at the default base height of 1.30 m, over some 7 % of the
    period, and joint 4 for 2.2 times its speed limit; the sine of the arm's
    task file stays below half the ratings, still over the speed limits):
    the stroke is beyond the LWR 4's data sheet before any controller plays it."""
    from analysis.robot_control import stroke_demand
    from sim.robot.lwr import TASK_FILE

    paper = stroke_demand(default_parameters(), samples=100)
    assert paper.peak_torque_share[3] == pytest.approx(1.14, abs=0.02)
    assert 0.03 <= paper.torque_over_share <= 0.12
    assert paper.peak_speed_share[3] == pytest.approx(2.23, abs=0.05)
    sine = stroke_demand(load_parameters(TASK_FILE), samples=100)
    assert np.max(sine.peak_torque_share) < 0.55
    assert sine.torque_over_share == 0.0
    with pytest.raises(ValueError, match="samples"):
        stroke_demand(default_parameters(), samples=1)
