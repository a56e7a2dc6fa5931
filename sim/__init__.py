"""Models and their integration: the shared simulation layer.

Architecture of the toolkit::

    sim  (parameters, contact laws; the 1-DoF hybrid model with Taylor-series
          steps and events located in the CasADi graph; the 6-DoF ball, its
          tick integrator, the sensor, the closed loop and the scenarios;
          compiled and cached)
     ├──> analysis     (return maps, fixed points, regions, optimal control,
     │                  validation of the analysis on the 6-DoF model)
     └──> controllers  (hand trajectories, lateral control, the observer:
                 │      control laws that take signals and never import sim)
    reports  (figures and tables; only reads results)   cli (the `dribble` command)

The 1-DoF model (:mod:`sim.vertical`) and the 6-DoF ball (:mod:`sim.ball`)
share every contact law (:mod:`sim.contact`): the first is the second
restricted to the hand's axis. ``sim`` uses ``controllers`` for the hand
motion and, in :mod:`sim.closed_loop`, for the laws it runs in its loop.
"""

from sim.contact import finger_stiffness, hunt_crossley_force, spring_force
from sim.parameters import (ParameterError, ParameterSet, default_parameters,
                            load_parameters, parse_assignment)
from sim.vertical import (CONTACTS, MODEL_KEYS, HybridTrajectory, IntegrationFailure,
                          Segment, Sensitivity, VerticalModel, model_of)

__all__ = [
    "CONTACTS", "MODEL_KEYS", "HybridTrajectory", "IntegrationFailure", "ParameterError",
    "ParameterSet", "Segment", "Sensitivity", "VerticalModel", "default_parameters",
    "finger_stiffness", "hunt_crossley_force", "load_parameters", "model_of",
    "parse_assignment", "spring_force",
]
