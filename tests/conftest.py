"""Shared fixtures of the test suite (pytest finds them here; helpers that
tests import live in :mod:`tests.command_line`)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from analysis import FixedPointSolver, best_orbit
from sim import default_parameters, model_of
from tests.command_line import run_cli


@pytest.fixture(scope="session")
def params():
    """The shipped default parameter set (docs/parameters.rst)."""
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


# --- optima and the task-tuned sine, solved once per test run ---------------------
# (tests/test_optimal.py, test_robust_optima.py, test_comparison_measures.py,
# test_trajectory_measures.py and test_scenarios.py share them)

def optimum_cache(params, folder):
    """``solved(objective, codesign=False, robust=False)``: the optimum of that
    problem at ``params`` (``for_baseline``) and its trajectory file in
    ``folder`` (None for a failed solve), solved at the first request and
    kept."""
    from analysis.optimal import OptimalControlProblem
    from analysis.optimal.workflow import optimize, write_optimum

    cache = {}

    def solved(objective: str, codesign: bool = False, robust: bool = False):
        key = (objective, codesign, robust)
        if key not in cache:
            result = optimize(OptimalControlProblem.for_baseline(params, objective, codesign,
                                                                 robust=robust))
            name = f"{objective}{'-codesign' if codesign else ''}{'-robust' if robust else ''}"
            cache[key] = (result, write_optimum(result, folder / f"{name}.json")
                          if result.ok else None)
        return cache[key]

    return solved


@pytest.fixture(scope="session")
def solved_optimum(params, tmp_path_factory):
    """``solved_optimum(objective, codesign=False, robust=False)``: the optimum
    of that problem at the default point and its trajectory file
    (:func:`optimum_cache`), kept for the rest of the run. Tests read them;
    none may change them."""
    return optimum_cache(params, tmp_path_factory.mktemp("optima"))


@pytest.fixture(scope="session")
def task_sine(params, nominal_orbit):
    """The plain sine tuned to the paper's task (its period and apex,
    :func:`analysis.optimal.initial_guess.sine_for_task`)."""
    from analysis.optimal.initial_guess import sine_for_task

    sine = sine_for_task(params, nominal_orbit.metrics.apex_height)
    assert sine is not None
    return sine


# --- the nominal runs and the quick report, once per test run -----------------------

@pytest.fixture(scope="session")
def nominal_start(params, nominal_orbit):
    """The ball's state at hand phase 0 on the nominal orbit, where every scenario starts."""
    from analysis.validation import orbit_start

    return orbit_start(params, nominal_orbit)


@pytest.fixture(scope="session")
def nominal_apex(params, nominal_orbit):
    """The nominal orbit's apex, which the verdict's ``apex_error`` judges [m]."""
    from analysis.validation import task_apex

    return task_apex(params, nominal_orbit)


@pytest.fixture(scope="session")
def nominal_run(params, nominal_start, nominal_apex):
    """``nominal_run(scenario)``: the scenario at the default parameters over
    its own duration on the ideal robot, judged against the nominal apex,
    simulated at the first request and kept for the run. Tests read it; none
    may change it."""
    from sim.scenarios import simulate

    cache = {}

    def run(name: str):
        if name not in cache:
            cache[name] = simulate(params, name, nominal_start, progress=False,
                                   task_apex=nominal_apex)
        return cache[name]

    return run


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory) -> Path:
    """The quick report's directory: ``$DRIBBLE_REPORT_DIR`` when set (CI
    builds it once with ``make report-quick`` and its documentation checks
    read the same), else ``dribble report --quick`` run here once."""
    given = os.environ.get("DRIBBLE_REPORT_DIR")
    if given:
        folder = Path(given).resolve()
        assert (folder / "index.html").is_file() and (folder / "manifest.json").is_file(), \
            f"DRIBBLE_REPORT_DIR={given}: no quick report there (make report-quick)"
        return folder
    folder = tmp_path_factory.mktemp("report")
    proc = run_cli("report", "--quick", "--out", str(folder), timeout=1800)
    assert proc.returncode == 0, f"stdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
    return folder
