"""The report's presets: every grid and setting in which one report differs
from another, as one object passed to the studies of :mod:`analysis.studies`.

:data:`FULL_PRESET` (the default) and :data:`QUICK_PRESET` (coarse grids, for
CI: ``dribble report --quick``) ship; :func:`load_preset` reads a user's own,
a TOML file whose keys change fields of the full preset
(``dribble report --preset FILE``), and names a wrong key or type.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import typing
from dataclasses import dataclass
from pathlib import Path

from analysis.trajectory_measures import BasinSettings, RobustnessSettings
from analysis.stiffness_study import StiffnessStudy
from sim import ParameterError

__all__ = ["FINGER_ROBOTS", "ReportPreset", "FULL_PRESET", "QUICK_PRESET", "REPORT_PRESETS", "load_preset"]

#: The 6-DoF robots a finger reading may run on (``finger_robots``).
FINGER_ROBOTS = ("ideal", "lwr")


@dataclass(frozen=True)
class ReportPreset:
    """Every grid and setting in which one report differs from another.

    The studies take the preset where they need one of its fields;
    :data:`FULL_PRESET` and :data:`QUICK_PRESET` ship, :func:`load_preset`
    reads a user's own. Everything else (the nominal orbit, its metrics, the
    scenarios, the tables) is the same under every preset.
    """

    name: str
    """The preset's name, shown on the report page with its ``description``."""
    description: str
    """What sets it apart from the full report, on the page after its name
    (empty: nothing shown)."""
    region_grid: tuple[int, int]
    """Grid points (x, y) of each region map of :data:`analysis.studies.REGION_MAPS`,
    each >= 2."""
    bifurcation_values: int
    """Values of the bifurcation diagram over the range of
    :data:`analysis.studies.BIFURCATION`, >= 2."""
    stiffness: StiffnessStudy
    """The hand-stiffness study (:func:`analysis.studies.stiffness`)."""
    basin: BasinSettings
    """The comparison's basin grid (:func:`analysis.studies.comparison`)."""
    robustness: RobustnessSettings
    """The comparison's parameter samples (:func:`analysis.studies.comparison`)."""
    noise_levels: tuple[float, ...]
    """σ_F of the noise sweep of :func:`analysis.studies.closed_loop` [N] (the
    torque noise follows, 0.04 m × σ_F)."""
    noise_seeds: tuple[int, ...]
    """Noise seeds of the sweep: its verdict is the worst over them."""
    mismatch_factors: tuple[float, ...]
    """The plant's ball mass or floor damping over the observer's model [-]."""
    stroke_accelerations: tuple[float, ...]
    """Peak accelerations of the sine strokes commanded to the arm without the
    ball (:func:`analysis.studies.full_robot`) [m/s²]."""
    finger_readings: tuple[int, ...]
    """The finger readings of :func:`analysis.finger_reading.finger_reading_study`:
    n_f, the beams of width b in parallel [-], each >= 1."""
    finger_robots: tuple[str, ...]
    """The 6-DoF models each finger reading runs on, of ``ideal`` and ``lwr``
    (empty: the 1-DoF model alone)."""
    finger_duration: float
    """Simulated time of each 6-DoF run of the finger readings [s]."""
    dpi: int
    """Resolution of the report's PNG figures [dots per inch]."""
    assumption_duration: float
    """Simulated time of each run of the arm's assumed values at the ends of
    their ranges (:func:`analysis.arm_assumptions.assumption_sweep`) [s], > 0."""

    def __post_init__(self):
        if len(self.region_grid) != 2 or min(self.region_grid) < 2:
            raise ParameterError("region_grid", f"got {list(self.region_grid)}; allowed: two "
                                                f"integers >= 2 (x and y points)")
        if self.bifurcation_values < 2:
            raise ParameterError("bifurcation_values",
                                 f"got {self.bifurcation_values}; allowed: an integer >= 2")
        if self.dpi < 1:
            raise ParameterError("dpi", f"got {self.dpi}; allowed: an integer >= 1")
        for key in ("noise_levels", "mismatch_factors", "stroke_accelerations"):
            values = getattr(self, key)
            if not values or not all(v > 0 and math.isfinite(v) for v in values):
                raise ParameterError(key, f"got {list(values)}; allowed: one or more "
                                          f"numbers > 0")
        if not self.finger_readings or min(self.finger_readings) < 1:
            raise ParameterError("finger_readings", f"got {list(self.finger_readings)}; "
                                                    f"allowed: one or more integers >= 1")
        unknown = [r for r in self.finger_robots if r not in FINGER_ROBOTS]
        if unknown:
            raise ParameterError("finger_robots", f"got {list(self.finger_robots)}; allowed: "
                                                  f"any of {', '.join(FINGER_ROBOTS)}")
        if not (self.finger_duration > 0 and math.isfinite(self.finger_duration)):
            raise ParameterError("finger_duration",
                                 f"got {self.finger_duration!r}; allowed: a number > 0 [s]")
        if not self.noise_seeds:
            raise ParameterError("noise_seeds", "got []; allowed: one or more integers")
        if not (self.assumption_duration > 0 and math.isfinite(self.assumption_duration)):
            raise ParameterError("assumption_duration",
                                 f"got {self.assumption_duration}; allowed: a number > 0 [s]")

    def with_changes(self, changes: dict, where: str = "") -> "ReportPreset":
        """A copy with some fields changed, from a TOML-like table.

        Parameters
        ----------
        changes : dict
            Field name → new value; a field that is itself settings
            (``stiffness``, ``basin``, ``robustness``) takes a table of its
            own fields. Lists stand for tuples; an integer is accepted for a
            float.
        where : str
            Said after each error message (e.g. the file the table is from).

        Raises
        ------
        sim.ParameterError
            For an unknown key (naming it and listing the allowed ones), a
            value of the wrong type (naming the key and the type allowed) or
            a value out of range.
        """
        return _changed(self, changes, "", where)


#: How a field's type reads in an error message: (one, several).
_TYPE_NAMES = {int: ("an integer", "integers"), float: ("a number", "numbers"),
               str: ("a string", "strings")}


def _type_text(hint) -> str:
    """How a field's type (``int``, ``float``, ``str`` or a tuple of one of
    them) reads in an error message."""
    args = typing.get_args(hint)
    if typing.get_origin(hint) is tuple:
        several = _TYPE_NAMES[args[0]][1]
        return f"a list of {several}" if args[-1] is Ellipsis else \
            f"a list of {len(args)} {several}"
    return _TYPE_NAMES[hint][0]


def _converted(key: str, value, hint, where: str):
    """``value`` of a TOML table as the field's type ``hint``, or ParameterError."""
    wrong = ParameterError(key, f"expected {_type_text(hint)}, got {value!r}{where}")
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is tuple:
        if not isinstance(value, list):
            raise wrong
        kinds = [args[0]] * len(value) if args[-1] is Ellipsis else list(args)
        if len(kinds) != len(value):
            raise wrong
        try:
            return tuple(_converted(key, v, k, where) for v, k in zip(value, kinds))
        except ParameterError:
            raise wrong from None
    if isinstance(value, bool):  # TOML's true/false is no number
        raise wrong
    if hint is float and isinstance(value, (int, float)):
        return float(value)
    if hint in (int, str) and isinstance(value, hint):
        return value
    raise wrong


def _changed(settings, changes, prefix: str, where: str):
    """A copy of the dataclass ``settings`` with the fields of ``changes``
    (:meth:`ReportPreset.with_changes`); ``prefix`` dots the keys of a nested table."""
    hints = typing.get_type_hints(type(settings))
    allowed = [f.name for f in dataclasses.fields(settings)]
    values = {}
    for name, value in changes.items():
        key = prefix + name
        if name not in allowed:
            raise ParameterError(key, f"unknown key{where}; allowed: {', '.join(allowed)}")
        current = getattr(settings, name)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                fields = ", ".join(f.name for f in dataclasses.fields(current))
                raise ParameterError(key, f"expected a table of {fields}, got {value!r}{where}")
            values[name] = _changed(current, value, key + ".", where)
        else:
            values[name] = _converted(key, value, hints[name], where)
    try:
        return dataclasses.replace(settings, **values)
    except ParameterError as exc:
        # A value out of range: the key with its table's prefix.
        raise ParameterError(prefix + exc.key, str(exc)[len(exc.key) + 2:] + where) from None


#: The full report: fine grids, every noise seed, 200 dpi.
FULL_PRESET = ReportPreset(
    name="full", description="",
    region_grid=(40, 32),
    bifurcation_values=60,
    # h from 0.4 mm to 10 mm: K_H from about 1/16 to 1000 times the default hand.
    stiffness=StiffnessStudy(values=(0.4e-3, 0.63e-3, 1.0e-3, 2.0e-3, 4.0e-3, 10.0e-3),
                             n_amplitude=16, n_offset=12, n_period=12),
    basin=BasinSettings(),
    robustness=RobustnessSettings(),
    noise_levels=(0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 5.0, 10.0),
    noise_seeds=(1, 2, 3),
    mismatch_factors=(0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.5, 1.75),
    stroke_accelerations=(10.0, 20.0, 26.0, 30.0, 35.0, 40.0, 45.0, 50.0, 60.0, 77.0),
    # n_f = 1, 2, 3 on both robots for the regulation scenario's 10 s.
    finger_readings=(1, 2, 3), finger_robots=("ideal", "lwr"), finger_duration=10.0,
    dpi=200,
    # The scenario's own 10 s: the verdict judges the last five cycles.
    assumption_duration=10.0,
)
#: The quick report (CI): coarse grids, one noise seed, 100 dpi.
QUICK_PRESET = ReportPreset(
    name="quick", description="coarse grids, reduced figure resolution",
    region_grid=(9, 7),
    bifurcation_values=14,
    # h = 0.4, 1, 10 mm: K_H ≈ 1/16, 1, 1000 times the default hand, on 7×6 grids (about 25 s
    # with two workers).
    stiffness=StiffnessStudy(values=(0.4e-3, 1.0e-3, 10.0e-3), n_amplitude=7, n_offset=6,
                             n_period=6),
    basin=BasinSettings(points=9, max_periods=200, curve_points=5),
    robustness=RobustnessSettings(samples=40),
    noise_levels=(0.01, 0.1, 0.3, 1.0, 10.0),
    noise_seeds=(1,),
    mismatch_factors=(0.8, 1.0, 1.2),
    stroke_accelerations=(10.0, 26.0, 40.0, 77.0),
    # The same three readings: after the full-robot study's compile of the arm's loop
    # each 10 s run takes about a second (the ideal robot's less), so the quick
    # report keeps them whole.
    finger_readings=(1, 2, 3), finger_robots=("ideal", "lwr"), finger_duration=10.0,
    dpi=100,
    # 6 s: the lateral transient of the 4 cm start is over after about 6
    # cycles, and five more are judged; some 1 s of computing a run.
    assumption_duration=6.0,
)
#: The shipped presets by name.
REPORT_PRESETS = {"full": FULL_PRESET, "quick": QUICK_PRESET}


def load_preset(spec) -> ReportPreset:
    """A shipped preset by name, or a TOML file's changes over :data:`FULL_PRESET`.

    The file's top-level keys are the fields of :class:`ReportPreset`; its
    ``[stiffness]``, ``[basin]`` and ``[robustness]`` tables change those
    settings' own fields, e.g.::

        region_grid = [20, 16]
        noise_seeds = [1]

        [basin]
        points = 11

    Without ``name`` and ``description`` the preset is named after the file.

    Parameters
    ----------
    spec : str or os.PathLike
        ``full``, ``quick`` (:data:`REPORT_PRESETS`) or the path of a TOML file.

    Raises
    ------
    sim.ParameterError
        For a file that does not exist or is no TOML, and for an unknown key,
        a wrong type or a value out of range in it (naming the key, and the
        keys or the type allowed).
    """
    if str(spec) in REPORT_PRESETS:
        return REPORT_PRESETS[str(spec)]
    path = Path(spec)
    if not path.is_file():
        raise ParameterError(str(spec), f"no such preset file; allowed: "
                                        f"{', '.join(REPORT_PRESETS)} or a TOML file")
    try:
        table = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(str(path), f"not a TOML file: {exc}") from None
    named = {"name": path.stem, "description": f"the full preset changed by {path.name}"}
    return FULL_PRESET.with_changes({**named, **table}, where=f" (in {path})")
