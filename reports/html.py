"""The report page: one self-contained HTML file (inline CSS, figures by file name).

:func:`render_index` lays out the sections of ``index.html`` from the
figures' captions and the tables of :mod:`reports.tables`; the numbers on the
page are shortened (the CSV files keep full precision).
"""

from __future__ import annotations

import html
import math
import platform
from importlib import metadata

import numpy as np

from reports.layout import (COMPARISON_DATA, COMPARISON_TABLE, METRICS_TABLE, MISMATCH_TABLE,
                            NOISE_DATA, NOISE_TABLE, ORBIT_DATA, PARAMETER_TABLE, RECOVERY_TABLE,
                            ROBOT_COLUMNS_TABLE, ROBOT_POLES_TABLE, ROBOT_ROBUSTNESS_TABLE,
                            ROBOT_POSTURE_TABLE, ROBOT_STROKE_TABLE, ROBOT_TRAJECTORIES_TABLE,
                            SIMULATION_TABLE, TITLE, TRACKING_TABLE, VALIDATION_TABLE)
from reports.tables import (ARM_ASSUMPTIONS_TABLE, METRIC_HEADER, PARAMETER_HEADER, metric_rows,
                            parameter_rows)

__all__ = ["render_index"]

#: How the finger section names each model after a force ("on the arm").
_FINGER_LABELS = {"one_dof": "on the 1-DoF model", "ideal": "on the ideal robot",
                 "lwr": "on the arm"}

_CSS = """
body { font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; } td.num { text-align: right; font-family: monospace; }
figure { margin: 1em 0 2em; } figure img { max-width: 100%; height: auto; }
figcaption { font-size: 0.9em; color: #444; }
.warning { background: #fff3f0; border-left: 4px solid #d55e00; padding: 0.5em 1em; }
.meta { color: #555; font-size: 0.9em; }
"""


def _esc(value) -> str:
    return html.escape(str(value), quote=True)


def _fmt(value) -> str:
    """Short text of a value for the page (the CSV files keep full precision)."""
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else "n/a"
    return str(value)


def _html_table(header, rows, numeric_columns=()) -> str:
    head = "".join(f"<th>{_esc(h)}</th>" for h in header)
    body = []
    for row in rows:
        cells = []
        for i, v in enumerate(row):
            cls = ' class="num"' if i in numeric_columns else ""
            cells.append(f"<td{cls}>{_esc(_fmt(v))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table>\n<tr>{head}</tr>\n" + "\n".join(body) + "\n</table>"


def _complex_text(m: complex) -> str:
    return f"{m.real:.6g} {'+' if m.imag >= 0 else '−'} {abs(m.imag):.6g}i"


def _versions() -> dict[str, str]:
    """Versions of the software that produced the numbers."""
    import casadi
    import matplotlib
    import scipy
    try:
        toolkit = metadata.version("elastic-dribbling")
    except metadata.PackageNotFoundError:
        toolkit = "not installed (source tree)"
    return {"elastic-dribbling": toolkit, "python": platform.python_version(),
            "casadi": casadi.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "matplotlib": matplotlib.__version__}


def _orbit_section(orbit) -> str:
    o = orbit
    parts = []
    if not o.is_orbit:
        parts.append(f'<p class="warning"><strong>No nominal orbit ({_esc(o.status)}):</strong> '
                     f"{_esc(o.reason)}. The figures below state this instead of showing "
                     f"data and the metrics are not available.</p>")
    rows = [("status", o.status, "-"), ("reason", o.reason or "-", "-"),
            ("section", o.section, "-"), ("period multiple k", o.period_multiple, "-")]
    if o.is_orbit and o.strobe_state is not None:
        rows += [("ball height z_B at phase 0", float(o.strobe_state[0]), "m"),
                 ("ball velocity v at phase 0", float(o.strobe_state[1]), "m/s")]
        for i, m in enumerate(o.multipliers):
            rows.append((f"multiplier λ{i + 1} (|λ{i + 1}| = {abs(m):.6g})", _complex_text(m), "-"))
        rows.append(("spectral radius ρ = max |λ|", o.spectral_radius, "-"))
        rows.append(("Newton iterations", o.newton_iterations, "-"))
        if o.metrics is not None:
            # Per period the hand's work must equal the floor's losses: a check
            # of the orbit's accuracy that a reader can see at a glance.
            balance = o.metrics.hand_work - o.metrics.floor_dissipation
            rows.append(("energy balance W_H − E_F per orbit period", balance, "J"))
    parts.append(_html_table(("quantity", "value", "unit"), rows, numeric_columns=(1,)))
    return "\n".join(parts)


def _preset_note(preset) -> str:
    """`` (NAME mode: DESCRIPTION)`` after the time stamp; nothing for a
    preset without a description (the full report)."""
    return f" ({_esc(preset.name)} mode: {_esc(preset.description)})" if preset.description else ""


def _paper_setting_text(runs) -> str:
    """The arm's runs at the report's own parameters (the paper's Fig. 13-14)."""
    if not runs:
        return ""
    parts = []
    for result in runs:
        m = result.to_json()["metrics"]
        text = f"<code>{_esc(result.scenario.name)}</code> <em>{_esc(result.status)}</em>"
        if result.reason:
            text += f" ({_esc(result.reason)})"
        if result.status in ("kept", "degraded"):
            arm = result.robot_metrics()
            worst = max(range(len(arm["joint_torque_limited_share"])),
                        key=lambda j: arm["joint_torque_limited_share"][j])
            text += (f": observer {1e3 * m['observer_error']:.1f} mm after the first cycle, "
                     f"lateral {1e3 * m['lateral_error']:.1f} mm, peak finger force "
                     f"{m['peak_hand_force']:.1f} N, hand up to "
                     f"{1e2 * arm['hand_tracking_error']:.1f} cm off its command, joint "
                     f"{worst + 1}'s commanded torque at its rating in "
                     f"{100 * arm['joint_torque_limited_share'][worst]:.1f} % of the ticks")
            if arm.get("feedforward_scaled_share"):
                text += (f" (the feed-forward slowed there, to "
                         f"{arm['feedforward_scale_min']:.2f} of itself at most)")
            if m.get("peak_tracking_error") is not None:
                text += f", peak tracking error {1e2 * m['peak_tracking_error']:.1f} cm"
        parts.append(text)
    return (f"<p><strong>At the paper's setting</strong> (the report's own parameters, the "
            f"paper's stroke and no task file; the paper's Fig. 13–14, figures "
            f"<em>arm_paper_*</em> below): {'; '.join(parts)}.</p>")


def _posture_text(study, table) -> str:
    """The paper's stroke against the joints' ratings, by base height."""
    demands = [c for c in study.postures if c.demand is not None]
    if not demands:
        return ""
    current = study.params.robot.base_height
    # The rigid-link demand, before any controller: whether any posture of the
    # range lets the arm play the stroke within its data sheet.
    torque = min(float(max(c.demand.peak_torque_share)) for c in demands)
    speed = min(float(max(c.demand.peak_speed_share)) for c in demands)
    kept = [c.base_height for c in demands
            if c.runs and all(r.status == "kept" for r in c.runs.values())]
    kept_text = (", ".join(f"{h:.2f}" for h in kept) + " m" if kept else "no base height")
    step = min((abs(b.base_height - a.base_height) for a, b in zip(demands, demands[1:])),
               default=0.0)
    statuses = [{name: r.status for name, r in c.runs.items()} for c in demands]
    changes = any(a != b for a, b in zip(statuses, statuses[1:]))
    edge = (f" The verdicts change from one base height to the next, {1e2 * step:.0f} cm apart, "
            "so the table shows the arm at the edge of what it can play, not a posture to "
            "choose." if changes else "")
    if torque > 1.0:
        within = (f"No base height keeps every joint within its rated torque (the most "
                  f"loaded joint asks at least {torque:.2f} times its rating at every "
                  f"height, and at least {speed:.2f} times its speed limit): where a "
                  f"joint reaches its rating the impedance law slows the feed-forward of "
                  f"every joint by one share, and the hand lags along the stroke by "
                  f"centimetres. Trajectories the arm can play are the optimiser's, with the "
                  f"arm's limits in it.")
    else:
        within = (f"At the best base height every joint stays within its rated torque (the "
                  f"most loaded at {torque:.2f} of its rating; the fastest at {speed:.2f} of "
                  f"its speed limit).")
    return f"""<p><strong>What the paper's stroke asks of the arm.</strong> The stroke
of the report's own parameters played by the rigid links with the hand held level above the
set-point, before any controller (<code>analysis.robot_control.stroke_demand</code>:
τ_J = M(q)·q̈ + n(q, q̇) along the stroke), at each base height of the assumed range
(the default is {current:.2f} m), with <code>vertical</code>, <code>regulation</code> and
<code>tracking</code> on the arm there (file <a href="{ROBOT_POSTURE_TABLE}">{ROBOT_POSTURE_TABLE}</a>).
{within} All three scenarios are kept at: {kept_text}.{edge}</p>
{_html_table(table[0], table[1], numeric_columns=(0, 1, 2, 3, 4, 5, 6))}
"""


def _arm_aware_text(study) -> str:
    """The fourth column: what the arm-aware 1-DoF model predicts of the arm."""
    from sim.robot.lwr import vertical_impedance

    aware = study.columns["arm_aware"]
    hand = vertical_impedance(study.params)
    model = (f"the 1-DoF model with the hand as the arm's effective vertical mass "
             f"Λ_z = {hand.effective_mass:.2f} kg behind the impedance's K_z = {hand.stiffness:g} N/m "
             f"and D_z = {hand.damping:.1f} N·s/m (ζ_z = {hand.damping_ratio:.2f}; Λ_z with the "
             f"other five directions free, {hand.held_mass:.2f} kg with them held), the "
             "commanded motion fed forward as the controller does, so that the hand yields "
             "under the finger force")
    if not aware.is_orbit:
        return f"<p>The fourth column would be {model}; it has no orbit here: {_esc(aware.reason)}.</p>"
    rows = {r["metric"]: r for r in study.columns["rows"]}
    apex, work = rows["apex height"], rows["hand work per cycle"]
    period = rows["period"]
    decay = next(r for r in study.columns["rows"] if r["metric"].startswith("decay"))
    rho = rows["ρ, the largest multiplier modulus"]["arm_aware"]

    def share(row, column):
        return 100 * abs(row[column] / row["arm"] - 1)

    return f"""<p>The fourth column is {model} (its state adds the hand's deflection from the
command and its rate; four multipliers). Against the arm: apex
{1e3 * abs(apex['arm_aware'] - apex['arm']):.2f} mm off (the 1-DoF model
{1e3 * abs(apex['one_dof'] - apex['arm']):.2f} mm), period
{1e3 * abs(period['arm_aware'] - period['arm']):.2f} ms, hand work {share(work, 'arm_aware'):.2f} %
off (the 1-DoF model {share(work, 'one_dof'):.2f} %). Its ρ = {_fmt(rho)} and the decay
of the same perturbation on its map, {_fmt(decay['arm_aware'])} a period, against the arm's
measured {_fmt(decay['arm'])}{_decay_comparison(decay)}.</p>"""


def _decay_comparison(decay: dict) -> str:
    """How the arm's measured decay compares with the arm-aware prediction."""
    if decay["arm"] is None or decay["arm_aware"] is None or not (
            math.isfinite(decay["arm"]) and math.isfinite(decay["arm_aware"])):
        return ""
    if abs(decay["arm"] - decay["arm_aware"]) <= 0.05:
        return ": the prediction holds within 0.05"
    faster = decay["arm"] < decay["arm_aware"]
    return (f": the arm damps a perturbation {'faster' if faster else 'more slowly'} than the "
            "yielding hand alone explains")


def _robot_section(study, robot_tables) -> str:
    """Section 8: the analysis on the LWR 4."""
    columns, poles, stroke, trajectories, robustness, postures = robot_tables
    rows = {r["metric"]: r for r in study.columns["rows"]}
    force = rows["peak finger force"]
    contact = rows["finger contact time"]["arm"]
    apex = rows["apex height"]
    vertical = rows["the same in vertical (lateral laws off)"]
    decay = next(r for r in study.columns["rows"] if r["metric"].startswith("decay"))
    mass, k = study.cartesian_mass, study.params.impedance.translational_stiffness
    ball = study.params.ball.mass
    natural_period = 2 * math.pi * math.sqrt(mass / k)
    # At a given impact speed the finger's force scales with √(reduced mass):
    # a hand of effective mass Λ instead of an infinite one lowers it by this share.
    reduction = 1 - math.sqrt(mass / (ball + mass))
    traj = study.params.trajectory
    stroke_acc = traj.amplitude * (2 * math.pi / traj.period) ** 2
    alone = min(study.stroke, key=lambda s: abs(s["acceleration"] - stroke_acc))
    limit = study.params.robot.hand_acceleration_limit
    followed = [s for s in study.stroke if s["limited_share"] == 0]
    best = max(followed, key=lambda s: s["acceleration"]) if followed else None
    at_limit = min(study.stroke, key=lambda s: abs(s["acceleration"] - limit))
    stroke_text = ("" if best is None else
                   f"Without the ball the arm follows a sine stroke up to {best['acceleration']:g} "
                   f"m/s² with no joint at its torque limit (hand within "
                   f"{1e3 * best['tracking_error']:.1f} mm of its command, largest tilt "
                   f"{1e3 * best['tilt']:.1f} mrad); at {at_limit['acceleration']:g} m/s² (the "
                   f"optimiser assumes {limit:g} m/s²) a joint is at its limit in "
                   f"{100 * at_limit['limited_share']:.0f} % of the ticks and the hand strays "
                   f"{1e3 * at_limit['tracking_error']:.0f} mm. ")
    statuses = study.columns["statuses"]
    return f"""
<h2>8. The full robot: the analysis on the LWR 4</h2>
<p>The same task on three models: the 1-DoF orbit, the 6-DoF ball with the robot as an
ideal velocity source, and the 6-DoF ball on the KUKA LWR 4 (elastic joints, Cartesian
impedance at 1 kHz, the wrist sensor with the hand's own load, the load compensation of
eq. 20–21), the 6-DoF runs all in <code>regulation</code> (the lateral laws are needed on the arm; the
finger middle is at the 1-DoF contact distance); a fourth column is the arm-aware 1-DoF
model's prediction of the arm (below the table). The arm's task is the shipped
<code>sim/robot/lwr_task.toml</code> over the report's parameters: a plain sine of the
paper orbit's period and apex ({study.params.trajectory.amplitude:g} m about
{study.params.trajectory.offset:g} m), which the arm follows, and integral lateral gains.
Verdicts: ideal robot <em>{_esc(statuses['ideal'])}</em>, arm <em>{_esc(statuses['arm'])}</em>
(file <a href="{ROBOT_COLUMNS_TABLE}">{ROBOT_COLUMNS_TABLE}</a>; 6-DoF values are means over
the last five cycles; the decay is that of a 5 mm higher start: the ball's height at the
strobe times kT less the unperturbed run's, its log fitted over six periods, and for the
1-DoF column the same fit on the return map's iterates, which a near-double multiplier
makes slower than ρ over six periods):</p>
{_html_table(columns[0], columns[1], numeric_columns=(2, 3, 4, 5, 6, 7))}
{_arm_aware_text(study)}
<p>Where the arm differs: its apex is {1e3 * (apex['ideal'] - apex['arm']):.1f} mm lower
and its hand does {100 * (1 - rows['hand work per cycle']['arm'] / rows['hand work per cycle']['ideal']):.0f} %
less work per cycle: its hand stays up to {1e3 * study.columns['hand_yield']:.1f} mm from
its commanded height, against {1e3 * alone['height_error']:.2f} mm without the ball on a
sine of {alone['acceleration']:g} m/s² (the strokes' table below): the ball pushes the
compliant hand back in each contact, so the fingers give it less. A perturbation of the height decays on the ideal robot as the return map
predicts ({_fmt(decay['ideal'])} a period in <code>regulation</code>,
{_fmt(vertical['ideal'])} in <code>vertical</code>, against the map's
{_fmt(decay['one_dof'])}); on the arm it decays faster ({_fmt(decay['arm'])}): the hand's yield depends on the
impact, which damps the cycle (not separated here into the shares of the joints and of the
impedance). <strong>Peak finger
force:</strong> the paper reports about 20 N along z (paper Fig. 14); the ideal robot gives
{force['ideal']:.1f} N and the arm {force['arm']:.1f} N. The impedance compliance explains
almost none of the difference: behind the 1500 N/m spring the hand has an effective mass
Λ = {mass:.2f} kg along z (natural period 2π√(Λ/K) = {natural_period:.2f} s against a
{1e3 * contact:.0f} ms contact), so within the contact it is a free mass, not a soft
spring, and a free mass of Λ instead of an infinite one lowers the finger force by at most
{100 * reduction:.0f} % (√ of the reduced mass) at the same impact speed. The rest of the
gap is not explained by the arm model; how many finger beams carry the ball moves the
force far more (section 9).</p>
{_paper_setting_text(study.paper_runs)}
{_posture_text(study, postures)}
<p>The impedance loop linearised at the regulation pose (python-control; file
<a href="{ROBOT_POLES_TABLE}">{ROBOT_POLES_TABLE}</a>): every pole inside the unit circle.</p>
{_html_table(poles[0], poles[1], numeric_columns=(1, 2, 3, 4))}
<p>{stroke_text}The strokes (file <a href="{ROBOT_STROKE_TABLE}">{ROBOT_STROKE_TABLE}</a>):</p>
{_html_table(stroke[0], stroke[1], numeric_columns=tuple(range(0, 8)))}
<p>Each trajectory of the comparison (section 5) commanded to the arm in
<code>regulation</code>, with the arm's lateral gains, from its own 1-DoF orbit (file
<a href="{ROBOT_TRAJECTORIES_TABLE}">{ROBOT_TRAJECTORIES_TABLE}</a>; the hand errors are
against its command, the torque shares against the joints' limits):</p>
{_html_table(trajectories[0], trajectories[1], numeric_columns=tuple(range(1, 11)))}
<p>The arm's <code>regulation</code> disturbed (file
<a href="{ROBOT_ROBUSTNESS_TABLE}">{ROBOT_ROBUSTNESS_TABLE}</a>): a ball key changes the
plant only, the observer keeps its model; the joint stiffness is the controller's and the
load observer's model of it, the plant's unchanged. The outcome: <em>kept</em>,
<em>recovered</em> (the push's lateral error came back within its tolerance and the verdict
is kept), or the verdict's <em>degraded</em>, <em>lost</em> or <em>failed</em>; the reason
names the failing checks, and for the push when the lateral error came back.</p>
{_html_table(robustness[0], robustness[1], numeric_columns=(3, 4, 5))}
"""


def _assumption_section(table, duration: float, setting: str = "on the arm's task",
                        file_name: str = ARM_ASSUMPTIONS_TABLE) -> str:
    """Section 8's table of the arm's assumed values at the ends of their
    ranges (:func:`analysis.arm_assumptions.assumption_sweep`).

    Parameters
    ----------
    table : (header, rows) of :func:`reports.tables.arm_assumption_rows`.
    duration : each run's simulated time [s].
    setting : where the sweep ran, as the text says it (the arm's task, or
        the paper's setting).
    file_name : the table's CSV file.
    """
    header, rows = table
    col = {name: i for i, name in enumerate(header)}
    status, checks, reason = col["status"], col["failed checks"], col["reason"]
    nominal = next((r for r in rows if r[col["end"]] == "nominal"), None)
    ends = [r for r in rows if r[col["end"]] != "nominal"]
    counts = {}
    for r in ends:
        counts[r[status]] = counts.get(r[status], 0) + 1
    summary = ", ".join(f"{n} {s}" for s, n in counts.items()) or "none"
    # An end "moves" when its status or the checks it fails differ from the nominal run's.
    moved = [r for r in ends if nominal is not None
             and (r[status], r[checks]) != (nominal[status], nominal[checks])]
    moved_text = ("; ".join(f"{r[0]} = {_fmt(r[col['value']])}"
                            + ("" if r[1] in ("", "-") else f" {r[1]}")
                            + f" ({r[col['end']]} end): {r[status]}"
                            + (f" ({r[reason]})" if r[reason] else "") for r in moved)
                  or "none: every end keeps the nominal verdict and its failing checks")
    nominal_text = ("" if nominal is None else
                    f"At the defaults the arm's run is <em>{_esc(nominal[status])}</em>"
                    f"{' (' + _esc(nominal[reason]) + ')' if nominal[reason] else ''}. ")
    # Each range's reasoning once, under the table, not on both of its rows.
    why = col["the range's reasoning"]
    shown = ([h for i, h in enumerate(header) if i != why],
             [[v for i, v in enumerate(r) if i != why] for r in rows])
    reasons = "".join(f"<li><code>{_esc(r[0])}</code>: {_esc(r[why])}</li>"
                      for r in ends if r[col["end"]] == "low")
    return f"""
<p>The arm's assumed values (not published for the LWR 4;
<code>analysis.arm_assumptions.ARM_ASSUMPTIONS</code> declares each with the range that its
provenance in the parameter table states, and why) swept one at a time to each end of its range, every other value at
its default, {_esc(setting)} in <code>regulation</code> ({duration:g} s a run; file
<a href="{file_name}">{file_name}</a>). {nominal_text}Verdicts at
the {len(ends)} ends: {_esc(summary)}. Where an end's verdict or its failing checks differ
from the nominal run's: {_esc(moved_text)}.</p>
{_html_table(*shown, numeric_columns=(3, 6, 7, 8))}
<p>Each range and its reasoning:</p>
<ul>{reasons}</ul>
"""


def _finger_section(study, table, file_name: str, default_fingers: int) -> str:
    """Section 9: the finger reading, its evidence and the decision."""
    reference = study.reference_model
    paper = study.paper_peak_force

    def peaks(reading) -> str:
        return ", ".join(f"{_fmt(run.peak_hand_force)} N {_FINGER_LABELS[run.model]}"
                         for run in reading.runs)

    evidence = "; ".join(f"n_f = {r.fingers} (K_H = {r.hand_stiffness:.0f} N/m): {peaks(r)}"
                         for r in study.readings)
    failing = [f"n_f = {r.fingers} {_FINGER_LABELS[run.model]} ({run.status}: {run.reason})"
               for r in study.readings for run in r.runs if not run.dribbles]
    dribbling = ("every reading dribbles on every model" if not failing else
                 "not every run dribbles: " + "; ".join(failing))
    closest = study.closest_to_paper()
    if closest is None:
        decision = (f"No reading dribbles on every model, so the evidence decides nothing; "
                    f"the defaults keep hand.fingers = {default_fingers}.")
    else:
        run = closest.run(reference)
        excess = 100 * (run.peak_hand_force / paper - 1)
        decision = (f"Of the readings that dribble on every model, n_f = {closest.fingers} "
                    f"is nearest the paper's {paper:g} N: {run.peak_hand_force:.1f} N "
                    f"{_FINGER_LABELS[reference]} ({excess:+.0f} %). The defaults use "
                    f"hand.fingers = {default_fingers}"
                    + (", this reading." if default_fingers == closest.fingers else
                       ", not this reading."))
    return f"""
<h2>9. The finger reading: how many beams carry the ball</h2>
<p>The paper uses "three fingers that are mounted along one common plane" (Sec. II), models
them as massless and uses "only their respective spring characteristics"; its contact law
(eq. 11) has one stiffness K(x_B, E, I_y), and footnote 10 gives E = 210000 N/mm²,
I_y = b·h³/12, b = 30 mm and h = 1 mm "for calculating the reflected contact stiffness": the
section of one finger. A ball touches the finger plane at one point, on one finger, and the
controller places it on the middle of the finger (Sec. III). Read as n_f such beams in
parallel, K_H = n_f·3·E·I_y/l³; each reading is run with every other parameter unchanged
(file <a href="{_esc(file_name)}">{_esc(file_name)}</a>; 6-DoF: <code>regulation</code>,
{study.duration:g} s, means over the last five cycles; the arm on its task):</p>
{_html_table(table[0], table[1], numeric_columns=(0, 1, 4, 5, 6, 7))}
<p><strong>Evidence:</strong> the paper's full robot peaks at about {paper:g} N along z
(paper Fig. 14); {_esc(evidence)}; {_esc(dribbling)}. The peak grows as √K_H (a spring met at nearly the
same impact speed: √(K_H·m_B)·v_rel), that is as √n_f: the readings differ far more
than the models do. A low-pass filter on the plotted force could also
bring a three-beam peak down to 20 N, but only with a cut-off near the contact's own
frequency, which would delay the peak by a large part of the contact; the paper filters
the measured wrench for its observer (Sec. III) and says nothing of a filter on its Fig. 14.
<strong>Decision:</strong> {_esc(decision)}</p>
"""


def render_index(nominal, figure_captions, generated: str, preset, comparison=None,
                 simulation=None, closed_loop=None, recovery=None, robot=None,
                 arm_assumptions=None, fingers=None) -> str:
    """The report page.

    Parameters
    ----------
    nominal : :class:`analysis.studies.NominalOrbit`.
    figure_captions : (file name, alt text, caption) of every figure, in order.
    generated : the time stamp shown.
    preset : the :class:`analysis.report_preset.ReportPreset` of the grids;
        one with a description is named with it under the title.
    comparison : (header, rows) of the comparison table, or None.
    simulation : ((header, rows) of the validation, (header, rows) of the
        scenarios), or None.
    closed_loop : ((header, rows) of the noise sweep, of the mismatch cases and
        of the tracking comparison), or None.
    recovery : (header, rows) of the comparison's 6-DoF replays, or None.
    robot : (:class:`analysis.studies.FullRobotStudy`, its five (header, rows)
        tables: columns, poles, strokes, trajectories, disturbances), or None.
    arm_assumptions : list of ((header, rows) of the arm's assumed values at
        the ends of their ranges, each run's simulated time [s], where the
        sweep ran, its file name), one per setting, shown in the full
        robot's section; or None.
    fingers : (:class:`analysis.finger_reading.FingerReadingStudy`, its
        (header, rows) table, the table's file name), or None.
    """
    versions = ", ".join(f"{_esc(k)} {_esc(v)}" for k, v in _versions().items())
    figs = "\n".join(
        f'<figure>\n<img src="{_esc(name)}" alt="{_esc(alt)}">\n'
        f"<figcaption><strong>Figure {i + 1}.</strong> {_esc(caption)}</figcaption>\n</figure>"
        for i, (name, alt, caption) in enumerate(figure_captions))
    metric_table = _html_table(METRIC_HEADER, metric_rows(nominal.orbit), numeric_columns=(1,))
    parameter_table = _html_table(PARAMETER_HEADER, parameter_rows(nominal.params),
                                  numeric_columns=(2,))
    k = nominal.orbit.period_multiple
    recovery_html = "" if recovery is None else f"""<p>The 6-DoF replays start by start (file
<a href="{RECOVERY_TABLE}">{RECOVERY_TABLE}</a>): <em>on task</em>, or the verdict and why
the ball is elsewhere.</p>
{_html_table(recovery[0], recovery[1])}"""
    comparison_html = "" if comparison is None else f"""
<h2>5. Optimal hand trajectories against the sinusoids</h2>
<p>The paper's sinusoid, the plain sinusoid with the same task (period and apex height; the
fair baseline: within the arm's 40 m/s² and as stable), the optimal trajectories of each
objective, their robust variants and the co-designed hands, all computed by the
event-located engine from their trajectory files (file
<a href="{COMPARISON_TABLE}">{COMPARISON_TABLE}</a>, details in
<a href="{COMPARISON_DATA}">{COMPARISON_DATA}</a>, trajectory files in <code>optima/</code>).
W_H: energy injected per cycle. <em>basin</em>: share of perturbed touchdowns (±40 ms in
time, ±1 m/s in speed) that converge to the row's own cycle, each start iterated until it has
converged or provably left (another attractor, no energy left, or far away after 400
periods); the basin curves figure shows the share against the size of the box.
<em>robust</em>: share of parameter samples (ball mass ±20 %, floor stiffness and damping
±30 %, hand stiffness ±30 %) under which the complete orbit search finds a stable orbit on
the task cycle (apex within 1 cm of the task's); <em>worst ρ</em>: over the samples with an
orbit on the task cycle, the largest of their smallest spectral radii. <em>other
attractors</em>: the other stable orbits of period 1, 2 and 4 the complete search finds at
the point. <em>1-DoF
playback</em>: the engine's playback reproduces the optimiser's orbit and monodromy matrix.
<em>6-DoF on task</em>: of seven perturbed starts (5–20 mm, 0.05–0.2 m/s) of the 6-DoF
<code>regulation</code> scenario with the observer in the loop and sensor noise, how many
end on the task cycle (the verdict's apex, apex-spread, period and contact checks). The
robust variant (<code>-robust</code>) shares one hand trajectory of 4 harmonics between the
nominal model and eight parameter corners (K_F, D_F, m, K_H at ±10 %), each with its own
periodic orbit stable within ρ = 0.85 and its apex within 2 cm of the task's, and keeps the
hand decelerating from 50 ms before the hand contact to 50 ms after it.</p>
{_html_table(comparison[0], comparison[1], numeric_columns=tuple(range(1, 9)))}
{recovery_html}
"""
    simulation_html = "" if simulation is None else f"""
<h2>6. The 6-DoF simulation and the validation of the analysis</h2>
<p>The <code>vertical</code> scenario runs the 6-DoF ball (17 states, LuGre friction, the
finger plane) with the robot as an ideal velocity source at 1 kHz, on the hand's axis at the
1-DoF contact distance, lateral control off. Started in the 1-DoF fixed point it must
reproduce that orbit (largest difference over the last cycles, file
<a href="{VALIDATION_TABLE}">{VALIDATION_TABLE}</a>):</p>
{_html_table(simulation[0][0], simulation[0][1], numeric_columns=(2, 3, 4))}
<p>The closed-loop scenarios with the force-only observer in the loop (file
<a href="{SIMULATION_TABLE}">{SIMULATION_TABLE}</a>; metrics over the last five cycles,
errors their maxima; time series in <code>simulations/NAME/timeseries.nc</code>, the tracking
animation in <a href="simulations/tracking/tracking.gif">simulations/tracking/tracking.gif</a>):</p>
{_html_table(simulation[1][0], simulation[1][1], numeric_columns=tuple(range(4, 11)))}
"""
    closed_loop_html = "" if closed_loop is None else f"""
<h2>7. The closed loop: an honest verdict, unknown plants, noise and tracking</h2>
<p>Every run is judged by checks against the <code>verdict.*</code> tolerances (the
parameter table): <em>kept</em> only when the ball stays on the commanded cycle (the 1-DoF
orbit's apex, one apex over the last cycles, the period, one hand and one floor contact a
cycle) and under control (the observer's and the lateral errors); <em>degraded</em> when it is
still dribbled but a check failed (the reason names it and its value); <em>lost</em> or
<em>failed</em> when the run ended early. Sensor noise swept from 0.01 to 10 N on
<code>regulation</code>, both observers: the Kalman-weighted one (the default) and the
paper's sliding-mode observer (file <a href="{NOISE_TABLE}">{NOISE_TABLE}</a>, dataset
<a href="{NOISE_DATA}">{NOISE_DATA}</a>):</p>
{_html_table(closed_loop[0][0], closed_loop[0][1], numeric_columns=(1, 4, 5))}
<p>The observer against a ball and a floor it does not know: the plant differs, the
observer keeps the nominal model (file <a href="{MISMATCH_TABLE}">{MISMATCH_TABLE}</a>):</p>
{_html_table(closed_loop[1][0], closed_loop[1][1], numeric_columns=(1, 5, 6, 7))}
<p>The paper's tracking (paper Fig. 15), the 45° turn and the 7 cm move at once, with the paper's
PID laws alone and with the set-point feed-forward (file
<a href="{TRACKING_TABLE}">{TRACKING_TABLE}</a>; lag: from the set-point to the ball at
50 % of the change, settle time at 98 %, the larger over distance and azimuth; peak error
during the ramp):</p>
{_html_table(closed_loop[2][0], closed_loop[2][1], numeric_columns=(2, 3, 4, 5))}
"""
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{_esc(TITLE)}</title>
<style>{_CSS}</style>
</head>
<body>
<h1>{_esc(TITLE)}</h1>
<p class="meta">Generated {_esc(generated)}{_preset_note(preset)}.<br>
Software: {versions}.</p>

<h2>1. Nominal orbit</h2>
<p>Period-{k} dribbling orbit of the 1-DoF vertical model, a fixed point of the
stroboscopic map at hand phase 0 (t = kT); its stability follows from the
multipliers, the eigenvalues of the map's Jacobian.</p>
{_orbit_section(nominal.orbit)}

<h2>2. Figures</h2>
{figs}

<h2>3. Orbit metrics</h2>
<p>Over one orbit period {k}T (file <a href="{METRICS_TABLE}">{METRICS_TABLE}</a>).</p>
{metric_table}

<h2>4. Parameters</h2>
<p>The resolved parameter set (file <a href="{PARAMETER_TABLE}">{PARAMETER_TABLE}</a>); the
provenance is the comment of the shipped defaults ("paper" = Haddadin et al., IROS 2011;
"assumed" = chosen by this project). The orbit itself is in
<a href="{ORBIT_DATA}">{ORBIT_DATA}</a>.</p>
{parameter_table}
{comparison_html}
{simulation_html}
{closed_loop_html}
{"" if robot is None else _robot_section(*robot)}
{"".join(_assumption_section(*sweep) for sweep in (arm_assumptions or ()))}
{"" if fingers is None else _finger_section(*fingers, nominal.params.hand.fingers)}
</body>
</html>
"""
