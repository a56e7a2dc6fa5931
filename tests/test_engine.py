"""The Taylor-series engine against the previous RK4 engine, a high-order
reference, its compiled code and its batched evaluation."""

from __future__ import annotations

import numpy as np
import pytest

from sim import VerticalModel
from sim.compiled import compiler
from sim.vertical import SUMMARY, TaylorSettings
from tests.rk4_reference import VerticalModel as RK4Model

ENGINE_AGREEMENT = 1e-9
COMPILED_AGREEMENT = 1e-12


def sampled_states(seed: int, n: int = 6):
    """Strobe states around the nominal orbit and touchdowns over the section."""
    rng = np.random.default_rng(seed)
    strobe = np.array([0.1717, 2.832]) + rng.normal(0, [0.03, 0.3], (n, 2))
    touchdown = np.column_stack([rng.uniform(0, 0.4, n), -rng.uniform(2.8, 6.0, n)])
    return strobe, touchdown


def strobe_image(model, x, p):
    traj = model.integrate(x, 0.0, p, periods=1, jacobian="state")
    return traj.x_end, traj.sensitivity.dx_dx0


def touchdown_image(model, point, p):
    phase, v = point
    traj = model.integrate([p[2], v], phase, p, floor_entries=1, t_max=phase + 2.0,
                           jacobian="state")
    s = traj.sensitivity
    jac = np.array([[s.dt_dt0, s.dt_dx0[1]], [s.dx_dt0[1], s.dx_dx0[1, 1]]])
    return np.array([traj.t_end, traj.x_end[1]]), jac


def rk4_strobe_image(model, x, p):
    traj = model.integrate(x, 0.0, p, t_end=p[11])
    return traj.final_state, model.sensitivity(traj, False).dx_dx0


def rk4_touchdown_image(model, point, p):
    phase, v = point
    traj = model.integrate([p[2], v], phase, p, floor_entries=1, t_max=phase + 2.0)
    s = model.sensitivity(traj, False)
    jac = np.array([[s.dt_dt0, s.dt_dx0[1]], [s.dx_dt0[1], s.dx_dx0[1, 1]]])
    return np.array([traj.t_end, traj.final_state[1]]), jac


@pytest.fixture(scope="module")
def rk4_models():
    return RK4Model("paper", steps=64), RK4Model("paper", steps=512)


@pytest.mark.parametrize("section", ["strobe", "floor"])
def test_maps_and_jacobians_agree_with_the_rk4_engine(section, model, params, rk4_models):
    """At sampled states, to 1e-9: the RK4 engine at 512 steps per window (its
    default of 64 steps is itself only good to about 5e-9 in the state and
    7e-8 in the Jacobian, see the convergence test)."""
    p = model.parameter_vector(params)
    strobe, touchdown = sampled_states(1)
    points = strobe if section == "strobe" else touchdown
    new = strobe_image if section == "strobe" else touchdown_image
    old = rk4_strobe_image if section == "strobe" else rk4_touchdown_image
    for point in points:
        image, jac = new(model, point, p)
        image_rk4, jac_rk4 = old(rk4_models[1], point, p)
        assert np.max(np.abs(image - image_rk4)) < ENGINE_AGREEMENT, point
        assert np.max(np.abs(jac - jac_rk4)) < ENGINE_AGREEMENT * max(1, np.abs(jac).max()), point


def test_the_rk4_engine_converges_to_the_new_one_at_fourth_order(model, params, rk4_models):
    p = model.parameter_vector(params)
    strobe, _ = sampled_states(2)
    checked = 0
    for x in strobe:
        image, _ = strobe_image(model, x, p)
        coarse = np.max(np.abs(rk4_strobe_image(rk4_models[0], x, p)[0] - image))
        fine = np.max(np.abs(rk4_strobe_image(rk4_models[1], x, p)[0] - image))
        if coarse < 1e-12:
            continue  # no contact on the way: both engines are exact
        checked += 1
        assert 1e-10 < coarse < 1e-7  # the RK4 engine's own error at its default
        assert fine < coarse / 100  # 8x the steps: 4096x less error, down to the new engine's
    assert checked >= 3


def test_default_settings_agree_with_a_high_order_reference(params):
    """Orders 30/32 and a third of the step lengths: the defaults are good to 1e-11."""
    reference = VerticalModel("paper", settings=TaylorSettings(
        floor_order=30, floor_step=0.3, hand_order=32, hand_step=0.6, flight_samples=32,
        iterations=8), compile=False)
    default = VerticalModel("paper", compile=False)
    p = default.parameter_vector(params)
    strobe, touchdown = sampled_states(3)
    for x in strobe:
        a, ja = strobe_image(default, x, p)
        b, jb = strobe_image(reference, x, p)
        assert np.max(np.abs(a - b)) < 1e-11
        assert np.max(np.abs(ja - jb)) < 1e-10 * max(1, np.abs(jb).max())
    for point in touchdown:
        a, ja = touchdown_image(default, point, p)
        b, jb = touchdown_image(reference, point, p)
        assert np.max(np.abs(a - b)) < 1e-11
        assert np.max(np.abs(ja - jb)) < 1e-10 * max(1, np.abs(jb).max())


@pytest.mark.skipif(compiler() is None, reason="no C compiler: nothing is compiled")
def test_compiled_and_virtual_machine_results_agree(params):
    vm = VerticalModel("paper", compile=False)
    compiled = VerticalModel("paper", compile=True)
    assert compiled.evaluator(1, "state") is not compiled.step_function(1, "state")
    p = vm.parameter_vector(params)
    strobe, touchdown = sampled_states(4, n=3)
    for x in strobe:
        for jac in (None, "state", "parameters"):
            a = vm.integrate(x, 0.0, p, periods=1, jacobian=jac, dense=True)
            b = compiled.integrate(x, 0.0, p, periods=1, jacobian=jac, dense=True)
            assert np.max(np.abs(a.x_end - b.x_end)) <= COMPILED_AGREEMENT
            for sa, sb in zip(a.segments, b.segments):
                np.testing.assert_allclose(sb.summary, sa.summary, rtol=COMPILED_AGREEMENT,
                                           atol=COMPILED_AGREEMENT)
                np.testing.assert_allclose(sb.coefficients, sa.coefficients,
                                           rtol=COMPILED_AGREEMENT, atol=1e-300)
            if jac:
                for name in ("dx_dx0", "dx_dt0", "dt_dx0", "dx_dp", "dt_dp"):
                    va, vb = getattr(a.sensitivity, name), getattr(b.sensitivity, name)
                    if va is not None:
                        np.testing.assert_allclose(vb, va, rtol=COMPILED_AGREEMENT,
                                                   atol=COMPILED_AGREEMENT)
    for point in touchdown:
        assert np.max(np.abs(np.array(touchdown_image(vm, point, p)[1]) -
                             touchdown_image(compiled, point, p)[1])) <= COMPILED_AGREEMENT


def test_batched_integration_equals_one_start_at_a_time(model, params):
    p = model.parameter_vector(params)
    _, touchdown = sampled_states(5, n=40)
    starts = np.column_stack([np.full(len(touchdown), params.ball.radius), touchdown[:, 1]])
    batch = model.integrate_batch(starts, touchdown[:, 0], p, floor_entries=1,
                                  t_max=touchdown[:, 0] + 2.0, jacobian="state")
    assert batch.ok.all()
    for i, (phase, v) in enumerate(touchdown):
        traj = model.integrate(starts[i], phase, p, floor_entries=1, t_max=phase + 2.0,
                               jacobian="state")
        s = traj.sensitivity
        jac = np.column_stack([np.vstack([s.dx_dx0, s.dt_dx0]), np.r_[s.dx_dt0, s.dt_dt0]])
        assert traj.t_end == batch.t_end[i]
        np.testing.assert_array_equal(traj.x_end, batch.x_end[i])
        np.testing.assert_allclose(batch.jacobian[i], jac, rtol=0, atol=1e-15)
        assert traj.entries(1) == batch.hand_entries[i]


def test_step_summary_names_match_the_metrics():
    assert SUMMARY == ("max_height", "peak_hand_force", "peak_hand_power", "hand_work",
                       "peak_floor_force", "floor_dissipation")


def test_a_stop_time_that_falls_on_a_contact_switch():
    """A cycle from a touchdown of the orbit to one period later, which ends
    on the next touchdown to the last bit (a case met by the report: the step
    functions report a switch at the stop without advancing, and the
    integration used to alternate between the modes there).

    The case was met with three beams (``hand.fingers`` = 3, the former
    default): the phase and speed below are that hand's orbit to the last
    bit, so the test keeps that hand; a stop exactly on a switch is what it
    studies, not the stiffness."""
    from analysis import FixedPointSolver
    from sim.parameters import load_parameters
    params = load_parameters(overrides={"hand.fingers": 3, "trajectory.shape": "sine",
                                        "trajectory.amplitude": 0.10549138339404217,
                                        "trajectory.offset": 0.5364971636302681})
    solver = FixedPointSolver(params)
    model, p = solver.model, solver.p
    phase, v = 0.28369822134582834, -4.250555856430543
    traj = model.integrate([params.ball.radius, v], phase, p, t_end=phase + 0.4)
    assert traj.t_end == pytest.approx(phase + 0.4, abs=1e-15)
    assert traj.x_end[1] == pytest.approx(v, abs=1e-9)
    batch = model.integrate_batch(np.array([[params.ball.radius, v]]), np.array([phase]), p,
                                  periods=(phase + 0.4) / 0.4, jacobian=None)
    assert batch.ok[0] and batch.t_end[0] == pytest.approx(phase + 0.4, abs=1e-15)
