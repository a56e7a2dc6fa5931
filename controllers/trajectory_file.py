"""The trajectory file (docs/outputs.rst): a hand trajectory as data.

An optimal hand trajectory reaches every command, and other programs,
through this JSON file, without importing the optimiser::

    {"period": T, "phase": [0, 1/N, ...], "height": [...], "velocity": [...],
     "acceleration": [...], "representation": {...}, "hand": {...} | null,
     "predicted": {...}, "objective": "...", "params": {...}}

The samples (N >= 1000, uniform in τ/T) are for other programs; playback
uses the exact ``representation``, here a Fourier series
(:class:`~controllers.trajectories.FourierTrajectory`). Reading checks the
whole file and says what is wrong in one line (:class:`TrajectoryFileError`).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from controllers.trajectories import FourierTrajectory

__all__ = ["TrajectoryFile", "TrajectoryFileError", "read_trajectory_file",
           "write_trajectory_file", "MIN_SAMPLES", "REPRESENTATIONS", "HAND_KEYS"]

#: Fewest samples a file must hold (docs/cli.rst).
MIN_SAMPLES = 1000
#: Exact representations a file may carry.
REPRESENTATIONS = ("fourier",)
#: Finger parameters a co-designed file may carry (keys of the ``hand`` group).
HAND_KEYS = ("finger_thickness", "contact_distance", "finger_middle_offset")
#: The samples must reproduce the representation to this height [m].
_SAMPLE_TOLERANCE = 1e-9


class TrajectoryFileError(ValueError):
    """A trajectory file that cannot be played back; the message says why."""


@dataclass(frozen=True)
class TrajectoryFile:
    """A trajectory file as read.

    Attributes
    ----------
    path : absolute path.
    period : T [s].
    trajectory : the exact hand motion.
    hand : co-designed finger parameters (keys of :data:`HAND_KEYS`) or None.
    data : the whole file (``predicted``, ``objective``, ``params`` ...).
    """

    path: str
    period: float
    trajectory: FourierTrajectory
    hand: dict | None
    data: dict

    def height_range(self, samples: int = 4096) -> tuple[float, float]:
        """(lowest, highest) finger-plane height over a period [m], the extremes
        of z_H of the exact representation at ``samples`` uniform phases."""
        tau = self.period * np.arange(samples) / samples
        z = self.trajectory.evaluate(tau, self.period)
        return float(z.min()), float(z.max())


def _fail(path, message: str):
    raise TrajectoryFileError(f"{path}: {message}")


def _numbers(path, data: dict, key: str, n: int | None = None) -> np.ndarray:
    values = data.get(key)
    if not isinstance(values, list) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        _fail(path, f"'{key}' must be a list of numbers")
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        _fail(path, f"'{key}' holds a value that is not finite")
    if n is not None and arr.size != n:
        _fail(path, f"'{key}' has {arr.size} values, 'phase' has {n}")
    return arr


def _representation(path, rep) -> FourierTrajectory:
    if not isinstance(rep, dict) or rep.get("type") not in REPRESENTATIONS:
        kind = rep.get("type") if isinstance(rep, dict) else rep
        _fail(path, f"representation: unknown type {kind!r}; allowed: {', '.join(REPRESENTATIONS)}")
    mean = rep.get("mean")
    if isinstance(mean, bool) or not isinstance(mean, (int, float)) or not math.isfinite(mean):
        _fail(path, "representation: 'mean' must be a finite number [m]")
    cos = _numbers(path, rep, "cosines")
    sin = _numbers(path, rep, "sines")
    if cos.size < 1 or cos.size != sin.size:
        _fail(path, "representation: 'cosines' and 'sines' must hold the same number K >= 1 "
                    "of coefficients")
    return FourierTrajectory(float(mean), [float(c) for c in cos], [float(s) for s in sin])


def read_trajectory_file(path) -> TrajectoryFile:
    """Read and check a trajectory file (cached per path and modification time).

    Raises
    ------
    TrajectoryFileError
        Naming the file and what is wrong.
    """
    path = os.path.abspath(os.fspath(path))
    try:
        stat = os.stat(path)
    except OSError:
        _fail(path, "trajectory file not found")
    return _read(path, stat.st_mtime_ns, stat.st_size)


@lru_cache(maxsize=32)
def _read(path: str, mtime_ns: int, size: int) -> TrajectoryFile:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        _fail(path, f"not a valid JSON file ({exc})")
    if not isinstance(data, dict):
        _fail(path, "must hold one JSON object")
    for key in ("period", "phase", "height", "velocity", "acceleration", "representation"):
        if key not in data:
            _fail(path, f"missing key {key!r}")
    period = data["period"]
    if isinstance(period, bool) or not isinstance(period, (int, float)) or \
            not (math.isfinite(period) and period > 0):
        _fail(path, f"'period' must be a number > 0 [s], got {period!r}")
    phase = _numbers(path, data, "phase")
    n = phase.size
    if n < MIN_SAMPLES or not np.allclose(phase, np.arange(n) / n, rtol=0, atol=1e-12):
        _fail(path, f"'phase' must hold N >= {MIN_SAMPLES} uniform values k/N in [0, 1), "
                    f"got {n} values")
    height = _numbers(path, data, "height", n)
    velocity = _numbers(path, data, "velocity", n)
    acceleration = _numbers(path, data, "acceleration", n)
    trajectory = _representation(path, data["representation"])
    tau = phase * period
    for name, values, k in (("height", height, 0), ("velocity", velocity, 1),
                            ("acceleration", acceleration, 2)):
        exact = trajectory.evaluate(tau, period, k)
        scale = max(1.0, float(np.max(np.abs(exact))))
        error = float(np.max(np.abs(values - exact)))
        if error > _SAMPLE_TOLERANCE * scale:
            _fail(path, f"'{name}' does not match the representation (largest difference "
                        f"{error:.3g})")
    hand = data.get("hand")
    if hand is not None:
        if not isinstance(hand, dict) or not set(hand) <= set(HAND_KEYS) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0
                for v in hand.values()):
            _fail(path, f"'hand' must be null or an object of positive numbers with keys among "
                        f"{', '.join(HAND_KEYS)} [m]")
    return TrajectoryFile(path, float(period), trajectory, hand, data)


def write_trajectory_file(path, trajectory: FourierTrajectory, period: float, *,
                          samples: int = 2000, hand: dict | None = None,
                          predicted: dict | None = None, objective: str | None = None,
                          params: dict | None = None, extra: dict | None = None) -> Path:
    """Write a numeric Fourier trajectory as a trajectory file (docs/outputs.rst).

    The file is written to a temporary sibling and then renamed, so that a
    reader never sees half a file.

    Parameters
    ----------
    path : path
        The file to write (its folder is created).
    trajectory : FourierTrajectory
        The hand motion z_H, with numeric coefficients [m]; it is written as the
        exact ``representation`` and sampled.
    period : float
        T, the period of the hand motion [s].
    samples : int
        N, the number of uniform samples of height, velocity and acceleration
        (at least :data:`MIN_SAMPLES`).
    hand : dict, optional
        The co-designed finger parameters (keys of :data:`HAND_KEYS`) [m].
    predicted : dict, optional
        The optimiser's prediction (state, multipliers, spectral radius,
        metrics).
    objective : str, optional
        The objective the trajectory optimises.
    params : dict, optional
        The resolved parameter set (:meth:`ParameterSet.to_dict`).
    extra : dict, optional
        Further top-level keys (they replace keys of the same name).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        When ``samples`` is below :data:`MIN_SAMPLES`.
    """
    if samples < MIN_SAMPLES:
        raise ValueError(f"samples: got {samples}; allowed: >= {MIN_SAMPLES}")
    phase = np.arange(samples) / samples
    tau = phase * period
    data = {
        "period": float(period),
        "phase": phase.tolist(),
        "height": trajectory.evaluate(tau, period, 0).tolist(),
        "velocity": trajectory.evaluate(tau, period, 1).tolist(),
        "acceleration": trajectory.evaluate(tau, period, 2).tolist(),
        "representation": {"type": "fourier", "mean": float(trajectory.mean),
                           "cosines": [float(c) for c in trajectory.cosines],
                           "sines": [float(s) for s in trajectory.sines],
                           "formula": "z_H(tau) = mean + sum_k cosines[k-1] cos(2 pi k tau / T) "
                                      "+ sines[k-1] sin(2 pi k tau / T), tau = t mod T"},
        "hand": hand,
        "predicted": predicted,
        "objective": objective,
        "params": params,
    }
    if extra:
        data.update(extra)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, allow_nan=False), encoding="utf-8")
    os.replace(tmp, path)
    return path
