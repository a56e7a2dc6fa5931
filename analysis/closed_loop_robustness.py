"""How far the closed loop forgives: the verdict of 6-DoF runs against the
sensor noise, against a plant that differs from the observer's model, and
the tracking of a moving set-point with and without the feed-forward.

Every run is a :func:`sim.scenarios.simulate` started on the plant's own
1-DoF orbit and judged by :mod:`sim.verdict`. The sweeps return xarray
Datasets (``status`` and the errors over the swept values), so that a user
can plot, save or compare them like the region maps.

================================  ==========================================
:func:`noise_sweep`               verdict and errors against σ_F (and σ_M
                                  in proportion), per observer method and
                                  noise seed
:func:`mismatch_sweep`            verdict and errors against the factor by
                                  which the plant's ball mass or floor
                                  damping differs from the observer's model
:func:`mismatch_cases`            named cases (the ball 20 % heavier, the
                                  floor damping ±30 %, the restitution off)
:func:`tracking_comparison`       the paper's tracking with the PID laws
                                  alone and with the feed-forward, per ramp
================================  ==========================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from analysis.fixed_points import FixedPointSolver, Orbit
from analysis.orbit_search import NoOrbitError, best_orbit, dribbling_orbit, floor_restitution
from analysis.validation import orbit_start, task_apex
from controllers.observer import OBSERVER_METHODS
from sim.parameters import ParameterError, ParameterSet
from sim.scenarios import SimulationResult, simulate
from sim.verdict import STATUS_ORDER, severity, tracking_metrics

__all__ = ["MODEL_SCALE_KEYS", "MismatchCase", "TrackingRun", "noise_sweep", "mismatch_sweep",
           "mismatched_plant",
           "mismatch_cases", "tracking_comparison", "touchdown_restitution"]

#: Plant key → the observer's key that keeps the observer on the nominal
#: value when the plant's changes (its model is the plant's times the scale).
MODEL_SCALE_KEYS = {"ball.mass": "observer.model_mass_scale",
                    "floor.stiffness": "observer.model_floor_stiffness_scale",
                    "floor.damping": "observer.model_floor_damping_scale"}
#: σ_M/σ_F of the default sensor [m]: the torque noise follows the force
#: noise in the sweep.
_TORQUE_PER_FORCE = 0.04


def touchdown_restitution(params: ParameterSet, orbit: Orbit | None = None) -> float:
    """The floor's coefficient of restitution at the touchdown speed of a ball
    falling from the apex of the 1-DoF orbit, √(2g(z_apex − r)), from the
    engine's floor contact (:func:`analysis.orbit_search.floor_restitution`).

    Parameters
    ----------
    params : ParameterSet
        The floor's K_F and D_F, g and r; the apex of its 1-DoF orbit (the
        offset z_0 + A if there is none).
    orbit : Orbit, optional
        That orbit, if already solved.
    """
    solver = FixedPointSolver(params)
    orbit = orbit if orbit is not None else best_orbit(solver)
    apex = orbit.metrics.apex_height if orbit.is_orbit and orbit.metrics is not None else \
        params.trajectory.offset + params.trajectory.amplitude
    speed = math.sqrt(2 * params.gravity * max(apex - params.ball.radius, 1e-6))
    return float(floor_restitution(solver, [speed])[0])


def _run(params: ParameterSet, scenario: str, orbit: Orbit | None = None,
         **kwargs) -> SimulationResult | str:
    """A judged run from the plant's own orbit (solved unless given; the
    observer's settings do not change it), or the reason there is none."""
    try:
        orbit = dribbling_orbit(params, orbit)
    except NoOrbitError as exc:
        return exc.message
    return simulate(params, scenario, orbit_start(params, orbit), progress=False,
                    task_apex=task_apex(params, orbit), **kwargs)


def _errors(result: SimulationResult | str) -> dict:
    """Status, reason and the verdict's errors of a run (NaN where not measured)."""
    if isinstance(result, str):
        return {"status": "failed", "reason": result, "observer_error": math.nan,
                "lateral_error": math.nan, "apex_height": math.nan, "survived": 0.0}
    m = result.metrics()
    checks = result.checks or {}

    def value(name):
        c = checks.get(name)
        return float(c.value) if c is not None and math.isfinite(c.value) else math.nan

    return {"status": result.status, "reason": result.reason or "",
            "observer_error": value("observer_error"), "lateral_error": value("lateral_error"),
            "apex_height": math.nan if m["apex_height"] is None else m["apex_height"],
            "survived": result.duration}


def _dataset(dims: dict, records: np.ndarray, attrs: dict) -> xr.Dataset:
    """The Dataset of an array of :func:`_errors` records over ``dims``."""
    names = list(dims)
    shape = records.shape
    data = {}
    units = {"observer_error": "m", "lateral_error": "m", "apex_height": "m", "survived": "s"}
    for key in ("observer_error", "lateral_error", "apex_height", "survived"):
        data[key] = (names, np.vectorize(lambda r: r[key], otypes=[float])(records),
                     {"units": units[key]})
    data["status"] = (names, np.vectorize(lambda r: r["status"], otypes=[object])(records)
                      .astype(str), {"meaning": " < ".join(STATUS_ORDER)})
    data["severity"] = (names, np.vectorize(lambda r: severity(r["status"]), otypes=[np.int32])
                        (records), {"meaning": ", ".join(f"{i} {s}"
                                                         for i, s in enumerate(STATUS_ORDER))})
    data["reason"] = (names, np.vectorize(lambda r: r["reason"], otypes=[object])(records)
                      .astype(str))
    assert records.shape == shape
    return xr.Dataset(data, coords=dims, attrs=attrs)


def noise_sweep(params: ParameterSet, noises, methods=OBSERVER_METHODS, seeds=(1,),
                scenario: str = "regulation") -> xr.Dataset:
    """The verdict and the errors of a scenario against the sensor noise.

    Parameters
    ----------
    params : ParameterSet
        The parameter set (the observer knows the plant).
    noises : sequence of float
        σ_F, the force noise per axis [N]; the torque noise σ_M follows in the
        default sensor's proportion (0.04 m).
    methods : sequence of str
        The observer methods (:data:`controllers.observer.OBSERVER_METHODS`).
    seeds : sequence of int
        Noise seeds; the verdict's curve takes the worst over them.
    scenario : str
        The scenario run at every point (:data:`sim.scenarios.SCENARIOS`).

    Returns
    -------
    xarray.Dataset
        Over (observer, noise [N], seed), ``observer`` being the method
        (xarray's ``sel`` takes ``method`` for itself): ``status``, ``severity`` (its rank in
        :data:`sim.verdict.STATUS_ORDER`), ``reason``, ``observer_error`` and
        ``lateral_error`` (the verdict's values [m]), ``apex_height`` [m] and
        ``survived`` (simulated time before the run ended [s]).
    """
    noises = [float(n) for n in noises]
    if not noises or any(not (n >= 0 and math.isfinite(n)) for n in noises):
        raise ParameterError("noises", f"got {noises!r}; allowed: numbers >= 0 N")
    orbit = dribbling_orbit(params)
    start, apex = orbit_start(params, orbit), task_apex(params, orbit)
    records = np.empty((len(methods), len(noises), len(seeds)), dtype=object)
    for i, method in enumerate(methods):
        for j, noise in enumerate(noises):
            for k, seed in enumerate(seeds):
                p = params.replace(**{"observer.method": method, "sensor.force_noise": noise,
                                      "sensor.torque_noise": _TORQUE_PER_FORCE * noise,
                                      "sensor.seed": int(seed)})
                records[i, j, k] = _errors(simulate(p, scenario, start, progress=False,
                                                    task_apex=apex))
    return _dataset({"observer": list(methods), "noise": noises, "seed": [int(s) for s in seeds]},
                    records, {"scenario": scenario,
                              "torque_noise_per_force_noise": _TORQUE_PER_FORCE,
                              "default_force_noise": params.sensor.force_noise})


def mismatched_plant(params: ParameterSet, key: str, factor: float) -> ParameterSet:
    """The plant's ``key`` times ``factor``, the observer's model kept nominal.

    Parameters
    ----------
    params : the nominal parameter set.
    key : a plant key of :data:`MODEL_SCALE_KEYS`.
    factor : the plant's value over the nominal one [-], > 0.

    Raises
    ------
    sim.ParameterError
        Naming ``quantity`` for another key, or ``key`` for a factor ≤ 0.
    """
    if key not in MODEL_SCALE_KEYS:
        raise ParameterError("quantity", f"got {key!r}; allowed: {', '.join(MODEL_SCALE_KEYS)}")
    if not (factor > 0 and math.isfinite(factor)):
        raise ParameterError(key, f"factor {factor!r}; allowed: > 0")
    scale_key = MODEL_SCALE_KEYS[key]
    return params.replace(**{key: params.get(key) * factor,
                             scale_key: params.get(scale_key) / factor})


def mismatch_sweep(params: ParameterSet, key: str, factors, methods=OBSERVER_METHODS,
                   scenario: str = "regulation") -> xr.Dataset:
    """The verdict and the errors against a plant that differs from the
    observer's model in one quantity.

    Parameters
    ----------
    params : ParameterSet
        The nominal parameter set: the observer's model.
    key : str
        The plant's quantity changed (:data:`MODEL_SCALE_KEYS`).
    factors : sequence of float
        The plant's value over the model's [-], > 0.
    methods : sequence of str
        The observer methods.
    scenario : str
        The scenario run at every point.

    Returns
    -------
    xarray.Dataset
        Over (observer, factor): as :func:`noise_sweep`, plus ``restitution``
        (the plant floor's at its touchdown speed, :func:`touchdown_restitution`).
    """
    factors = [float(f) for f in factors]
    records = np.empty((len(methods), len(factors)), dtype=object)
    restitution = []
    for j, factor in enumerate(factors):
        plant = mismatched_plant(params, key, factor)
        orbit = best_orbit(FixedPointSolver(plant))
        restitution.append(touchdown_restitution(plant, orbit))
        for i, method in enumerate(methods):
            records[i, j] = _errors(_run(plant.replace(**{"observer.method": method}), scenario,
                                         orbit))
    ds = _dataset({"observer": list(methods), "factor": factors}, records,
                  {"scenario": scenario, "quantity": key,
                   "meaning": f"the plant's {key} over the observer's model"})
    ds["restitution"] = ("factor", np.array(restitution), {"units": "1"})
    return ds


@dataclass
class MismatchCase:
    """One named plant-model mismatch and its runs."""

    label: str
    """What differs, e.g. ``"ball 20 % heavier"``."""
    changes: dict
    """Plant key → factor over the observer's model."""
    restitution: float
    """The plant floor's restitution at its touchdown speed [-]."""
    results: dict
    """Observer method → its run (:class:`sim.results.SimulationResult`), or
    the reason there is none (str)."""


def mismatch_cases(params: ParameterSet, cases, methods=OBSERVER_METHODS,
                   scenario: str = "regulation") -> list[MismatchCase]:
    """Named mismatch cases, each run with every observer method.

    Parameters
    ----------
    params : ParameterSet
        The nominal parameter set: the observer's model.
    cases : sequence of (label, {plant key: factor})
        The cases; keys of :data:`MODEL_SCALE_KEYS`.
    methods : sequence of str
        The observer methods.
    scenario : str
        The scenario of every run.
    """
    out = []
    for label, changes in cases:
        plant = params
        for key, factor in changes.items():
            plant = mismatched_plant(plant, key, factor)
        orbit = best_orbit(FixedPointSolver(plant))
        results = {m: _run(plant.replace(**{"observer.method": m}), scenario, orbit)
                   for m in methods}
        out.append(MismatchCase(label, dict(changes), touchdown_restitution(plant, orbit),
                                results))
    return out


@dataclass
class TrackingRun:
    """One run of the paper's tracking task."""

    label: str
    """The controller and the ramp, e.g. ``"feed-forward, 4 s ramp"``."""
    feedforward: bool
    """Whether the set-point feed-forward acted (else the paper's PID laws alone)."""
    ramp_time: float
    """Duration of the set-point ramp [s]."""
    result: SimulationResult
    """The run."""
    metrics: dict
    """:func:`sim.verdict.tracking_metrics` of the run."""


def tracking_comparison(params: ParameterSet, ramp_times=(4.0, 2.0)) -> list[TrackingRun]:
    """The paper's simultaneous 45° + 7 cm set-point change with the PID laws
    alone (k_ff = 0) and with the feed-forward of ``params`` (its
    ``lateral.tilt_per_speed``, or 0.5 rad·s/m if that is 0), per ramp time.

    Parameters
    ----------
    params : ParameterSet
        The parameter set.
    ramp_times : sequence of float
        The ramp durations [s] (the paper's plot does not give it).

    Raises
    ------
    analysis.orbit_search.NoOrbitError
        When ``params`` has no 1-DoF orbit to start from.
    """
    gain = params.lateral.tilt_per_speed or 0.5
    # One orbit for every run: the feed-forward does not act on the 1-DoF model.
    orbit = dribbling_orbit(params)
    out = []
    for ramp in ramp_times:
        for on in (False, True):
            p = params.replace(**{"lateral.tilt_per_speed": gain if on else 0.0})
            result = _run(p, "tracking", orbit, ramp_time=float(ramp))
            label = f"{'feed-forward' if on else 'PID alone'}, {ramp:g} s ramp"
            out.append(TrackingRun(label, on, float(ramp), result, tracking_metrics(result)))
    return out
