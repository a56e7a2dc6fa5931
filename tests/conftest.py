"""Shared problem factories of the test suite (one place, reused by every test)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from analysis import FixedPointSolver, model_for
from sim import default_parameters

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def params():
    """The shipped default parameter set (MODEL.md Section 2)."""
    return default_parameters()


@pytest.fixture(scope="session")
def model(params):
    return model_for(params.trajectory.shape)


@pytest.fixture(scope="session")
def nominal_orbit(params):
    """The nominal period-1 orbit on the stroboscopic section."""
    orbit = FixedPointSolver(params, "strobe").solve()
    assert orbit.is_orbit, orbit.reason
    return orbit


def run_cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``dribble`` as a user would (a subprocess), from the repository root."""
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "cli.main", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)
