"""Bifurcation diagram along the hand amplitude A: continuation, flip, period doubling.

On the default parameters (one finger beam, K_H = 911 N/m) the period-1
orbit loses stability in a flip at A ≈ 0.2820 m (a real multiplier crosses
−1; 0.2650 m with three beams) and a stable period-2 orbit
(two alternating bounce heights) is born there; both continue to the end of
the range 0.15–0.32 m used here.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from analysis.bifurcation import MAX_ORBITS, bifurcation_diagram, flip_values
from analysis.fixed_points import STATUSES, FixedPointSolver
from analysis.orbit_search import best_orbit
from analysis.return_maps import make_map
from reports.bifurcation_plots import plot_bifurcation
from reports.figures import save_figure

KEY = "trajectory.amplitude"
VALUES = np.linspace(0.15, 0.32, 12)

# Tolerances, and why.
#: The diagram's fixed point against a direct solve [m, m/s]: both stop Newton
#: within its step tolerance (1e-8), from different starts.
STATE_AGREEMENT = 1e-7
#: Multiplier moduli [-] and apex heights [m] of that orbit: evaluated at
#: points up to 1e-8 apart, whose Jacobians and metrics differ by about that.
MULTIPLIER_AGREEMENT, APEX_AGREEMENT = 1e-6, 1e-6
#: The flip of the period-1 branch: 0.2820 m by bisection (best_orbit's most
#: negative real multiplier crosses -1 between 0.282029 and 0.282030 m; 0.2650 m
#: with three beams, window (0.26, 0.27)); the linear interpolation on this
#: 12-value grid must land within 5 mm of it [m].
FLIP_WINDOW = (0.277, 0.287)
#: A period-2 orbit: P^2(x) = x to Newton's tolerance [m, m/s], and P(x)
#: farther than this from x [m, m/s] (a genuine period 2, not the period-1 orbit).
PERIOD_2_RESIDUAL, PERIOD_2_SEPARATION = 1e-7, 1e-3
STABLE, FLIP, NO_ORBIT = (STATUSES.index(s) for s in ("stable", "flip", "no-orbit"))
ORBIT_VARIABLES = ("apex_height", "multiplier_real", "multiplier_imag", "multiplier_modulus",
                   "spectral_radius", "state")


@pytest.fixture(scope="module")
def diagram(params):
    return bifurcation_diagram(params, KEY, VALUES, period_multiples=(1, 2))


def _best_slot(ds, k, i):
    """Slot of the orbit with the smallest spectral radius at value index i."""
    sub = ds.sel(period_multiple=k).isel(value=i)
    present = np.flatnonzero(sub["orbit_status"].values >= 0)
    assert present.size, str(sub["reason"].values)
    return int(present[np.argmin(sub["spectral_radius"].values[present])])


def test_dataset_layout(diagram, params):
    ds = diagram
    assert ds["apex_height"].dims == ("period_multiple", "value", "orbit", "bounce")
    assert ds["multiplier_modulus"].dims == ("period_multiple", "value", "orbit", "multiplier")
    assert ds.sizes == {"period_multiple": 2, "value": VALUES.size, "orbit": MAX_ORBITS,
                        "bounce": 2, "multiplier": 2, "coordinate": 2}
    np.testing.assert_array_equal(ds["value"].values, VALUES)
    assert ds["value"].attrs["parameter"] == KEY and ds["value"].attrs["units"] == "m"
    assert json.loads(ds.attrs["params"]) == params.to_dict()
    # Every value has a status; orbit quantities are NaN exactly in the empty slots.
    assert np.all((ds["status"].values >= 0) & (ds["status"].values < len(STATUSES)))
    empty = ds["orbit_status"].values < 0
    for name in ORBIT_VARIABLES:
        nan = np.isnan(ds[name].values)
        nan = nan.reshape(nan.shape[:3] + (-1,))
        assert np.array_equal(nan.any(axis=-1), empty), name
        assert np.array_equal(nan.all(axis=-1), empty), name
    assert np.array_equal(ds["branch"].values < 0, empty)
    # No orbit: the status says why (no NaN hides a reason).
    no_orbit = ds["orbit_count"].values == 0
    assert np.all(ds["status"].values[no_orbit] >= NO_ORBIT)
    assert all(str(r) for r in ds["reason"].values[no_orbit])


def test_dataset_round_trips_through_netcdf(diagram, tmp_path):
    path = tmp_path / "bifurcation.nc"
    diagram.to_netcdf(path, engine="scipy")
    back = xr.open_dataset(path, engine="scipy").load()
    np.testing.assert_array_equal(back["orbit_status"].values, diagram["orbit_status"].values)
    np.testing.assert_array_equal(back["apex_height"].values, diagram["apex_height"].values)


@pytest.mark.parametrize("i", [0, 6, 9, 11])
def test_period_1_agrees_with_a_direct_solve(diagram, params, i):
    v = float(VALUES[i])
    direct = best_orbit(FixedPointSolver(params.replace(**{KEY: v})))
    assert direct.is_orbit, direct.reason
    sub = diagram.sel(period_multiple=1).isel(value=i, orbit=_best_slot(diagram, 1, i))
    assert STATUSES[int(sub["orbit_status"])] == direct.status
    assert STATUSES[int(diagram["status"].sel(period_multiple=1).values[i])] == direct.status
    np.testing.assert_allclose(sub["state"].values, direct.state, atol=STATE_AGREEMENT)
    np.testing.assert_allclose(sub["multiplier_modulus"].values, np.abs(direct.multipliers),
                               atol=MULTIPLIER_AGREEMENT)
    # A period-1 orbit has the same apex in every hand period.
    np.testing.assert_allclose(sub["apex_height"].values, direct.metrics.apex_height,
                               atol=APEX_AGREEMENT)


def test_period_1_flip_gives_birth_to_a_period_2_orbit(diagram, params):
    ds = diagram
    flips = flip_values(ds, 1)
    assert len(flips) == 1
    a_flip = flips[0]
    # 0.2820 m by bisection; 0.2826 m interpolated linearly on this 12-value grid.
    assert FLIP_WINDOW[0] < a_flip < FLIP_WINDOW[1]
    p1 = ds["status"].sel(period_multiple=1).values
    np.testing.assert_array_equal(p1, np.where(VALUES < a_flip, STABLE, FLIP))

    o2 = ds["orbit_status"].sel(period_multiple=2).values
    has_p2 = (o2 >= 0).any(axis=1)
    # Supercritical: no period-2 orbit before the flip, a stable one after it.
    np.testing.assert_array_equal(has_p2, VALUES > a_flip)
    assert np.all(ds["status"].sel(period_multiple=2).values[has_p2] == STABLE)
    # Before the flip, P^2 only has the period-1 orbit, and the reason says so.
    assert all("period 1" in str(r) for r in ds["reason"].sel(period_multiple=2).values[~has_p2])
    first = int(np.flatnonzero(has_p2)[0])
    # The first period-2 orbit came from the flip guesses, without a cold search.
    assert ds["cold_search"].sel(period_multiple=2).values[first] == 0

    for i in np.flatnonzero(has_p2):
        j = _best_slot(ds, 2, i)
        sub = ds.sel(period_multiple=2).isel(value=i, orbit=j)
        solver = FixedPointSolver(params.replace(**{KEY: float(VALUES[i])}), "strobe", 2)
        x = sub["state"].values
        one = make_map("strobe", solver.model, solver.p, 1)
        # A genuine period-2 orbit: P^2(x) = x but P(x) != x.
        np.testing.assert_allclose(solver.map(x), x, atol=PERIOD_2_RESIDUAL)
        assert np.max(np.abs(one(x) - x)) > PERIOD_2_SEPARATION
        # Two alternating bounces, the higher first, around the period-1 apex.
        high, low = sub["apex_height"].values
        apex_1 = ds["apex_height"].sel(period_multiple=1).values[i, _best_slot(ds, 1, i), 0]
        assert high > apex_1 > low
    # The split grows from zero at the flip.
    split = [np.subtract(*ds["apex_height"].sel(period_multiple=2).values[i, _best_slot(ds, 2, i)])
             for i in np.flatnonzero(has_p2)]
    assert np.all(np.diff(split) > 0)
    assert split[0] < 0.5 * split[-1]


def test_invalid_sweeps_are_rejected(params):
    with pytest.raises(ValueError, match="increasing"):
        bifurcation_diagram(params, KEY, [0.2, 0.1])
    with pytest.raises(ValueError, match="not a numeric"):
        bifurcation_diagram(params, "trajectory.shape", [0.1, 0.2])
    with pytest.raises(ValueError, match="period_multiples"):
        bifurcation_diagram(params, KEY, [0.1, 0.2], period_multiples=(0,))
    with pytest.raises(ValueError, match=KEY):  # out of range: ParameterError names the key
        bifurcation_diagram(params, KEY, [-0.1, 0.2])


def test_plot_bifurcation(diagram, tmp_path):
    from matplotlib.figure import Figure

    fig = plot_bifurcation(diagram)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 2
    top, bottom = fig.axes
    assert "trajectory.amplitude" in bottom.get_xlabel() and "[m]" in bottom.get_xlabel()
    assert "apex" in top.get_ylabel()
    path = tmp_path / "bifurcation.png"
    save_figure(fig, path)
    assert path.stat().st_size > 10_000
