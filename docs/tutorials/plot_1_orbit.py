"""
1. An orbit, its multipliers and its two sections
=================================================

The 1-DoF model at the default parameter point: find the dribbling orbit on
the stroboscopic section (hand phase 0) and on the floor-touchdown section,
compare their multipliers, and draw the orbit and the multipliers with the
report's own figures.
"""

# %%
# The parameter set and the orbit on the stroboscopic section
# ------------------------------------------------------------
# :func:`~sim.default_parameters` is the shipped parameter file. A
# :class:`~analysis.FixedPointSolver` holds the compiled return map of one
# section; :func:`~analysis.best_orbit` runs the complete orbit search in its
# box and returns the least unstable orbit found.
import numpy as np

from analysis import FixedPointSolver, best_orbit
from sim import default_parameters

params = default_parameters()
strobe = best_orbit(FixedPointSolver(params, section="strobe"))
print("status:", strobe.status)
print("state at phase 0: z = %.6f m, v = %.6f m/s" % tuple(strobe.state))
print("multipliers:", np.round(strobe.multipliers, 6))
print("spectral radius: %.6f" % strobe.spectral_radius)

# %%
# The same orbit on the touchdown section
# ---------------------------------------
# On ``z = r, v < 0`` the coordinates are the hand phase of the touchdown and
# the touchdown speed. The two maps are conjugate near the orbit (the time of
# flight from one section to the other is a smooth function of the state),
# so their Jacobians are similar matrices and the multipliers agree.
floor = best_orbit(FixedPointSolver(params, section="floor"))
print("touchdown: phase = %.6f s, v = %.6f m/s" % tuple(floor.state))
print("multipliers:", np.round(floor.multipliers, 6))
print("largest difference of the multipliers: %.2e"
      % np.max(np.abs(np.sort_complex(strobe.multipliers) - np.sort_complex(floor.multipliers))))

# %%
# The orbit's metrics
# -------------------
# Apex, contact times, peak forces, the work of the hand and the floor's
# dissipation over one period (they balance on a periodic orbit).
for name, value in strobe.metrics.to_dict().items():
    print(f"{name:>20s}  {value:.6g}")

# %%
# The report's figures
# --------------------
# :func:`analysis.studies.nominal_orbit` samples the orbit over two periods;
# :func:`~reports.plot_orbit_time_series` and :func:`~reports.plot_multipliers`
# are the figures of the report.
from analysis import studies
from reports import plot_multipliers, plot_orbit_time_series

nominal = studies.nominal_orbit(params)
s = nominal.series
orbit_figure = plot_orbit_time_series(s["times"], s["z"], s["hand_height"], s["floor_force"],
                                      s["hand_force"], params.ball.radius,
                                      params.trajectory.period)

# %%
multiplier_figure = plot_multipliers(strobe.multipliers, strobe.status)
