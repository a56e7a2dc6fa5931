"""The arm's assumed values (:mod:`analysis.arm_assumptions`): every assumed
``robot.*`` key declared with a range that its provenance states and that
holds its default, the report's table of the sweep, and the sweep itself."""

import math
from dataclasses import fields

import pytest

from analysis.arm_assumptions import (ARM_ASSUMPTIONS, ENDS, NOT_ARM_ASSUMPTIONS, AssumedValue,
                                      AssumptionRun, assumption_sweep)
from analysis.full_robot import ArmCase
from sim import ParameterError, default_parameters
from sim.parameters import RobotParams, provenance
from reports.tables import (ARM_ASSUMPTIONS_HEADER, ARM_ROBUSTNESS_HEADER, arm_assumption_rows,
                            arm_robustness_rows)

ROBOT_KEYS = {f"robot.{f.name}" for f in fields(RobotParams)}


def test_every_robot_key_is_declared_or_said_to_be_no_arm_assumption():
    """A new ``robot.*`` field fails here until it is one line of
    ARM_ASSUMPTIONS (with its range) or of NOT_ARM_ASSUMPTIONS (with why)."""
    declared = {a.key for a in ARM_ASSUMPTIONS}
    assert len(declared) == len(ARM_ASSUMPTIONS), "a key declared twice"
    assert not declared & set(NOT_ARM_ASSUMPTIONS)
    missing = ROBOT_KEYS - declared - set(NOT_ARM_ASSUMPTIONS)
    assert not missing, f"robot.* keys without a declared range: {sorted(missing)}"
    assert set(NOT_ARM_ASSUMPTIONS) <= ROBOT_KEYS
    assert all(reason for reason in NOT_ARM_ASSUMPTIONS.values())


def test_every_declared_robot_key_is_assumed_and_states_its_range_in_the_defaults():
    comments = provenance()
    for a in ARM_ASSUMPTIONS:
        if a.key.startswith("robot."):
            assert a.key in ROBOT_KEYS, a.key
            comment = comments[a.key].lower()
            assert "assumed" in comment and "range" in comment, (a.key, comments[a.key])


def test_each_range_holds_its_default_and_has_a_reason():
    defaults = default_parameters()
    for a in ARM_ASSUMPTIONS:
        value = defaults.get(a.key)
        assert a.low <= value <= a.high, (a.key, a.low, value, a.high)
        assert a.low < a.high and a.reason, a.key
        assert a.unit


def test_an_empty_range_is_an_error_naming_the_key():
    with pytest.raises(ParameterError, match="robot.gear_ratio"):
        AssumedValue("robot.gear_ratio", 200.0, 100.0, "reversed")
    with pytest.raises(ParameterError, match="robot.gear_ratio"):
        AssumedValue("robot.gear_ratio", math.nan, 100.0, "no number")


def test_the_table_has_a_row_per_run_with_the_range_and_the_verdict():
    """The table builder on a small synthetic sweep (no simulation)."""
    declared = (AssumedValue("robot.joint_stiffness_wrist", 2e3, 1e4, "the wrist drives"),)
    runs = [AssumptionRun("", "nominal", math.nan, "kept", "", (), 0.004, 0.002, 38.0),
            AssumptionRun("robot.joint_stiffness_wrist", "low", 2e3, "degraded",
                          "lateral_error 0.011 > 0.01; observer_error 0.012 > 0.01",
                          ("lateral_error", "observer_error"), 0.012, 0.011, 37.0),
            AssumptionRun("robot.joint_stiffness_wrist", "high", 1e4, "failed",
                          "ParameterError: --robot: lwr: no posture", (), None, None, None)]
    rows = arm_assumption_rows(runs, declared)
    assert [len(r) for r in rows] == [len(ARM_ASSUMPTIONS_HEADER)] * 3
    column = {name: i for i, name in enumerate(ARM_ASSUMPTIONS_HEADER)}
    assert rows[0][column["end"]] == "nominal" and rows[0][column["value"]] is None
    low, high = rows[1], rows[2]
    assert (low[column["assumed value"]], low[column["unit"]], low[column["value"]]) == \
        ("robot.joint_stiffness_wrist", "N·m/rad", 2e3)
    assert low[column["status"]] == "degraded" and "observer_error" in low[column["reason"]]
    assert low[column["failed checks"]] == "lateral_error observer_error"
    assert high[column["status"]] == "failed" and high[column["observer error [m]"]] is None
    assert low[column["the range's reasoning"]] == "2000-10000: the wrist drives"


class _Run:
    """What the disturbance rows read of a SimulationResult."""

    def __init__(self, status, reason, push):
        self.status, self.reason, self.push = status, reason, push

    def metrics(self):
        return {"lateral_error": 0.002, "observer_error": 0.004}


def test_each_disturbance_says_kept_recovered_or_its_verdict_with_the_reason():
    push = (5.0, (0.0, 0.1, 0.0))
    cases = [ArmCase("nominal", _Run("kept", None, None), None),
             ArmCase("pushed", _Run("kept", None, push), 0.8, True),
             ArmCase("pushed, observer off", _Run("degraded", "observer_error 0.02 > 0.01", push),
                     0.8, True),
             ArmCase("pushed away", _Run("lost", "no finger contact for 1.2 s", push), None, True)]
    rows = arm_robustness_rows(cases)
    column = {name: i for i, name in enumerate(ARM_ROBUSTNESS_HEADER)}
    outcomes = [r[column["outcome"]] for r in rows]
    assert outcomes == ["kept", "recovered", "degraded", "lost"]
    reasons = [r[column["reason"]] for r in rows]
    assert reasons[0] == ""
    assert "0.8 s after the push" in reasons[1]
    assert "0.8 s after the push" in reasons[2] and "observer_error" in reasons[2]
    assert "never came back" in reasons[3] and "finger contact" in reasons[3]


@pytest.mark.slow
def test_the_sweep_runs_the_arm_at_each_end_of_one_range():
    """One declaration swept on the arm's task: the nominal run and both ends,
    each with a verdict; an end beyond the posture's reach is a failed row,
    not an exception."""
    from sim.robot.lwr import task_parameters

    params = task_parameters(default_parameters())
    declared = (AssumedValue("robot.motor_coulomb_friction", 0.0, 1.0, "none to 1 N·m"),)
    runs = assumption_sweep(params, declared, duration=6.0)
    assert [(r.key, r.end) for r in runs] == \
        [("", "nominal")] + [("robot.motor_coulomb_friction", end) for end in ENDS]
    assert [r.value for r in runs[1:]] == [0.0, 1.0]
    for r in runs:
        assert r.status in ("kept", "degraded", "lost", "failed")
        assert (r.status == "kept") == (r.reason == "")
        assert bool(r.failed_checks) == (r.status in ("degraded", "lost"))
        assert all(name in r.reason for name in r.failed_checks)
        assert r.peak_finger_force is not None and r.peak_finger_force > 0
    unreachable = assumption_sweep(params, (AssumedValue("robot.base_height", 3.0, 3.0,
                                                         "out of reach"),), duration=1.0)
    assert unreachable[1].status == "failed" and "base_height" in unreachable[1].reason


def test_the_page_names_the_ends_whose_verdict_moves():
    """The section's text on a synthetic table: an end that fails another
    check than the nominal run is named, one that fails the same is not."""
    from reports.html import _assumption_section

    runs = [AssumptionRun("", "nominal", math.nan, "degraded", "observer_error 0.014 > 0.01",
                          ("observer_error",), 0.014, 0.002, 38.0),
            AssumptionRun("robot.gear_ratio", "low", 100.0, "degraded",
                          "lateral_error 0.02 > 0.01; observer_error 0.04 > 0.01",
                          ("lateral_error", "observer_error"), 0.04, 0.02, 46.0),
            AssumptionRun("robot.gear_ratio", "high", 160.0, "degraded",
                          "observer_error 0.014 > 0.01", ("observer_error",), 0.014, 0.002, 38.0)]
    text = _assumption_section((ARM_ASSUMPTIONS_HEADER, arm_assumption_rows(runs)), 6.0)
    assert "6 s a run" in text and "2 degraded" in text
    assert "robot.gear_ratio = 100 (low end): degraded" in text
    assert "(high end)" not in text


@pytest.mark.slow
def test_the_report_tabulates_every_declared_value_at_both_ends(quick_report):
    import csv
    import json

    from reports.tables import ARM_ASSUMPTIONS_PAPER_TABLE, ARM_ASSUMPTIONS_TABLE

    manifest = json.loads((quick_report / "manifest.json").read_text(encoding="utf-8"))
    page = (quick_report / "index.html").read_text(encoding="utf-8")
    # The arm's task, and the paper's setting (the report's own parameters).
    for table in (ARM_ASSUMPTIONS_TABLE, ARM_ASSUMPTIONS_PAPER_TABLE):
        assert table in manifest["tables"]
        with (quick_report / table).open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        assert [r["end"] for r in rows[:1]] == ["nominal"]
        assert [(r["assumed value"], r["end"]) for r in rows[1:]] == \
            [(a.key, end) for a in ARM_ASSUMPTIONS for end in ENDS]
        assert all(r["status"] in ("kept", "degraded", "lost", "failed") for r in rows)
        assert all((r["status"] == "kept") == (r["reason"] == "") for r in rows)
        assert f'href="{table}"' in page
    robustness = (quick_report / "robot_robustness.csv").read_text(encoding="utf-8")
    assert robustness.splitlines()[0].startswith("case,outcome,status")
