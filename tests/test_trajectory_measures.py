"""The measures of any trajectory (analysis/trajectory_measures.py), taken on
a trajectory file written by the optimiser and on the plain sine tuned to the
task, against what is known of them independently: the optimiser's own
prediction of the orbit, the sine's closed-form hand motion, and the
parameter point the command line makes of a file."""

from __future__ import annotations

import numpy as np
import pytest

from analysis import FixedPointSolver, best_orbit
from analysis.optimal.workflow import STATE_TOLERANCE, playback_parameters
from analysis.trajectory_measures import (RECOVERY_STARTS, BasinSettings, RobustnessSettings,
                                          measure_trajectory, recovery_6dof,
                                          with_trajectory_file)
from sim import ParameterError, load_parameters

#: Small grids: the measures' own tests (test_comparison_measures.py) check
#: them against brute force; here they only have to run on each trajectory.
BASIN = BasinSettings(points=5, curve_points=3, curve_scales=(0.025, 1.0))
ROBUST = RobustnessSettings(samples=4)


@pytest.mark.parametrize("codesign", [False, True])
def test_a_trajectory_file_plays_back_as_the_optimiser_wrote_it(params, solved_optimum, codesign):
    """The parameter point of a file: the optimiser's playback parameters, and
    the command line's ``--set trajectory.shape=file`` (period and
    co-designed fingers from the file)."""
    objective = "stability" if codesign else "peak-power"
    result, path = solved_optimum(objective, codesign=codesign)
    played = with_trajectory_file(params, path)
    assert played == playback_parameters(result, path)
    assert played == load_parameters(overrides={"trajectory.shape": "file",
                                                "trajectory.file": str(path)})
    if codesign:
        assert played.hand.contact_distance == result.hand["contact_distance"]
        assert played.hand.contact_distance != params.hand.contact_distance


def test_a_missing_trajectory_file_names_its_key(params, tmp_path):
    with pytest.raises(ParameterError) as error:
        with_trajectory_file(params, tmp_path / "none.json")
    assert error.value.key == "trajectory.file" and "not found" in str(error.value)


def test_the_measures_of_a_file_written_by_the_optimiser(params, solved_optimum):
    """From the file and the optimiser's prediction as the guess: the cycle
    the optimiser predicted, the hand within the arm's limits, and the other
    attractor of the plain peak-power optimum (a second period-1 orbit).

    With the default one-beam hand that second cycle, 4.6 cm higher, is the
    least unstable (rho 0.6111 against the optimum's 0.6316, which sits on its
    stability constraint), so the file alone (no guess) gives it; the scipy
    baseline (analysis.scipy_baseline, apart from sim) settles the file's
    strobe map to both, (0.38479144, 2.05412533) with |lambda| 0.63167 and
    (0.47679609, 1.91528224) with |lambda| 0.61108 (finite differences).
    With three beams the optimum's cycle was the least unstable and its
    neighbours a second period-1 orbit and two period-4 bounces."""
    result, path = solved_optimum("peak-power")
    apex = result.problem.task.apex_height
    played = with_trajectory_file(params, path)
    alone = best_orbit(FixedPointSolver(played))
    np.testing.assert_allclose(alone.state, [0.47679609, 1.91528224], atol=1e-6)
    assert alone.spectral_radius < result.spectral_radius
    measures = measure_trajectory(played, BASIN, ROBUST, guess=result.state,
                                  task_apex=apex, recovery=False)
    assert np.max(np.abs(measures.orbit.state - result.state)) <= STATE_TOLERANCE
    assert measures.orbit.metrics.apex_height == pytest.approx(apex, abs=1e-7)
    limits = result.problem.limits
    assert measures.peak_hand_acceleration <= limits.acceleration
    assert measures.peak_hand_speed <= limits.speed
    assert [a["period_multiple"] for a in measures.attractors] == [1]
    other = measures.attractors[0]
    assert other["apex_height"] == pytest.approx(alone.metrics.apex_height, abs=1e-9)
    assert other["spectral_radius"] == pytest.approx(alone.spectral_radius, abs=1e-9)
    assert 0.0 <= measures.basin.share <= 1.0 and measures.basin.curve[0] == (0.025, 1.0)
    assert measures.robustness.samples == 4 and measures.recovery is None
    json = measures.to_json()
    assert json["basin_share"] == measures.basin.share and json["recovery_6dof"] is None
    assert json["status"] == measures.orbit.status == "stable"


def test_the_measures_of_the_task_tuned_sine(task_sine, nominal_orbit):
    """The sine's cycle reaches the task's apex; its peak hand speed and
    acceleration are A·ω and A·ω² (ω = 2π/T); a start on the cycle and one
    5 mm above it stay on the task cycle in the 6-DoF replay."""
    apex = nominal_orbit.metrics.apex_height
    measures = measure_trajectory(task_sine, BASIN, ROBUST, task_apex=apex, recovery=False)
    assert measures.orbit.metrics.apex_height == pytest.approx(apex, abs=1e-9)
    traj = task_sine.trajectory
    omega = 2 * np.pi / traj.period
    assert measures.peak_hand_speed == pytest.approx(traj.amplitude * omega, rel=1e-9)
    assert measures.peak_hand_acceleration == pytest.approx(traj.amplitude * omega ** 2, rel=1e-9)
    assert measures.cycle["time"][0] == pytest.approx(0.0, abs=1e-12)
    recovery = recovery_6dof(task_sine, measures.orbit, apex, starts=RECOVERY_STARTS[:1])
    assert (recovery.starts, recovery.on_task, recovery.nominal_on_task) == (1, 1, True)
    assert recovery.outcomes == ["kept", "kept"]


def test_the_recovery_names_its_robot(task_sine):
    """A robot the closed loop does not know is refused, naming the option."""
    orbit = best_orbit(FixedPointSolver(task_sine))
    with pytest.raises(ParameterError) as error:
        recovery_6dof(task_sine, orbit, orbit.metrics.apex_height, starts=(), robot="kuka")
    assert error.value.key == "--robot" and "ideal" in str(error.value)


def test_a_trajectory_without_a_cycle_has_no_measures(params):
    """A sine too small to dribble (0.02 m at z0 = 0.55 m): no orbit, the
    hand's peaks, no measure (and none in the JSON)."""
    sine = params.replace(**{"trajectory.shape": "sine", "trajectory.amplitude": 0.02,
                             "trajectory.offset": 0.55})
    measures = measure_trajectory(sine, BASIN, ROBUST)
    assert not measures.orbit.is_orbit
    assert measures.peak_hand_acceleration == pytest.approx(0.02 * (2 * np.pi / 0.4) ** 2)
    assert (measures.basin, measures.robustness, measures.recovery, measures.attractors,
            measures.cycle) == (None, None, None, None, None)
    json = measures.to_json()
    assert json["status"] == measures.orbit.status and json["metrics"] is None
    assert all(json[k] is None for k in ("basin_share", "basin_curve", "robust_share",
                                         "robust_worst_spectral_radius", "other_attractors",
                                         "recovery_6dof"))
