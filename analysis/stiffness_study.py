"""The hand-stiffness study: stable regions and contact metrics against K_H.

How does the compliance of the fingers shape the dribbling cycle? The study
sweeps one parameter that enters the cantilever hand stiffness (by default the
finger thickness h, docs/parameters.rst),

    K_H = n_f · 3·E·I_y / l³,    I_y = b·h³/12,

from a very compliant hand to an almost rigid one, and at every value computes

* the region map over amplitude and offset, (A, z_0), at the base period T;
* the region map over amplitude and period, (A, T), at the base offset z_0;
* the stable area fraction of each map (stable grid points / all points);
* the best orbit (smallest spectral radius) at the nominal point, the base
  parameters' own (A, z_0, T): its status, spectral radius ρ, hand and floor
  contact times t_H, t_F, peak hand force max|F_H|, peak hand power
  max|F_H·dz_H/dt| and hand work W_H.

The maps come from :func:`analysis.sweep.sweep_in_memory`, the nominal orbit
from :func:`analysis.orbit_search.best_orbit` (the complete search
of :mod:`analysis.orbit_search`), cross-checked by Newton's method started
from the orbits of the map points around the nominal point (an orbit outside
the search box may still be found that way), and the best of all is
reported. The result is one
:class:`xarray.Dataset` with a ``stiffness`` dimension (layout in
:func:`run_stiffness_study`). Every status is an integer code into
:data:`analysis.fixed_points.STATUSES`; quantities of an orbit are NaN only
where there is no orbit, and the status (and, at the nominal point, the
reason) says why.

A massless spring contact of the ball on a fixed hand lasts half a period of
the ball on the spring, π·sqrt(m_B/K_H): the stiffer the hand, the shorter the
contact and the larger the force for the same momentum exchange. The dataset
carries that reference as ``spring_half_period``.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import json
import math
import time
from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from analysis.fixed_points import STATUSES, FixedPointSolver, Orbit
from analysis.orbit_search import best_orbit
from analysis.regions import Axis, RegionSpec
from analysis.sweep import sweep_in_memory
from sim.contact import finger_thickness
from sim.parameters import ParameterSet, field_metadata

__all__ = ["STIFFNESS_KEYS", "MAPS", "NOMINAL_METRICS", "StiffnessStudy", "run_stiffness_study",
           "thickness_for_stiffness"]

#: Parameters that change K_H without changing anything else of the 1-DoF model.
STIFFNESS_KEYS = ("hand.finger_thickness", "hand.finger_width", "hand.youngs_modulus",
                  "hand.contact_distance", "hand.fingers")

#: The two region maps: prefix -> (x key, y key, y dimension name).
MAPS = {
    "az": ("trajectory.amplitude", "trajectory.offset", "offset"),
    "at": ("trajectory.amplitude", "trajectory.period", "period"),
}

#: Orbit metrics reported at the nominal point (names of :class:`analysis.metrics.OrbitMetrics`).
NOMINAL_METRICS = ("hand_contact_time", "peak_hand_force", "peak_hand_power",
                   "floor_contact_time", "hand_work", "apex_height")

_METRIC_ATTRS = {
    "hand_contact_time": ("s", "t_H", "hand contact time per period"),
    "peak_hand_force": ("N", "max|F_H|", "peak hand (finger) force"),
    "peak_hand_power": ("W", "max|F_H dz_H/dt|", "peak hand power"),
    "floor_contact_time": ("s", "t_F", "floor contact time per period"),
    "hand_work": ("J", "W_H", "work done by the hand on the ball per period"),
    "apex_height": ("m", "z_apex", "apex height of the ball centre"),
}

#: Quantities of the best orbit stored per map point: (name, unit, symbol, description).
_MAP_QUANTITIES = (("spectral_radius", "1", "rho", "spectral radius"),
                   ("hand_contact_time", "s", "t_H", "hand contact time"),
                   ("peak_hand_force", "N", "max|F_H|", "peak hand force"))

_STATUS_CODE = {s: k for k, s in enumerate(STATUSES)}
_FLAGS = {"flag_values": np.arange(len(STATUSES), dtype=np.int8),
          "flag_meanings": " ".join(s.replace("-", "_") for s in STATUSES)}


def thickness_for_stiffness(params: ParameterSet, stiffness: float) -> float:
    """Finger thickness that gives a hand stiffness, the other hand values fixed.

    Inverts K_H = n_f·3·E·b·h³/(12·l³) for h (:func:`sim.contact.finger_thickness`).

    Parameters
    ----------
    params : ParameterSet
        Supplies n_f, E [Pa], b [m] and l [m].
    stiffness : float
        Wanted hand stiffness K_H [N/m], > 0.

    Returns
    -------
    float
        Finger thickness h [m].
    """
    if not stiffness > 0:
        raise ValueError(f"stiffness: got {stiffness!r}; allowed: > 0 N/m")
    hand = params.hand
    return finger_thickness(hand.fingers, hand.youngs_modulus, hand.finger_width,
                            hand.contact_distance, stiffness)


# Finger thicknesses h [m] of the full study: K_H / K_H(1 mm) = (h / 1 mm)³ is about
# 1/50, 1/16, 1/4, 1, 4, 16, 64, 250 and 1000 (0.27 mm: very compliant,
# 10 mm: nearly rigid next to the floor's K_F = 2·10⁴ N/m ... 9.1·10⁵ N/m with one beam).
_FULL_THICKNESS = (0.27e-3, 0.40e-3, 0.63e-3, 1.0e-3, 1.6e-3, 2.5e-3, 4.0e-3, 6.3e-3, 10.0e-3)


@dataclass(frozen=True)
class StiffnessStudy:
    """Settings of the hand-stiffness study.

    Attributes
    ----------
    key : str
        Dotted parameter key swept to change K_H, one of :data:`STIFFNESS_KEYS`
        (default ``hand.finger_thickness``, h [m]).
    values : tuple of float
        Values of ``key`` in its SI unit ([m] for h, b and l, [Pa] for E,
        [-] for n_f). The default thicknesses 0.27 mm to 10 mm give
        K_H ≈ 18 N/m to 9.1·10⁵ N/m, about 50× softer to 1000× stiffer than
        the default hand (one beam, h = 1 mm, K_H ≈ 911 N/m).
    amplitude : (float, float)
        Range of the amplitude A [m] (x axis of both maps).
    offset : (float, float)
        Range of the offset z_0 [m] (y axis of the (A, z_0) map).
    period : (float, float)
        Range of the period T [s] (y axis of the (A, T) map).
    n_amplitude, n_offset, n_period : int
        Grid points along A, z_0 and T (each >= 2).

    Notes
    -----
    Every grid point must be a valid parameter set: the lowest finger-plane
    height, z_0 − A/4 for the ``paper`` trajectory (z_0 − A for ``sine``),
    must stay above a ball lying on the floor, 2·r_B = 0.15 m by default. The
    default ranges satisfy this with margin (lowest: 0.30 − 0.35/4 = 0.2125 m
    in the (A, z_0) map, 0.45 − 0.35/4 = 0.3625 m in the (A, T) map at the
    default z_0); :meth:`validate` checks it for given base parameters.

    The report's settings are those of its preset
    (:attr:`analysis.report_preset.ReportPreset.stiffness`).
    """

    key: str = "hand.finger_thickness"
    values: tuple[float, ...] = _FULL_THICKNESS
    amplitude: tuple[float, float] = (0.05, 0.35)
    offset: tuple[float, float] = (0.30, 0.70)
    period: tuple[float, float] = (0.25, 0.60)
    n_amplitude: int = 31
    n_offset: int = 21
    n_period: int = 21

    # --- grids ----------------------------------------------------------------

    def axis(self, key: str) -> Axis:
        """The grid axis of one trajectory parameter.

        Parameters
        ----------
        key : {"trajectory.amplitude", "trajectory.offset", "trajectory.period"}
            A [m], z_0 [m] or T [s].

        Returns
        -------
        analysis.regions.Axis
            ``n_<name>`` values from the range ``<name>`` of the settings.
        """
        name = key.split(".")[-1]
        (lo, hi), n = getattr(self, name), getattr(self, f"n_{name}")
        return Axis.parse(f"{key}={float(lo)!r}:{float(hi)!r}:{int(n)}", f"--{name}")

    def region_spec(self, params: ParameterSet, map: str) -> RegionSpec:
        """The region sweep of one map.

        Parameters
        ----------
        params : ParameterSet
            Parameters of the sweep (one stiffness value).
        map : {"az", "at"}
            ``"az"``: A [m] (x) against z_0 [m] (y) at the parameters' T;
            ``"at"``: A [m] (x) against T [s] (y) at the parameters' z_0.

        Returns
        -------
        analysis.regions.RegionSpec
        """
        if map not in MAPS:
            raise ValueError(f"map: got {map!r}; allowed: {', '.join(MAPS)}")
        x_key, y_key, _ = MAPS[map]
        return RegionSpec(params, self.axis(x_key), self.axis(y_key))

    def point_params(self, params: ParameterSet, i: int) -> ParameterSet:
        """Base parameters with the i-th stiffness value.

        Parameters
        ----------
        params : ParameterSet
            Base parameters.
        i : int
            Index into :attr:`values`.

        Returns
        -------
        ParameterSet
            A validated copy with ``key`` set to ``values[i]`` (rounded for
            the integer ``hand.fingers``).
        """
        value = self.values[i]
        if field_metadata(self.key)["kind"] is int:
            value = int(round(value))
        return params.replace(**{self.key: value})

    def validate(self, params: ParameterSet) -> None:
        """Check the settings against base parameters before any solve.

        Parameters
        ----------
        params : ParameterSet
            The base parameters of the study; every stiffness value and every
            grid point of both maps is checked on them.

        Raises
        ------
        ValueError
            For a key that does not set K_H, or no / repeated values.
        sim.ParameterError
            For a stiffness value that is not a valid parameter.
        analysis.regions.GridError
            For a grid point that is not a valid parameter set (e.g. a hand
            driven into the ball lying on the floor).
        """
        if self.key not in STIFFNESS_KEYS:
            raise ValueError(f"key: got {self.key!r}; allowed: {', '.join(STIFFNESS_KEYS)}")
        if len(self.values) < 1:
            raise ValueError("values: at least one value is needed")
        if len(set(self.values)) != len(self.values):
            raise ValueError(f"values: repeated values in {self.values!r}")
        for i in range(len(self.values)):
            self.point_params(params, i)
        for m in MAPS:
            self.region_spec(params, m).validate()

    def to_json(self) -> dict:
        """The settings as a JSON-serialisable dictionary."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


# --- tasks (top level, so that worker processes can run them) -----------------------


def _map_task(params_tree: dict, x_text: str, y_text: str) -> xr.Dataset:
    spec = RegionSpec(ParameterSet.from_dict(params_tree), Axis.parse(x_text, "--x"),
                      Axis.parse(y_text, "--y"))
    return sweep_in_memory(spec)


def _map_guesses(ds: xr.Dataset, x: float, y: float) -> list[np.ndarray]:
    """Strobe states of every orbit at the (up to 4) grid points around (x, y)."""
    if ds.attrs.get("section") != "strobe":
        return []
    guesses = []
    near = lambda c, v: sorted({int(np.clip(np.searchsorted(c, v) - d, 0, c.size - 1))  # noqa: E731
                                for d in (0, 1)})
    for j in near(ds["y"].values, y):
        for i in near(ds["x"].values, x):
            for k in np.flatnonzero(ds["orbit_status"].values[j, i] >= 0):
                guesses.append(np.array(ds["state"].values[j, i, k], dtype=float))
    return guesses


def _nominal_task(params_tree: dict, guesses: list) -> dict:
    """Best orbit at one nominal point: the complete search of ``solve()``, plus
    Newton from the orbits of the neighbouring map points (continuation may
    reach an orbit outside the search box)."""
    solver = FixedPointSolver(ParameterSet.from_dict(params_tree))
    cold: Orbit = best_orbit(solver)
    candidates = []
    for guess in guesses:
        found = solver.refine(np.asarray(guess, dtype=float))
        if found.is_orbit:
            candidates.append((found, "continued from the neighbouring map points"))
    # The same orbit found both ways differs in ρ by Newton's tolerance only:
    # another one replaces the cold search's only if it is clearly better.
    orbit, found_by = cold, "complete search" if cold.is_orbit else ""
    for candidate in candidates:
        if not orbit.is_orbit or candidate[0].spectral_radius < orbit.spectral_radius - 1e-6:
            orbit, found_by = candidate
    out = {"status": orbit.status, "reason": orbit.reason or "", "found_by": found_by,
           "spectral_radius": math.nan, **{m: math.nan for m in NOMINAL_METRICS}}
    if orbit.is_orbit:
        out["spectral_radius"] = orbit.spectral_radius
        metrics = orbit.metrics.to_dict()
        for m in NOMINAL_METRICS:
            out[m] = float(metrics[m])
    return out


def _run_tasks(tasks, pool) -> list:
    if pool is None:
        return [f(*args) for f, args in tasks]
    futures = [pool.submit(f, *args) for f, args in tasks]
    return [f.result() for f in futures]


def run_stiffness_study(params: ParameterSet, study: StiffnessStudy | None = None,
                        workers: int = 1) -> xr.Dataset:
    """Run the hand-stiffness study.

    Parameters
    ----------
    params : ParameterSet
        Base parameters; their amplitude A [m], offset z_0 [m] and period T [s]
        are the nominal point, and z_0 resp. T are held fixed in the (A, T)
        resp. (A, z_0) map.
    study : StiffnessStudy, optional
        Settings (default: the full study, ``StiffnessStudy()``).
    workers : int, optional
        Local processes; the 2·n_s maps and n_s nominal solves are independent
        tasks, and the result does not depend on how they are distributed.

    Returns
    -------
    xarray.Dataset
        Dimensions ``stiffness`` (n_s), ``amplitude``, ``offset``, ``period``.
        Coordinates: ``stiffness`` (the swept parameter's values, its unit in
        ``units``), ``amplitude`` A [m], ``offset`` z_0 [m], ``period`` T [s].
        Variables:

        * ``hand_stiffness(stiffness)``: K_H [N/m];
        * ``spring_half_period(stiffness)``: π·sqrt(m_B/K_H) [s];
        * ``az_status(stiffness, offset, amplitude)``,
          ``at_status(stiffness, period, amplitude)``: status code of the best
          orbit (:data:`analysis.fixed_points.STATUSES`);
        * ``az_spectral_radius``, ``at_spectral_radius`` (same dims): ρ of the
          best orbit [-], NaN where there is no orbit;
        * ``az_hand_contact_time``, ``at_hand_contact_time`` [s] and
          ``az_peak_hand_force``, ``at_peak_hand_force`` [N] of the best
          orbit, NaN where there is no orbit;
        * ``az_stable_fraction(stiffness)``, ``at_stable_fraction``: stable
          grid points / grid points, in [0, 1];
        * ``nominal_status(stiffness)`` (code), ``nominal_reason`` (why there
          is no orbit, else empty), ``nominal_found_by`` (``"complete search"``
          or ``"continued from the neighbouring map points"``, empty without
          an orbit), ``nominal_spectral_radius`` [-] and the
          best orbit's ``nominal_hand_contact_time`` [s],
          ``nominal_peak_hand_force`` [N], ``nominal_peak_hand_power`` [W],
          ``nominal_floor_contact_time`` [s], ``nominal_hand_work`` [J],
          ``nominal_apex_height`` [m] (NaN only without an orbit).

        Attributes: the swept key, the base parameters and the study settings
        (JSON), the nominal A, z_0, T, the base K_H, the status names and the
        run time in seconds.
    """
    study = study or StiffnessStudy()
    study.validate(params)
    start = time.perf_counter()
    n_s = len(study.values)
    point_params = [study.point_params(params, i) for i in range(n_s)]
    trees = [p.to_dict() for p in point_params]
    axes = {m: (study.axis(MAPS[m][0]).to_text(), study.axis(MAPS[m][1]).to_text()) for m in MAPS}

    map_tasks = [(_map_task, (trees[i], *axes[m])) for i in range(n_s) for m in MAPS]
    nominal_point = {"az": (params.trajectory.amplitude, params.trajectory.offset),
                     "at": (params.trajectory.amplitude, params.trajectory.period)}
    pool_context = cf.ProcessPoolExecutor(max_workers=workers) if workers > 1 \
        else contextlib.nullcontext()
    with pool_context as pool:
        results = _run_tasks(map_tasks, pool)
        maps = {(i, m): results[len(MAPS) * i + k] for i in range(n_s) for k, m in enumerate(MAPS)}
        guesses = [[g for m in MAPS for g in _map_guesses(maps[(i, m)], *nominal_point[m])]
                   for i in range(n_s)]
        nominal = _run_tasks([(_nominal_task, (trees[i], guesses[i])) for i in range(n_s)], pool)

    a_ax = study.axis("trajectory.amplitude")
    data_vars: dict = {}
    for m, (_, _, y_dim) in MAPS.items():
        dims = ("stiffness", y_dim, "amplitude")
        stacked = [maps[(i, m)] for i in range(n_s)]
        status = np.stack([d["status"].values for d in stacked]).astype(np.int8)
        best = {q[0]: np.stack([d[q[0]].isel(orbit=0).values for d in stacked])
                for q in _MAP_QUANTITIES}
        is_orbit = status < _STATUS_CODE["no-orbit"]
        for name, values in best.items():
            # Quantities only where there is an orbit, and always there.
            if not np.all(np.isfinite(values[is_orbit])):
                raise RuntimeError(f"{m} map: non-finite {name} of an orbit")
            values[~is_orbit] = np.nan
        title = "(A, z_0)" if m == "az" else "(A, T)"
        data_vars[f"{m}_status"] = (dims, status, {
            **_FLAGS, "long_name": f"classification of the best orbit, {title} map"})
        for name, unit, symbol, what in _MAP_QUANTITIES:
            data_vars[f"{m}_{name}"] = (dims, best[name], {
                "units": unit, "symbol": symbol, "long_name": f"{what} of the best orbit, {title} map"})
        fraction = np.mean(status == _STATUS_CODE["stable"], axis=(1, 2))
        data_vars[f"{m}_stable_fraction"] = (("stiffness",), fraction, {
            "units": "1", "long_name": f"stable grid points / grid points, {title} map"})

    k_h = np.array([p.hand.stiffness for p in point_params])
    masses = np.array([p.ball.mass for p in point_params])
    data_vars["hand_stiffness"] = (("stiffness",), k_h, {
        "units": "N/m", "symbol": "K_H", "long_name": "hand stiffness n_f*3*E*b*h^3/(12*l^3)"})
    data_vars["spring_half_period"] = (("stiffness",), np.pi * np.sqrt(masses / k_h), {
        "units": "s", "long_name": "pi*sqrt(m_B/K_H), contact time of the ball on a fixed spring hand"})
    data_vars["nominal_status"] = (("stiffness",), np.array(
        [_STATUS_CODE[r["status"]] for r in nominal], dtype=np.int8), {
        **_FLAGS, "long_name": "classification of the best orbit at the nominal point"})
    data_vars["nominal_reason"] = (("stiffness",), np.array([r["reason"] for r in nominal], dtype=str),
                                   {"long_name": "why there is no orbit at the nominal point"})
    data_vars["nominal_found_by"] = (("stiffness",), np.array([r["found_by"] for r in nominal],
                                                               dtype=str),
                                     {"long_name": "how the nominal orbit was found"})
    data_vars["nominal_spectral_radius"] = (("stiffness",), np.array(
        [r["spectral_radius"] for r in nominal]), {
        "units": "1", "symbol": "rho", "long_name": "spectral radius of the best orbit at the nominal point"})
    for name in NOMINAL_METRICS:
        unit, symbol, long_name = _METRIC_ATTRS[name]
        data_vars[f"nominal_{name}"] = (("stiffness",), np.array([r[name] for r in nominal]), {
            "units": unit, "symbol": symbol, "long_name": f"{long_name}, best orbit at the nominal point"})

    meta = field_metadata(study.key)
    axis_attrs = lambda key: {"parameter": key, "units": field_metadata(key)["unit"],  # noqa: E731
                              "symbol": field_metadata(key)["symbol"]}
    ds = xr.Dataset(
        data_vars,
        coords={
            "stiffness": ("stiffness", np.asarray(study.values, dtype=float),
                          {"parameter": study.key, "units": meta["unit"], "symbol": meta["symbol"],
                           "long_name": f"swept parameter {study.key}"}),
            "amplitude": ("amplitude", a_ax.values, axis_attrs("trajectory.amplitude")),
            "offset": ("offset", study.axis("trajectory.offset").values,
                       axis_attrs("trajectory.offset")),
            "period": ("period", study.axis("trajectory.period").values,
                       axis_attrs("trajectory.period")),
        },
        attrs={
            "title": "elastic-dribbling hand-stiffness study",
            "stiffness_key": study.key,
            "nominal_amplitude": params.trajectory.amplitude,
            "nominal_offset": params.trajectory.offset,
            "nominal_period": params.trajectory.period,
            "base_hand_stiffness": params.hand.stiffness,
            "status_names": json.dumps(list(STATUSES)),
            "params": json.dumps(params.to_dict()),
            "study": json.dumps(study.to_json()),
            "conventions": "status codes index status_names; NaN quantities only where there is "
                           "no orbit (status no-orbit or failed)",
        },
    )
    ds.attrs["seconds"] = time.perf_counter() - start
    return ds
