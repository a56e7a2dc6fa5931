"""End-to-end check of ``dribble report --quick``: every promised artefact exists and is usable.

The quick report takes minutes: these tests are the slow tier's, and they
read the one quick report of the test run (``quick_report`` in
``tests/conftest.py``; CI builds it once with ``make report-quick`` and
shares it with the documentation checks).
"""

from __future__ import annotations

import csv
import json
import struct
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

# The repository root, independent of the directory pytest is started from.
REPO_ROOT = Path(__file__).resolve().parents[1]

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _png_size(path: Path) -> tuple[int, int]:
    """(width, height) [px] from the IHDR chunk, which PNG requires to come first."""
    head = path.read_bytes()[:24]
    assert head[:8] == PNG_SIGNATURE, f"{path.name} is not a PNG file"
    assert head[12:16] == b"IHDR", f"{path.name} has no IHDR chunk first"
    return struct.unpack(">II", head[16:24])


@pytest.fixture(scope="module")
def report_dir(quick_report) -> Path:
    """The quick report of this test run (built once, :func:`conftest.quick_report`)."""
    return quick_report


@pytest.fixture(scope="module")
def manifest(report_dir) -> dict:
    return json.loads((report_dir / "manifest.json").read_text(encoding="utf-8"))


def test_manifest_lists_existing_non_empty_files(report_dir, manifest):
    for group in ("figures", "tables", "data"):
        assert manifest[group], f"manifest lists no {group}"
        for name in manifest[group]:
            path = report_dir / name
            assert path.is_file(), f"{group}: {name} missing"
            assert path.stat().st_size > 0, f"{group}: {name} is empty"


def test_figures_are_real_pngs(report_dir, manifest):
    for name in manifest["figures"]:
        width, height = _png_size(report_dir / name)
        assert width > 100 and height > 100, f"{name} is only {width}x{height} px"


def test_index_references_figures_and_tables(report_dir, manifest):
    page = (report_dir / "index.html").read_text(encoding="utf-8")
    assert "elastic-dribbling report" in page
    for name in manifest["figures"]:
        assert f'src="{name}"' in page, f"index.html does not show {name}"
    assert "apex_height" in page  # metrics table
    assert "(quick mode: coarse grids, reduced figure resolution)" in page  # the preset's name
    assert "hand.contact_distance" in page  # parameter table
    for package in ("casadi", "numpy", "scipy"):
        assert package in page


def test_csv_tables_have_header_and_rows(report_dir, manifest):
    headers = {"metrics.csv": ["metric", "value", "unit"],
               "parameters.csv": ["key", "symbol", "value", "unit", "provenance"]}
    for name in manifest["tables"]:
        with (report_dir / name).open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
        assert len(rows) >= 2, f"{name} has no data rows"
        if name in headers:
            assert rows[0] == headers[name]
        assert all(len(r) == len(rows[0]) for r in rows), f"{name} has ragged rows"
    with (report_dir / "parameters.csv").open(newline="", encoding="utf-8") as fh:
        keys = {row["key"]: row for row in csv.DictReader(fh)}
    assert keys["hand.contact_distance"]["unit"] == "m"
    assert keys["hand.contact_distance"]["provenance"]


def test_orbit_json_matches_metrics(report_dir, manifest):
    orbit = json.loads((report_dir / "orbit.json").read_text(encoding="utf-8"))
    assert orbit["status"] in ("stable", "unstable", "flip", "complex-unstable", "no-orbit",
                               "failed")
    with (report_dir / "metrics.csv").open(newline="", encoding="utf-8") as fh:
        metrics = {row["metric"]: row for row in csv.DictReader(fh)}
    if orbit["metrics"] is not None:
        assert float(metrics["apex_height"]["value"]) == pytest.approx(
            orbit["metrics"]["apex_height"], rel=1e-12)
        assert metrics["apex_height"]["unit"] == "m"


def test_simulation_section_validates_the_analysis_and_animates_tracking(report_dir, manifest):
    from PIL import Image

    with (report_dir / "validation.csv").open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["trajectory"] for r in rows} >= {"paper"}
    assert all(r["passed"] == "yes" for r in rows), [r for r in rows if r["passed"] != "yes"]
    with (report_dir / "simulation.csv").open(newline="", encoding="utf-8") as fh:
        scenarios = {r["scenario"]: r for r in csv.DictReader(fh)}
    assert set(scenarios) == {"vertical", "planar", "regulation", "tracking"}
    assert all(r["status"] == "kept" for r in scenarios.values())
    gif = report_dir / "simulations" / "tracking" / "tracking.gif"
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.n_frames >= 100
    page = (report_dir / "index.html").read_text(encoding="utf-8")
    assert "simulations/tracking/tracking.gif" in page
    assert "observer_filters.png" in manifest["figures"]


def test_the_comparison_carries_robust_rows_basin_curves_and_6dof_replays(report_dir, manifest):
    """docs/cli.rst's compare keys, in the report's comparison.json: every row
    with a basin curve and a 6-DoF recovery, the robust variant of every
    objective; and the closed-loop studies' tables."""
    data = json.loads((report_dir / "comparison.json").read_text(encoding="utf-8"))
    names = [row["trajectory"] for row in data["rows"]]
    assert {"paper", "sine", "peak-power-robust", "stability-robust"} <= set(names)
    for row in data["rows"]:
        if row["spectral_radius"] is None:  # a failed solve has no orbit to measure
            continue
        scales = [s for s, _ in row["basin_curve"]]
        assert scales[-1] == 1.0 and scales == sorted(scales)
        assert all(0.0 <= share <= 1.0 for _, share in row["basin_curve"])
        assert set(row["recovery_6dof"]) >= {"starts", "on_task"}
        assert 0 <= row["recovery_6dof"]["on_task"] <= row["recovery_6dof"]["starts"] == 7
        assert row["robust_share"] is not None and isinstance(row["other_attractors"], list)
    for name in ("recovery.csv", "noise_sweep.csv", "mismatch.csv", "tracking.csv"):
        assert name in manifest["tables"]
    assert "compare_basin_curves.png" in manifest["figures"]
    for name in ("closed_loop_noise.png", "closed_loop_mismatch.png", "closed_loop_tracking.png"):
        assert name in manifest["figures"]


def _csv_rows(path: Path) -> list[dict]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_the_full_robot_section(report_dir, manifest):
    """Section 8: the columns agree where physics says they must (the ideal
    robot's cycle is the 1-DoF one; the arm's within centimetres and its verdict
    dribbles; the arm-aware model's within 2 mm and 1 ms of the arm's), every pole of the impedance loop is inside the unit circle, the
    arm saturates at the paper's 77 m/s² but not at 10, every comparison row
    was commanded to the arm, every disturbance has a verdict, and the posture
    table shows the paper's stroke over a rating at every base height."""
    columns = {r["metric"]: r for r in _csv_rows(report_dir / "robot_columns.csv")}
    apex = columns["apex height"]
    assert abs(float(apex["6-DoF, ideal robot"]) - float(apex["1-DoF"])) < 1e-3
    assert abs(float(apex["6-DoF, LWR 4"]) - float(apex["1-DoF"])) < 0.02
    # The fourth column, the arm-aware 1-DoF model, predicts the arm: apex
    # within 2 mm and period within 1 ms of its cycle, hand work nearer the
    # arm's than the ideal hand's prediction.
    arm_apex = float(apex["6-DoF, LWR 4"])
    assert abs(float(apex["arm-aware 1-DoF"]) - arm_apex) < 2e-3
    period = columns["period"]
    assert abs(float(period["arm-aware 1-DoF"]) - float(period["6-DoF, LWR 4"])) < 1e-3
    work = columns["hand work per cycle"]
    arm_work = float(work["6-DoF, LWR 4"])
    assert abs(float(work["arm-aware 1-DoF"]) / arm_work - 1) \
        < abs(float(work["1-DoF"]) / arm_work - 1)
    # vertical on the ideal robot is the 1-DoF model's restriction: the same decay
    vertical = columns["the same in vertical (lateral laws off)"]
    assert abs(float(vertical["6-DoF, ideal robot"]) - float(vertical["1-DoF"])) < 1e-4
    poles = _csv_rows(report_dir / "robot_poles.csv")
    assert poles and all(float(p["|z| [-]"]) < 1.0 for p in poles)
    stroke = {float(r["peak acceleration [m/s²]"]): r
              for r in _csv_rows(report_dir / "robot_stroke.csv")}
    assert float(stroke[10.0]["ticks at a limit [-]"]) == 0.0
    assert float(stroke[77.0]["ticks at a limit [-]"]) > 0.5
    data = json.loads((report_dir / "comparison.json").read_text(encoding="utf-8"))
    on_arm = _csv_rows(report_dir / "robot_trajectories.csv")
    assert len(on_arm) == len(data["rows"]) + len(data["codesign_rows"])
    assert {r["status"] for r in on_arm} <= {"kept", "degraded", "lost", "failed"}
    sine = next(r for r in on_arm if r["trajectory"] == "sine")
    assert sine["status"] in ("kept", "degraded") and float(sine["hand tracking error [m]"]) < 0.01
    cases = _csv_rows(report_dir / "robot_robustness.csv")
    assert len(cases) == 8 and all(c["status"] for c in cases)
    # The paper's stroke against the ratings at each base height of the range:
    # over joint 4's rating wherever the arm reaches it (measured 1.14-1.16).
    postures = _csv_rows(report_dir / "robot_posture.csv")
    assert [float(r["base height [m]"]) for r in postures] == [1.2, 1.25, 1.3, 1.35, 1.4]
    reached = [r for r in postures if r["vertical"]]
    assert reached and all(float(r["largest |τ_J|/τ_J,max [-]"]) > 1.0 for r in reached)
    assert all(r["reason"] for r in postures if not r["vertical"])
    for name in ("robot_poles.png", "robot_stroke.png",
                 "simulations/arm_regulation/arm.png", "simulations/arm_tracking/forces.png"):
        assert name in manifest["figures"]
    assert "8. The full robot" in (report_dir / "index.html").read_text(encoding="utf-8")
