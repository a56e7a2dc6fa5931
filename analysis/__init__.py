"""Analysis of the dribbling cycle on the models of :mod:`sim`.

* :mod:`analysis.return_maps` — stroboscopic and floor-touchdown maps, exact Jacobians;
* :mod:`analysis.fixed_points` — Newton's method, multipliers, classification;
* :mod:`analysis.orbit_search` — every orbit of a parameter point in a stated box;
* :mod:`analysis.metrics` — orbit metrics;
* :mod:`analysis.regions`, :mod:`analysis.sweep` — region maps by continuation,
  run serially, on processes or on Dask, resumable, stored as NetCDF;
* :mod:`analysis.boundaries` — exact flip, fold, Neimark–Sacker and grazing boundaries;
* :mod:`analysis.bifurcation` — bifurcation diagrams along one parameter;
* :mod:`analysis.stiffness_study` — how the hand stiffness shapes regions and contact;
* :mod:`analysis.optimal` — optimal hand trajectories, co-design and the comparison;
* :mod:`analysis.validation` — the 1-DoF orbit and its decay on the 6-DoF simulation;
* :mod:`analysis.scipy_baseline`, :mod:`analysis.benchmark` — the plain scipy
  implementation used as baseline and cross-check, and the benchmarks.
"""

from analysis.fixed_points import (STATUSES, FixedPointSolver, Orbit, classify, find_orbits,
                                   model_for, same_orbit)
from analysis.metrics import OrbitMetrics, orbit_metrics
from analysis.orbit_search import SearchBox, SearchResult, search_box, search_orbits
from analysis.return_maps import MapEvaluation, SectionError, StroboscopicMap, TouchdownMap, make_map

__all__ = [
    "STATUSES", "FixedPointSolver", "MapEvaluation", "Orbit", "OrbitMetrics", "SectionError",
    "StroboscopicMap", "TouchdownMap", "classify", "find_orbits", "make_map", "model_for",
    "orbit_metrics", "same_orbit", "SearchBox", "SearchResult", "search_box", "search_orbits",
]
