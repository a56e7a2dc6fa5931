"""The comparison's measures of how far an orbit forgives, against answers
known independently: the basin against a brute-force iteration of every
start, its curve, and the robustness of an unperturbed sample set; and the
comparison's rows: placed by name, with the keys of ``dribble compare``."""

from __future__ import annotations

import numpy as np
import pytest

from analysis import FixedPointSolver, best_orbit
from analysis.optimal.comparison import ComparisonRow, OptimumRecord, compare
from analysis.optimal.workflow import playback_parameters, verify
from analysis.return_maps import TouchdownMap
from analysis.trajectory_measures import (BasinSettings, RobustnessSettings, TrajectoryMeasures,
                                          basin_of_attraction, robustness)

#: The keys of a row of ``dribble compare``, in order (other programs read them) ...
ROW_KEYS = ["trajectory", "metrics", "spectral_radius", "multipliers", "verified_in_simulation",
            "file", "status", "peak_hand_acceleration", "peak_hand_speed", "basin_share",
            "basin_curve", "robust_share", "robust_worst_spectral_radius", "other_attractors",
            "recovery_6dof", "arm", "codesign"]
#: ... and those of an optimum's row after them.
OPTIMUM_KEYS = ["objective_value", "solve_seconds", "ipopt_status", "hand", "limit_violation",
                "playback_state_error", "playback_monodromy_error", "playback_problem"]


@pytest.fixture(scope="module")
def sine(task_sine):
    """The task-tuned sine: a basin with both outcomes in the default box."""
    solver = FixedPointSolver(task_sine)
    return task_sine, solver, best_orbit(solver)


@pytest.mark.slow
def test_the_basin_is_that_of_a_brute_force_iteration(sine):
    """Every start of a 7×7 grid iterated 600 periods in one integration, then
    judged by its distance to the cycle alone: the batched, early-stopping
    measure agrees start by start."""
    p, solver, orbit = sine
    settings = BasinSettings(points=7, curve_scales=())
    basin = basin_of_attraction(solver, orbit, settings)
    model, mp, period = solver.model, solver.p, solver.period
    phase, v_td = TouchdownMap(model, mp).from_strobe(orbit.strobe_state)
    tt, vv = np.meshgrid(basin.times, basin.speeds, indexing="ij")
    t0 = phase + period + tt.ravel()
    x0 = np.column_stack([np.full(t0.size, p.ball.radius), np.minimum(v_td + vv.ravel(), -1e-3)])
    end = model.integrate_batch(x0, t0, mp, periods=np.ceil(t0.max() / period) + 600,
                                jacobian=None)
    distance = np.max(np.abs(end.x_end - orbit.strobe_state), axis=1)
    brute = (end.ok & (distance < 1e-6)).reshape(tt.shape)
    assert 0 < brute.mean() < 1  # a grid with both outcomes
    np.testing.assert_array_equal(basin.converged, brute)
    assert basin.undecided == 0


def test_the_basin_curve_shrinks_to_certainty_near_a_stable_cycle(sine):
    _, solver, orbit = sine
    basin = basin_of_attraction(solver, orbit, BasinSettings(points=5, curve_points=5))
    scales = [s for s, _ in basin.curve]
    shares = [v for _, v in basin.curve]
    assert scales == list(BasinSettings().curve_scales)
    assert shares[0] == 1.0          # ±1 ms, ±0.025 m/s: all converge
    assert shares[-1] < 1.0          # the default box is not all in the basin
    assert all(0.0 <= v <= 1.0 for v in shares)


def test_robustness_of_unperturbed_samples_is_the_nominal_cycle(params, nominal_orbit):
    """Zero widths: every sample is the nominal point, whose stable orbit lies
    on the task cycle; the worst ρ is the nominal one."""
    none = RobustnessSettings(samples=3, ball_mass=0.0, floor_stiffness=0.0, floor_damping=0.0,
                              hand_stiffness=0.0)
    result = robustness(params, nominal_orbit, none)
    assert result.share == 1.0 and result.missing == 0
    assert result.worst_spectral_radius == pytest.approx(nominal_orbit.spectral_radius, abs=1e-9)
    # A task 5 cm above the cycle: no sample has an orbit on it.
    off = robustness(params, nominal_orbit, none, nominal_orbit.metrics.apex_height + 0.05)
    assert off.share == 0.0 and off.missing == 3 and off.worst_spectral_radius is None


def test_a_row_of_an_optimum_keeps_the_keys_of_dribble_compare(solved_optimum):
    result, path = solved_optimum("peak-power")
    check = verify(result, path)
    measures = TrajectoryMeasures(playback_parameters(result, path), check.orbit, 39.9, 1.9)
    row = ComparisonRow.from_measures("peak-power", measures,
                                      optimum=OptimumRecord(result, str(path), check))
    data = row.to_json()
    assert list(data) == ROW_KEYS + OPTIMUM_KEYS
    assert data["verified_in_simulation"] is True and data["file"] == str(path)
    assert data["objective_value"] == result.objective_value and data["basin_share"] is None
    failed = ComparisonRow.from_measures("energy", measures, True, OptimumRecord(result))
    assert not failed.verified and failed.label == "energy (co-design)"
    assert list(failed.to_json()) == ROW_KEYS + OPTIMUM_KEYS[:5]


@pytest.mark.slow
def test_compare_places_the_sinusoids_by_name(params, task_sine, tmp_path):
    """Without optima, the rows are the paper's sinusoid and the task-tuned
    sine (found by its role, whatever the order the rows were computed in),
    each with the keys of ``dribble compare``."""
    comparison = compare(params, tmp_path, objectives=(), codesign_objectives=(),
                         robust_objectives=(), basin=None, robust=None)
    assert [row.name for row in comparison.rows] == ["paper", "sine"]
    assert comparison.codesign_rows == [] and comparison.task is None
    paper, sine = comparison.to_json()["rows"]
    assert list(paper) == ROW_KEYS and list(sine) == ROW_KEYS + ["sine"]
    assert sine["sine"] == {"amplitude": task_sine.trajectory.amplitude,
                            "offset": task_sine.trajectory.offset}
    assert paper["verified_in_simulation"] and paper["recovery_6dof"]["starts"] == 7
