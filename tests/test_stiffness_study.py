"""The hand-stiffness study: dataset layout, K_H, contact-time physics and its figures.

The quick report's study (3 stiffnesses, 7×6 grids; about 25 s on two processes) is
shared by the tests.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from matplotlib.figure import Figure

from analysis.fixed_points import STATUSES
from analysis.regions import GridError
from analysis.report_preset import QUICK_PRESET
from analysis.stiffness_study import StiffnessStudy, run_stiffness_study, thickness_for_stiffness
from reports.stiffness_plots import plot_stiffness_regions, plot_stiffness_trends
from sim import default_parameters

STABLE, NO_ORBIT = STATUSES.index("stable"), STATUSES.index("no-orbit")


@pytest.fixture(scope="module")
def study():
    return QUICK_PRESET.stiffness


@pytest.fixture(scope="module")
def ds(study):
    return run_stiffness_study(default_parameters(), study, workers=2)


def test_dimensions_and_coordinates(ds, study):
    assert dict(ds.sizes) == {"stiffness": 3, "amplitude": 7, "offset": 6, "period": 6}
    np.testing.assert_array_equal(ds["stiffness"].values, study.values)
    assert ds["stiffness"].attrs["parameter"] == "hand.finger_thickness"
    for prefix, y_dim in (("az", "offset"), ("at", "period")):
        for name in ("status", "spectral_radius", "hand_contact_time", "peak_hand_force"):
            assert ds[f"{prefix}_{name}"].dims == ("stiffness", y_dim, "amplitude")
        assert ds[f"{prefix}_stable_fraction"].dims == ("stiffness",)
    for name in ("hand_stiffness", "nominal_status", "nominal_spectral_radius",
                 "nominal_hand_contact_time", "nominal_peak_hand_force", "nominal_peak_hand_power",
                 "nominal_floor_contact_time", "nominal_hand_work"):
        assert ds[name].dims == ("stiffness",)
    assert ds["amplitude"].values[[0, -1]].tolist() == pytest.approx([0.05, 0.35])
    assert ds["offset"].values[[0, -1]].tolist() == pytest.approx([0.30, 0.70])
    assert ds["period"].values[[0, -1]].tolist() == pytest.approx([0.25, 0.60])


def test_area_fractions(ds):
    for prefix in ("az", "at"):
        frac = ds[f"{prefix}_stable_fraction"].values
        assert np.all((frac >= 0) & (frac <= 1))
        np.testing.assert_allclose(frac, np.mean(ds[f"{prefix}_status"].values == STABLE, axis=(1, 2)))
        assert np.all(frac > 0), "each quick map has a stable region"


def test_nan_only_without_orbit(ds):
    """Statuses are always set; orbit quantities are NaN exactly where there is no orbit."""
    for prefix in ("az", "at"):
        status = ds[f"{prefix}_status"].values
        assert np.all((status >= 0) & (status < len(STATUSES)))
        for name in ("spectral_radius", "hand_contact_time", "peak_hand_force"):
            values = ds[f"{prefix}_{name}"].values
            np.testing.assert_array_equal(np.isnan(values), status >= NO_ORBIT)
        rho = ds[f"{prefix}_spectral_radius"].values
        assert np.all(rho[status == STABLE] < 1) and np.all(rho[(status > STABLE) & (status < NO_ORBIT)] >= 1)


def test_hand_stiffness_follows_cantilever_formula(ds):
    hand = default_parameters().hand
    for h, k in zip(ds["stiffness"].values, ds["hand_stiffness"].values):
        expected = hand.fingers * 3 * hand.youngs_modulus * hand.finger_width * h**3 \
            / (12 * hand.contact_distance**3)
        assert k == pytest.approx(expected, rel=1e-12)
    # The quick values span 1/16 to 1000 times the default hand (911 N/m).
    ratio = ds["hand_stiffness"].values / hand.stiffness
    assert ratio.min() < 0.1 and ratio.max() > 500


def test_thickness_for_stiffness_inverts_formula():
    p = default_parameters()
    assert thickness_for_stiffness(p, p.hand.stiffness) == pytest.approx(p.hand.finger_thickness,
                                                                         rel=1e-12)


def test_contact_time_decreases_with_stiffness(ds):
    """A stiffer hand gives a shorter hand contact, close to the half period π·sqrt(m_B/K_H)
    of the ball on a fixed spring (the hand moves during contact, so not exactly)."""
    assert np.all(ds["nominal_status"].values == STABLE)
    order = np.argsort(ds["hand_stiffness"].values)
    t_h = ds["nominal_hand_contact_time"].values[order]
    assert np.all(np.diff(t_h) < 0)
    m_b = default_parameters().ball.mass
    spring = np.pi * np.sqrt(m_b / ds["hand_stiffness"].values[order])
    np.testing.assert_allclose(ds["spring_half_period"].values[order], spring, rtol=1e-12)
    assert np.all((t_h / spring > 0.9) & (t_h / spring < 1.2))
    # The same momentum exchanged in a shorter contact: larger peak force and power.
    assert np.all(np.diff(ds["nominal_peak_hand_force"].values[order]) > 0)
    assert np.all(np.diff(ds["nominal_peak_hand_power"].values[order]) > 0)
    for name in ("nominal_spectral_radius", "nominal_floor_contact_time", "nominal_hand_work"):
        assert np.all(np.isfinite(ds[name].values))
    assert set(ds["nominal_found_by"].values) <= {"complete search",
                                                  "continued from the neighbouring map points"}
    assert np.all(ds["nominal_reason"].values == "")


def test_figures_save_to_png(ds, tmp_path):
    figures = {"az": plot_stiffness_regions(ds, "az"), "at": plot_stiffness_regions(ds, map="at"),
               "trends": plot_stiffness_trends(ds)}
    for name, fig in figures.items():
        assert isinstance(fig, Figure)
        path = tmp_path / f"{name}.png"
        fig.savefig(path, format="png", dpi=60)
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len([a for a in figures["az"].axes if a.get_visible()]) == 3 + 1  # panels + colour bar
    with pytest.raises(ValueError, match="map"):
        plot_stiffness_regions(ds, "zz")


def test_invalid_settings_are_rejected_before_solving():
    p = default_parameters()
    # z_0 = 0.2 m with A = 0.35 m drives the hand to 0.1125 m < 2·r_B = 0.15 m.
    with pytest.raises(GridError, match="trajectory.amplitude"):
        replace(QUICK_PRESET.stiffness, offset=(0.2, 0.7)).validate(p)
    with pytest.raises(ValueError, match="key"):
        replace(QUICK_PRESET.stiffness, key="ball.mass").validate(p)
    with pytest.raises(ValueError, match="finger_thickness"):
        replace(QUICK_PRESET.stiffness, values=(-1e-3, 1e-3)).validate(p)
    assert math.isclose(StiffnessStudy().values[3], p.hand.finger_thickness)
