"""The full robot (docs/model.rst, "The robot"): the LWR 4 with elastic joints under
Cartesian impedance control, its load compensation, and the closed loop with
the ball (``--robot lwr``)."""

from pathlib import Path

import numpy as np
import pytest

from analysis.robot_control import closed_loop_poles, linearised_arm, robot_alone
from analysis.validation import orbit_start, task_apex
from sim.parameters import default_parameters, load_parameters
from sim.robot.lwr import arm_start
from sim.scenarios import simulate

LWR_TASK = Path(__file__).resolve().parents[1] / "sim" / "robot" / "lwr_task.toml"


def _start(params):
    hand = np.zeros(12)
    hand[0:3] = [0.0, 0.48, 0.47]
    return hand, arm_start(params, hand)


def _hold(params, hand):
    """The command, its rates and the stroke that hold the hand at ``hand``."""
    stroke = np.zeros(5)
    stroke[0] = hand[2] - params.hand.plane_offset
    return hand[0:6], np.zeros(6), stroke


def test_the_arm_alone_holds_still_in_the_virtual_machine():
    """The fast tier's look at the arm in the loop's wiring, without compiling
    it: 40 ticks of the arm alone at rest under its controllers, its load
    compensation and shaper (CasADi's virtual machine); the hand stays within
    5 µm of the command, the torques within their limits, the load estimate
    near the hand's weight."""
    params = default_parameters()
    hand, _ = _start(params)
    alone = robot_alone(params, "lwr", hand, compiled=False)
    x = alone.state
    for _ in range(40):
        x, log = alone.step(x, *_hold(params, hand))
    position = alone.layout.split(x)["hand"][0:3]
    assert np.max(np.abs(position - hand[0:3])) < 5e-6
    assert np.all(np.abs(log["motor_torque"]) < [176, 176, 100, 100, 100, 38, 38])
    from sim.robot.arm import arm_model

    weight = arm_model().hand.mass * params.gravity  # the hand's weight on the sensor
    assert abs(np.linalg.norm(log["load_estimate"][0:3]) - weight) < 0.05 * weight


@pytest.mark.slow
def test_the_arm_start_under_gravity_compensation_stays_at_rest():
    """Motors at θ = q + K_J⁻¹·g(q), the command at the hand's pose: the
    gravity compensation from motor positions holds the arm (with its load
    compensation and shaper, as in the closed loop), the hand moves by less
    than 0.05 mm over 0.5 s."""
    params = default_parameters()
    hand, _ = _start(params)
    alone = robot_alone(params, "lwr", hand)
    x = alone.state
    worst = 0.0
    for _ in range(500):
        x, _ = alone.step(x, *_hold(params, hand))
        position = alone.layout.split(x)["hand"][0:3]
        worst = max(worst, float(np.max(np.abs(position - hand[0:3]))))
    assert worst < 5e-5, worst


@pytest.mark.slow
def test_the_impedance_step_response_matches_its_linearisation():
    """A 5 mm step of the commanded height (through the command shaper, as
    the closed loop commands it): the nonlinear arm under its controller
    settles on the command, its overshoot is the one the linearised closed
    loop (python-control) predicts within 0.1 of the step, and every
    discrete pole lies inside the unit circle."""
    import control

    params = default_parameters().replace(**{"robot.motor_coulomb_friction": 0.0})
    linear = linearised_arm(params)
    poles = closed_loop_poles(linear)
    assert max(p["magnitude"] for p in poles) < 1.0
    alone = linear.alone
    hand = alone.layout.split(linear.state)["hand"]
    command, rate, stroke = _hold(params, hand)
    command = command.copy()
    command[2] += 0.005
    x = linear.state.copy()
    heights = []
    for _ in range(1500):
        x, _ = alone.step(x, command, rate, stroke)
        heights.append(float(alone.layout.split(x)["hand"][2]))
    heights = np.array(heights) - linear.position[2]
    u = np.zeros((3, 1500))
    u[2] = 0.005
    response = control.forced_response(linear.system, U=u, X0=np.zeros(linear.state.size))
    predicted = response.outputs[2]
    # The linear model's output is the hand at the step's start; the
    # nonlinear run's the hand at its end.
    predicted = np.r_[predicted[1:], predicted[-1]]
    assert abs(heights[-1] - 0.005) < 1e-4
    overshoot, predicted_overshoot = heights.max() / 0.005 - 1, predicted.max() / 0.005 - 1
    assert abs(overshoot - predicted_overshoot) < 0.1, (overshoot, predicted_overshoot)
    assert np.max(np.abs(heights - predicted)) < 2e-4


@pytest.fixture(scope="module")
def vertical_run():
    params = default_parameters()
    return params, simulate(params, "vertical", orbit_start(params), robot="lwr",
                            progress=False, task_apex=task_apex(params))


@pytest.mark.slow
def test_the_load_observer_sees_the_hand_accelerate(vertical_run):
    """Eq. 20-21: the observed vertical acceleration of the hand follows the
    simulated one (RMS error under a fifth of the stroke's RMS acceleration),
    and subtracting the hand's load removes most of it from the sensor's
    sample in flight."""
    _, run = vertical_run
    log = run.log
    true, estimate = log["hand_acceleration"][1:, 2], log["estimated_hand_acceleration"][1:, 2]
    rms = np.sqrt(np.mean(true ** 2))
    assert rms > 10.0  # the stroke accelerates the hand by tens of m/s²
    assert np.sqrt(np.mean((true - estimate) ** 2)) < 0.2 * rms
    flight = log["mode"][1:, 0] == 0
    raw = (log["wrench"] + log["true_load"])[1:, 2][flight]
    compensated = log["load_estimate"][1:, 2][flight]
    load = log["true_load"][1:, 2][flight]
    assert np.sqrt(np.mean((raw - log["wrench"][1:, 2][flight] - compensated) ** 2)) < \
        0.25 * np.sqrt(np.mean(load ** 2))


@pytest.mark.slow
def test_vertical_on_the_arm_with_the_paper_stroke_is_kept(vertical_run):
    """``vertical --robot lwr`` with the defaults (the paper's stroke, 77 m/s²
    at its peak, which asks joint 4 for 1.14 times its rated torque, and the
    paper's 200 N·m/rad wrist) over the scenario's 4 s: ``kept``. Where the
    stroke asks too much the feed-forward is slowed as a whole (its share s
    down to about a half, measured 0.51, in some 12 % of the ticks): the
    hand lags along the stroke (within 5 cm; measured 3.8 cm) but does not
    turn, so the ball stays where it started along the finger within 1.5 cm
    (measured 6 mm; with each joint clipped on its own, 5.4 cm and
    ``degraded``), and the peak finger force is within 3 N of the paper's
    ≈20 N (Fig. 14; measured 21.7 N)."""
    _, run = vertical_run
    assert run.status == "kept", run.reason
    log = run.log
    assert np.max(np.abs(log["hand_coordinates"][:, 2] - log["commanded_hand"][:, 2])) < 0.05
    arm = run.robot_metrics()
    assert 0.3 < arm["feedforward_scale_min"] < 0.8
    assert 0.05 < arm["feedforward_scaled_share"] < 0.2
    distance = np.hypot(log["ball_state"][:, 0], log["ball_state"][:, 1])
    assert np.max(np.abs(distance - distance[0])) < 0.015
    assert abs(run.to_json()["metrics"]["peak_hand_force"] - 20.0) < 3.0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["regulation", "tracking"])
def test_the_papers_setting_is_kept_on_the_arm(name):
    """``regulation`` and ``tracking`` (45° and 7 cm at once along 4 s ramps)
    on the arm with the defaults, no task file (the paper's Sec. IV-C,
    Fig. 13-15): ``kept``, every check of the verdict passed, the tracking
    within its 3 cm (measured: regulation lateral 0.9 mm, observer 1.6 mm;
    tracking peak 1.9 cm, final lateral 9.2 mm, observer 2.6 mm)."""
    params = default_parameters()
    run = simulate(params, name, orbit_start(params), robot="lwr", progress=False,
                   task_apex=task_apex(params))
    assert run.status == "kept", run.reason
    assert all(c.passed for c in run.checks.values())
    if name == "tracking":
        assert run.checks["tracking_error"].value <= params.verdict.tracking_tolerance


@pytest.mark.slow
def test_vertical_on_the_arm_at_the_papers_wrist_stiffness_reaches_the_papers_cycle():
    """``vertical --robot lwr`` with the task sine at the paper's 200 N·m/rad
    for 6 s (no lateral control): a periodic cycle (the last five apexes
    within 0.5 mm of each other, one hand and one floor contact a cycle, the
    period within 1 ms of T), its apex within 3 mm of the 1-DoF orbit's
    (measured 0.8 mm below: the compliant arm yields a little under the
    contact), the ball within 2 cm of its start along the finger (measured
    1.35 cm), and the peak finger force within 3 N of the paper's ≈20 N
    (Fig. 14; measured 20.0 N with the one-beam hand; three beams lost the
    ball here within 2 s)."""
    params = load_parameters(LWR_TASK)
    assert params.impedance.rotational_stiffness == 200.0
    apex = task_apex(params)
    run = simulate(params, "vertical", orbit_start(params), duration=6.0, robot="lwr",
                   progress=False, task_apex=apex)
    assert run.status == "kept", run.reason
    cycles = run.cycle_metrics()[-5:]
    apexes = np.array([c["apex_height"] for c in cycles])
    assert np.ptp(apexes) < 5e-4, apexes
    assert all(c["hand_contacts"] == 1 and c["floor_contacts"] == 1 for c in cycles)
    assert all(abs(c["period"] - params.trajectory.period) < 1e-3 for c in cycles)
    assert abs(apexes.mean() - apex) < 0.003, (apexes.mean(), apex)
    distance = np.hypot(run.log["ball_state"][:, 0], run.log["ball_state"][:, 1])
    assert np.max(np.abs(distance - distance[0])) < 0.02
    assert abs(run.to_json()["metrics"]["peak_hand_force"] - 20.0) < 3.0


@pytest.mark.slow
def test_the_arm_figure_is_readable(vertical_run):
    """``arm.png``: axes labelled with units, legends inside the figure and over
    no data, ticks that do not collide (:func:`figure_checks.check_readable`)."""
    from figure_checks import check_readable

    from reports.robot_plots import arm_figure

    _, run = vertical_run
    check_readable(arm_figure(run), "arm.png")


@pytest.mark.slow
def test_regulation_on_the_arm_keeps_the_cycle_and_settles():
    """``regulation --robot lwr`` with the task the arm can follow
    (``sim/robot/lwr_task.toml``: the task-tuned sine, integral lateral
    action) for 10 s: one hand and one floor contact every cycle, the apex
    within 1 cm of the 1-DoF orbit's, the ball settled on the set-point within
    1 cm, the observer within 2 cm (the ideal robot's: 2 mm), and no tick
    at a torque bound: the commanded joint torques within the rated ones,
    the motor torques within the motors' own bound."""
    params = load_parameters(LWR_TASK)
    run = simulate(params, "regulation", orbit_start(params), duration=10.0, robot="lwr",
                   progress=False, task_apex=task_apex(params))
    assert run.status in ("kept", "degraded"), run.reason
    checks = run.checks
    for name in ("judged_cycles", "apex_error", "apex_spread", "period_error", "contact_misses",
                 "lateral_error"):
        assert checks[name].passed, (name, checks[name])
    assert checks["observer_error"].value < 0.02
    arm = run.robot_metrics()
    assert arm["torque_limited_share"] == 0
    assert max(arm["peak_joint_torque_share"]) < 1
    assert max(arm["peak_motor_torque_share"]) < 1


def test_the_tick_integrator_matches_pinocchio_articulated_body_dynamics():
    """The arm over 300 ticks of open-loop motor torques (gravity torques plus
    3 Hz sines of 0.5-8 N·m): the tick integrator (M and n held over each
    tick, RK4 on 4 substeps) against Pinocchio's articulated-body algorithm
    for the links, with M and n evaluated continuously, integrated by LSODA
    (rtol 1e-10): the joints move by 0.05 rad and agree to 1e-4 rad
    (measured 2.8e-5)."""
    import casadi as ca
    import pinocchio as pin
    from scipy.integrate import solve_ivp

    from sim.robot.arm import URDF_PATH, arm_model
    from sim.robot.joints import FRICTION_SPEED, arm_step
    from sim.robot.lwr import joint_parameters

    params = default_parameters()
    hand, start = _start(params)
    joints = joint_parameters(params)
    x, tau = ca.SX.sym("x", 28), ca.SX.sym("tau", 7)
    step = ca.Function("step", [x, tau], [arm_step(arm_model(), x, tau, ca.DM.zeros(7),
                                                   ca.DM(joints.vector()),
                                                   params.robot.base_height, params.gravity,
                                                   1e-3)])
    model = pin.buildModelFromUrdf(str(URDF_PATH))
    data = model.createData()
    model.gravity.linear = np.array([0.0, 0.0, params.gravity])  # the base hangs z down
    k, d, b = joints.stiffness, joints.damping, joints.motor_inertia

    def rhs(t, s, tau_m):
        q, dq, theta, dtheta = s[0:7], s[7:14], s[14:21], s[21:28]
        tau_j = k * (theta - q) + d * (dtheta - dq)
        friction = joints.viscous_friction * dtheta + \
            joints.coulomb_friction * np.tanh(dtheta / FRICTION_SPEED)
        return np.concatenate([dq, pin.aba(model, data, q, dq, tau_j), dtheta,
                               (tau_m - tau_j - friction) / b])

    ours, reference = start.state.copy(), start.state.copy()
    amplitude = np.array([6.0, -8.0, 2.0, 5.0, 1.0, -1.0, 0.5])
    for i in range(300):
        tau_m = start.joint_torque + amplitude * np.sin(2 * np.pi * 3 * i * 1e-3)
        ours = np.array(step(ours, tau_m)).ravel()
        reference = solve_ivp(rhs, (0, 1e-3), reference, args=(tau_m,), method="LSODA",
                              rtol=1e-10, atol=1e-12).y[:, -1]
    assert np.abs(reference[0:7] - start.state[0:7]).max() > 0.02
    assert np.abs(ours[0:7] - reference[0:7]).max() < 1e-4


def test_the_substeps_resolve_the_stiffest_joint_mode():
    """The link-side joint modes √eig(M⁻¹·K_J) at the start pose span 79-1342
    rad/s; one RK4 substep (0.25 ms) turns the stiffest by under 0.5 rad, well
    inside RK4's stability limit (2.8) and accurate."""
    from analysis.robot_control import joint_modes
    from sim.robot.joints import ARM_SUBSTEPS

    params = default_parameters()
    modes = joint_modes(params)
    assert modes.size == 7 and modes[0] > 50.0
    assert modes[-1] / (params.sensor.rate * ARM_SUBSTEPS) < 0.5


@pytest.mark.slow
def test_the_simulation_benchmark_times_the_arm():
    """``dribble benchmark --simulate --robot lwr`` (short): its chunks are timed
    and classed, and the arm runs faster than real time."""
    from analysis.benchmark import format_simulation_benchmark, run_simulation_benchmark

    result = run_simulation_benchmark(load_parameters(LWR_TASK), duration=1.0, repeat=1,
                                      robot="lwr")
    text = format_simulation_benchmark(result)
    assert "robot lwr" in text and "flight" in text
    assert result["realtime_factor"] > 1.0


@pytest.mark.slow
def test_the_paper_strokes_joins_ask_the_motors_no_spike():
    """The paper's stroke has jerk jumps at τ = 0 and 4T/5, and at 1 kHz the
    ticks land on them. With the stroke's exact one-sided derivatives the
    motor-torque demand at those ticks stays within 1.5× of the neighbouring
    ticks' (the nested central differences of before asked 9-10× the limit
    there: a snap of 1.4e7 m/s⁴ against a true 1.2e5)."""
    params = default_parameters()
    run = simulate(params, "regulation", orbit_start(params), duration=1.2, robot="lwr",
                   progress=False)
    assert run.duration == pytest.approx(1.2)
    limits = np.array([176, 176, 100, 100, 100, 38, 38.0])
    share = np.max(np.abs(run.log["torque_demand"]) / limits, axis=1)
    period, rate = params.trajectory.period, params.sensor.rate
    joins = sorted({int(round((k + f) * period * rate)) for k in range(4) for f in (0.0, 0.8)})
    joins = [j for j in joins if 2 <= j < share.size - 1]
    assert len(joins) >= 4
    ratios = [share[j] / max(share[j - 1], share[j + 1]) for j in joins]
    assert max(ratios) < 1.5, dict(zip(joins, np.round(ratios, 3)))


def test_each_disturbance_says_whether_it_scales_or_sets():
    """A scaled floor damping multiplies D_F (it used to be set to the factor,
    D_F = 1.2 N·s/m²); a set key takes the value; a plant change leaves the
    observer's model nominal; the shipped cases mean what they meant."""
    from analysis.closed_loop_robustness import mismatched_plant
    from analysis.full_robot import ROBUSTNESS_CASES, disturbed_parameters

    params = load_parameters(LWR_TASK)
    scaled = disturbed_parameters(params, {"floor.damping": ("scale", 1.2)})
    assert scaled.floor.damping == pytest.approx(1.2 * params.floor.damping, rel=1e-15)
    assert scaled.observer.model_floor_damping_scale == params.observer.model_floor_damping_scale
    assert disturbed_parameters(params, {"floor.damping": ("set", 1.2)}).floor.damping == 1.2
    plant = disturbed_parameters(params, {"floor.damping": ("plant", 1.2)})
    assert plant == mismatched_plant(params, "floor.damping", 1.2)
    assert plant.floor.damping * plant.observer.model_floor_damping_scale == \
        pytest.approx(params.floor.damping * params.observer.model_floor_damping_scale)
    cases = {label: disturbed_parameters(params, changes) for label, changes, _ in ROBUSTNESS_CASES}
    assert cases["nominal"] == params
    assert cases["ball 20 % heavier than the observer assumes"] == \
        mismatched_plant(params, "ball.mass", 1.2)
    noisy = cases["sensor noise ×3"]
    assert noisy == params.replace(**{"sensor.force_noise": 3.0 * params.sensor.force_noise,
                                      "sensor.torque_noise": 3.0 * params.sensor.torque_noise})
    for label, value in (("−30", 0.7), ("−15", 0.85), ("+15", 1.15), ("+30", 1.3)):
        assert cases[f"controller's joint stiffness {label} %"] == \
            params.replace(**{"robot.joint_stiffness_model_scale": value})


@pytest.mark.parametrize("changes, allowed", [
    ({"floor.damping": 1.2}, "(kind, value)"),
    ({"floor.damping": ("multiply", 1.2)}, "allowed: scale, set, plant"),
    ({"sensor.force_noise": ("plant", 3.0)}, "allowed: ball.mass"),
    ({"trajectory.shape": ("scale", 2.0)}, "use 'set'"),
    ({"floor.damping": ("scale", "twice")}, "a number"),
    ({"floor.dampening": ("set", 1.0)}, "unknown key"),
])
def test_a_disturbance_of_a_wrong_kind_is_bad_input(changes, allowed):
    from analysis.full_robot import disturbed_parameters
    from sim.parameters import ParameterError

    with pytest.raises(ParameterError) as info:
        disturbed_parameters(default_parameters(), changes)
    assert info.value.key == next(iter(changes))
    assert allowed in str(info.value)
