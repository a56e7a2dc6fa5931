"""Fixed points, multipliers and classification of the 1-DoF model."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis import FixedPointSolver, best_orbit, classify
from analysis.benchmark import generic_start
from analysis.scipy_baseline import ScipyDribbler
from sim import MODEL_KEYS
from tests.command_line import run_cli
from tests.impact_map import ImpactDribbler

SECTION_AGREEMENT = 1e-6


def test_nominal_point_has_a_stable_period_1_dribbling_orbit(nominal_orbit):
    assert nominal_orbit.status == "stable"
    assert nominal_orbit.spectral_radius < 1
    assert nominal_orbit.metrics.hand_contacts == 1
    assert nominal_orbit.metrics.floor_contacts == 1
    m = nominal_orbit.metrics
    assert 0 < m.hand_contact_time < 0.4 and 0 < m.floor_contact_time < 0.4
    assert m.peak_hand_force > 0 and m.peak_floor_force > 0 and m.peak_hand_power > 0


def test_energy_balance_of_the_periodic_orbit(nominal_orbit):
    # Over one period the hand injects what the floor dissipates.
    m = nominal_orbit.metrics
    assert m.hand_work == pytest.approx(m.floor_dissipation, rel=1e-7)


def test_both_sections_give_the_same_multipliers(params, nominal_orbit):
    floor = best_orbit(FixedPointSolver(params, "floor"))
    assert floor.status == nominal_orbit.status
    np.testing.assert_allclose(np.sort_complex(floor.multipliers),
                               np.sort_complex(nominal_orbit.multipliers), atol=SECTION_AGREEMENT)
    np.testing.assert_allclose(floor.strobe_state, nominal_orbit.state, atol=SECTION_AGREEMENT)
    assert 0 <= floor.state[0] < params.trajectory.period and floor.state[1] < 0


def test_orbit_agrees_with_the_independent_scipy_baseline(params, nominal_orbit):
    base = ScipyDribbler(params).settle(generic_start(params))
    assert base.settled
    np.testing.assert_allclose(base.state, nominal_orbit.state, atol=1e-7)
    # Finite differences of the baseline limit this comparison.
    np.testing.assert_allclose(np.sort_complex(base.multipliers),
                               np.sort_complex(nominal_orbit.multipliers), atol=1e-5)


def test_warm_start_and_fixed_point_sensitivity(params, nominal_orbit):
    solver = FixedPointSolver(params)
    tangent = solver.fixed_point_sensitivity(nominal_orbit)
    key = "trajectory.amplitude"
    j = MODEL_KEYS.index(key)
    h = 1e-6
    plus = FixedPointSolver(params.replace(**{key: params.get(key) + h})).refine(nominal_orbit.state)
    minus = FixedPointSolver(params.replace(**{key: params.get(key) - h})).refine(nominal_orbit.state)
    assert plus.newton_iterations <= 3
    fd = (plus.state - minus.state) / (2 * h)
    np.testing.assert_allclose(tangent[:, j], fd, rtol=1e-5)


def test_rigid_impact_limit(params):
    """Stiffer floor and hand (D_F scaled with K_F, so e(v) is fixed): the orbit
    and multipliers converge to those of an independent impact map, with the
    error falling like the contact time, 1/sqrt(scale)."""
    rigid_state, rigid_mult = ImpactDribbler(params).fixed_point([0.17, 2.8])
    errors = []
    guess = rigid_state
    for scale in (1e2, 1e3, 1e4):
        stiff = params.replace(**{
            "floor.stiffness": params.floor.stiffness * scale,
            "floor.damping": params.floor.damping * scale,
            "hand.youngs_modulus": params.hand.youngs_modulus * scale,
        })
        orbit = FixedPointSolver(stiff).refine(guess)
        assert orbit.status == "stable", orbit.reason
        guess = orbit.state
        errors.append(max(np.max(np.abs(orbit.state - rigid_state)),
                          np.max(np.abs(np.sort_complex(orbit.multipliers) -
                                        np.sort_complex(rigid_mult)))))
    assert errors[0] > errors[1] > errors[2]
    for coarse, fine in zip(errors, errors[1:]):
        assert coarse / fine > 2.5  # sqrt(10) = 3.16 expected
    assert errors[-1] < 3e-3


def test_a_hand_far_above_the_floor_is_a_no_orbit_result_naming_the_box(params):
    orbit = best_orbit(FixedPointSolver(params.replace(**{"trajectory.offset": 2.0})))
    assert orbit.status == "no-orbit"
    assert "no period-1 dribbling orbit" in orbit.reason
    assert "searched touchdown phase in [0, 0.4) s x touchdown speed in" in orbit.reason


def test_ball_that_comes_to_rest_is_a_result(params):
    # A very lossy floor: every bounce dies before the hand can pump energy in.
    orbit = best_orbit(FixedPointSolver(params.replace(**{"floor.damping": 3e4,
                                                         "trajectory.amplitude": 0.02})))
    assert orbit.status == "no-orbit"
    assert "rest" in orbit.reason or "never reaches" in orbit.reason


def test_period_2_search_does_not_report_the_period_1_orbit(params):
    orbit = best_orbit(FixedPointSolver(params, period_multiple=2))
    assert orbit.status == "no-orbit"
    assert "period 1" in orbit.reason


@pytest.mark.parametrize("mult, expected", [
    ([0.5, -0.3], "stable"),
    ([0.3 + 0.5j, 0.3 - 0.5j], "stable"),
    ([1.2, 0.1], "unstable"),
    ([-1.4, 0.2], "flip"),
    ([0.8 + 0.9j, 0.8 - 0.9j], "complex-unstable"),
])
def test_classification(mult, expected):
    assert classify(np.array(mult)) == expected


def test_cli_fixed_point_json_contract():
    proc = run_cli("fixed-point", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert set(data) >= {"status", "reason", "section", "period_multiple", "state", "multipliers",
                         "spectral_radius", "metrics", "params"}
    assert data["status"] == "stable" and data["section"] == "strobe"
    assert set(data["metrics"]) == {"apex_height", "peak_hand_force", "peak_floor_force",
                                    "hand_contact_time", "floor_contact_time", "hand_work",
                                    "floor_dissipation", "peak_hand_power", "hand_contacts",
                                    "floor_contacts"}
    moduli = [abs(complex(*m)) for m in data["multipliers"]]
    assert moduli == sorted(moduli, reverse=True)
    assert data["spectral_radius"] == pytest.approx(moduli[0])


def test_cli_floor_section_with_guess_and_all():
    # The default orbit touches down at phase 0.3603 s, -4.364 m/s (one finger
    # beam; 0.3584 s, -4.25 m/s with three): the scipy baseline
    # (analysis.scipy_baseline, written apart from sim) settles the strobe map to
    # (0.168071, 2.913605) and its flow meets the floor at 0.360327 s.
    proc = run_cli("fixed-point", "--json", "--section", "floor", "--guess", "0.36,-4.36", "--all")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert len(data["orbits"]) >= 1
    best = data["orbits"][0]
    assert best["section"] == "floor" and best["status"] == "stable"
    assert best["state"][0] == pytest.approx(0.3603, abs=1e-3)


def test_cli_no_orbit_exits_0():
    proc = run_cli("fixed-point", "--json", "--set", "trajectory.offset=2.0")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["status"] == "no-orbit" and data["reason"]


@pytest.mark.slow
def test_benchmark_command_runs_and_its_baseline_agrees(params):
    from analysis.benchmark import format_benchmark, run_benchmark
    result = run_benchmark(params, repeat=1, brute_force_starts=10)
    assert result["baseline_settled"] and result["warm_status"] == "stable"
    assert result["cross_check_state_error"] < 1e-7
    assert result["cross_check_multiplier_error"] < 1e-5
    assert "speed-up" in format_benchmark(result)


@pytest.mark.parametrize("shift", [0.0, 1.0], ids=["in [0, T)", "a period on"])
def test_newton_on_the_floor_section_evaluates_each_point_once(params, shift):
    """Every accepted step on the touchdown section keeps the phase in [0, T);
    the trial's evaluation serves the wrapped point (it used to be evaluated
    again after every step: 2n + 1 evaluations for n steps, now n + 1)."""
    solver = FixedPointSolver(params, "floor")
    orbit = best_orbit(solver)
    solver.step_tolerance = 0.0     # converged on the residual: at the last point evaluated
    calls = []
    evaluate = solver.map.evaluate

    def counted(point, *args, **kwargs):
        calls.append(np.array(point, dtype=float))
        return evaluate(point, *args, **kwargs)

    solver.map.evaluate = counted
    guess = orbit.state + [shift * solver.period + 2e-3, 0.02]
    y, ev, steps = solver.newton(guess)
    solver.map.evaluate = evaluate
    assert 2 <= steps and len(calls) <= steps + 1
    np.testing.assert_allclose(y, orbit.state, atol=1e-7)
    assert 0 <= y[0] < solver.period
    # The evaluation returned is the fixed point's.
    np.testing.assert_array_equal(ev.point, y)
    fresh = solver.map.evaluate(y, jacobian=True)
    np.testing.assert_allclose(ev.residual, fresh.residual, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ev.jacobian, fresh.jacobian, rtol=1e-9, atol=1e-12)
