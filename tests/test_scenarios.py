"""Closed-loop scenarios: the vertical validation against the 1-DoF analysis,
lateral regulation and tracking with the force-only observer, lost balls,
failures and the `dribble simulate` contract."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from analysis.validation import TOLERANCES, orbit_start, validate_decay, validate_orbit
from sim.parameters import load_parameters
from sim.scenarios import SetpointSchedule, simulate
from tests.command_line import run_cli

#: After settling, the ball stays this close to the set-point (at its apexes).
LATERAL_TOLERANCE = 0.01
#: From the second cycle on, the observer's estimate stays this close to the ball.
OBSERVER_TOLERANCE = 0.005


def test_vertical_reproduces_the_one_dof_orbit(params):
    check = validate_orbit(params)
    assert check.simulation.status == "kept"
    for row in check.rows:
        assert row["passed"], row
    assert set(r["metric"] for r in check.rows) == set(TOLERANCES)
    # The ball stays on the axis: no lateral motion, no spin.
    ball = check.simulation.log["ball_state"]
    assert np.max(np.abs(ball[:, 0])) == 0 and np.max(np.abs(ball[:, 10:13])) == 0
    assert np.max(np.abs(ball[:, 1] - ball[0, 1])) == 0


def test_a_vertical_perturbation_decays_at_the_rate_of_the_multipliers(params):
    decay = validate_decay(params, perturbation=(0.005, 0.0), periods=8)
    # The 6-DoF deviations are the 1-DoF map's iterates (two integrators) ...
    assert decay.map_error <= 1e-9
    # ... close to the linear prediction M^k·δ (second-order terms of a 5 mm δ) ...
    assert np.max(np.abs(decay.simulated - decay.linear)) <= 0.05 * 0.005 / 0.4 * 10
    # ... and their slowest modal amplitude shrinks by ρ per period.
    assert decay.fitted_rate == pytest.approx(decay.spectral_radius, abs=0.01)


def test_vertical_with_an_optimum_trajectory_file(solved_optimum):
    result, path = solved_optimum("peak-power")
    file_params = load_parameters(overrides={"trajectory.shape": "file",
                                             "trajectory.file": str(path)})
    # The optimum's own cycle, refined from the optimiser's prediction: with the
    # one-beam hand the file also has a second stable period-1 cycle, 4.6 cm
    # higher and less unstable (rho 0.6111 against the optimum's 0.6316, which
    # sits on its stability constraint; the scipy baseline settles to both),
    # so the least unstable orbit validate_orbit would pick is not the
    # optimum's (with three beams it was).
    from analysis import FixedPointSolver
    orbit = FixedPointSolver(file_params).refine(result.state)
    check = validate_orbit(file_params, cycles=3, orbit=orbit)
    for row in check.rows:
        assert row["passed"], row
    assert check.orbit.spectral_radius == pytest.approx(result.spectral_radius, abs=1e-6)


def test_the_set_point_rate_is_the_derivative_of_the_schedule():
    schedule = SetpointSchedule(0.6, 0.0, ((3.0, 7.0, 0.0, 0.8), (5.0, 12.0, 0.07, 0.0)))
    t, h = np.linspace(0.0, 14.0, 701), 1e-6
    numeric = (schedule.at(t + h) - schedule.at(t - h)) / (2 * h)
    # Central differences are O(h²) inside a ramp, O(h) where the smoothstep's
    # second derivative jumps (its ends): h·|d²/dt²|/2 ≤ 3e-7 here.
    assert np.max(np.abs(schedule.rate(t) - numeric)) <= 1e-6


@pytest.fixture(scope="module")
def start(nominal_start):
    """The ball's state at hand phase 0 on the 1-DoF orbit, where every scenario starts."""
    return nominal_start


def _settled(result, after: float):
    return [c for c in result.cycle_metrics() if c["start"] >= after]


# The start's 2.5 cm transient is over within two cycles; the integral
# tilt laws (integral time K_P/K_I = 2 s) then take back the last 1.3 cm they
# wound up in it within two integral times.
SETTLE = 4.0


@pytest.mark.parametrize("name, settle", [("planar", SETTLE), ("regulation", SETTLE)])
def test_the_ball_settles_at_the_set_point_and_the_observer_converges(nominal_run, name, settle):
    result = nominal_run(name)
    assert result.status == "kept", result.reason
    cycles = result.cycle_metrics()
    assert len(cycles) >= 15
    assert max(c["lateral_error"] for c in _settled(result, settle)) <= LATERAL_TOLERANCE
    # Within two cycles the estimate is within 5 mm of the ball, and stays so.
    assert max(c["observer_error"] for c in cycles[1:]) <= OBSERVER_TOLERANCE
    # The vertical cycle is kept: one hand and one floor contact per cycle.
    assert all((c["hand_contacts"], c["floor_contacts"]) == (1, 1) for c in cycles)
    if name == "planar":  # the 3-DoF ball never leaves its plane
        ball = result.log["ball_state"]
        assert np.max(np.abs(ball[:, 0])) <= 1e-12
        assert np.max(np.abs(ball[:, 11:13])) <= 1e-12


def test_tracking_keeps_the_cycle_through_the_simultaneous_set_point_change(nominal_run):
    result = nominal_run("tracking")
    assert result.status == "kept", result.reason
    cycles = result.cycle_metrics()
    assert all((c["hand_contacts"], c["floor_contacts"]) == (1, 1) for c in cycles)
    sp = result.setpoints
    assert np.degrees(sp[-1, 1] - sp[0, 1]) == pytest.approx(45.0)
    assert sp[-1, 0] - sp[0, 0] == pytest.approx(0.07)
    # The ball reaches the final set-point a second after the ramp (ends at 7 s).
    assert max(c["lateral_error"] for c in _settled(result, 8.0)) <= LATERAL_TOLERANCE
    # The observer keeps up while the set-point moves.
    assert max(c["observer_error"] for c in cycles[1:]) <= OBSERVER_TOLERANCE


@pytest.mark.parametrize("name", ["planar", "regulation", "tracking"])
def test_the_observer_converges_for_every_draw_of_the_sensor_noise(params, start, name):
    """Not one lucky noise sequence: five seeds of the sensor noise besides the default."""
    settle = 8.0 if name == "tracking" else SETTLE
    for seed in range(2, 7):  # the default is 1
        result = simulate(params.replace(**{"sensor.seed": seed}), name, start, progress=False)
        assert result.status == "kept", (seed, result.reason)
        cycles = result.cycle_metrics()
        assert max(c["observer_error"] for c in cycles[1:]) <= OBSERVER_TOLERANCE, seed
        assert max(c["lateral_error"] for c in _settled(result, settle)) <= LATERAL_TOLERANCE, seed


def test_a_blind_observer_loses_the_ball_with_time_and_reason(params, start):
    """An observer that never registers a contact predicts from its first guess
    alone: the hand follows a ghost and the ball is lost."""
    blind = params.replace(**{"observer.contact_threshold": 1e6})
    result = simulate(blind, "regulation", start, duration=10.0, progress=False)
    assert result.status == "lost"
    assert "t = " in result.reason
    assert result.duration < 10.0


def test_a_contact_too_stiff_for_the_integrator_is_a_failure_with_its_reason(params):
    hard = params.replace(**{"floor.stiffness": 1e9, "floor.damping": 1.2e5})
    result = simulate(hard, "vertical", orbit_start(hard), duration=1.0, progress=False)
    assert result.status == "failed"
    assert "too stiff" in result.reason


def test_cli_simulate_writes_the_interface_time_series(tmp_path):
    out = tmp_path / "run"
    proc = run_cli("simulate", "--scenario", "regulation", "--duration", "1.2",
                   "--out", str(out), "--json")
    code, stdout, stderr = proc.returncode, proc.stdout, proc.stderr
    assert code == 0, stderr
    payload = json.loads(stdout)
    assert set(payload) >= {"scenario", "robot", "duration", "wall_seconds", "status", "reason",
                            "metrics"}
    assert payload["scenario"] == "regulation" and payload["robot"] == "ideal"
    # 1.2 s are three cycles: too few to show the cycle, so not kept.
    assert payload["status"] == "degraded" and "judged_cycles" in payload["reason"]
    assert payload["checks"]["judged_cycles"]["passed"] is False
    assert set(payload["metrics"]) >= {"apex_height", "period", "peak_hand_force",
                                       "lateral_error", "observer_error",
                                       "observer_error_after_first_cycle",
                                       "peak_lateral_error_after_first_cycle"}
    ds = xr.open_dataset(out / "timeseries.nc")
    for name in ("ball_position", "ball_velocity", "hand_position", "estimated_ball_position",
                 "hand_force", "floor_force"):
        assert ds[name].dims == ("time", "axis"), name
    assert list(ds["axis"].values) == ["x", "y", "z"]
    assert ds["time"].values[-1] == pytest.approx(1.2)
    assert ds.sizes["time"] == 1201
    ds.close()
    for name in ("time_series.png", "lateral.png", "forces.png", "observer_error.png"):
        assert (out / name).stat().st_size > 10_000


@pytest.mark.parametrize("args, option", [
    (["--scenario", "juggle"], "--scenario"),
    # The arm cannot put the hand 2.5 m below a base mounted at 3 m.
    (["--scenario", "vertical", "--robot", "lwr", "--set", "robot.base_height=3.0"], "--robot"),
    (["--scenario", "vertical", "--robot", "kuka"], "--robot"),
    (["--scenario", "vertical", "--duration", "-1"], "--duration"),
    (["--scenario", "vertical", "--set", "observer.centre_direction=sideways"],
     "observer.centre_direction"),
    (["--scenario", "vertical", "--set", "lateral.distance=2.0"], "lateral.distance"),
])
def test_cli_simulate_bad_input_exits_2_naming_the_option(args, option, tmp_path):
    proc = run_cli("simulate", *args, "--out", str(tmp_path / "x"))
    code, stderr = proc.returncode, proc.stderr
    assert code == 2
    assert option in stderr and len(stderr.strip().splitlines()) == 1


def test_a_push_changes_the_ball_velocity_by_exactly_its_amount_in_flight(params, start):
    """The push acts at the chunk boundary at or after its time: in flight (no
    contact, same gravity) the two runs differ by Δv from then on, and their
    positions by Δv·(t − t_push)."""
    from sim.parameters import ParameterError

    dv = np.array([0.02, -0.03, 0.05])
    plain = simulate(params, "vertical", start, duration=0.6, progress=False)
    pushed = simulate(params, "vertical", start, duration=0.6, progress=False, push=(0.03, dv))
    t_push = pushed.push[0]
    assert t_push == pytest.approx(0.05)
    t = pushed.log.time
    window = (t > t_push) & (t < 0.1)
    assert np.all(pushed.log["mode"][window, 0] == 0)
    diff = pushed.log["ball_state"][window] - plain.log["ball_state"][window]
    np.testing.assert_allclose(diff[:, 3:6], np.tile(dv, (window.sum(), 1)), atol=1e-12)
    np.testing.assert_allclose(diff[:, 0:3], np.outer(t[window] - t_push, dv), atol=1e-12)
    with pytest.raises(ParameterError, match="push"):
        simulate(params, "vertical", start, duration=0.6, progress=False, push=(1.0, dv))
