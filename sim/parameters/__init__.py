"""Parameter sets: typed groups, the shipped defaults, merging and validation.

A parameter set is one TOML file (schema: docs/parameters.rst). The
defaults ship with the package in ``default_params.toml``; a user file is
merged over them and single keys can be overridden with ``--set KEY=VALUE``.
Everything is checked once, here, so that the models never see nonsense:
every violation raises :class:`ParameterError` naming the dotted key and the
allowed range.

Four modules, one concept each:

* :mod:`sim.parameters.fields` — one parameter: the metadata of its field
  (symbol, unit, range, type), the check of its value, :class:`ParameterError`;
* :mod:`sim.parameters.groups` — the groups, one frozen dataclass per table
  of the file (``BallParams``, ``FloorParams``, …);
* :mod:`sim.parameters.parameter_set` — :class:`ParameterSet`, the complete
  set: built from a tree or copied with keys replaced, checked as a whole
  (the constraints between keys); its dotted keys (``leaf_keys``,
  ``numeric_keys``, ``field_metadata``);
* :mod:`sim.parameters.loading` — resolving a set: the shipped defaults
  (``default_parameters``, their comments: ``provenance``), a user's file
  and ``--set`` overrides (``load_parameters``, ``parse_assignment``).

Every name is imported here, ``from sim.parameters import ParameterSet``, and
re-exported by :mod:`sim`.
"""

from sim.parameters.fields import ParameterError
from sim.parameters.groups import (TRAJECTORY_SHAPES, BallParams, FloorParams, FrictionParams,
                                   HandParams, ImpedanceParams, LateralParams, ObserverParams,
                                   RobotParams, SensorParams, TrajectoryParams, VerdictParams)
from sim.parameters.loading import (SHIPPED_PARAMETER_FILES, default_parameters, load_parameters,
                                    parameter_file, parse_assignment, provenance)
from sim.parameters.parameter_set import ParameterSet, field_metadata, leaf_keys, numeric_keys

__all__ = ["ParameterError", "FrictionParams", "BallParams", "FloorParams", "HandParams",
           "TrajectoryParams", "RobotParams", "ImpedanceParams", "SensorParams",
           "ObserverParams", "LateralParams", "VerdictParams", "ParameterSet",
           "TRAJECTORY_SHAPES", "default_parameters", "load_parameters", "parse_assignment",
           "field_metadata", "leaf_keys", "numeric_keys", "provenance", "SHIPPED_PARAMETER_FILES",
           "parameter_file"]
