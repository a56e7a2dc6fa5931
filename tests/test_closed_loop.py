"""The closed loop as blocks meeting through ports: named layouts, robots
behind one interface, a loop shared across parameter values."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from controllers.impedance import GAINS, ImpedanceGains
from controllers.ports import Layout, LayoutError
from sim.closed_loop import ClosedLoop, LoopConfig, log_layout
from sim.parameters import ParameterError, default_parameters
from sim.robot.catalogue import robot_named, robots
from sim.robot.ideal import IdealRobot
from sim.robot.interface import Robot, RobotMotion, RobotStart
from sim.robot.lwr_robot import LwrRobot

LAYOUT = Layout("example", [("a", 2), ("b", 1), ("empty", 0), ("c", 3)])


def test_a_layout_packs_and_splits_numbers_and_symbols_alike():
    vector = LAYOUT.pack(a=[1, 2], b=3, empty=[], c=[4, 5, 6])
    assert vector.tolist() == [1, 2, 3, 4, 5, 6] and LAYOUT.size == 6
    parts = LAYOUT.split(vector)
    assert parts["a"].tolist() == [1, 2] and parts["c"].tolist() == [4, 5, 6]
    parts["b"][:] = 9  # numpy views: writing a field writes the vector
    assert vector[2] == 9
    rows = LAYOUT.zeros(4)
    LAYOUT.split(rows)["c"][:] = 1.0
    assert rows[:, 3:].sum() == 12 and rows[:, :3].sum() == 0
    x = LAYOUT.symbol()
    packed = LAYOUT.pack(LAYOUT.split(x))
    assert isinstance(packed, ca.SX)
    assert np.array(ca.Function("f", [x], [packed])(np.arange(6.0))).ravel().tolist() == \
        list(range(6))
    assert LAYOUT.index("b") == 2 and LAYOUT.size_of("c") == 3 and "empty" in LAYOUT


def test_a_layout_names_what_does_not_fit():
    with pytest.raises(LayoutError, match="missing 'c'"):
        LAYOUT.pack(a=[1, 2], b=3, empty=[])
    with pytest.raises(LayoutError, match="no field 'd'.*it has: a, b, empty, c"):
        LAYOUT.pack(a=[1, 2], b=3, empty=[], c=[4, 5, 6], d=1)
    with pytest.raises(LayoutError, match="field 'a' takes 2 values, got 3"):
        LAYOUT.pack(a=[1, 2, 3], b=3, empty=[], c=[4, 5, 6])
    with pytest.raises(LayoutError, match="expected 6 values, got 5"):
        LAYOUT.split(np.zeros(5))
    with pytest.raises(LayoutError, match="declared twice"):
        Layout("bad", [("a", 1), ("a", 2)])
    with pytest.raises(LayoutError, match="not one"):
        LAYOUT.index("a")


def test_the_impedance_gains_go_through_their_layout_and_back():
    gains = ImpedanceGains(np.arange(6.0), np.arange(36.0).reshape(6, 6), 0.5, 10.0, 2.0, 0.3,
                           0.01)
    vector = gains.vector()
    assert vector.size == GAINS.size == 47
    k, d, share, k_null, d_null, b, d_tau = ImpedanceGains.split(vector)
    assert np.array_equal(np.array(k).ravel(), gains.stiffness)
    assert np.array_equal(np.array(d), gains.damping)
    assert [float(np.ravel(v)[0]) for v in (share, k_null, d_null, b, d_tau)] == \
        [0.5, 10.0, 2.0, 0.3, 0.01]


def test_robots_are_named_once():
    assert list(robots()) == ["ideal", "lwr"]
    assert isinstance(robot_named("lwr"), LwrRobot) and isinstance(robot_named("ideal"), IdealRobot)
    custom = IdealRobot()
    assert robot_named(custom) is custom
    with pytest.raises(ParameterError, match=r"--robot.*'rigid'.*allowed: ideal, lwr"):
        robot_named("rigid")


def test_each_robot_adds_its_own_log_fields():
    ideal, arm = log_layout(IdealRobot()), log_layout(LwrRobot())
    assert "commanded_hand" in ideal and "motor_torque" not in ideal
    assert arm.names[:len(ideal.names)] == ideal.names
    assert set(arm.names) - set(ideal.names) == set(LwrRobot.log.names)


def test_a_loop_shared_across_control_rates_runs_at_the_new_rate(monkeypatch):
    """``with_parameters`` for another ``sensor.rate`` gives the loop of that
    rate (Δt, the observer's filters and noise model, the constant inputs),
    as a loop built for it would; another centre direction is refused."""
    monkeypatch.setenv("DRIBBLE_COMPILE", "0")  # a one-tick chunk, traced only
    params = default_parameters()
    slower = params.replace(**{"sensor.rate": 500.0})
    shared = ClosedLoop(params, chunk=1).with_parameters(slower)
    fresh = ClosedLoop(slower, chunk=1)
    assert shared.dt == fresh.dt == pytest.approx(2e-3)
    config = LoopConfig(fixed_pose=(0.0, 0.5, 0.0))
    assert np.array_equal(shared.config_vector(config), fresh.config_vector(config))
    assert np.array_equal(shared.observer.parameter_vector(), fresh.observer.parameter_vector())
    other = params.replace(**{"observer.centre_direction": "force"})
    with pytest.raises(ValueError, match="centre_direction"):
        ClosedLoop(params, chunk=1).with_parameters(other)


class HalfwayHand(Robot):
    """A third robot, for the test: each tick the hand goes half the way to
    its command (a first-order lag), and it counts its ticks."""

    name = "halfway"
    state = Layout("halfway state", [("ticks", 1)])
    log = Layout("halfway log", [("lag", 6)])

    def start(self, params, hand):
        return RobotStart(np.zeros(1), None, np.zeros(6))

    def advance(self, signals, command, command_rate, carried):
        hand = signals.hand + 0.5 * (command - signals.hand)
        return RobotMotion(hand, (hand - signals.hand) / signals.dt,
                           {"ticks": signals.state["ticks"] + 1}, command,
                           {"lag": command - hand})


def test_a_new_robot_is_a_new_class_not_new_branches(monkeypatch):
    """The loop runs a robot it has never seen: its state, log fields and
    name come with it (traced without compiling, to keep the test short)."""
    from analysis.validation import orbit_start
    from sim.scenarios import simulate

    monkeypatch.setenv("DRIBBLE_COMPILE", "0")
    params = default_parameters()
    result = simulate(params, "vertical", orbit_start(params), duration=0.2, progress=False,
                      robot=HalfwayHand())
    assert result.status in ("kept", "degraded") and result.robot.name == "halfway"
    assert result.to_json()["robot"] == "halfway"
    lag = result.log["lag"][1:]
    assert np.abs(lag[:, 2]).max() > 1e-4  # the stroke runs ahead of the lagging hand
    commanded = result.log["commanded_hand"][1:]
    hand = result.log["hand_coordinates"][1:]
    assert np.allclose(commanded - hand, lag, atol=1e-12)


def test_simulate_is_its_four_stages(params, nominal_start, nominal_apex):
    """``simulate`` is ``loop_inputs``, ``loop_start``, ``run_loop`` and
    ``judge_run``, each callable on its own: the stages give the same run to
    the last bit, and each stage's product says what it holds."""
    from sim.closed_loop import INPUTS
    from sim.scenarios import judge_run, loop_inputs, loop_start, run_loop, simulate

    inputs = loop_inputs(params, "regulation", duration=0.6)
    assert inputs.ticks == 600 and inputs.rows.shape == (600, INPUTS.size)
    assert np.array_equal(INPUTS.split(inputs.rows)["stroke"], inputs.stroke[:, 1:].T)
    start = loop_start(params, inputs, nominal_start)
    assert start.loop.robot.name == "ideal" and start.state.size == start.loop.state_layout.size
    assert np.array_equal(start.loop.state_layout.split(start.state)["command"],
                          start.loop.state_layout.split(start.state)["hand"])
    run = run_loop(params, inputs, start, progress=False)
    assert run.rows.shape == (600, start.loop.log_layout.size) and run.status is None
    staged = judge_run(params, inputs, start, run, nominal_apex)
    whole = simulate(params, "regulation", nominal_start, duration=0.6, progress=False,
                     task_apex=nominal_apex)
    assert np.array_equal(staged.log.rows, whole.log.rows, equal_nan=True)  # NaN: no solidified point at t = 0
    assert staged.status == whole.status and staged.events == whole.events
