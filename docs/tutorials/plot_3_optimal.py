"""
3. An optimal hand trajectory against the sinusoid
==================================================

Solve the periodic optimal-control problem for the smallest peak hand power
on the paper's task (its period and apex height), write the optimum as a
trajectory file, play the file back through the event-located engine, and
compare it with the paper's sinusoid.
"""

# %%
# The problem and its solution
# ----------------------------
# :meth:`~analysis.OptimalControlProblem.for_baseline` states the task of the
# paper's orbit at this parameter point (period and apex), the hand's limits
# (``robot.*``) and one objective; :func:`~analysis.optimize` transcribes it
# (closed-form flights, Taylor-series multiple shooting of the contacts) and
# solves it with IPOPT from the paper's orbit.
import tempfile
from pathlib import Path

import numpy as np

from analysis import OptimalControlProblem, optimize, verify, write_optimum
from sim import default_parameters

params = default_parameters()
problem = OptimalControlProblem.for_baseline(params, "peak-power")
print(problem.describe())
result = optimize(problem)
print("status:", result.status, "| IPOPT:", result.ipopt_status, "|",
      result.iterations, "iterations, %.2f s" % result.solve_seconds)
print("spectral radius of the optimum: %.4f" % result.spectral_radius)

# %%
# The trajectory file, and its playback
# -------------------------------------
# :func:`~analysis.write_optimum` writes the file of docs/cli.rst: the hand
# sampled over one period, the exact Fourier series it was optimised as, the
# predicted orbit and the parameters. :func:`~analysis.verify` plays it back
# through the engine (``trajectory.shape = "file"``) and compares the orbit
# found afresh with the optimiser's prediction.
out = Path(tempfile.mkdtemp(prefix="tutorial-optimum-"))
path = write_optimum(result, out / "trajectory.json")
check = verify(result, path)
print("verified:", check.verified, "| state error %.1e, monodromy error %.1e"
      % (check.state_error, check.monodromy_error))

from controllers import read_trajectory_file

file = read_trajectory_file(path)
print("period %.3f s, %d samples, objective %r" % (file.period, len(file.data["phase"]),
                                                   file.data["objective"]))

# %%
# Against the paper's sinusoid
# ----------------------------
# The same metrics, from the engine, for both hand motions: the paper's
# trajectory (eq. 22) and the optimum played back from its file (the
# ``dribble fixed-point --set trajectory.shape=file --set trajectory.file=...``
# of the command line).
from analysis import FixedPointSolver, best_orbit, playback_parameters

paper = best_orbit(FixedPointSolver(params))
played = best_orbit(FixedPointSolver(playback_parameters(result, path)))
print(f"{'':>18s} {'paper':>10s} {'optimum':>10s}")
for key in ("apex_height", "peak_hand_force", "peak_hand_power", "hand_work",
            "hand_contact_time"):
    print(f"{key:>18s} {getattr(paper.metrics, key):10.4f} {getattr(played.metrics, key):10.4f}")
print(f"{'spectral radius':>18s} {paper.spectral_radius:10.4f} {played.spectral_radius:10.4f}")

# %%
# The two hand motions over one period
# ------------------------------------
import matplotlib.pyplot as plt

T = params.trajectory.period
tau = np.linspace(0.0, T, 400)
paper_height = np.asarray(params.trajectory.hand_trajectory().height(
    tau, params.trajectory.amplitude, T, params.trajectory.offset), dtype=float).ravel()
phase = np.asarray(file.data["phase"])
fig, (ax_z, ax_a) = plt.subplots(2, 1, figsize=(7, 5), sharex=True, layout="constrained")
ax_z.plot(tau, paper_height, label="paper (eq. 22)")
ax_z.plot(phase * T, file.data["height"], label="peak-power optimum (file)")
ax_z.set_ylabel("finger plane z_H [m]")
ax_z.legend(loc="lower left")
paper_acc = np.gradient(np.gradient(paper_height, tau), tau)
ax_a.plot(tau, paper_acc, label="paper")
ax_a.plot(phase * T, file.data["acceleration"], label="optimum")
limit = params.robot.hand_acceleration_limit
ax_a.axhline(limit, color="grey", ls=":")
ax_a.axhline(-limit, color="grey", ls=":", label="robot.hand_acceleration_limit")
ax_a.set_xlabel("hand phase τ [s]")
ax_a.set_ylabel("d²z_H/dt² [m/s²]")
ax_a.legend(loc="lower left", fontsize="small")

# %%
# The played-back orbit, drawn by the report's figure
# ---------------------------------------------------
from analysis import studies
from reports import plot_orbit_time_series

s = studies.nominal_orbit(playback_parameters(result, path)).series
orbit_figure = plot_orbit_time_series(s["times"], s["z"], s["hand_height"], s["floor_force"],
                                      s["hand_force"], params.ball.radius, T)
