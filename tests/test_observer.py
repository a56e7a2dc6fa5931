"""The force-only observer: solidification from a synthetic wrench, the
filters against python-control, the flight prediction."""

from __future__ import annotations

import casadi as ca
import control
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from controllers.filters import group_delay, pt2, pt3
from controllers.hand_pose import euler_rotation
from controllers.observer import solidify
from sim.ball import STATE_SIZE, ball_parameter_vector, ball_symbols, contact_forces
from sim.closed_loop import _observer_for
from sim.robot.ideal import IdealRobot
from sim.hand import HandPose
from sim.sensor import wrench_on_hand


def synthetic_contact(params, l, across, depth, slip, angles, origin):
    """The plant's contact forces for a ball pressed ``depth`` into the fingers at
    (l, across) of a hand at ``origin`` with Euler ``angles``, its contact point
    slipping at ``slip`` (hand frame x, y) with settled bristles; returns
    (wrench on the hand, ball centre, contact point, normal force, tangential force)."""
    h = params.hand
    rot = Rotation.from_euler("ZXY", angles).as_matrix()
    normal = -rot[:, 2]
    clamp = origin - h.plane_offset * rot[:, 2]
    point_on_plane = clamp + l * rot[:, 1] + across * rot[:, 0]
    centre = point_on_plane + (params.ball.radius - depth) * normal
    x = np.zeros(STATE_SIZE)
    x[0:3] = centre
    x[3:6] = slip[0] * rot[:, 0] + slip[1] * rot[:, 1]
    x[6] = 1.0
    x[15:17] = 0.9 / 1000 * np.asarray(slip) / max(np.linalg.norm(slip), 1e-12)
    sym = ball_symbols(ca.DM(ball_parameter_vector(params)))
    hand = HandPose(ca.DM(origin), ca.DM(rot), ca.DM.zeros(3), ca.DM.zeros(3))
    forces = contact_forces(ca.DM(x), hand, sym, 0, 1)
    wrench = np.array(wrench_on_hand(forces, hand)).ravel()
    f_world = np.array(forces.hand_force).ravel()
    f_n = float(f_world @ normal)
    return wrench, centre, point_on_plane, f_n, np.linalg.norm(f_world - f_n * normal)


@pytest.mark.parametrize("l, across, angles", [(0.12, 0.0, (0.0, 0.0, 0.0)),
                                               (0.06, 0.02, (0.5, 0.08, -0.04)),
                                               (0.145, -0.03, (-1.2, -0.05, 0.1))])
def test_solidification_recovers_the_contact_point_and_the_ball(params, l, across, angles):
    obs = _observer_for(params, 1e-3, IdealRobot())
    origin = np.array([0.1, 0.45, 0.6])
    rot = Rotation.from_euler("ZXY", angles).as_matrix()
    np.testing.assert_allclose(np.array(euler_rotation(*angles)), rot, atol=1e-15)
    # Without friction the recovery is exact.
    wrench, centre, point, f_n, f_t = synthetic_contact(params, l, across, 0.006, (0.0, 0.0),
                                                       angles, origin)
    assert f_t == pytest.approx(0.0, abs=1e-12) and f_n > 0
    p_h, c_h, dist = (np.array(v).ravel() for v in solidify(ca.DM(wrench[:3]), ca.DM(wrench[3:]),
                                                            obs.model, "normal"))
    np.testing.assert_allclose(origin + rot @ p_h, point, atol=1e-12)
    np.testing.assert_allclose(origin + rot @ c_h, centre, atol=1e-12)
    assert dist[0] == pytest.approx(l, abs=1e-12)
    # With sliding friction the line of action is tilted: it meets the
    # undeformed plane δ·F_t/F_n from the contact (δ = 6 mm, F_t/F_n > 0.5: 3 mm
    # or more here), but the
    # solidification intersects it with the plane as the ball bends it (δ
    # above), so the recovery stays exact (to Newton's rounding).
    wrench, centre, point, f_n, f_t = synthetic_contact(params, l, across, 0.006, (0.3, -0.2),
                                                       angles, origin)
    assert f_t > 0.5 * f_n
    p_h, c_h, dist = (np.array(v).ravel() for v in solidify(ca.DM(wrench[:3]), ca.DM(wrench[3:]),
                                                            obs.model, "normal"))
    np.testing.assert_allclose(origin + rot @ p_h, point, atol=1e-12)
    np.testing.assert_allclose(origin + rot @ c_h, centre, atol=1e-12)
    assert dist[0] == pytest.approx(l, abs=1e-12)
    # Eq. 19 as printed (along the force) is exact only without friction.
    _, c_force, _ = (np.array(v).ravel() for v in solidify(ca.DM(wrench[:3]), ca.DM(wrench[3:]),
                                                           obs.model, "force"))
    assert np.linalg.norm(origin + rot @ c_force - centre) > 0.01


def test_the_filters_are_the_designed_transfer_functions(params):
    dt = 1e-3
    for filt, cutoff in ((pt2(200.0, 0.7071, dt), 200.0), (pt3(5.0, dt), 5.0)):
        assert float(np.real(control.dcgain(filt.discrete))) == pytest.approx(1.0, abs=1e-10)
        # Pre-warped Tustin: the discrete gain at the cutoff is the continuous one.
        w = 2 * np.pi * cutoff
        g_c = abs(control.evalfr(filt.continuous, 1j * w))
        g_d = abs(control.evalfr(filt.discrete, np.exp(1j * w * dt)))
        assert g_d == pytest.approx(g_c, rel=1e-9)
        # The state-space realisation reproduces python-control's response.
        u = np.sin(np.arange(300) * 0.05) + (np.arange(300) > 50)
        x = filt.initial_state(0.0)
        ys = []
        for uk in u:
            x, y = filt.step(x, ca.DM([uk]))
            x = np.array(x)
            ys.append(float(y))
        _, ref = control.forced_response(filt.discrete, np.arange(300) * dt, u)
        np.testing.assert_allclose(ys, ref, atol=1e-12)
        # The hand-written Tustin transform is python-control's.
        sampled = control.sample_system(filt.continuous, dt, method="tustin",
                                        prewarp_frequency=w)
        num = np.atleast_1d(np.squeeze(sampled.num[0][0]))
        den = np.atleast_1d(np.squeeze(sampled.den[0][0]))
        num = np.concatenate([np.zeros(den.size - num.size), num]) / den[0]
        np.testing.assert_allclose(filt.discrete_numerator, num, rtol=0, atol=1e-13)
        np.testing.assert_allclose(filt.discrete_denominator, den / den[0], rtol=0, atol=1e-13)
    assert group_delay(pt2(200.0, 0.7071, dt)) == pytest.approx(2 * 0.7071 / (2 * np.pi * 200))
    assert group_delay(pt3(5.0, dt)) == pytest.approx(3 / (2 * np.pi * 5.0))


def test_the_flight_prediction_is_the_exact_parabola(params):
    """No force measured: the estimate flies ballistically (to round-off)."""
    obs = _observer_for(params, 1e-3, IdealRobot())
    state = ca.SX.sym("s", obs.state_size)
    wrench = ca.SX.sym("w", 6)
    hand = ca.SX.sym("h", 6)
    rates = ca.SX.sym("r", 6)
    new, out = obs.step(state, wrench, hand, rates)
    step = ca.Function("step", [state, wrench, hand, rates], [new, out])
    p0, v0 = np.array([0.0, 0.6, 0.2]), np.array([0.05, -0.02, 2.5])
    s = obs.initial_state(p0, v0)
    g = params.gravity
    for k in range(250):
        s, o = step(s, np.zeros(6), np.r_[0, 0, 2.0, 0, 0, 0], np.zeros(6))
        s = np.array(s).ravel()
    t = 0.25
    o = np.array(o).ravel()
    exact = p0 + v0 * t + 0.5 * np.array([0, 0, -g]) * t * t
    np.testing.assert_allclose(o[0:3], exact, atol=1e-12)
    np.testing.assert_allclose(o[3:6], v0 + np.array([0, 0, -g]) * t, atol=1e-12)


def test_a_wrench_the_ball_cannot_make_is_not_taken_for_a_contact(params):
    """A ball can only push the fingers up, along a line that meets them where
    they are elastic (from 0.1·L_f to L_f along them). A finger contact
    (the plant's own wrench at l = 0.12 m) is taken; the same force pulling,
    a line 1 cm from the sensor (what the load compensation leaves of the
    hand's own inertia, whose centre of mass is that near) and a line beyond
    the finger tip are not: the estimate then flies ballistically, exactly
    as with no force at all."""
    obs = _observer_for(params, 1e-3, IdealRobot())
    state, wrench = ca.SX.sym("s", obs.state_size), ca.SX.sym("w", 6)
    hand, rates = ca.SX.sym("h", 6), ca.SX.sym("r", 6)
    step = ca.Function("step", [state, wrench, hand, rates], obs.step(state, wrench, hand, rates))
    origin = np.array([0.0, 0.5, 0.4])
    pose = np.r_[origin, 0.0, 0.0, 0.0]
    contact, *_ = synthetic_contact(params, 0.12, 0.0, 0.01, (0.0, 0.0), (0.0, 0.0, 0.0), origin)
    assert contact[2] > 5.0  # the ball pushes the hand up, some newtons

    def run(measured, ticks=30):
        s = obs.initial_state(origin + [0.0, 0.12, -0.15], np.array([0.0, 0.0, -1.0]))
        flags = []
        for _ in range(ticks):
            s, o = step(s, measured, pose, np.zeros(6))
            s, o = np.array(s).ravel(), np.array(o).ravel()
            flags.append(o[12])
        return np.array(flags), o[0:6]

    taken, _ = run(contact)
    assert taken[-1] == 1.0
    _, ballistic = run(np.zeros(6))
    force = np.array([0.0, 0.0, 10.0])
    near_sensor = np.r_[force, np.cross([0.0, 0.01, -params.hand.plane_offset], force)]
    beyond_tip = np.r_[force, np.cross([0.0, 1.3 * params.hand.finger_length,
                                        -params.hand.plane_offset], force)]
    for measured in (-contact, near_sensor, beyond_tip):
        flags, estimate = run(measured)
        assert np.all(flags == 0.0)
        np.testing.assert_allclose(estimate, ballistic, atol=1e-12)
