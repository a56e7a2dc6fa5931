"""Shared fixtures of the test suite (pytest finds them here; helpers that
tests import live in :mod:`tests.command_line`)."""

from __future__ import annotations

import pytest

from analysis import FixedPointSolver, best_orbit
from sim import default_parameters, model_of


@pytest.fixture(scope="session")
def params():
    """The shipped default parameter set (MODEL.md Section 2)."""
    return default_parameters()


@pytest.fixture(scope="session")
def model(params):
    return model_of(params)


@pytest.fixture(scope="session")
def nominal_orbit(params):
    """The nominal period-1 orbit on the stroboscopic section."""
    orbit = best_orbit(FixedPointSolver(params, "strobe"))
    assert orbit.is_orbit, orbit.reason
    return orbit
