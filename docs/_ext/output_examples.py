"""Tiny instances of the toolkit's output datasets, built at doc-build time.

The output-files page prints their structure (``dribble-dataset``), so the
variables, dimensions and attributes shown are those the code writes today.
Each is small (seconds); the compiled functions come from the cache that
the tutorials filled.
"""

from __future__ import annotations

import tempfile

import numpy as np


def region():
    """A 3 × 2 region map with its boundaries (``dribble region``: ``DIR/region.nc``)."""
    from analysis import Axis, RegionSpec, run_region
    from sim import default_parameters

    spec = RegionSpec(default_parameters(), Axis("trajectory.amplitude", 0.1, 0.3, 3),
                      Axis("trajectory.offset", 0.4, 0.5, 2))
    with tempfile.TemporaryDirectory() as out:
        return run_region(spec, out, progress=False).load()


def bifurcation():
    """A bifurcation diagram at three amplitudes (report: ``bifurcation.nc``)."""
    from analysis import bifurcation_diagram
    from sim import default_parameters

    return bifurcation_diagram(default_parameters(), "trajectory.amplitude",
                               np.linspace(0.15, 0.3, 3), period_multiples=(1, 2))


def stiffness():
    """The quick report's stiffness study (report: ``stiffness_study.nc``)."""
    from analysis import QUICK_PRESET, run_stiffness_study
    from sim import default_parameters

    return run_stiffness_study(default_parameters(), QUICK_PRESET.stiffness, workers=2)


def timeseries():
    """One second of ``regulation`` (``dribble simulate``: ``DIR/timeseries.nc``)."""
    from analysis import FixedPointSolver, best_orbit, orbit_start
    from sim import default_parameters, simulate

    params = default_parameters()
    orbit = best_orbit(FixedPointSolver(params))
    return simulate(params, "regulation", orbit_start(params, orbit), duration=1.0,
                    progress=False).to_dataset()


def trajectory_file():
    """The peak-power optimum's trajectory file (``dribble optimize``), as JSON."""
    import json
    from pathlib import Path

    from analysis import OptimalControlProblem, optimize, write_optimum
    from sim import default_parameters

    result = optimize(OptimalControlProblem.for_baseline(default_parameters(), "peak-power"))
    with tempfile.TemporaryDirectory() as out:
        path = write_optimum(result, Path(out) / "trajectory.json")
        return json.loads(Path(path).read_text())
