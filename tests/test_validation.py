"""The validation of the 1-DoF analysis on the 6-DoF layer beyond the nominal
orbit: the decay of a perturbation of a period-2 orbit, strobe times between
the loop's ticks, and the interpolation of the logged state between ticks.
(The nominal orbit's checks are in ``tests/test_scenarios.py``.)"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from analysis import FixedPointSolver, best_orbit
from analysis.orbit_search import NoOrbitError, dribbling_orbit
from analysis.validation import validate_decay, vertical_state_at
from sim import ParameterError


def test_a_perturbation_of_a_period_two_orbit_decays_at_its_multipliers(params):
    """Past the flip (A = 0.30 m; the flip is at 0.2820 m with the default
    one-beam hand, tests/test_bifurcation.py, 0.2650 m with three beams, where
    this test used 0.28 m) the stable orbit has period 2: the deviation is
    taken every 2T and follows P², decaying by ρ of P² per 2T. At 0.30 m the
    period-1 orbit's ρ is 1.164 and P²'s 0.338 (three beams at 0.28 m: 1.153,
    0.359)."""
    p = params.replace(**{"trajectory.amplitude": 0.30})
    orbit = best_orbit(FixedPointSolver(p, period_multiple=2))
    assert orbit.status == "stable" and orbit.period_multiple == 2
    decay = validate_decay(p, perturbation=(0.002, 0.0), periods=4, orbit=orbit)
    period = 2 * p.trajectory.period
    assert decay.simulation.duration == pytest.approx(4 * period)
    np.testing.assert_allclose(decay.simulated[0], [0.002, 0.0], atol=1e-12)
    assert decay.map_error <= 1e-9
    # M is DP², so M^n·δ predicts the deviation at n·2T to second order in δ.
    assert np.max(np.abs(decay.simulated - decay.linear)) <= 0.1 * 0.002 * 10
    assert decay.fitted_rate == pytest.approx(decay.spectral_radius, abs=0.02)


def test_strobe_times_between_ticks_are_interpolated(params):
    """T = 0.4005 s puts every other strobe time half-way between two ticks of
    1 ms: the nearest tick is 0.5 ms off, a millimetre of flight; the
    interpolated state follows the 1-DoF iterates as on the ticks."""
    p = params.replace(**{"trajectory.period": 0.4005})
    decay = validate_decay(p, perturbation=(0.005, 0.0), periods=4)
    assert decay.map_error <= 1e-8
    assert decay.fitted_rate == pytest.approx(decay.spectral_radius, abs=0.02)


class _Log:
    """A log of two fields, as ``SimulationResult.log`` reads them."""

    def __init__(self, time, ball_state):
        self.time = time
        self._fields = {"ball_state": ball_state}

    def __getitem__(self, name):
        return self._fields[name]


def _flight(t, z0=0.5, v0=1.5, g=9.81):
    state = np.zeros((t.size, 17))
    state[:, 2] = z0 + v0 * t - 0.5 * g * t**2
    state[:, 5] = v0 - g * t
    return state


def test_the_interpolated_state_is_exact_in_flight_and_the_tick_at_a_tick():
    t = np.arange(11) * 1e-3
    run = SimpleNamespace(log=_Log(t, _flight(t)))
    between = np.array([0.0, 2.5e-4, 3.7e-3, 9.99e-3, 1e-2])
    expected = _flight(between)[:, [2, 5]]
    np.testing.assert_allclose(vertical_state_at(run, between), expected, rtol=0, atol=1e-12)
    # Not a polynomial: the ticks are returned as logged.
    wiggly = _flight(t)
    wiggly[:, 2] += 1e-3 * np.sin(1e3 * t)
    run = SimpleNamespace(log=_Log(t, wiggly))
    np.testing.assert_allclose(vertical_state_at(run, t[3:6]), wiggly[3:6][:, [2, 5]],
                               rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="within the run"):
        vertical_state_at(run, [0.0, 0.011])


def test_the_orbit_of_a_run_is_solved_or_the_reason_raised(params, nominal_orbit):
    orbit = dribbling_orbit(params)
    np.testing.assert_allclose(orbit.strobe_state, nominal_orbit.strobe_state, atol=1e-12)
    assert dribbling_orbit(params, nominal_orbit) is nominal_orbit
    # The hand far above the floor: the ball comes to rest, no orbit.
    high = params.replace(**{"trajectory.offset": 2.0})
    with pytest.raises(NoOrbitError) as info:
        dribbling_orbit(high)
    assert isinstance(info.value, ParameterError) and info.value.key == "trajectory"
    assert info.value.message == f"no 1-DoF orbit: {info.value.orbit.reason}"
    assert "no period-1 dribbling orbit" in str(info.value)
