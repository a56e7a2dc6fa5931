"""
5. A sweep on a Dask cluster, interrupted and resumed
=====================================================

The rows of a region sweep are independent tasks. :func:`~analysis.run_region`
runs them in this process, on local processes (``workers=N``) or on a Dask
distributed cluster (``scheduler=ADDRESS``), with identical results. Every
finished point is appended to its row's log, so a sweep that was killed
continues where it stopped (``resume=True``, ``dribble region --resume``).
"""

# %%
# A cluster
# ---------
# A :class:`distributed.LocalCluster` stands in for a real one: a scheduler
# and two worker processes on this machine. The workers are forked from this
# process (``multiprocessing-method = "fork"``); with Dask's default, spawn,
# a script has to keep its cluster under ``if __name__ == "__main__":``,
# since each worker imports the main module again. On a real cluster
# (``dask scheduler`` and ``dask worker`` on other machines) the workers
# import the toolkit, and the sweep directory must be on storage they share,
# since they write the row logs.
import tempfile
import time
from pathlib import Path

import dask
from distributed import LocalCluster

from analysis import Axis, RegionSpec, run_region, status_counts
from sim import default_parameters

dask.config.set({"distributed.worker.multiprocessing-method": "fork"})
cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                       dashboard_address=None)
print("scheduler:", cluster.scheduler_address)

params = default_parameters()
spec = RegionSpec(params, Axis("trajectory.amplitude", 0.05, 0.35, 14),
                  Axis("trajectory.period", 0.25, 0.60, 10))
out = Path(tempfile.mkdtemp(prefix="tutorial-dask-"))
start = time.perf_counter()
complete = run_region(spec, out, scheduler=cluster.scheduler_address, progress=False)
print("swept %d points in %.1f s:" % (complete.x.size * complete.y.size,
                                      time.perf_counter() - start), status_counts(complete))

# %%
# The row logs
# ------------
# ``DIR/rows/row_JJJJJ.jsonl`` holds one JSON line per finished point of row
# j (:func:`~analysis.row_log_path`, :func:`~analysis.read_row_log`); the
# traced boundary edges are logged under ``DIR/edges``.
from analysis import read_row_log, row_log_path

for j in range(3):
    records = read_row_log(row_log_path(out, j))
    print(f"row {j}: {len(records)} points, statuses",
          [r["status"] for r in records])

# %%
# An interruption
# ---------------
# A sweep killed mid-way (``kill -9`` included) leaves complete rows, rows
# cut off in the middle (possibly with a torn last line) and rows not started.
# Here that state is made by hand: the dataset is removed, row 2 cut after
# five points and half a line, rows 7 to 9 removed.
(out / "region.nc").unlink()
path = row_log_path(out, 2)
lines = path.read_text().splitlines(keepends=True)
path.write_text("".join(lines[:5]) + lines[5][: len(lines[5]) // 2])
for j in (7, 8, 9):
    row_log_path(out, j).unlink()
import shutil

shutil.rmtree(out / "edges", ignore_errors=True)
print("points left in the logs:",
      sum(len(read_row_log(row_log_path(out, j))) for j in range(spec.y.n)))

# %%
# Resumed
# -------
# The same sweep with ``resume=True`` computes only the missing points (the
# torn line is dropped and recomputed) and gives the same dataset as the
# uninterrupted run.
import numpy as np

start = time.perf_counter()
resumed = run_region(spec, out, scheduler=cluster.scheduler_address, resume=True,
                     progress=False)
print("resumed in %.1f s" % (time.perf_counter() - start))
same = all(np.array_equal(complete[name].values, resumed[name].values, equal_nan=True)
           for name in ("status", "spectral_radius", "apex_height", "orbit_count"))
print("identical to the uninterrupted sweep:", same)
cluster.close()

# %%
# The map of the resumed sweep
# ----------------------------
from analysis import boundary_segments, EdgeResult
import json

from reports import plot_region

edges = [EdgeResult.from_dict(d) for d in json.loads((out / "boundaries.json").read_text())]
region_figure = plot_region(resumed, boundary_segments([e.point for e in edges if e.point]),
                            title="amplitude × period, resumed on Dask")
