"""The hand's load on the wrist sensor, estimated for the tick the sensor
averages (:mod:`controllers.load_compensation`, paper eq. 20-21), and what
the load compensation leaves on the arm (``--robot lwr``)."""

import casadi as ca
import numpy as np
import pytest

from controllers.load_compensation import acceleration_observer_step, hand_load_wrench

MASS, GRAVITY, DT = 0.5, 9.81, 1e-3
AMPLITUDE, OMEGA = 0.1, 2 * np.pi * 2.5  # the stroke's fundamental: 0.1 m at 2.5 Hz, 25 m/s²


def _motion(t):
    """A hand moving along z: z = A·sin(ωt) (velocity, acceleration)."""
    return AMPLITUDE * OMEGA * np.cos(OMEGA * t), -AMPLITUDE * OMEGA ** 2 * np.sin(OMEGA * t)


def _tick_loads(gain, model_error=0.0, ticks=400):
    """A one-joint "arm" (a slider along z carrying the hand, J = e_z): its
    joint torque τ_J = m·(a + g) at each tick's end, its rate exact. Returns
    the load the observer predicts for each tick and the tick's exact mean of
    m·(g⃗ − a), both along z [N]; ``model_error`` [m/s²] biases the
    observer's model of the acceleration."""
    jacobian = ca.DM([[0], [0], [1], [0], [0], [0]])
    estimate = ca.DM([_motion(0.0)[0]])
    predicted, exact = [], []
    for k in range(ticks):
        t0, t1 = k * DT, (k + 1) * DT
        v1, a1 = _motion(t1)
        start = ca.mtimes(jacobian, estimate)
        estimate, _ = acceleration_observer_step(
            estimate, ca.DM([v1]), ca.DM([MASS * (a1 + GRAVITY)]), ca.DM([[MASS]]),
            ca.DM([MASS * (GRAVITY + model_error)]), gain, DT)
        end = ca.mtimes(jacobian, estimate)
        load = hand_load_wrench((end - start) / DT, ca.DM.zeros(3), ca.DM.eye(3), MASS,
                                ca.DM.zeros(3), ca.DM.zeros(3, 3), GRAVITY)
        predicted.append(float(load[2]))
        exact.append(MASS * (-GRAVITY - (v1 - _motion(t0)[0]) / DT))
    return np.array(predicted), np.array(exact)


def test_the_load_estimate_is_the_mean_over_the_tick_the_sensor_averages():
    """At the default gain the observer takes the measured rates as they are:
    whatever its model says (here 5 m/s² off), the load it predicts is the
    tick's exact mean of m·(g⃗ − a) within 1 µN, where the load at the tick's
    end (the instant the estimate used to be taken at) is off by up to
    m·ȧ·Δt/2 ≈ 0.1 N on this stroke."""
    from sim.parameters import default_parameters

    gain = default_parameters().observer.load_observer_gain
    predicted, exact = _tick_loads(gain, model_error=5.0)
    assert np.max(np.abs(predicted - exact)) < 1e-6
    ends = np.arange(1, len(exact) + 1) * DT
    instant = MASS * (-GRAVITY - _motion(ends)[1])
    assert np.max(np.abs(instant - exact)) > 0.09


def test_a_small_gain_trusts_the_model_and_absorbs_its_steady_error():
    """k_O·Δt = 0.2: the model's acceleration (taken at the tick's end)
    predicts the rates, and the correction absorbs a steady error of the
    model: with the model exact or 5 m/s² off, the load is the tick's mean
    within 10 mN once the start has decayed (0.1 s)."""
    for model_error in (0.0, 5.0):
        predicted, exact = _tick_loads(200.0, model_error)
        assert np.max(np.abs(predicted - exact)[100:]) < 0.01


@pytest.mark.slow
def test_the_arm_leaves_little_of_the_hands_load_in_contact():
    """``regulation --robot lwr`` for 2 s with the task file: the sensor's
    sample of each tick less the estimate the next tick subtracts from it
    (the rows' true_load against the next row's load_estimate) leaves under
    0.1 N RMS per force axis during the finger contacts and in flight, where
    the instantaneous estimate left 0.9 N along the fingers in contact."""
    from pathlib import Path

    from analysis.validation import orbit_start, task_apex
    from sim.parameters import load_parameters
    from sim.scenarios import simulate

    params = load_parameters(Path(__file__).resolve().parents[1] / "sim" / "robot" /
                             "lwr_task.toml")
    run = simulate(params, "regulation", orbit_start(params), duration=2.0, robot="lwr",
                   progress=False, task_apex=task_apex(params))
    log = run.log
    residual = log["true_load"][1:-1, 0:3] - log["load_estimate"][2:, 0:3]
    contact = log["mode"][1:-1, 0] >= 2
    assert contact.sum() > 50
    for share in (contact, ~contact):
        assert np.all(np.sqrt(np.mean(residual[share] ** 2, axis=0)) < 0.1)
