"""Optimal hand trajectories: constraints, optimality, playback, the baseline
comparisons, co-design, infeasibility and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis import FixedPointSolver, best_orbit, search_orbits
from analysis.optimal import OBJECTIVES, OptimalControlProblem
from analysis.metrics import orbit_metrics
from analysis.optimal.shooting import contact_step_function
from analysis.optimal.workflow import (MONODROMY_TOLERANCE, STATE_TOLERANCE, optimize,
                                       playback_parameters, transcription_for, verify)
from analysis.scipy_baseline import ScipyDribbler
from controllers.trajectory_file import read_trajectory_file
from sim import MODEL_KEYS, VerticalModel
from sim.vertical import FLOOR, HAND, SUMMARY
from tests.command_line import run_cli

#: IPOPT's own verdicts of meeting its optimality tolerance.
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@pytest.fixture(scope="module")
def optima(solved_optimum):
    """Every objective solved at the default point and written to a file
    (solved once per test run: conftest's ``solved_optimum``)."""
    return {objective: solved_optimum(objective) for objective in OBJECTIVES}


@pytest.fixture(scope="module")
def paper_orbit(params):
    return best_orbit(FixedPointSolver(params))


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_each_optimum_meets_its_constraints_and_the_solver_tolerance(optima, objective):
    result, path = optima[objective]
    prob = result.problem
    assert result.ok and result.ipopt_status in CONVERGED, result.reason
    # Hand limits on a grid 20 times finer than the transcription's.
    assert result.limit_violation <= 0
    # A stable cycle inside the stability margin, of the task's period and apex.
    assert result.spectral_radius <= 1 - prob.stability_margin + 1e-8
    assert sum(result.durations) == pytest.approx(prob.task.period, abs=1e-12)
    data = read_trajectory_file(path).data
    assert data["period"] == prob.task.period and data["objective"] == objective
    assert len(data["phase"]) >= 1000


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_playback_of_each_optimum_agrees_with_its_prediction(optima, objective):
    result, path = optima[objective]
    check = verify(result, path)
    assert check.verified, check.reason
    assert check.state_error <= STATE_TOLERANCE and check.monodromy_error <= MONODROMY_TOLERANCE
    # The task holds in playback: the apex height, one hand and one floor contact.
    m = check.orbit.metrics
    assert m.apex_height == pytest.approx(result.problem.task.apex_height, abs=1e-7)
    assert (m.hand_contacts, m.floor_contacts) == (1, 1)
    # Energy balance and the exact quadratures of the prediction.
    assert m.hand_work == pytest.approx(result.predicted["hand_work"], rel=1e-7)
    assert m.floor_dissipation == pytest.approx(result.predicted["floor_dissipation"], rel=1e-7)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_the_cold_search_finds_each_optimum_orbit(optima, objective):
    """Without the prediction as a guess, the complete search finds the
    optimum's orbit among all orbits. The energy and peak-force optima sit
    near a fold (multiplier 0.95) with an unstable partner less than a cell
    away, which the search finds too."""
    result, path = optima[objective]
    solver = FixedPointSolver(playback_parameters(result, path))
    search = search_orbits(solver)
    orbits = search.orbits
    assert search.explanation is None
    predicted = np.asarray(result.state)
    distance = [np.max(np.abs(o.state - predicted)) for o in orbits]
    best = orbits[int(np.argmin(distance))]
    assert min(distance) < 1e-7
    assert best.spectral_radius == pytest.approx(result.spectral_radius, abs=1e-6)
    assert best_orbit(solver).spectral_radius == pytest.approx(min(o.spectral_radius for o in orbits))


def test_playback_through_the_independent_scipy_baseline(params, optima):
    """The trajectory file summed by numpy and integrated by solve_ivp: the
    same fixed point and multipliers."""
    result, path = optima["peak-power"]
    baseline = ScipyDribbler(playback_parameters(result, path))
    image, jac = baseline.strobe_jacobian(result.state)
    assert np.max(np.abs(image - result.state)) < 1e-8
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(jac)),
                               np.sort_complex(result.multipliers), atol=1e-6)


def test_most_stable_optimum_beats_the_paper_baseline(optima, paper_orbit):
    result, path = optima["stability"]
    assert verify(result, path).orbit.spectral_radius < paper_orbit.spectral_radius


def test_least_energy_optimum_injects_no_more_than_the_baseline(optima, paper_orbit):
    result, path = optima["energy"]
    assert verify(result, path).orbit.metrics.hand_work <= paper_orbit.metrics.hand_work


def test_peak_objectives_lower_their_peaks(optima, paper_orbit):
    for objective, metric in (("peak-power", "peak_hand_power"), ("peak-force", "peak_hand_force")):
        result, path = optima[objective]
        played = getattr(verify(result, path).orbit.metrics, metric)
        assert played < getattr(paper_orbit.metrics, metric), objective


def test_warm_start_from_a_neighbouring_optimum(params, optima):
    """A task 5 mm higher, started from the optimum: fewer iterations than a
    cold start of the same problem. The energy optimum (a smooth objective);
    the peak-power one, an epigraph whose active set the primal guess alone
    does not carry, takes as many warm as cold (40 against 38 with one beam)."""
    result, _ = optima["energy"]
    nearby = result.problem.with_task(apex_height=result.problem.task.apex_height + 0.005)
    warm = optimize(nearby, initial=result.values)
    cold = optimize(nearby)
    assert warm.ok and cold.ok
    assert warm.iterations < 40 and warm.iterations < cold.iterations


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["energy", "stability"])
def test_codesigned_fingers_within_their_bounds_and_strength(params, objective, solved_optimum):
    result, path = solved_optimum(objective, codesign=True)
    assert result.ok, result.reason
    problem = result.problem
    bounds = problem.bounds
    h, l = result.hand["finger_thickness"], result.hand["contact_distance"]
    assert bounds.thickness[0] <= h <= bounds.thickness[1]
    assert bounds.contact_distance[0] <= l <= min(bounds.contact_distance[1],
                                                  params.hand.finger_length - bounds.tip_margin)
    check = verify(result, path)
    assert check.verified, check.reason
    # Bending stress and deflection at the played-back peak force (1 % slack:
    # the transcription bounds the force at its samples).
    force = check.orbit.metrics.peak_hand_force
    hp = params.hand
    stress = 6 * force * l / (hp.fingers * hp.finger_width * h ** 2)
    assert stress <= 1.01 * bounds.allowed_stress
    stiffness = playback_parameters(result, path).hand.stiffness
    assert force / stiffness <= 1.01 * bounds.deflection_ratio * l
    # The file carries the fingers; playback applies them unless overridden.
    proc = run_cli("fixed-point", "--json", "--set", "trajectory.shape=file",
                   "--set", f"trajectory.file={path}")
    assert proc.returncode == 0, proc.stderr
    played = json.loads(proc.stdout)
    assert played["params"]["hand"]["finger_thickness"] == pytest.approx(h)
    assert played["status"] == "stable"
    # Energy: the co-designed hand needs no more energy than the given one.
    if objective == "energy":
        fixed, _ = solved_optimum(objective)
        assert result.objective_value <= fixed.objective_value + 1e-9


def test_an_unreachable_apex_is_an_infeasibility_result(params):
    problem = OptimalControlProblem.for_baseline(params, "energy").with_task(apex_height=0.9)
    result = optimize(problem)
    assert result.status == "infeasible"
    assert "IPOPT" in result.reason and "apex 0.9 m" in result.reason


@pytest.mark.slow
def test_cli_infeasible_task_exits_0_with_the_result():
    # The arm cannot lift the hand to the paper's apex height.
    proc = run_cli("optimize", "--json", "--objective", "energy", "--set",
                   "robot.hand_height_max=0.5")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["status"] == "infeasible" and data["file"] is None


def test_a_value_not_measured_is_null_in_the_json():
    """A failed row's peaks are NaN in Python; the JSON of the command line,
    which allows no NaN, carries null there (the status says why)."""
    from cli.main import _json_values
    payload = {"status": "infeasible", "peak": float("nan"),
               "rows": [{"share": np.float64("inf"), "n": 3, "name": "x"}]}
    assert json.loads(json.dumps(_json_values(payload), allow_nan=False)) == \
        {"status": "infeasible", "peak": None, "rows": [{"share": None, "n": 3, "name": "x"}]}


def test_cli_bad_robot_exits_2_naming_it():
    proc = run_cli("optimize", "--objective", "energy", "--robot", "puma")
    assert proc.returncode == 2
    assert "--robot" in proc.stderr and "lwr" in proc.stderr


def test_cli_bad_objective_exits_2_naming_it():
    proc = run_cli("optimize", "--objective", "speed")
    assert proc.returncode == 2
    assert "--objective" in proc.stderr and "energy" in proc.stderr
    assert proc.stderr.count("\n") == 1


@pytest.mark.parametrize("content, message", [
    ("{not json", "not a valid JSON file"),
    ('{"period": 0.4}', "missing key 'phase'"),
    ("SHORT", "N >= 1000"),
    ("MISMATCH", "'height' does not match the representation"),
    ("BADREP", "representation: unknown type 'spline'"),
])
def test_malformed_trajectory_file_exits_2_naming_the_problem(optima, tmp_path, content, message):
    _, path = optima["peak-power"]
    data = json.loads(path.read_text())
    if content == "SHORT":
        for key in ("phase", "height", "velocity", "acceleration"):
            data[key] = data[key][:500]
        data["phase"] = list(np.arange(500) / 500)
        content = json.dumps(data)
    elif content == "MISMATCH":
        data["height"][10] += 1e-3
        content = json.dumps(data)
    elif content == "BADREP":
        data["representation"]["type"] = "spline"
        content = json.dumps(data)
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    proc = run_cli("fixed-point", "--set", "trajectory.shape=file", "--set", f"trajectory.file={bad}")
    assert proc.returncode == 2
    assert "trajectory.file" in proc.stderr and message in proc.stderr, proc.stderr


@pytest.mark.slow
def test_file_trajectory_plays_back_in_region_and_rejects_its_fixed_keys(optima, tmp_path):
    _, path = optima["peak-power"]
    proc = run_cli("region", "--json", "--set", "trajectory.shape=file", "--set",
                   f"trajectory.file={path}", "--x", "ball.mass=0.16:0.18:3", "--y",
                   "floor.damping=2300:2500:2", "--out", str(tmp_path / "map"), "--no-boundaries")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["counts"]["stable"] >= 1
    proc = run_cli("region", "--set", "trajectory.shape=file", "--set", f"trajectory.file={path}",
                   "--x", "trajectory.amplitude=0.1:0.2:3", "--y", "ball.mass=0.16:0.18:3",
                   "--out", str(tmp_path / "bad"))
    assert proc.returncode == 2 and "--x" in proc.stderr and "file trajectory" in proc.stderr
    proc = run_cli("fixed-point", "--set", "trajectory.shape=file", "--set",
                   f"trajectory.file={path}", "--set", "trajectory.period=0.5")
    assert proc.returncode == 2 and "trajectory.period" in proc.stderr


def test_the_optimiser_measures_each_step_with_the_engines_function(optima):
    """The hand's work and the floor's dissipation of every contact step of an
    orbit: the optimiser's value equals the engine's to the last digit, because
    both are computed by the same functions of sim.contact_metrics (this test
    changes nothing; it shows it). Both sides run in CasADi's virtual machine."""
    result, path = optima["peak-power"]
    params = playback_parameters(result, path)
    model = VerticalModel(params.trajectory.hand_trajectory(), compile=False)
    p = model.parameter_vector(params)
    traj = model.integrate(result.state, 0.0, p, periods=1, dense=True)
    transcription = transcription_for(result.problem)
    pad = model.steps.coefficient_length
    work, dissipation = SUMMARY.index("hand_work"), SUMMARY.index("floor_dissipation")
    checked = {FLOOR: 0, HAND: 0}
    for seg in traj.segments:
        if not any(seg.mode):
            continue
        contact = FLOOR if seg.mode[FLOOR] else HAND
        mode = 1 + contact  # the floor and hand modes of the step functions
        engine = np.array(model.step_function(mode, None, True)(
            np.concatenate([[seg.x0[0], seg.x0[1], seg.t0, 1.0], p]))).ravel()
        sigma, summary = engine[4], engine[5 + 2 * pad:]
        np.testing.assert_array_equal(summary, seg.summary)  # the driver's record
        step = contact_step_function(mode, transcription.K, transcription.disc.samples,
                                     transcription.settings)
        ocp = step(seg.x0, seg.t0, sigma, p[len(MODEL_KEYS):], p[:len(MODEL_KEYS)])
        assert float(ocp[6]) == summary[work if contact == HAND else dissipation]
        checked[contact] += 1
    assert checked[FLOOR] >= 2 and checked[HAND] >= 2
    metrics = orbit_metrics(traj)
    assert metrics.hand_work == pytest.approx(result.predicted["hand_work"], rel=1e-8)
