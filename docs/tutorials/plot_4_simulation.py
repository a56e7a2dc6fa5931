"""
4. A 6-DoF scenario with the force-only observer
=================================================

Run the ``regulation`` scenario: the 6-DoF ball, started 4 cm and 3° off the
lateral set-point with spin, dribbled by the ideal robot at 1 kHz while the
controllers see only the observer's estimate, built from the wrist wrench.
Judge the run, draw it with the report's figures, write ``timeseries.nc``
and read it back with xarray.
"""

# %%
# The run
# -------
# The ball starts at hand phase 0 in the 1-DoF fixed point
# (:func:`~analysis.orbit_start`); :func:`~analysis.task_apex` is the apex the
# verdict holds the run to. :func:`~sim.simulate` builds (once per machine:
# compiled to C and cached) and runs the closed loop sensor → observer →
# controllers → robot → ball. ``dribble simulate --scenario regulation`` is
# this call followed by :func:`~reports.save_simulation`.
from analysis import FixedPointSolver, best_orbit, orbit_start, task_apex
from sim import default_parameters, simulate

params = default_parameters()
orbit = best_orbit(FixedPointSolver(params))
result = simulate(params, "regulation", orbit_start(params, orbit), duration=6.0,
                  task_apex=task_apex(params, orbit), progress=False)
print(f"{result.scenario.name}: {result.status}", f"({result.reason})" if result.reason else "")
print("simulated %.1f s in %.2f s" % (result.duration, result.wall_seconds))
for name, check in result.checks.items():
    print(f"  {name:>15s}: {check.value:.4g} (tolerance {check.tolerance:g}) "
          f"{'passed' if check.passed else 'FAILED'}")

# %%
# The report's figures of the run
# -------------------------------
# :func:`~reports.run_figures` draws them as the paper draws Fig. 12–14: the
# ball and the hand in the cylindrical coordinates d_B, φ_B and z with the
# contacts shaded, the contact forces on the hand in the hand frame, the
# observer's error, and the lateral coordinates with a top view to scale.
from reports import run_figures

figures = run_figures(result)
print(sorted(figures))

# %%
# ``timeseries.nc``
# -----------------
# :meth:`~sim.SimulationResult.to_dataset` is the time series of docs/outputs.rst
# (dimension ``time`` in s, ``axis`` = x, y, z for world-frame vectors); the
# command line writes it as ``DIR/timeseries.nc``.
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

out = Path(tempfile.mkdtemp(prefix="tutorial-simulation-"))
result.to_dataset().to_netcdf(out / "timeseries.nc")
series = xr.open_dataset(out / "timeseries.nc")
print(series)

# %%
# The observer against the true ball, from the file alone
# -------------------------------------------------------
# The estimate is what the controllers use; its error is small in flight and
# corrected at each finger contact (the variable ``hand_force`` is non-zero
# there).
import matplotlib.pyplot as plt

error = np.linalg.norm(series["estimated_ball_position"] - series["ball_position"], axis=1)
in_hand = np.linalg.norm(series["hand_force"], axis=1) > 0
fig, ax = plt.subplots(figsize=(7, 3), layout="constrained")
ax.plot(series["time"], 1e3 * error, lw=0.8, label="|estimate − ball|")
ax.fill_between(series["time"], 0, 1e3 * error.max(), where=in_hand, color="C1", alpha=0.3,
                lw=0, label="finger contact")
ax.set_xlabel("time [s]")
ax.set_ylabel("observer error [mm]")
ax.legend(loc="upper right")
print("observer error after the first cycle: max %.2f mm"
      % (1e3 * error[series["time"].values > 0.4].max()))
series.close()
