"""The report's tables: rows of results, CSV files and JSON data.

Each ``*_rows`` function turns a result object of :mod:`analysis` or
:mod:`sim` into table rows (values, not text: the CSV files keep full
precision, the HTML page shortens them); :func:`write_csv` writes them.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path

import numpy as np

from analysis.metrics import METRIC_LABELS, OrbitMetrics
from sim import ParameterSet, default_parameters
from sim.parameters import field_metadata, leaf_keys, provenance

__all__ = ["METRIC_HEADER", "PARAMETER_HEADER", "VALIDATION_HEADER",
           "SIMULATION_HEADER", "metric_rows", "parameter_rows", "comparison_table",
           "validation_rows", "simulation_rows", "write_csv", "finite", "NOISE_HEADER",
           "MISMATCH_HEADER", "TRACKING_HEADER", "noise_rows", "mismatch_rows", "tracking_rows",
           "RECOVERY_HEADER", "recovery_rows", "COLUMNS_HEADER", "column_rows", "POLES_HEADER",
           "pole_rows", "STROKE_HEADER", "stroke_rows", "ARM_TRAJECTORY_HEADER",
           "arm_trajectory_rows", "ARM_ROBUSTNESS_HEADER", "arm_robustness_rows",
           "POSTURE_HEADER", "posture_rows",
           "ARM_ASSUMPTIONS_TABLE", "ARM_ASSUMPTIONS_PAPER_TABLE", "ARM_ASSUMPTIONS_HEADER",
           "arm_assumption_rows"]

METRIC_HEADER = ("metric", "value", "unit", "description")
PARAMETER_HEADER = ("key", "symbol", "value", "unit", "provenance")
VALIDATION_HEADER = ("trajectory", "metric", "1-DoF", "6-DoF", "difference", "tolerance",
                     "passed", "why")
SIMULATION_HEADER = ("scenario", "status", "reason", "checks passed", "duration [s]",
                     "x real time",
                     "apex [m]", "period [s]", "peak finger force [N]", "lateral error [m]",
                     "observer error [m]")


def metric_rows(orbit) -> list[tuple[str, object, str, str]]:
    """(metric, value, unit, description) of an :class:`analysis.Orbit`, the
    units and descriptions of :data:`analysis.metrics.METRIC_LABELS`; values
    are None without an orbit, so that the table keeps its rows either way."""
    values = orbit.metrics.to_dict() if (orbit.is_orbit and orbit.metrics is not None) else {}
    names = list(values) or [f.name for f in dataclasses.fields(OrbitMetrics)]
    return [(name, values.get(name), METRIC_LABELS[name].unit, METRIC_LABELS[name].description)
            for name in names]


def _normalise_unit(text: str) -> str:
    """Unit as written in the TOML comments (ASCII) in the notation of the schema."""
    return text.replace("^2", "²").replace("^3", "³").replace("^4", "⁴").replace("*", "·")


def parameter_rows(params: ParameterSet) -> list[tuple[str, str, object, str, str]]:
    """(key, symbol, value, unit, provenance) for every key, in file order.

    Parameters
    ----------
    params : ParameterSet
        The parameter set tabulated; a value that differs from the default is
        marked ``overridden`` in its provenance.
    """
    comments = provenance()
    defaults = default_parameters()
    rows = []
    for key in leaf_keys():
        meta = field_metadata(key)
        unit = meta["unit"]
        source = comments.get(key, "")
        # The comment repeats the unit in brackets; the unit has its own
        # column, so keep only the source (and flag a disagreement).
        if source.startswith("[") and "]" in source:
            comment_unit, source = source[1:].split("]", 1)
            source = source.strip()
            if _normalise_unit(comment_unit.strip()) != unit:
                source += f" (file comment gives the unit [{comment_unit.strip()}])"
        value = params.get(key)
        default = defaults.get(key)
        if value != default:
            # The shipped provenance describes the default, not this value.
            source = f"overridden (default {default!r}: {source})"
        rows.append((key, meta["symbol"], value, unit, source))
    return rows


#: Columns of the comparison table: (header, (row, metrics) → value, format).
_COMPARISON_COLUMNS = (
    ("trajectory", lambda r, m: r.label, "{}"),
    ("W_H [J]", lambda r, m: m and m.hand_work, "{:.4f}"),
    ("max|F_H| [N]", lambda r, m: m and m.peak_hand_force, "{:.2f}"),
    ("max F_F [N]", lambda r, m: m and m.peak_floor_force, "{:.1f}"),
    ("max|P_H| [W]", lambda r, m: m and m.peak_hand_power, "{:.2f}"),
    ("max|a_H| [m/s²]", lambda r, m: r.peak_hand_acceleration, "{:.1f}"),
    ("t_H [ms]", lambda r, m: m and 1e3 * m.hand_contact_time, "{:.2f}"),
    ("t_F [ms]", lambda r, m: m and 1e3 * m.floor_contact_time, "{:.2f}"),
    ("ρ", lambda r, m: r.orbit.spectral_radius, "{:.4f}"),
    ("multipliers", lambda r, m: ", ".join(f"{z.real:.3f}{z.imag:+.3f}j"
                                           for z in r.orbit.multipliers), "{}"),
    ("basin", lambda r, m: None if r.basin is None else 100 * r.basin.share, "{:.0f} %"),
    ("robust", lambda r, m: None if r.robustness is None else 100 * r.robustness.share,
     "{:.0f} %"),
    ("worst ρ", lambda r, m: None if r.robustness is None
     else r.robustness.worst_spectral_radius, "{:.3f}"),
    ("other attractors", lambda r, m: None if r.attractors is None else
     (", ".join(f"period {a['period_multiple']} (apex {a['apex_height']:.3f} m)"
                for a in r.attractors) or "none"), "{}"),
    ("1-DoF playback", lambda r, m: "yes" if r.verified else "no", "{}"),
    ("6-DoF on task", lambda r, m: None if r.recovery is None else
     f"{r.recovery.on_task}/{r.recovery.starts}"
     + ("" if r.recovery.nominal_on_task else " (nominal off)"), "{}"),
)


#: The columns of the rows played on the arm (``compare --robot lwr``).
_ARM_COLUMNS = (
    ("on the arm", lambda r, m: None if r.arm is None else r.arm.status, "{}"),
    ("arm on task", lambda r, m: None if r.arm is None else
     f"{r.arm.recovery.on_task}/{r.arm.recovery.starts}", "{}"),
    ("arm max|τ|/τ_max", lambda r, m: None if r.arm is None else r.arm.peak_torque_share,
     "{:.2f}"),
    ("arm max|F_H| [N]", lambda r, m: None if r.arm is None else
     r.arm.metrics.get("peak_hand_force"), "{:.1f}"),
    ("dense replay max|τ|/τ_max", lambda r, m: None if r.optimum is None
     or r.optimum.arm_demand is None else
     max(r.optimum.arm_demand.peak_torque_share, r.optimum.arm_demand.peak_motor_share),
     "{:.2f}"),
)


def comparison_table(rows) -> tuple[list[str], list[list[str]]]:
    """(header, rows of formatted cells) of the comparison's rows
    (:class:`analysis.optimal.comparison.ComparisonRow`); with the arm's
    columns when a row was played on the arm."""
    columns = _COMPARISON_COLUMNS
    if any(getattr(row, "arm", None) is not None for row in rows):
        columns = columns + _ARM_COLUMNS
    header = [h for h, _, _ in columns]
    body = []
    for row in rows:
        m = row.orbit.metrics if row.orbit.is_orbit else None
        cells = []
        for _, value, fmt in columns:
            v = value(row, m)
            cells.append("—" if v is None or (isinstance(v, float) and not np.isfinite(v))
                         else fmt.format(v))
        body.append(cells)
    return header, body


def validation_rows(validation) -> list[tuple]:
    """Rows of :data:`VALIDATION_HEADER` of an :class:`analysis.studies.Validation`:
    one per compared metric of each trajectory in ``validation.checks``."""
    rows = []
    for name, check in validation.checks:
        for r in check.rows:
            rows.append((name, r["metric"], r["one_dof"], r["six_dof"], r["difference"],
                         f"{r['tolerance']:g} ({r['kind']})", "yes" if r["passed"] else "NO",
                         r["why"]))
    return rows


def simulation_rows(results) -> list[tuple]:
    """Rows of :data:`SIMULATION_HEADER`, one per :class:`sim.results.SimulationResult`
    of ``results`` (the metrics of its last cycles, :meth:`SimulationResult.metrics`)."""
    rows = []
    for result in results:
        m = result.metrics()
        checks = result.checks or {}
        passed = sum(c.passed for c in checks.values())
        rows.append((result.scenario.name, result.status, result.reason or "",
                     f"{passed}/{len(checks)}", f"{result.duration:g}", m.get("realtime_factor"),
                     m["apex_height"],
                     m["period"], m["peak_hand_force"], m["lateral_error"], m["observer_error"]))
    return rows


NOISE_HEADER = ("observer", "force noise [N]", "verdict (worst seed)", "statuses by seed",
                "median observer error [m]", "median lateral error [m]", "why (worst seed)")
MISMATCH_HEADER = ("case", "plant's floor restitution", "observer", "status", "reason",
                   "observer error [m]", "lateral error [m]", "apex [m]")
TRACKING_HEADER = ("run", "status", "tracking lag [s]", "settle time [s]",
                   "peak tracking error [m]", "largest tilt [rad]", "reason")


def noise_rows(ds) -> list[tuple]:
    """Rows of the noise sweep: per observer method and noise level the worst
    verdict over the seeds, every seed's status, the median errors over the
    seeds and the worst seed's reason.

    Parameters
    ----------
    ds : xarray.Dataset
        :func:`analysis.closed_loop_robustness.noise_sweep`.
    """
    rows = []
    for method in ds["observer"].values:
        for noise in ds["noise"].values:
            point = ds.sel(observer=method, noise=noise)
            worst = int(point["severity"].argmax("seed"))
            rows.append((str(method), float(noise), str(point["status"].values[worst]),
                         " ".join(str(v) for v in point["status"].values),
                         float(point["observer_error"].median("seed")),
                         float(point["lateral_error"].median("seed")),
                         str(point["reason"].values[worst])))
    return rows


def mismatch_rows(cases) -> list[tuple]:
    """Rows of the named mismatch cases, one per case and observer method.

    Parameters
    ----------
    cases : list of MismatchCase
        :func:`analysis.closed_loop_robustness.mismatch_cases`.
    """
    rows = []
    for case in cases:
        for method, result in case.results.items():
            if isinstance(result, str):
                rows.append((case.label, case.restitution, method, "failed", result, None, None,
                             None))
                continue
            checks = result.checks or {}
            rows.append((case.label, case.restitution, method, result.status,
                         result.reason or "", checks["observer_error"].value,
                         checks["lateral_error"].value if "lateral_error" in checks else None,
                         result.metrics()["apex_height"]))
    return rows


def tracking_rows(runs) -> list[tuple]:
    """Rows of the tracking comparison.

    Parameters
    ----------
    runs : list of TrackingRun
        :func:`analysis.closed_loop_robustness.tracking_comparison`.
    """
    return [(run.label, run.result.status, run.metrics["tracking_lag"],
             run.metrics["tracking_settle_time"], run.metrics["peak_tracking_error"],
             float(abs(run.result.log["tilt"]).max()), run.result.reason or "")
            for run in runs]


RECOVERY_HEADER = ("trajectory", "on the cycle", "+5 mm", "+10 mm", "+20 mm", "−10 mm",
                   "+0.05 m/s", "+0.1 m/s", "+0.2 m/s")


def recovery_rows(rows) -> list[tuple]:
    """Per comparison row, the outcome of each start of its 6-DoF replay
    (:class:`analysis.trajectory_measures.Recovery`): ``on task`` or the
    verdict's status and why the ball is not on the task cycle.

    Parameters
    ----------
    rows : sequence of ComparisonRow
        The comparison's rows; those without a replay are left out.
    """
    out = []
    for row in rows:
        if row.recovery is None:
            continue
        cells = ["on task" if o in ("kept", "degraded") else o for o in row.recovery.outcomes]
        out.append((row.label, *cells))
    return out


COLUMNS_HEADER = ("metric", "unit", "1-DoF", "6-DoF, ideal robot", "6-DoF, LWR 4",
                  "arm − ideal", "arm-aware 1-DoF", "arm-aware − arm")
POLES_HEADER = ("mode", "natural frequency [Hz]", "damped frequency [Hz]", "damping ratio [-]",
                "|z| [-]")
STROKE_HEADER = ("peak acceleration [m/s²]", "amplitude [m]", "tracking error [m]",
                 "height error [m]", "largest tilt [rad]", "largest torque share [-]",
                 "at joint", "ticks at a limit [-]")
ARM_TRAJECTORY_HEADER = ("trajectory", "peak acceleration [m/s²]", "status", "hand tracking "
                         "error [m]", "hand height error [m]", "largest torque share [-]",
                         "at joint", "ticks at a limit [-]", "apex [m]", "lateral error [m]",
                         "peak finger force [N]", "reason")
ARM_ROBUSTNESS_HEADER = ("case", "outcome", "status", "lateral error [m]",
                         "observer error [m]", "recovery after the push [s]", "reason")
POSTURE_HEADER = ("base height [m]", "largest |τ_J|/τ_J,max [-]", "at joint",
                  "period above a rating [-]", "largest |q̇|/q̇_max [-]", "at joint",
                  "period above a speed limit [-]", "vertical", "regulation", "tracking",
                  "reason")


def column_rows(columns: dict) -> list[tuple]:
    """Rows of :data:`COLUMNS_HEADER`.

    Parameters
    ----------
    columns : :func:`analysis.full_robot.three_columns`'s dict.
    """
    def difference(a, b):
        return a - b if a is not None and b is not None else None

    return [(r["metric"], r["unit"], r["one_dof"], r["ideal"], r["arm"],
             difference(r["arm"], r["ideal"]), r["arm_aware"],
             difference(r["arm_aware"], r["arm"])) for r in columns["rows"]]


def pole_rows(poles: list[dict]) -> list[tuple]:
    """Rows of :data:`POLES_HEADER`: each complex pair once (Im z ≥ 0), slowest first.

    Parameters
    ----------
    poles : :func:`analysis.robot_control.closed_loop_poles`.
    """
    rows = []
    for p in poles:
        if p["z"].imag < 0:
            continue
        kind = "pair" if p["z"].imag > 0 else "real"
        rows.append((f"{len(rows) + 1} ({kind})", float(p["natural_frequency"]),
                     float(p["frequency"]), float(p["damping"]), float(p["magnitude"])))
    return rows


def _largest_share(shares) -> tuple[float, int | None]:
    """The largest torque share over the joints and its joint (1-based; None without data)."""
    shares = np.asarray(shares if shares is not None and len(shares) else [math.nan])
    return float(np.max(shares)), (int(np.argmax(shares)) + 1 if np.isfinite(shares).all()
                                   else None)


def stroke_rows(stroke: list[dict]) -> list[tuple]:
    """Rows of :data:`STROKE_HEADER`.

    Parameters
    ----------
    stroke : :func:`analysis.robot_control.stroke_tracking`'s records.
    """
    rows = []
    for s in stroke:
        rows.append((s["acceleration"], s["amplitude"], s["tracking_error"], s["height_error"],
                     s["tilt"], *_largest_share(s["peak_torque_share"]), s["limited_share"]))
    return rows


def posture_rows(cases) -> list[tuple]:
    """Rows of :data:`POSTURE_HEADER`: the stroke's demand on the joints and
    the scenarios' statuses at each base height; the reason names each
    scenario that was not kept (or why the height is out of reach).

    Parameters
    ----------
    cases : :func:`analysis.full_robot.posture_sweep`'s cases.
    """
    rows = []
    for c in cases:
        if c.demand is None:
            rows.append((c.base_height, math.nan, None, math.nan, math.nan, None, math.nan,
                         "", "", "", c.reason or ""))
            continue
        status = [c.runs[name].status if name in c.runs else "" for name in
                  ("vertical", "regulation", "tracking")]
        reasons = "; ".join(f"{name}: {r.reason}" for name, r in c.runs.items() if r.reason)
        rows.append((c.base_height, *_largest_share(c.demand.peak_torque_share),
                     c.demand.torque_over_share, *_largest_share(c.demand.peak_speed_share),
                     c.demand.speed_over_share, *status, reasons))
    return rows


def arm_trajectory_rows(runs) -> list[tuple]:
    """Rows of :data:`ARM_TRAJECTORY_HEADER`.

    Parameters
    ----------
    runs : :func:`analysis.full_robot.trajectories_on_arm`'s runs.
    """
    rows = []
    for r in runs:
        m = r.metrics
        rows.append((r.name, r.peak_hand_acceleration, r.status, m.get("hand_tracking_error"),
                     m.get("hand_height_error"), *_largest_share(m.get("peak_torque_share")),
                     m.get("torque_limited_share"),
                     m.get("apex_height"), m.get("lateral_error"), m.get("peak_hand_force"),
                     r.reason))
    return rows


def _case_reason(case) -> str:
    """The reason of a disturbance's row: the verdict's, and for a push how
    it went (when the lateral error came back, or that it never did)."""
    reason = case.result.reason or ""
    if case.result.push is None:
        return reason
    if case.recovery_time is None:
        back = "the lateral error never came back within its tolerance after the push"
    else:
        back = f"lateral error within its tolerance {case.recovery_time:.2g} s after the push"
    return f"{back}; {reason}" if reason else back


def arm_robustness_rows(cases) -> list[tuple]:
    """Rows of :data:`ARM_ROBUSTNESS_HEADER`.

    Parameters
    ----------
    cases : :func:`analysis.full_robot.arm_robustness`'s cases.
    """
    rows = []
    for c in cases:
        m = c.result.metrics()
        rows.append((c.label, c.outcome, c.result.status, m["lateral_error"],
                     m["observer_error"], c.recovery_time, _case_reason(c)))
    return rows


#: The file of :func:`arm_assumption_rows` in the report directory.
ARM_ASSUMPTIONS_TABLE = "robot_assumptions.csv"
#: The same sweep at the paper's setting (the report's own parameters, no task file).
ARM_ASSUMPTIONS_PAPER_TABLE = "robot_assumptions_paper.csv"
ARM_ASSUMPTIONS_HEADER = ("assumed value", "unit", "end", "value", "status", "failed checks",
                          "observer error [m]", "lateral error [m]", "peak finger force [N]",
                          "reason", "the range's reasoning")


def arm_assumption_rows(runs, assumptions=None) -> list[tuple]:
    """Rows of :data:`ARM_ASSUMPTIONS_HEADER`, one per run: the nominal one,
    then each assumed value at each end of its range.

    Parameters
    ----------
    runs : :func:`analysis.arm_assumptions.assumption_sweep`'s runs.
    assumptions : the :class:`analysis.arm_assumptions.AssumedValue`
        declarations swept, for the unit and the range's reasoning (default
        :data:`analysis.arm_assumptions.ARM_ASSUMPTIONS`).
    """
    # Here, not at the top: the sweep's module pulls in the closed loop, which
    # the other tables do not need.
    from analysis.arm_assumptions import ARM_ASSUMPTIONS

    declared = {a.key: a for a in (ARM_ASSUMPTIONS if assumptions is None else assumptions)}
    rows = []
    for r in runs:
        if not r.key:
            rows.append(("nominal (every value at its default)", "", r.end, None, r.status,
                         " ".join(r.failed_checks), r.observer_error, r.lateral_error, r.peak_finger_force, r.reason, ""))
            continue
        a = declared.get(r.key)
        rows.append((r.key, field_metadata(r.key)["unit"], r.end, r.value, r.status,
                     " ".join(r.failed_checks), r.observer_error, r.lateral_error, r.peak_finger_force, r.reason,
                     "" if a is None else f"{a.low:g}-{a.high:g}: {a.reason}"))
    return rows


def _csv_value(value) -> str:
    """Full-precision text of a value (empty for a missing one)."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def write_csv(path: Path, header, rows) -> None:
    """Write a table as CSV, every number at full precision.

    Parameters
    ----------
    path : path
        The CSV file (overwritten; its folder must exist).
    header : sequence of str
        The column names, the first line.
    rows : iterable of sequences
        The rows of values; None and non-finite floats are written empty.
    """
    with Path(path).open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in rows:
            writer.writerow([_csv_value(v) for v in row])


def finite(obj):
    """A copy of a JSON tree with non-finite floats replaced by None (JSON has no NaN):
    ``obj`` is a dict, list, tuple (copied as a list) or a leaf value."""
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
