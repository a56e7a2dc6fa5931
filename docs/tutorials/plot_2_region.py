"""
2. A region map with its exact boundaries, read back with xarray
================================================================

Classify a grid of hand amplitudes and offsets (every point's orbits,
multipliers and metrics), locate the exact stability boundaries between
neighbouring points, draw the map, and read the NetCDF file it wrote with
plain xarray.
"""

# %%
# The sweep
# ---------
# A :class:`~analysis.RegionSpec` is the base parameter set and two
# :class:`~analysis.Axis` objects (``KEY``, low, high, number of values).
# :func:`~analysis.run_region` sweeps it row by row by continuation, traces
# the boundaries on every edge between a stable and a non-stable point and
# writes ``DIR/region.nc`` (``dribble region`` is this call). The grid here is
# small so that the page builds in seconds; the report's is 40 × 32.
import tempfile
from pathlib import Path

from analysis import Axis, RegionSpec, boundary_segments, run_region, status_counts
from sim import default_parameters

params = default_parameters()
spec = RegionSpec(params, Axis("trajectory.amplitude", 0.05, 0.35, 16),
                  Axis("trajectory.offset", 0.30, 0.70, 12))
out = Path(tempfile.mkdtemp(prefix="tutorial-region-"))
ds = run_region(spec, out, workers=2, progress=False)
print(status_counts(ds))
print(sorted(p.name for p in out.iterdir()))

# %%
# The boundaries
# --------------
# Every edge between a stable and a non-stable point carries its located
# crossing (or the reason none was found): its type (flip, fold,
# Neimark–Sacker, grazing), the parameter values and the residual of the
# condition there. :func:`~analysis.boundary_segments` joins them cell by
# cell into curves.
import json

from analysis import EdgeResult

edges = [EdgeResult.from_dict(d) for d in json.loads((out / "boundaries.json").read_text())]
points = [e.point for e in edges if e.point is not None]
print(len(edges), "edges between a stable and a non-stable point,", len(points), "located")
for p in points[:6]:
    print(f"  {p.kind:>15s} at A = {p.x:.4f} m, z0 = {p.y:.4f} m, residual {p.condition:.1e}")
segments = boundary_segments(points)

# %%
# The map
# -------
# :func:`~reports.plot_region` is the report's figure: the spectral radius of
# the best orbit at every point, no orbit in grey, the boundary curves on top.
from reports import plot_region

region_figure = plot_region(ds, segments, title="amplitude × offset, 16 × 12 points")

# %%
# Reading the dataset with xarray
# -------------------------------
# ``region.nc`` is an ordinary NetCDF file: any program reads it without this
# toolkit. The grid is the coordinates ``x`` and ``y`` (their keys are the
# attributes ``x_key`` and ``y_key``); up to three coexisting orbits per point
# are the dimension ``orbit``; the statuses are coded, their names in the
# attribute ``status_names``.
import xarray as xr

with xr.open_dataset(out / "region.nc") as region:
    print(region)
    names = json.loads(region.attrs["status_names"])
    status = region["status"].to_series().map(lambda code: names[code])
    print(status.value_counts())
    best = region["spectral_radius"].isel(orbit=0).where(region["status"] == 0)
    where = best.argmin(dim=("y", "x"))
    print("most stable point: A = %.3f m, z0 = %.3f m, rho = %.4f"
          % (float(region.x[where["x"]]), float(region.y[where["y"]]), float(best.min())))
