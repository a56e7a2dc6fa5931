"""The 1-DoF vertical ball-hand-floor model and its event-located integration.

Model (docs/model.rst, "The 1-DoF hybrid system"): state ``x = (z, v)``, height of the ball centre
and its velocity; floor contact by Hunt-Crossley while ``δ_F = r − z > 0``;
hand contact by the cantilever fingers while ``δ_H = z + r − z_H(t) > 0``;
``m·dv/dt = −m·g + F_F + F_H``. It is the 6-DoF ball of :mod:`sim.ball`
restricted to the hand's axis, without spin, touching the fingers at the
contact distance l: both evaluate the same laws of :mod:`sim.contact`
(``tests/test_ball.py`` checks that the accelerations agree). Both contacts at
once cannot happen: the parameter checks keep the hand's lowest point above a
ball lying on the floor.

Three modules, one concept each:

* :mod:`sim.vertical.steps` — the symbolic step of each contact mode
  (closed-form flights, Taylor-series contacts, events located in the CasADi
  graph, exact derivatives, the step's metrics);
* :mod:`sim.vertical.model` — :class:`VerticalModel`, which compiles the
  steps and drives them (one trajectory, or many starts in lockstep), and
  :func:`model_of`, the model of a parameter set;
* :mod:`sim.vertical.records` — what an integration returns: steps with
  their polynomials, sensitivities, trajectories, batch results, failures;
* :mod:`sim.vertical.arm_hand` — the hand model ``"arm"``: the arm's hand as
  its effective vertical mass behind the impedance, which adds the hand's
  deflection from its command and its rate to the state (z, v, e, ė).
"""

from sim.vertical.model import VerticalModel, model_of
from sim.vertical.records import BatchResult, HybridTrajectory, IntegrationFailure, Segment, Sensitivity
from sim.vertical.steps import (CONTACTS, FLOOR, HAND, MODEL_KEYS, SUMMARY, StepBuilder,
                                TaylorSettings)

__all__ = ["BatchResult", "CONTACTS", "FLOOR", "HAND", "HybridTrajectory", "IntegrationFailure",
           "MODEL_KEYS", "SUMMARY", "Segment", "Sensitivity", "StepBuilder", "TaylorSettings",
           "VerticalModel", "model_of"]
