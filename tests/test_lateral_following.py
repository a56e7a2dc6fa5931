"""The lateral laws' integrals and the arm's command shaper against a moving
set-point: the integrals hold during a ramp, and the arm follows a steadily
moving command without the shaper's lag."""

import casadi as ca
import numpy as np
import pytest

from analysis.robot_control import robot_alone
from sim.robot.lwr import regulation_hand
from controllers.lateral import LateralGains, TiltController
from sim import load_parameters

GAINS = LateralGains(kp_distance=0.6, ki_distance=0.3, kd_distance=0.05, kp_azimuth=0.36,
                     ki_azimuth=0.18, kd_azimuth=0.03, max_tilt=0.1)


def _integrals(setpoint_rate):
    state, _, _ = TiltController(GAINS).step(
        ca.DM([0.01, -0.02]), ca.DM([0.0, 0.58, 0.3]), ca.DM.zeros(3), (0.60, 0.0), 0.001,
        setpoint_rate=setpoint_rate)
    return np.array(ca.evalf(state)).ravel()


def test_the_integrals_run_at_rest_and_hold_while_the_set_point_moves():
    at_rest = _integrals((0.0, 0.0))
    # e_d = 0.60 - 0.58 m over dt = 1 ms; e_phi = 0.
    assert at_rest == pytest.approx([0.01 + 0.001 * 0.02, -0.02], abs=1e-12)
    for rate in ((0.0175, 0.0), (0.0, 0.196), (-0.01, 0.05)):
        assert _integrals(rate) == pytest.approx([0.01, -0.02], abs=0)


def test_the_arm_follows_a_steadily_moving_command_without_the_shapers_lag():
    params = load_parameters(None, {})
    alone = robot_alone(params)
    hand = regulation_hand(params)
    speed, dt = 0.1, 1.0 / params.sensor.rate
    stroke = np.zeros(5)
    stroke[0] = hand[2] - params.hand.plane_offset
    lag_of_shaper = 2.0 / (2 * np.pi * params.impedance.command_bandwidth) * speed
    state, lags = alone.state, []
    for k in range(1, 1201):
        t = k * dt
        command = hand[0:6].copy()
        command[1] += speed * max(t - 0.2, 0.0)
        rate = np.zeros(6)
        rate[1] = speed if t > 0.2 else 0.0
        state, _ = alone.step(state, command, rate, stroke)
        if t > 0.9:
            lags.append(command[1] - alone.layout.split(state)["hand"][1])
    # Without the lead the hand trails by the shaper's 2/omega * v = 8 mm.
    assert lag_of_shaper == pytest.approx(0.008, rel=0.01)
    assert max(abs(x) for x in lags) < 0.1 * lag_of_shaper
