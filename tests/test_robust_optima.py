"""Robust optima (``--robust``): their constraints hold on a fine grid and
at every parameter corner when the trajectory file is played back, an
independent integration reproduces their orbit, and they clear the issue's
bar against the task-tuned sine; co-designed fingers a robot can build."""

from __future__ import annotations

import numpy as np
import pytest

from analysis import FixedPointSolver, best_orbit, search_orbits
from analysis.optimal import OptimalControlProblem
from analysis.optimal.problem import RobustSettings
from analysis.optimal.workflow import playback_parameters, verify
from analysis.scipy_baseline import ScipyDribbler
from analysis.trajectory_measures import (BasinSettings, RobustnessSettings, basin_of_attraction,
                                          measure_trajectory, with_trajectory_file)
from analysis.validation import orbit_start, task_apex
from sim.scenarios import simulate
from sim.vertical import HAND
from tests.conftest import optimum_cache

OBJECTIVES = ("peak-power", "peak-force")


# The robust problems are solved with the three-beam hand (``hand.fingers =
# 3``, K_H = 2734 N/m): with the one-beam default IPOPT stops at its 1500
# iterations on the robust peak-power and peak-force problems (an open
# problem of the toolkit, not of these checks, which test the method).
@pytest.fixture(scope="module")
def params():
    from sim import load_parameters
    return load_parameters(overrides={"hand.fingers": 3})


@pytest.fixture(scope="module")
def solved_optimum(params, tmp_path_factory):
    """Conftest's ``solved_optimum`` at this module's parameters, once per module."""
    return optimum_cache(params, tmp_path_factory.mktemp("robust_optima"))


@pytest.fixture(scope="module")
def task_sine(params):
    """The plain sine tuned to the paper's task at this module's parameters."""
    from analysis.optimal.initial_guess import sine_for_task
    return sine_for_task(params, best_orbit(FixedPointSolver(params)).metrics.apex_height)


@pytest.fixture(scope="module")
def robust_optima(solved_optimum):
    """The robust optima (solved once per module)."""
    out = {objective: solved_optimum(objective, robust=True) for objective in OBJECTIVES}
    for result, _ in out.values():
        assert result.ok, result.reason
    return out


@pytest.mark.slow
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_the_constraints_hold_on_a_fine_grid_in_playback(robust_optima, objective):
    result, path = robust_optima[objective]
    settings = result.problem.robust
    assert result.problem.harmonics == settings.harmonics == 4
    assert result.limit_violation <= 0  # 4000 phases: height, speed, acceleration
    check = verify(result, path)
    assert check.verified, check.reason
    # The hand decelerates from 50 ms before the hand entry to 50 ms after the exit.
    params = playback_parameters(result, path)
    solver = FixedPointSolver(params)
    traj = solver.model.integrate(check.orbit.strobe_state, 0.0, solver.p, periods=2, dense=True)
    hand = [(t, entering) for t, c, entering in traj.events if c == HAND]
    entry = next(t for t, entering in hand if entering)
    exit_ = next(t for t, entering in hand if not entering and t > entry)
    w = settings.contact_window
    times = np.linspace(entry - w, exit_ + w, 2001)
    _, _, acceleration = solver.model.hand_motion(times, solver.p)
    assert np.max(acceleration) <= 1e-6 * params.robot.hand_acceleration_limit


@pytest.mark.slow
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_every_corner_has_its_stable_orbit_near_the_task_in_playback(params, robust_optima,
                                                                      objective):
    """The file played back at each corner's parameters: the complete search
    finds the orbit the optimiser predicted there, stable within ρ̄_c, its apex
    within the tolerance of the task."""
    result, path = robust_optima[objective]
    settings = result.problem.robust
    base = playback_parameters(result, path)
    apex = result.problem.task.apex_height
    assert len(result.predicted["corners"]) == len(settings.corners) == 8
    for corner in result.predicted["corners"]:
        changes = {key: base.get(key) * factor for key, factor in corner["changes"].items()}
        orbits = search_orbits(FixedPointSolver(base.replace(**changes))).orbits
        found = min(orbits, key=lambda o: abs(o.metrics.apex_height - corner["apex_height"]))
        assert found.metrics.apex_height == pytest.approx(corner["apex_height"], abs=1e-6)
        assert found.spectral_radius == pytest.approx(corner["spectral_radius"], abs=1e-5)
        assert found.spectral_radius <= settings.corner_spectral_radius + 1e-6, corner
        assert abs(found.metrics.apex_height - apex) <= settings.corner_apex_tolerance + 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_an_independent_integration_reproduces_the_orbit(robust_optima, objective):
    """The file summed by numpy and integrated by scipy's solve_ivp."""
    result, path = robust_optima[objective]
    baseline = ScipyDribbler(playback_parameters(result, path))
    image, jac = baseline.strobe_jacobian(result.state)
    assert np.max(np.abs(image - result.state)) < 1e-8
    rho = float(np.max(np.abs(np.linalg.eigvals(jac))))
    assert rho == pytest.approx(result.spectral_radius, abs=1e-6)


@pytest.mark.slow
def test_a_robust_optimum_clears_the_bar_of_the_task_tuned_sine(params, robust_optima, task_sine):
    """Within the arm's limits, peak hand force and peak power below the
    sine's, basin and robustness at least the sine's, and 7/7 perturbed 6-DoF
    starts back on the task cycle (the issue's bar)."""
    apex = task_apex(params)
    basin, robust = BasinSettings(curve_scales=()), RobustnessSettings(samples=60)
    sine = measure_trajectory(task_sine, basin, robust, task_apex=apex)
    result, path = robust_optima["peak-power"]
    optimum = measure_trajectory(with_trajectory_file(params, path), basin, robust,
                                 guess=result.state, task_apex=apex)
    m, s = optimum.orbit.metrics, sine.orbit.metrics
    assert optimum.peak_hand_acceleration <= params.robot.hand_acceleration_limit
    assert m.peak_hand_force < s.peak_hand_force
    assert m.peak_hand_power < s.peak_hand_power
    assert optimum.basin.share >= sine.basin.share
    assert optimum.robustness.share >= sine.robustness.share
    assert optimum.recovery.on_task == optimum.recovery.starts == 7
    assert optimum.recovery.nominal_on_task
    # No other stable orbit of period 1, 2 or 4 next to it (the plain optimum
    # has a second period-1 orbit and two period-4 bounces).
    assert optimum.attractors == []


@pytest.mark.slow
def test_the_plain_optimum_without_the_robust_constraints_is_fragile(params, robust_optima,
                                                                      solved_optimum):
    """What the constraints buy: the plain peak-power optimum's basin on the
    same measure is a fraction of the robust one's."""
    apex = task_apex(params)
    plain, plain_path = solved_optimum("peak-power")
    settings = BasinSettings(curve_scales=())
    solver = FixedPointSolver(playback_parameters(plain, plain_path))
    fragile = basin_of_attraction(solver, solver.refine(plain.state), settings)
    result, path = robust_optima["peak-power"]
    solver = FixedPointSolver(playback_parameters(result, path))
    robust = basin_of_attraction(solver, solver.refine(result.state), settings)
    assert robust.share > 5 * fragile.share
    assert apex == pytest.approx(result.problem.task.apex_height)


@pytest.mark.slow
def test_a_codesigned_hand_keeps_the_ball_on_the_finger_in_regulation(params, solved_optimum):
    """The co-designed contact distance stays 3 cm from the fingertip, the 6-DoF
    scenario holds the ball there (the file's finger middle), and the ball is
    kept on the task cycle."""
    result, path = solved_optimum("stability", codesign=True)
    assert result.ok, result.reason
    problem = result.problem
    l = result.hand["contact_distance"]
    assert l <= params.hand.finger_length - problem.bounds.tip_margin + 1e-9
    assert result.hand["finger_middle_offset"] == l
    played = playback_parameters(result, path)
    assert played.hand.finger_middle_offset == pytest.approx(l)
    orbit = best_orbit(FixedPointSolver(played), guess=result.state)
    run = simulate(played, "regulation", orbit_start(played, orbit), progress=False,
                   task_apex=problem.task.apex_height)
    assert run.status == "kept", run.reason
    assert run.checks["lateral_error"].value <= 0.01


def test_robust_settings_reach_the_problem(params):
    settings = RobustSettings(harmonics=3, corners=RobustSettings().corners[:2])
    problem = OptimalControlProblem.for_baseline(params, "energy", robust=settings)
    assert problem.robust is settings and problem.harmonics == 3
    assert "robust over 2 corners" in problem.describe()
