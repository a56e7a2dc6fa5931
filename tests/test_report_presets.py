"""The report's presets (:mod:`analysis.report_preset`): the two shipped ones
hold the grids the quick and the full report have always used, a user's TOML
file changes fields of the full preset, and a wrong key or type is a clear
error that names it and what is allowed, from Python and from ``dribble
report``.
"""

from __future__ import annotations

from dataclasses import fields
from types import SimpleNamespace

import pytest

from analysis import studies
from analysis.trajectory_measures import BasinSettings, RobustnessSettings
from analysis.report_preset import (FULL_PRESET, QUICK_PRESET, REPORT_PRESETS, ReportPreset,
                                    load_preset)
from cli.main import main
from sim import ParameterError, default_parameters


def _file(tmp_path, text: str, name: str = "mine.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_the_shipped_presets_hold_the_reports_grids():
    """The quick and the full report's settings, as they were before the preset."""
    assert (QUICK_PRESET.region_grid, FULL_PRESET.region_grid) == ((9, 7), (40, 32))
    assert (QUICK_PRESET.bifurcation_values, FULL_PRESET.bifurcation_values) == (14, 60)
    assert QUICK_PRESET.stiffness.values == (0.4e-3, 1.0e-3, 10.0e-3)
    assert (QUICK_PRESET.stiffness.n_amplitude, QUICK_PRESET.stiffness.n_offset,
            QUICK_PRESET.stiffness.n_period) == (7, 6, 6)
    assert FULL_PRESET.stiffness.values == (0.4e-3, 0.63e-3, 1.0e-3, 2.0e-3, 4.0e-3, 10.0e-3)
    assert (FULL_PRESET.stiffness.n_amplitude, FULL_PRESET.stiffness.n_offset,
            FULL_PRESET.stiffness.n_period) == (16, 12, 12)
    assert QUICK_PRESET.basin == BasinSettings(points=9, max_periods=200, curve_points=5)
    assert FULL_PRESET.basin == BasinSettings()
    assert QUICK_PRESET.robustness == RobustnessSettings(samples=40)
    assert FULL_PRESET.robustness == RobustnessSettings()
    assert QUICK_PRESET.noise_levels == (0.01, 0.1, 0.3, 1.0, 10.0)
    assert FULL_PRESET.noise_levels == (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 5.0,
                                        10.0)
    assert (QUICK_PRESET.noise_seeds, FULL_PRESET.noise_seeds) == ((1,), (1, 2, 3))
    assert QUICK_PRESET.mismatch_factors == (0.8, 1.0, 1.2)
    assert FULL_PRESET.mismatch_factors == (0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.5, 1.75)
    assert QUICK_PRESET.stroke_accelerations == (10.0, 26.0, 40.0, 77.0)
    assert FULL_PRESET.stroke_accelerations == (10.0, 20.0, 26.0, 30.0, 35.0, 40.0, 45.0,
                                                50.0, 60.0, 77.0)
    assert (QUICK_PRESET.dpi, FULL_PRESET.dpi) == (100, 200)
    assert REPORT_PRESETS == {"full": FULL_PRESET, "quick": QUICK_PRESET}


def test_the_studies_read_the_preset():
    assert studies.basin_settings(QUICK_PRESET) is QUICK_PRESET.basin
    assert studies.robustness_settings() is FULL_PRESET.robustness


def test_a_name_gives_the_shipped_preset():
    assert load_preset("quick") is QUICK_PRESET
    assert load_preset("full") is FULL_PRESET


def test_a_file_changes_fields_of_the_full_preset(tmp_path):
    path = _file(tmp_path, "region_grid = [5, 4]\nnoise_levels = [1, 2.5]\n"
                           "[basin]\npoints = 7\n[stiffness]\nvalues = [1e-3]\n")
    preset = load_preset(path)
    assert preset.region_grid == (5, 4)
    assert preset.noise_levels == (1.0, 2.5) and all(isinstance(v, float)
                                                     for v in preset.noise_levels)
    assert preset.basin == BasinSettings(points=7)
    assert preset.stiffness.values == (1e-3,)
    assert preset.stiffness.n_amplitude == FULL_PRESET.stiffness.n_amplitude
    unchanged = {f.name for f in fields(ReportPreset)} - {"name", "description", "region_grid",
                                                          "noise_levels", "basin", "stiffness"}
    for name in unchanged:
        assert getattr(preset, name) == getattr(FULL_PRESET, name), name
    # Named after the file, unless it names itself.
    assert preset.name == "mine" and "mine.toml" in preset.description
    named = load_preset(_file(tmp_path, 'name = "coarse"\ndescription = "my grids"\n', "b.toml"))
    assert (named.name, named.description) == ("coarse", "my grids")


@pytest.mark.parametrize("text, key, allowed", [
    ("region_grids = [5, 4]", "region_grids", "region_grid, bifurcation_values"),
    ("[basin]\npionts = 7", "basin.pionts", "points, time_span"),
    ("[stiffness]\nn_amplitud = 7", "stiffness.n_amplitud", "n_amplitude"),
])
def test_an_unknown_key_is_named_with_the_allowed_ones(tmp_path, text, key, allowed):
    with pytest.raises(ParameterError) as info:
        load_preset(_file(tmp_path, text))
    assert info.value.key == key
    assert "unknown key" in str(info.value) and allowed in str(info.value)
    assert "mine.toml" in str(info.value)


@pytest.mark.parametrize("text, key, expected", [
    ('region_grid = "big"', "region_grid", "a list of 2 integers"),
    ("region_grid = [5, 4, 3]", "region_grid", "a list of 2 integers"),
    ("region_grid = [5.0, 4]", "region_grid", "a list of 2 integers"),
    ("bifurcation_values = true", "bifurcation_values", "an integer"),
    ("dpi = 2.5", "dpi", "an integer"),
    ("noise_levels = 0.5", "noise_levels", "a list of numbers"),
    ("noise_levels = [true]", "noise_levels", "a list of numbers"),
    ("name = 3", "name", "a string"),
    ("basin = 3", "basin", "a table of points, time_span"),
    ("[basin]\ntime_span = \"wide\"", "basin.time_span", "a number"),
])
def test_a_value_of_the_wrong_type_names_the_key_and_the_type(tmp_path, text, key, expected):
    with pytest.raises(ParameterError) as info:
        load_preset(_file(tmp_path, text))
    assert info.value.key == key
    assert f"expected {expected}" in str(info.value)


@pytest.mark.parametrize("text, key", [
    ("region_grid = [1, 4]", "region_grid"),
    ("bifurcation_values = 1", "bifurcation_values"),
    ("noise_levels = []", "noise_levels"),
    ("mismatch_factors = [0.0, 1.0]", "mismatch_factors"),
    ("noise_seeds = []", "noise_seeds"),
])
def test_a_value_out_of_range_names_the_key(tmp_path, text, key):
    with pytest.raises(ParameterError) as info:
        load_preset(_file(tmp_path, text))
    assert info.value.key == key and "allowed" in str(info.value)


def test_a_missing_or_malformed_file_is_named(tmp_path):
    with pytest.raises(ParameterError, match="no such preset file; allowed: full, quick"):
        load_preset(tmp_path / "none.toml")
    with pytest.raises(ParameterError, match="not a TOML file"):
        load_preset(_file(tmp_path, "region_grid = ["))


def test_dribble_report_names_a_bad_preset_in_one_line(tmp_path, capsys):
    bad = _file(tmp_path, "[basin]\npionts = 7\n")
    assert main(["report", "--preset", str(bad), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: basin.pionts: unknown key") and "\n" not in err
    assert not (tmp_path / "r").exists()
    # A stiffness grid that is no parameter set fails before the first study.
    low = _file(tmp_path, "[stiffness]\noffset = [0.2, 0.7]\n", "low.toml")
    assert main(["report", "--preset", str(low), "--out", str(tmp_path / "r")]) == 2
    assert "--preset: the stiffness study: " in capsys.readouterr().err
    # --quick is short for --preset quick, not a second choice beside it.
    assert main(["report", "--quick", "--preset", "full"]) == 2
    assert "not allowed with" in capsys.readouterr().err


def test_quick_is_short_for_the_quick_preset(monkeypatch, tmp_path):
    import reports

    given = []

    def build(params, out, preset, progress=None):
        given.append(preset)
        (tmp_path / "index.html").write_text("", encoding="utf-8")
        return tmp_path / "index.html"

    monkeypatch.setattr(reports, "build_report", build, raising=False)
    path = _file(tmp_path, "dpi = 50\n")
    for argv in (["--quick"], ["--preset", "quick"], [], ["--preset", str(path)]):
        assert main(["report", *argv, "--out", str(tmp_path)]) == 0
    assert given[:3] == [QUICK_PRESET, QUICK_PRESET, FULL_PRESET]
    assert given[3].dpi == 50 and given[3].name == "mine"


def _page(preset) -> str:
    from reports.html import render_index

    orbit = SimpleNamespace(is_orbit=False, metrics=None, status="no-orbit", reason="none here",
                            section="strobe", period_multiple=1)
    return render_index(SimpleNamespace(orbit=orbit, params=default_parameters()), [],
                        "2024-01-01T00:00:00+00:00", preset)


def test_the_page_names_the_preset():
    assert "(quick mode: coarse grids, reduced figure resolution)" in _page(QUICK_PRESET)
    assert " mode:" not in _page(FULL_PRESET)
    own = FULL_PRESET.with_changes({"name": "mine", "description": "finer <basins>"})
    assert "(mine mode: finer &lt;basins&gt;)" in _page(own)
