"""Which constraints of the robust problem matter: the robust optimum solved
again with one of its ingredients taken away, each variant measured like a
row of the comparison (:func:`analysis.trajectory_measures.measure_trajectory`:
basin, robustness, worst ρ, 6-DoF recovery).

    from analysis.optimal.ablation import robust_ablation
    from sim import default_parameters

    for row in robust_ablation(default_parameters()):
        print(row["variant"], row["basin"], row["robust"], row["worst_rho"])

The README's table of the robust optima is this function's output for
``peak-power`` with 100 robustness samples (a few minutes on one core).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
import tempfile

from analysis.optimal.problem import OptimalControlProblem, RobustSettings
from analysis.optimal.workflow import optimize, playback_parameters, write_optimum
from analysis.trajectory_measures import BasinSettings, RobustnessSettings, measure_trajectory
from sim import ParameterSet

__all__ = ["ABLATIONS", "robust_ablation"]

#: (name, changes of :class:`RobustSettings`): each variant leaves one thing out.
ABLATIONS = (
    ("all constraints", {}),
    ("without the deceleration window", {"contact_window": 0.0}),
    ("without the corners", {"corners": ()}),
    ("without the corners' apex bound", {"corner_apex_tolerance": None}),
    ("corners within rho 0.95", {"corner_spectral_radius": 0.95}),
    ("10 harmonics", {"harmonics": 10}),
    ("4 harmonics only", {"corners": (), "contact_window": 0.0}),
)


def robust_ablation(params: ParameterSet, objective: str = "peak-power", samples: int = 100,
                    variants=ABLATIONS) -> list[dict]:
    """Solve and measure each variant of the robust problem.

    Parameters
    ----------
    params : ParameterSet
        The parameter point; its ``paper`` orbit gives the task.
    objective : str
        The objective of every variant.
    samples : int
        Parameter samples of each variant's robustness.
    variants : sequence of (str, dict)
        Names and changes of :class:`~analysis.optimal.problem.RobustSettings`.

    Returns
    -------
    list of dict
        Per variant: ``variant``, ``status`` (IPOPT's outcome) and, for a
        solved one, ``spectral_radius``, ``peak_hand_force`` [N],
        ``peak_hand_power`` [W], ``basin`` and ``robust`` [-], ``worst_rho``
        [-], ``on_task`` (of the 7 perturbed 6-DoF starts) and
        ``solve_seconds`` [s].
    """
    base = RobustSettings()
    out = []
    with tempfile.TemporaryDirectory() as folder:
        for name, changes in variants:
            settings = dataclasses.replace(base, **changes)
            problem = OptimalControlProblem.for_baseline(params, objective, robust=settings)
            result = optimize(problem)
            entry = {"variant": name, "status": result.status}
            if result.ok:
                path = write_optimum(result, Path(folder) / f"{len(out)}.json")
                measured = measure_trajectory(playback_parameters(result, path), BasinSettings(),
                                              RobustnessSettings(samples=samples),
                                              guess=result.state,
                                              task_apex=problem.task.apex_height)
                m = measured.orbit.metrics
                entry.update(spectral_radius=measured.orbit.spectral_radius,
                             peak_hand_force=m.peak_hand_force,
                             peak_hand_power=m.peak_hand_power, basin=measured.basin.share,
                             robust=measured.robustness.share,
                             worst_rho=measured.robustness.worst_spectral_radius,
                             on_task=measured.recovery.on_task, solve_seconds=result.solve_seconds)
            out.append(entry)
    return out
