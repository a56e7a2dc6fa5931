"""The verdict of a closed-loop run (docs/cli.rst, ``dribble simulate``): a
ball is ``kept`` only on the commanded cycle and under control; the verdict
against the sensor noise and against a plant unlike the observer's model;
the paper's tracking with the set-point feed-forward; the tracking metrics
against a known lag."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from analysis import FixedPointSolver, best_orbit
from analysis.closed_loop_robustness import mismatch_cases, noise_sweep, tracking_comparison
from analysis.orbit_search import floor_restitution
from analysis.studies import MISMATCH_CASES
from analysis.validation import orbit_start, task_apex
from sim.closed_loop import LoopLog, log_layout
from sim.robot.ideal import IdealRobot
from sim.contact import hunt_crossley_restitution
from sim.scenarios import SetpointSchedule, simulate
from sim.verdict import STATUS_ORDER, severity, tracking_metrics
from tests.command_line import run_cli

#: The issue's target for the paper's tracking with the feed-forward on [m].
TRACKING_TARGET = 0.03


@pytest.fixture(scope="module")
def start(nominal_start):
    return nominal_start


@pytest.fixture(scope="module")
def apex(nominal_apex):
    return nominal_apex


def test_the_nominal_runs_are_kept_with_every_check_passed(nominal_run):
    for name in ("vertical", "planar", "regulation"):
        result = nominal_run(name)
        assert result.status == "kept", (name, result.reason)
        assert result.checks and all(c.passed for c in result.checks.values())
        # The apex is the 1-DoF orbit's to a fraction of a millimetre.
        assert result.checks["apex_error"].value <= 5e-4


def test_unusable_sensing_is_not_kept(params, start, apex):
    """1e6 N of noise: the observer (its contact threshold rises with the noise)
    never registers a contact and only predicts; the hand still bounces the
    ball. The old verdict called this ``kept``."""
    noisy = params.replace(**{"sensor.force_noise": 1e6})
    result = simulate(noisy, "regulation", start, progress=False, task_apex=apex)
    assert result.status != "kept"
    assert severity(result.status) >= severity("degraded")
    assert not result.checks["observer_error"].passed
    assert result.checks["observer_error"].value > 0.1
    assert result.reason


def test_a_ball_on_a_period_two_bounce_is_not_kept(params):
    """Past the flip (A = 0.30 m; the flip is at 0.2820 m with the default
    one-beam hand, 0.2650 m with three beams, where this test used 0.28 m)
    the ball bounces on the stable period-2 orbit: two apexes 7 cm apart (7.3
    cm either way), each cycle with one hand and one floor contact."""
    p = params.replace(**{"trajectory.amplitude": 0.30})
    period_one = best_orbit(FixedPointSolver(p))
    period_two = best_orbit(FixedPointSolver(p, period_multiple=2))
    assert period_one.status == "flip" and period_two.status == "stable"
    result = simulate(p, "regulation", tuple(period_two.strobe_state), progress=False,
                      task_apex=task_apex(p, period_one))
    assert result.status == "degraded"
    assert not result.checks["apex_spread"].passed
    assert result.checks["apex_spread"].value > 0.05
    assert result.checks["contact_misses"].passed  # the contacts alone do not show it
    assert "apex_spread" in result.reason


def test_a_ball_on_another_apex_is_not_kept(params, start):
    """The commanded cycle is the A = 0.22 m orbit's; the ball runs on the
    A = 0.20 m one, 2.3 cm lower, with every contact as it should be."""
    other = task_apex(params.replace(**{"trajectory.amplitude": 0.22}))
    result = simulate(params, "regulation", start, progress=False, task_apex=other)
    assert result.status == "degraded"
    assert not result.checks["apex_error"].passed
    assert result.checks["apex_error"].value > 0.01
    assert result.checks["apex_spread"].passed and result.checks["contact_misses"].passed


def test_a_run_too_short_to_judge_is_not_kept(params, start, apex):
    result = simulate(params, "regulation", start, duration=1.0, progress=False,
                      task_apex=apex)
    assert result.status == "degraded"
    assert not result.checks["judged_cycles"].passed


def test_the_verdict_is_monotonic_in_the_sensor_noise(params):
    noises = (0.01, 0.1, 0.3, 1.0, 10.0)
    ds = noise_sweep(params, noises, seeds=(1,))
    for method in ds["observer"].values:
        worst = [int(v) for v in ds["severity"].sel(observer=method).max("seed").values]
        assert worst == sorted(worst), (method, ds["status"].sel(observer=method).values)
        assert worst[0] == 0 and worst[-1] >= severity("lost"), method
    # Every run reports its status in the contract's list, with a reason when not kept.
    statuses = ds["status"].values.ravel()
    assert set(statuses) <= set(STATUS_ORDER)
    reasons = ds["reason"].values.ravel()
    assert all(r for s, r in zip(statuses, reasons) if s != "kept")


def test_the_mismatch_runs_report_their_verdicts(params):
    cases = mismatch_cases(params, MISMATCH_CASES, methods=("kalman",))
    assert [c.label for c in cases] == [label for label, _ in MISMATCH_CASES]
    for case in cases:
        result = case.results["kalman"]
        assert result.status in STATUS_ORDER
        assert set(result.checks) >= {"observer_error", "lateral_error", "apex_error"}
        if result.status != "kept":
            assert result.reason
        # The lateral control keeps the ball at the set-point whatever the model.
        assert result.checks["lateral_error"].passed, case.label
    restitution = {c.label: c.restitution for c in cases}
    nominal = mismatch_cases(params, (("nominal", {"ball.mass": 1.0}),), methods=("kalman",))[0]
    assert nominal.results["kalman"].status == "kept"
    assert nominal.restitution - restitution[MISMATCH_CASES[-1][0]] == pytest.approx(0.08, abs=0.01)
    # The model uncertainty κ is what makes the heavier ball observable: an
    # observer that trusts its mass is off by an order of magnitude more.
    heavier = cases[0].results["kalman"].checks["observer_error"].value
    trusting = mismatch_cases(params.replace(**{"observer.model_uncertainty": 0.0}),
                              MISMATCH_CASES[:1], methods=("kalman",))
    assert trusting[0].results["kalman"].checks["observer_error"].value > 5 * heavier


def test_the_papers_tracking_keeps_the_cycle_within_3_cm_with_the_feedforward(params):
    runs = {(r.feedforward, r.ramp_time): r for r in tracking_comparison(params, (4.0,))}
    with_ff, pid = runs[(True, 4.0)], runs[(False, 4.0)]
    assert with_ff.result.status == "kept", with_ff.result.reason
    assert with_ff.metrics["peak_tracking_error"] <= TRACKING_TARGET
    assert abs(with_ff.metrics["tracking_lag"]) <= 0.2
    # The paper's PID laws alone chase the set-point: 15 cm behind, degraded.
    assert pid.metrics["peak_tracking_error"] > 3 * TRACKING_TARGET
    assert pid.result.status == "degraded" and "tracking_error" in pid.result.reason
    assert pid.metrics["tracking_lag"] > 0.5
    cycles = with_ff.result.cycle_metrics()
    assert all((c["hand_contacts"], c["floor_contacts"]) == (1, 1) for c in cycles)


def test_tracking_metrics_of_a_ball_a_known_time_behind(params):
    """A ball exactly 0.5 s behind the set-point: lag and settle time 0.5 s, and
    the peak error the set-point's largest displacement over 0.5 s."""
    schedule = SetpointSchedule(0.6, 0.0, ((3.0, 7.0, 0.07, math.radians(45.0)),))
    t = np.arange(0.0, 12.0, 1e-3)
    sp = schedule.at(t)
    behind = schedule.position(t - 0.5)
    layout = log_layout(IdealRobot())
    log = LoopLog(t, layout.zeros(t.size), layout)
    log["ball_state"][:, 0:2] = behind
    fake = SimpleNamespace(log=log, setpoints=sp, schedule=schedule)
    m = tracking_metrics(fake)
    assert m["tracking_lag"] == pytest.approx(0.5, abs=2e-3)
    assert m["tracking_settle_time"] == pytest.approx(0.5, abs=2e-3)
    now, then = schedule.position(t), schedule.position(t - 0.5)
    window = (t >= 3.0) & (t <= 7.0)
    expected = np.max(np.linalg.norm(now - then, axis=1)[window])
    assert m["peak_tracking_error"] == pytest.approx(expected, rel=1e-9)
    for coordinate in ("distance", "azimuth"):
        assert m["tracking_lag_by_coordinate"][coordinate]["lag"] == pytest.approx(0.5, abs=2e-3)


def test_the_sliding_mode_observer_tracks_the_ball(params, start, apex, nominal_run):
    smo = params.replace(**{"observer.method": "sliding_mode"})
    result = simulate(smo, "regulation", start, progress=False, task_apex=apex)
    assert result.status == "kept", result.reason
    assert result.checks["observer_error"].value <= 0.005
    # It is a different law: the same run differs from the Kalman one.
    kalman = nominal_run("regulation")
    assert kalman.checks["observer_error"].value != result.checks["observer_error"].value


def test_the_hunt_crossley_restitution_has_a_closed_form(params):
    """Without gravity the engine's floor bounce gives the closed form's e."""
    weightless = params.replace(**{"gravity": 1e-9})
    speeds = np.array([0.5, 1.0, 3.0, 5.0])
    engine = floor_restitution(FixedPointSolver(weightless), speeds)
    closed = [hunt_crossley_restitution(params.floor.stiffness, params.floor.damping, v)
              for v in speeds]
    np.testing.assert_allclose(engine, closed, rtol=0, atol=1e-8)
    assert hunt_crossley_restitution(params.floor.stiffness, 0.0, 3.0) == 1.0


@pytest.mark.slow
def test_cli_simulate_reports_checks_and_the_wall_split(tmp_path):
    proc = run_cli("simulate", "--scenario", "regulation", "--no-animation", "--out",
                   str(tmp_path / "run"), "--json")
    assert proc.returncode == 0, proc.stderr
    payload = json.loads(proc.stdout)
    assert payload["status"] == "kept"
    assert payload["reason"] is None
    for name, check in payload["checks"].items():
        assert set(check) == {"value", "tolerance", "passed"}, name
        assert check["passed"] is True
    split = payload["wall_split"]
    assert set(split) == {"startup", "simulation", "output"}
    assert payload["wall_seconds"] == pytest.approx(sum(split.values()))
    # The noise that froze the hand: exit 0 (a result), but not kept.
    proc = run_cli("simulate", "--scenario", "regulation", "--no-animation", "--duration", "4",
                   "--set", "sensor.force_noise=1e6", "--out", str(tmp_path / "noisy"), "--json")
    assert proc.returncode == 0, proc.stderr
    noisy = json.loads(proc.stdout)
    assert noisy["status"] != "kept" and not noisy["checks"]["observer_error"]["passed"]


def test_ramp_time_is_bad_input_outside_tracking(tmp_path):
    proc = run_cli("simulate", "--scenario", "regulation", "--ramp-time", "2", "--out",
                   str(tmp_path / "r"))
    assert proc.returncode == 2
    assert "--ramp-time" in proc.stderr and "tracking" in proc.stderr


@pytest.mark.slow
def test_the_closed_loop_figures_are_labelled_with_units_and_hide_nothing(params):
    """The report's figures of this study, read as the simulation figures are."""
    from analysis.closed_loop_robustness import mismatch_sweep
    from reports.closed_loop_plots import mismatch_figure, noise_figure, tracking_figure
    from tests.figure_checks import check_readable

    noise = noise_sweep(params, (0.01, 0.3, 10.0), seeds=(1, 2))
    mismatch = {key: mismatch_sweep(params, key, (0.8, 1.0, 1.2))
                for key in ("ball.mass", "floor.damping")}
    runs = tracking_comparison(params, (4.0,))
    for name, fig in (("noise", noise_figure(noise, {"observer": 0.01, "lateral": 0.01})),
                      ("mismatch", mismatch_figure(mismatch, 0.01)),
                      ("tracking", tracking_figure(runs, 0.03))):
        fig.canvas.draw()
        check_readable(fig, name)
