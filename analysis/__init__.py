"""Analysis of the dribbling cycle on the models of :mod:`sim`.
"""

from analysis.fixed_points import STATUSES, FixedPointSolver, Orbit, classify, same_orbit
from analysis.metrics import OrbitMetrics, orbit_metrics
from analysis.orbit_search import SearchBox, SearchResult, best_orbit, search_box, search_orbits
from analysis.return_maps import MapEvaluation, SectionError, StroboscopicMap, TouchdownMap, make_map
