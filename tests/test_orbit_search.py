"""The complete orbit search against a brute force with the independent scipy baseline."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis import FixedPointSolver, best_orbit
from analysis.orbit_search import search_box, search_orbits
from analysis.scipy_baseline import ScipyDribbler
from analysis.scipy_baseline import brute_force_orbits, touchdown_starts
from tests.command_line import run_cli

STATE_AGREEMENT = 1e-7
MULTIPLIER_AGREEMENT = 1e-6

#: The point of the issue: a stable orbit that the old settling seeds missed.
MISSED_POINT = {"trajectory.amplitude": 0.15, "trajectory.offset": 0.65}

#: (overrides, k, what brute force finds): "attractor" — at least one orbit,
#: which the search must find too; "none" — nothing, and the search must not
#: find any orbit either.
POINTS = [
    pytest.param(MISSED_POINT, 1, "attractor", id="issue-point-stable-and-unstable",
                 marks=pytest.mark.slow),
    pytest.param({}, 1, "attractor", id="nominal-stable", marks=pytest.mark.slow),
    pytest.param({"hand.finger_thickness": 0.0005}, 1, "attractor", id="soft-hand-stable",
                 marks=pytest.mark.slow),
    pytest.param({"trajectory.amplitude": 0.3}, 2, "attractor", id="flip-region-period-2",
                 marks=pytest.mark.slow),
    pytest.param({"trajectory.shape": "sine", "trajectory.amplitude": 0.1}, 2, "attractor",
                 id="sine-flip-region-period-2", marks=pytest.mark.slow),
    pytest.param({"trajectory.amplitude": 0.05, "trajectory.offset": 0.6}, 1, "none",
                 id="no-orbit"),
    pytest.param({"trajectory.amplitude": 0.1, "trajectory.offset": 0.4}, 1, "none",
                 id="no-orbit-low-hand"),
]


@pytest.mark.parametrize("overrides, k, expected", POINTS)
def test_search_finds_every_orbit_that_brute_force_finds(params, overrides, k, expected):
    """Brute force: 40 touchdowns (8 phases x 5 speeds spanning the lower box)
    settled by the scipy baseline and polished with its variational Jacobian.
    Every orbit it finds, the search finds with the same multipliers; every
    orbit the search finds is a fixed point of the baseline's P^k with the
    baseline's multipliers."""
    point = params.replace(**overrides)
    solver = FixedPointSolver(point, "strobe", k)
    box = search_box(solver)
    speeds = np.geomspace(box.speed_low, min(box.speed_high, 3 * box.speed_low), 5)
    starts = touchdown_starts(point, 8, speeds)
    if overrides is MISSED_POINT:
        # The issue's independent starts, from which brute force found the orbit.
        r, z0 = point.ball.radius, point.trajectory.offset
        starts += [(0.0, np.array([z, v])) for z in (r + 0.02, z0 - r - 0.02, 0.25)
                   for v in (-4.0, -2.0, 2.0, 4.0)]
    brute = brute_force_orbits(point, k, starts)
    found = search_orbits(solver, box)
    assert bool(brute) == (expected == "attractor"), [o["state"] for o in brute]
    if expected == "none":
        assert not found.orbits, [o.state for o in found.orbits]
    for orbit in brute:
        match = [o for o in found.orbits
                 if any(np.max(np.abs(s - orbit["state"])) < STATE_AGREEMENT
                        for s in _cycle_states(solver, o))]
        assert match, f"{overrides}: brute force found {orbit['state']}, the search did not"
        np.testing.assert_allclose(np.sort_complex(match[0].multipliers),
                                   np.sort_complex(orbit["multipliers"]),
                                   atol=MULTIPLIER_AGREEMENT)
    if overrides is MISSED_POINT:
        assert brute[0]["starts"] >= 3
    baseline = ScipyDribbler(point, rtol=1e-11, atol=1e-13)
    for orbit in found.orbits:
        assert orbit.metrics.hand_contacts == k and orbit.metrics.floor_contacts == k
        image, jac = baseline.strobe_jacobian(orbit.state, k)
        assert np.max(np.abs(image - orbit.state)) < 1e-9
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(jac)),
                                   np.sort_complex(orbit.multipliers), atol=MULTIPLIER_AGREEMENT)


def _cycle_states(solver, orbit):
    """The k strobe states of a period-k orbit."""
    from analysis import StroboscopicMap
    one = StroboscopicMap(solver.model, solver.p, 1)
    states = [orbit.state]
    for _ in range(solver.k - 1):
        states.append(one(states[-1]))
    return states


def test_the_issue_point_has_its_stable_orbit(params):
    orbit = best_orbit(FixedPointSolver(params.replace(**MISSED_POINT)))
    assert orbit.status == "stable"
    # With the default one-beam hand (three beams: (0.129639, -4.947914),
    # 0.2573 +- 0.5340j, apex 0.660 m); the scipy baseline's settle()
    # (analysis.scipy_baseline, independent of sim) iterates its own strobe map
    # from (0.1648, -4.956) to (0.16182333, -5.00607719), multipliers
    # 0.31774 +- 0.49297j by finite differences.
    np.testing.assert_allclose(orbit.state, [0.161823, -5.006077], atol=1e-6)
    np.testing.assert_allclose(sorted(orbit.multipliers, key=lambda m: m.imag),
                               [0.3178 - 0.4929j, 0.3178 + 0.4929j], atol=1e-4)
    assert orbit.metrics.apex_height == pytest.approx(0.668, abs=1e-3)


def test_no_orbit_states_the_searched_box(params):
    orbit = best_orbit(FixedPointSolver(params.replace(**{"trajectory.amplitude": 0.05,
                                               "trajectory.offset": 0.6})))
    assert orbit.status == "no-orbit"
    assert "searched touchdown phase in [0, 0.4) s x touchdown speed in [" in orbit.reason
    assert "24 x 24 starts" in orbit.reason


def test_box_bounds_follow_from_the_floor_and_the_hand(params):
    solver = FixedPointSolver(params)
    box = search_box(solver)
    # Lift-off from the lowest box speed just reaches the hand's lowest point.
    r, g = params.ball.radius, params.gravity
    reach = np.sqrt(2 * g * (params.trajectory.lowest_height - 2 * r))
    lift = solver.model.floor_bounce(box.speed_low, solver.p)[1]
    assert lift == pytest.approx(reach, rel=1e-3)
    # The nominal orbit's touchdown speed (4.36 m/s; 4.25 with three beams) lies well inside.
    assert box.speed_low < 4.25 < box.speed_high / 2


def test_a_floor_too_lossy_to_reach_the_hand_needs_no_search(params):
    orbit = best_orbit(FixedPointSolver(params.replace(**{"floor.damping": 3e4})))
    assert orbit.status == "no-orbit"
    assert "never reaches the hand" in orbit.reason and "K_F/D_F" in orbit.reason


def test_both_sections_find_the_same_orbits(params):
    point = params.replace(**MISSED_POINT)
    strobe = search_orbits(FixedPointSolver(point, "strobe")).orbits
    floor = search_orbits(FixedPointSolver(point, "floor")).orbits
    assert len(strobe) == len(floor) == 2
    for a, b in zip(strobe, floor):
        assert a.status == b.status
        np.testing.assert_allclose(np.sort_complex(a.multipliers), np.sort_complex(b.multipliers),
                                   atol=1e-8)
        np.testing.assert_allclose(a.strobe_state, b.strobe_state, atol=1e-9)


def test_cli_all_returns_every_orbit_of_the_issue_point():
    proc = run_cli("fixed-point", "--json", "--all", "--set", "trajectory.amplitude=0.15",
                   "--set", "trajectory.offset=0.65")
    assert proc.returncode == 0, proc.stderr
    orbits = json.loads(proc.stdout)["orbits"]
    assert [o["status"] for o in orbits] == ["stable", "unstable"]
    # The one-beam orbit, as in test_the_issue_point_has_its_stable_orbit.
    assert orbits[0]["state"] == pytest.approx([0.161823, -5.006077], abs=1e-6)
