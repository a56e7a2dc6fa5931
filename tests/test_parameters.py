"""Parameter sets: defaults, merging, overrides and every rejection (docs/parameters.rst)."""

from __future__ import annotations

import json

import pytest

from sim import ParameterError, default_parameters, load_parameters, parse_assignment
from sim.parameters import leaf_keys, provenance
from tests.command_line import run_cli

MODEL_MD_KEYS = [
    "gravity", "ball.mass", "ball.radius", "ball.inertia_factor", "floor.stiffness",
    "floor.damping", "floor.friction.sigma0", "floor.friction.sigma1", "floor.friction.sigma2",
    "floor.friction.mu_c", "floor.friction.mu_s", "floor.friction.v_s", "floor.friction.alpha",
    "hand.fingers", "hand.youngs_modulus", "hand.finger_width", "hand.plane_width",
    "hand.finger_thickness", "hand.finger_length", "hand.contact_distance", "hand.plane_offset",
    "hand.finger_middle_offset", "trajectory.shape", "trajectory.amplitude",
    "trajectory.period", "trajectory.offset",
]


def test_defaults_have_every_key_of_model_md_with_unit_and_provenance():
    keys = leaf_keys()
    for key in MODEL_MD_KEYS:
        assert key in keys
    comments = provenance()
    for key in keys:
        assert comments[key].startswith("["), f"{key}: no unit in the default file"
        assert len(comments[key]) > 6, f"{key}: no provenance in the default file"


def test_default_values_and_derived_hand_stiffness(params):
    assert params.trajectory.shape == "paper"
    assert params.trajectory.amplitude == 0.20
    # K_H = n_f * 3 E b h^3 / (12 l^3) (docs/model.rst), with the default n_f = 1 (one
    # beam, docs/model.rst): E b h^3 / (4 l^3) = 1.575 / 0.001728 = 911.458 N/m
    # at l = 0.12 m (a third of the three beams' 2734.375 N/m)
    assert params.hand.fingers == 1
    expected = 1 * 3 * 2.1e11 * 0.03 * 0.001**3 / 12 / 0.12**3
    assert params.hand.stiffness == pytest.approx(expected, rel=1e-12)
    assert params.hand.stiffness == pytest.approx(2734.375 / 3, abs=1e-9)


def test_partial_file_merges_over_defaults(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[trajectory]\namplitude = 0.15\nshape = 'sine'\n[hand]\nfingers = 4\n")
    p = load_parameters(f, {"trajectory.period": 0.5})
    assert p.trajectory.amplitude == 0.15 and p.trajectory.shape == "sine"
    assert p.hand.fingers == 4 and p.trajectory.period == 0.5
    assert p.ball.mass == default_parameters().ball.mass


def test_set_values_are_parsed_as_toml_or_bare_strings():
    assert parse_assignment("trajectory.amplitude=0.1") == ("trajectory.amplitude", 0.1)
    assert parse_assignment("trajectory.shape=sine") == ("trajectory.shape", "sine")
    assert parse_assignment("hand.fingers=2") == ("hand.fingers", 2)


BAD_OVERRIDES = [
    ({"ball.colour": 1.0}, "ball.colour"),
    ({"trajectory.amplitud": 0.1}, "trajectory.amplitud"),
    ({"ball.mass": 0.0}, "ball.mass"),
    ({"ball.mass": -1.0}, "ball.mass"),
    ({"floor.stiffness": -5.0}, "floor.stiffness"),
    ({"trajectory.period": 0.0}, "trajectory.period"),
    ({"hand.youngs_modulus": 0}, "hand.youngs_modulus"),
    ({"trajectory.amplitude": 1.5}, "trajectory.amplitude"),
    ({"trajectory.amplitude": -0.1}, "trajectory.amplitude"),
    ({"trajectory.shape": "square"}, "trajectory.shape"),
    ({"ball.mass": "heavy"}, "ball.mass"),
    ({"ball.mass": True}, "ball.mass"),
    ({"hand.fingers": 2.5}, "hand.fingers"),
    ({"hand.contact_distance": 0.2}, "hand.contact_distance"),
    ({"floor.friction.mu_s": 0.5}, "floor.friction.mu_s"),
    ({"ball.inertia_factor": 2.0}, "ball.inertia_factor"),
    ({"floor.damping": float("nan")}, "floor.damping"),
    ({"trajectory.offset": 0.1, "trajectory.amplitude": 0.0}, "trajectory.offset"),
]


@pytest.mark.parametrize("overrides, key", BAD_OVERRIDES, ids=[k for _, k in BAD_OVERRIDES])
def test_nonsense_is_rejected_naming_the_key(overrides, key):
    with pytest.raises(ParameterError) as info:
        load_parameters(None, overrides)
    assert info.value.key == key
    assert str(info.value).startswith(key)
    assert "\n" not in str(info.value)


def test_amplitude_error_states_the_allowed_range():
    with pytest.raises(ParameterError, match=r"allowed: < 1\.2 m"):
        load_parameters(None, {"trajectory.amplitude": 1.5})


def test_bad_files_are_rejected(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[trajectory\namplitude = ")
    with pytest.raises(ParameterError, match="not a valid TOML"):
        load_parameters(bad)
    with pytest.raises(ParameterError, match="not found"):
        load_parameters(tmp_path / "missing.toml")
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("[ball]\ncolour = 'red'\n")
    with pytest.raises(ParameterError) as info:
        load_parameters(unknown)
    assert info.value.key == "ball.colour"
    table = tmp_path / "table.toml"
    table.write_text("ball = 3\n")
    with pytest.raises(ParameterError) as info:
        load_parameters(table)
    assert info.value.key == "ball"


CLI_REJECTIONS = [
    (["params", "--set", "ball.mass=-1"], "ball.mass"),
    (["params", "--set", "ball.colour=1"], "ball.colour"),
    (["params", "--set", "trajectory.amplitude=2"], "trajectory.amplitude"),
    (["params", "--set", "trajectory.period=0"], "trajectory.period"),
    (["params", "--set", "noequals"], "noequals"),
    (["fixed-point", "--section", "apex"], "--section"),
    (["fixed-point", "--period-multiple", "0"], "--period-multiple"),
    (["fixed-point", "--guess", "1,2,3"], "--guess"),
    (["fixed-point", "--section", "floor", "--guess", "0.1,2.0"], "--guess"),
    (["fixed-point", "--bogus"], "--bogus"),
    (["params", "--params", "/nonexistent/p.toml"], "/nonexistent/p.toml"),
]


@pytest.mark.parametrize("argv, name", CLI_REJECTIONS, ids=[" ".join(a) for a, _ in CLI_REJECTIONS])
def test_cli_rejects_bad_input_with_status_2_and_one_line(argv, name):
    proc = run_cli(*argv)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert name in lines[0]
    assert proc.stdout == ""


def test_cli_params_json_is_the_resolved_set():
    proc = run_cli("params", "--json", "--set", "trajectory.shape=sine")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["trajectory"]["shape"] == "sine"
    assert data["hand"]["fingers"] == 1  # the default n_f (sim/default_params.toml)
    toml_out = run_cli("params")
    assert toml_out.returncode == 0 and "[trajectory]" in toml_out.stdout
