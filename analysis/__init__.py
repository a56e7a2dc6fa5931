"""Analysis of the dribbling cycle on the models of :mod:`sim`.

Return maps (:mod:`analysis.return_maps`), fixed points with their multipliers
and classification (:mod:`analysis.fixed_points`), and orbit metrics
(:mod:`analysis.metrics`). Stable regions and optimal trajectories join here.
"""

from analysis.fixed_points import STATUSES, FixedPointSolver, Orbit, classify, find_orbits, model_for
from analysis.metrics import OrbitMetrics, orbit_metrics
from analysis.return_maps import MapEvaluation, SectionError, StroboscopicMap, TouchdownMap, make_map

__all__ = [
    "STATUSES", "FixedPointSolver", "MapEvaluation", "Orbit", "OrbitMetrics", "SectionError",
    "StroboscopicMap", "TouchdownMap", "classify", "find_orbits", "make_map", "model_for",
    "orbit_metrics",
]
