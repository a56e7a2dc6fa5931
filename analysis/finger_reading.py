"""The finger reading: how many of the hand's cantilevers carry the ball.

The paper (Haddadin et al., IROS 2011, Sec. II) uses "three fingers that are
mounted along one common plane" and, in the model, "only their respective
spring characteristics"; its contact law (eq. 11) has one stiffness
K(x_B, E, I_y), computed (footnote 10) "for calculating the reflected contact
stiffness" from E = 210000 N/mm², I_y = b·h³/12, b = 30 mm and h = 1 mm, the
section of one finger. Read with n_f beams of that section in parallel,

    K_H(l) = n_f · 3·E·I_y / l³,

the hand is 911 N/m (one beam), 1823 N/m (two) or 2734 N/m (three) at
l = 0.12 m. Which reading the paper's numbers support is a question of
evidence: its Fig. 14 shows a peak hand contact force of about
:data:`PAPER_PEAK_FORCE` on the full robot.

:func:`finger_reading_study` runs each reading (``hand.fingers`` = n_f, every
other parameter unchanged) on the three models of :mod:`analysis.full_robot`:

* the 1-DoF model: the dribbling orbit at the parameters
  (:func:`analysis.orbit_search.dribbling_orbit`), its peak finger force,
  hand contact time and spectral radius ρ;
* the 6-DoF ball on the ideal robot (:func:`sim.scenarios.simulate`,
  ``regulation``, the paper's stroke): the verdict, the peak finger force and
  the contact time (means over the last cycles);
* the 6-DoF ball on the LWR 4 (``robot="lwr"``), on the arm's task
  (:func:`sim.robot.lwr.task_parameters`: a sine the arm can follow), started
  on that task's own 1-DoF orbit.

A run that fails is a result with a status and its reason, never an
exception that ends the study.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from analysis.orbit_search import NoOrbitError, dribbling_orbit
from analysis.report_preset import FINGER_ROBOTS, FULL_PRESET, ReportPreset
from analysis.validation import orbit_start, task_apex
from sim.contact import finger_stiffness
from sim.parameters import ParameterError, ParameterSet
from sim.robot.lwr import task_parameters
from sim.scenarios import simulate

__all__ = ["PAPER_PEAK_FORCE", "FINGER_MODELS", "ModelRun", "FingerReading",
           "FingerReadingStudy", "hand_stiffness", "run_reading", "finger_reading_study"]

#: The paper's peak hand contact force on the full robot [N]: "The maximal
#: contact force is ~20 N along the z-axis" (Haddadin et al., IROS 2011,
#: Sec. IV-C, Fig. 14: the flexible-joint robot under Cartesian impedance
#: control, 6-DoF ball, regulation).
PAPER_PEAK_FORCE = 20.0

#: The models each reading runs on: name → what it is (the table's and the
#: figure's labels).
FINGER_MODELS = {"one_dof": "1-DoF model", "ideal": "6-DoF, ideal robot",
                 "lwr": "6-DoF, LWR 4 (arm's task)"}

#: The 1-DoF orbit status of a dribbling cycle that attracts (:data:`analysis.fixed_points.STATUSES`).
_STABLE = "stable"
#: The statuses of a reading that dribbles: a stable 1-DoF orbit; a 6-DoF run
#: that kept the ball to the end, with every check passed (``kept``) or one
#: failed (``degraded``, e.g. the observer's 1 cm; :mod:`sim.verdict`).
_DRIBBLING = (_STABLE, "kept", "degraded")


@dataclass(frozen=True)
class ModelRun:
    """One reading on one model: its verdict and the contact it gives."""

    model: str
    """The model, a key of :data:`FINGER_MODELS`."""
    status: str
    """The 1-DoF orbit's status (:data:`analysis.fixed_points.STATUSES`), the
    6-DoF run's verdict (``kept``, ``degraded``, ``lost``, ``failed``;
    :mod:`sim.verdict`; the orbit's status when there was none to start
    on), or ``error`` when the run raised."""
    reason: str | None
    """Why there is no orbit, which checks failed or what the error was
    (None when it dribbled)."""
    peak_hand_force: float
    """max |F_H|, the peak finger force on the ball [N] (6-DoF: the mean over
    the last cycles); NaN without a cycle."""
    hand_contact_time: float
    """t_H, the finger contact time per cycle [s]; NaN without a cycle."""
    spectral_radius: float = math.nan
    """ρ, the largest multiplier modulus of the 1-DoF orbit [-] (NaN on the
    6-DoF models, and without an orbit)."""

    @property
    def dribbles(self) -> bool:
        """Whether the model dribbles: a stable 1-DoF orbit, a 6-DoF run that
        kept the ball to the end (verdict ``kept`` or ``degraded``)."""
        return self.status in _DRIBBLING


@dataclass(frozen=True)
class FingerReading:
    """One reading, n_f beams of width b, on every model of the study."""

    fingers: int
    """n_f, the beams in parallel [-] (``hand.fingers``)."""
    hand_stiffness: float
    """K_H at the 1-DoF contact distance l, n_f·3·E·I_y/l³ [N/m]."""
    runs: tuple[ModelRun, ...]
    """The runs, in the order of :data:`FINGER_MODELS` (those the preset asked for)."""

    def run(self, model: str) -> ModelRun | None:
        """The run on one model, or None when it was not run.

        Parameters
        ----------
        model : str
            A key of :data:`FINGER_MODELS`.
        """
        return next((r for r in self.runs if r.model == model), None)

    @property
    def dribbles(self) -> bool:
        """Whether every model that ran dribbles (:attr:`ModelRun.dribbles`)."""
        return all(r.dribbles for r in self.runs)


@dataclass(frozen=True)
class FingerReadingStudy:
    """The readings side by side, with the paper's peak force."""

    readings: tuple[FingerReading, ...]
    """The readings, in the preset's order."""
    duration: float
    """Simulated time of each 6-DoF run [s]."""
    paper_peak_force: float = PAPER_PEAK_FORCE
    """The paper's peak hand contact force on the full robot [N] (Fig. 14)."""

    @property
    def models(self) -> tuple[str, ...]:
        """The models that ran, in the order of :data:`FINGER_MODELS`."""
        ran = {r.model for reading in self.readings for r in reading.runs}
        return tuple(m for m in FINGER_MODELS if m in ran)

    @property
    def reference_model(self) -> str | None:
        """The model compared with the paper's full robot: the arm if it ran,
        else the ideal robot, else the 1-DoF model (None without runs)."""
        return next((m for m in ("lwr", "ideal", "one_dof") if m in self.models), None)

    def closest_to_paper(self) -> FingerReading | None:
        """Of the readings that dribble on every model, the one whose peak
        finger force on :attr:`reference_model` is nearest the paper's; None
        when no reading dribbles everywhere."""
        model = self.reference_model
        candidates = [r for r in self.readings if r.dribbles and model is not None]
        if not candidates:
            return None
        return min(candidates, key=lambda r: abs(r.run(model).peak_hand_force
                                                 - self.paper_peak_force))

    def table(self) -> tuple[tuple[str, ...], list[tuple]]:
        """The study as one table: a row per reading and model.

        Returns
        -------
        (header, rows)
            Columns: n_f [-], K_H [N/m], model, status, peak finger force [N],
            its ratio to the paper's 20 N [-], contact time [s], ρ [-], reason.
        """
        header = ("fingers n_f [-]", "K_H [N/m]", "model", "status", "peak finger force [N]",
                  "peak / paper's 20 N [-]", "finger contact time [s]", "rho [-]", "reason")
        rows = [(reading.fingers, reading.hand_stiffness, FINGER_MODELS[run.model], run.status,
                 run.peak_hand_force, run.peak_hand_force / self.paper_peak_force,
                 run.hand_contact_time, run.spectral_radius, run.reason or "")
                for reading in self.readings for run in reading.runs]
        return header, rows


def hand_stiffness(params: ParameterSet) -> float:
    """K_H = n_f·3·E·I_y/l³ of the parameters' hand at its contact distance l [N/m].

    Parameters
    ----------
    params : ParameterSet
        Supplies n_f, E [Pa], b [m], h [m] and l [m] (``hand.*``).
    """
    h = params.hand
    return float(finger_stiffness(h.fingers, h.youngs_modulus, h.finger_width,
                                  h.finger_thickness, h.contact_distance))


def _one_dof(params: ParameterSet) -> ModelRun:
    """The reading's 1-DoF orbit as a :class:`ModelRun`."""
    try:
        orbit = dribbling_orbit(params)
    except NoOrbitError as exc:
        return ModelRun("one_dof", exc.orbit.status, exc.orbit.reason, math.nan, math.nan)
    m = orbit.metrics
    return ModelRun("one_dof", orbit.status, None if orbit.status == _STABLE else
                    f"the orbit is {orbit.status}", float(m.peak_hand_force),
                    float(m.hand_contact_time), float(orbit.spectral_radius))


def _six_dof(params: ParameterSet, robot: str, duration: float) -> ModelRun:
    """``regulation`` on a robot from the parameters' 1-DoF orbit, as a :class:`ModelRun`."""
    try:
        orbit = dribbling_orbit(params)
    except NoOrbitError as exc:
        return ModelRun(robot, exc.orbit.status, f"no 1-DoF orbit to start on: "
                                                 f"{exc.orbit.reason}", math.nan, math.nan)
    try:
        run = simulate(params, "regulation", orbit_start(params, orbit), robot=robot,
                       duration=duration, progress=False, task_apex=task_apex(params, orbit))
        metrics = run.metrics()
    # Any failure of one run (a build or an integration error) is that run's
    # result, so the other readings still run.
    except Exception as exc:  # noqa: BLE001
        return ModelRun(robot, "error", f"{type(exc).__name__}: {exc}", math.nan, math.nan)
    peak, contact = metrics.get("peak_hand_force"), metrics.get("hand_contact_time")
    return ModelRun(robot, run.status, run.reason,
                    math.nan if peak is None else float(peak),
                    math.nan if contact is None else float(contact))


def run_reading(params: ParameterSet, fingers: int, robots=("ideal", "lwr"),
                   duration: float = 10.0) -> FingerReading:
    """One reading, ``hand.fingers`` = n_f, on the 1-DoF model and the robots.

    Parameters
    ----------
    params : ParameterSet
        The parameter set (the report's; every key but ``hand.fingers`` is kept).
    fingers : int
        n_f, the beams in parallel [-], >= 1.
    robots : sequence of str
        The 6-DoF models to run, of ``"ideal"`` (on ``params``) and ``"lwr"``
        (on the arm's task, :func:`sim.robot.lwr.task_parameters`).
    duration : float
        Simulated time of each 6-DoF run [s].

    Returns
    -------
    FingerReading

    Raises
    ------
    sim.ParameterError
        For ``fingers`` < 1 (``hand.fingers``) or a robot not allowed.
    """
    unknown = [r for r in robots if r not in FINGER_ROBOTS]
    if unknown:
        raise ParameterError("robots", f"got {unknown}; allowed: ideal, lwr")
    reading = params.replace(**{"hand.fingers": fingers})
    runs = [_one_dof(reading)]
    for robot in ("ideal", "lwr"):
        if robot in robots:
            on = task_parameters(reading) if robot == "lwr" else reading
            runs.append(_six_dof(on, robot, duration))
    return FingerReading(int(fingers), hand_stiffness(reading), tuple(runs))


def finger_reading_study(params: ParameterSet,
                         preset: ReportPreset = FULL_PRESET) -> FingerReadingStudy:
    """Every reading of the preset on every model it names (:func:`run_reading`).

    Parameters
    ----------
    params : ParameterSet
        The report's parameter set.
    preset : ReportPreset, optional
        Its ``finger_readings`` (the n_f values), ``finger_robots`` (the 6-DoF
        models) and ``finger_duration`` (each 6-DoF run's simulated time [s]).

    Returns
    -------
    FingerReadingStudy
    """
    readings = tuple(run_reading(params, n, preset.finger_robots, preset.finger_duration)
                     for n in preset.finger_readings)
    return FingerReadingStudy(readings, preset.finger_duration)
