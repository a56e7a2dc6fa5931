"""Physics of the 1-DoF hybrid model against closed forms and independent integrations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from analysis import StroboscopicMap, TouchdownMap
from sim import MODEL_KEYS, VerticalModel, model_of
from sim.vertical import FLOOR, HAND

FD_STEP_STATE = 1e-6
AD_FD_RTOL = 1e-6


def central_difference(fn, x, step):
    x = np.asarray(x, dtype=float)
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = step * max(abs(x[j]), 1e-2)
        cols.append((fn(x + e) - fn(x - e)) / (2 * e[j]))
    return np.column_stack(cols)


@pytest.mark.parametrize("section", ["strobe", "floor"])
def test_ad_jacobian_of_each_map_equals_central_differences(section, model, params, nominal_orbit):
    p = model.parameter_vector(params)
    if section == "strobe":
        pmap, point = StroboscopicMap(model, p), nominal_orbit.state
    else:
        pmap = TouchdownMap(model, p)
        point = pmap.from_strobe(nominal_orbit.state)
    # Off the fixed point, so that the test is not helped by symmetry.
    point = point + np.array([1e-3, -2e-2])
    ev = pmap.evaluate(point, jacobian=True, parameters=True)
    lifted = lambda y: pmap.evaluate(y).residual + y  # noqa: E731 (phase not wrapped)
    fd = central_difference(lifted, point, FD_STEP_STATE)
    assert np.max(np.abs(ev.jacobian - fd)) <= AD_FD_RTOL * np.max(np.abs(fd))

    def image_of_p(q):
        other = type(pmap)(model, q)
        return other.evaluate(point).residual + point

    fd_p = central_difference(image_of_p, p, 1e-6)
    # hand.fingers is an integer in the file but a real symbol in the model.
    scale = np.max(np.abs(fd_p), axis=0)
    err = np.abs(ev.parameter_jacobian - fd_p)
    for j, key in enumerate(MODEL_KEYS):
        assert np.all(err[:, j] <= AD_FD_RTOL * max(scale[j], 1e-12)), key


@pytest.mark.slow
def test_energy_is_conserved_without_damping_and_hand_over_20_bounces(params):
    model = VerticalModel(params.trajectory.shape, contacts=("floor",))
    p = model.parameter_vector(params.replace(**{"floor.damping": 0.0}))
    m, g, r = params.ball.mass, params.gravity, params.ball.radius
    x0 = np.array([0.6, 0.0])
    energy0 = m * g * x0[0]
    traj = model.integrate(x0, 0.0, p, floor_entries=21, t_max=100.0, dense=True)
    exits = [t for t, c, entering in traj.events if c == FLOOR and not entering]
    entries = [t for t, c, entering in traj.events if c == FLOOR and entering]
    assert len(exits) == 20
    # Energy at every floor exit (no spring energy there: δ_F = 0).
    for seg in traj.segments:
        if seg.end == "event" and seg.mode[FLOOR]:
            z, v = seg.x1[:2]
            assert z == pytest.approx(r, abs=1e-13)  # event time resolved to a few ulps of t
            energy = 0.5 * m * v**2 + m * g * z
            assert abs(energy - energy0) <= 1e-8 * energy0
    # Flight time between bounces is 2 v / g.
    for t_exit, t_entry in zip(exits, entries[1:]):
        seg = next(s for s in traj.segments if s.end == "event" and s.mode[FLOOR]
                   and abs(s.t0 + s.duration - t_exit) < 1e-15)
        v_exit = seg.x1[1]
        assert t_entry - t_exit == pytest.approx(2 * v_exit / g, rel=1e-10)


def hunt_crossley_restitution(stiffness, damping, mass, gravity, v_in):
    """Independent integration of the Hunt-Crossley contact ODE in δ = r − z."""
    def rhs(t, y):
        d, dd = y
        force = max(0.0, stiffness * d + damping * d * dd)
        return [dd, gravity - force / mass]

    def release(t, y):
        return y[0]
    release.terminal, release.direction = True, -1
    sol = solve_ivp(rhs, (0, 1.0), [0.0, v_in], method="DOP853", rtol=1e-12, atol=1e-15,
                    events=release, first_step=1e-7)
    return -sol.y_events[0][0][1] / v_in


@pytest.mark.parametrize("v_in", [1.0, 2.5, 4.0])
def test_floor_restitution_matches_an_independent_hunt_crossley_integration(params, v_in):
    model = VerticalModel(params.trajectory.shape, contacts=("floor",))
    p = model.parameter_vector(params)
    r = params.ball.radius
    traj = model.integrate([r, -v_in], 0.0, p, floor_entries=2, t_max=10.0, dense=True)
    exit_seg = next(s for s in traj.segments if s.end == "event" and s.mode[FLOOR])
    e_model = exit_seg.x1[1] / v_in
    e_ref = hunt_crossley_restitution(params.floor.stiffness, params.floor.damping,
                                      params.ball.mass, params.gravity, v_in)
    assert e_model == pytest.approx(e_ref, rel=1e-8)
    if v_in == 2.5:
        assert 0.75 < e_model < 0.85  # docs/model.rst: restitution ≈ 0.8 at 2.5 m/s


def test_hand_contact_force_is_the_cantilever_spring(params, model, nominal_orbit):
    p = model.parameter_vector(params)
    traj = model.integrate(nominal_orbit.state, 0.0, p, periods=1, dense=True)
    t, x = traj.dense()
    sig = model.signals(t, x, p)
    inside = sig["hand_penetration"] > 0
    assert inside.any()
    np.testing.assert_allclose(sig["hand_force"][inside],
                               -params.hand.stiffness * sig["hand_penetration"][inside], rtol=1e-12)
    # No force out of contact, and both forces vanish continuously at the switches.
    assert np.all(sig["hand_force"][~inside] == 0)
    for t_event, contact, _ in traj.events:
        i = np.argmin(np.abs(t - t_event))
        force = sig["hand_force"] if contact == HAND else sig["floor_force"]
        assert abs(force[i]) < 1e-9


def test_models_are_built_once_and_shared(params):
    sine = params.replace(**{"trajectory.shape": "sine"})
    assert model_of(params) is model_of(params)
    assert model_of(sine) is not model_of(params)
