"""The finger reading (:mod:`analysis.finger_reading`): n_f = 1, 2, 3 beams
of width b on the 1-DoF model against an independent closed form, and on the
robots (slow tier)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from analysis.finger_reading import (PAPER_PEAK_FORCE, FingerReadingStudy, ModelRun,
                                     finger_reading_study, hand_stiffness, run_reading)
from analysis.fixed_points import FixedPointSolver
from analysis.orbit_search import dribbling_orbit
from analysis.report_preset import QUICK_PRESET
from sim import ParameterError

#: The quick preset's readings on the 1-DoF model alone.
ONE_DOF = replace(QUICK_PRESET, finger_robots=())


@pytest.fixture(scope="module")
def one_dof_study(params):
    return finger_reading_study(params, ONE_DOF)


def test_more_beams_give_a_stiffer_hand_a_larger_force_and_a_shorter_contact(one_dof_study):
    readings = one_dof_study.readings
    assert [r.fingers for r in readings] == [1, 2, 3]
    assert one_dof_study.models == ("one_dof",)
    k = np.array([r.hand_stiffness for r in readings])
    # K_H = n_f·3·E·b·h³/(12·l³): 911.46 N/m a beam at the defaults.
    np.testing.assert_allclose(k, 3 * 2.1e11 * 0.030 * 1e-9 / 12 / 0.12**3 * np.arange(1, 4),
                               rtol=1e-12)
    runs = [r.run("one_dof") for r in readings]
    assert all(run.status == "stable" and run.dribbles and run.reason is None for run in runs)
    force = [run.peak_hand_force for run in runs]
    contact = [run.hand_contact_time for run in runs]
    assert force[0] < force[1] < force[2]
    assert contact[0] > contact[1] > contact[2]
    assert all(0 < run.spectral_radius < 1 for run in runs)
    # One beam is the reading nearest the paper's 20 N (Fig. 14).
    assert one_dof_study.reference_model == "one_dof"
    assert one_dof_study.closest_to_paper().fingers == 1
    header, rows = one_dof_study.table()
    assert len(rows) == 3 and len(header) == len(rows[0])
    assert rows[0][5] == pytest.approx(force[0] / PAPER_PEAK_FORCE)


def _impact(params):
    """The 1-DoF orbit's contact: (v_rel at impact [m/s], mean hand
    acceleration over the contact [m/s²], orbit) from a dense sampling of its
    trajectory over one period."""
    solver = FixedPointSolver(params)
    orbit = dribbling_orbit(params)
    period = params.trajectory.period
    traj = solver.model.integrate(orbit.strobe_state, 0.0, solver.p, t_end=period, dense=True)
    t, x = traj.dense()
    fine = np.linspace(0.0, period, 100_001)  # 4 µs, some 10⁴ samples a contact
    states = np.vstack([np.interp(fine, t, x[0]), np.interp(fine, t, x[1])])
    sig = solver.model.signals(fine, states, solver.p)
    inside = np.flatnonzero(sig["hand_penetration"] > 0)
    first, last = inside[0], inside[-1]
    v_rel = states[1, first] - sig["hand_velocity"][first]
    acceleration = (sig["hand_velocity"][last] - sig["hand_velocity"][first]) / (fine[last]
                                                                                - fine[first])
    return v_rel, acceleration, orbit


@pytest.mark.parametrize("fingers", [1, 2, 3])
def test_the_1dof_peak_follows_the_spring_energy_balance(params, fingers):
    """A massless linear spring K_H met at the relative speed v_rel stores the
    ball's relative kinetic energy: F_peak = sqrt(K_H·m_B)·|v_rel|, over half
    a period π·sqrt(m_B/K_H). The hand is no inertial frame: during the
    contact it decelerates at some −13 to −18 m/s², which presses the ball
    into the fingers with c = m_B·(−g − a_H) ≈ 0.9 N, so the spring-mass
    oscillation about that load gives F_peak = c + sqrt(c² + K_H·m_B·v_rel²)
    at the mean a_H. The closed form with it is within 2 % (the hand's
    acceleration changes by a third over the contact), without it a lower
    bound within 8 %."""
    reading = params.replace(**{"hand.fingers": fingers})
    k, m = hand_stiffness(reading), reading.ball.mass
    v_rel, a_hand, orbit = _impact(reading)
    assert v_rel > 0  # the ball, risen from the floor, meets the fingers from below
    peak = orbit.metrics.peak_hand_force
    plain = math.sqrt(k * m) * abs(v_rel)
    load = m * (-reading.gravity - a_hand)
    loaded = load + math.sqrt(load**2 + k * m * v_rel**2)
    assert 0.92 * peak < plain < peak
    assert loaded == pytest.approx(peak, rel=0.02)
    assert orbit.metrics.hand_contact_time == pytest.approx(math.pi * math.sqrt(m / k),
                                                            rel=0.05)


def test_a_failed_run_is_a_status_with_its_reason(params):
    # At A = 2 cm the hand cannot sustain a bounce: no orbit, and nothing for
    # the 6-DoF run to start on; the study goes on.
    reading = run_reading(params.replace(**{"trajectory.amplitude": 0.02}), 1,
                             robots=("ideal",))
    one_dof, ideal = reading.runs
    assert (one_dof.model, one_dof.status) == ("one_dof", "no-orbit")
    assert (ideal.model, ideal.status) == ("ideal", "no-orbit")
    assert "no 1-DoF orbit to start on" in ideal.reason
    assert math.isnan(ideal.peak_hand_force) and not reading.dribbles
    study = FingerReadingStudy((reading,), 10.0)
    assert study.reference_model == "ideal" and study.closest_to_paper() is None


def test_a_robot_not_allowed_is_named(params):
    with pytest.raises(ParameterError, match="robots.*allowed: ideal, lwr"):
        run_reading(params, 1, robots=("kuka",))
    with pytest.raises(ParameterError, match="finger_readings"):
        replace(QUICK_PRESET, finger_readings=(0, 1))
    with pytest.raises(ParameterError, match="finger_robots"):
        replace(QUICK_PRESET, finger_robots=("kuka",))


def test_a_degraded_run_dribbles_a_lost_one_does_not():
    kept = ModelRun("lwr", "degraded", "observer_error 0.0118 > 0.01", 23.8, 0.041)
    lost = ModelRun("ideal", "lost", "ball left the hand", math.nan, math.nan)
    assert kept.dribbles and not lost.dribbles


@pytest.mark.slow
def test_the_readings_on_the_robots(params):
    """Every reading dribbles on the ideal robot and on the arm, with the
    1-DoF model's ordering of the force, and one beam is nearest the paper's
    20 N on the arm."""
    study = finger_reading_study(params, QUICK_PRESET)
    assert study.models == ("one_dof", "ideal", "lwr")
    for model in study.models:
        runs = [r.run(model) for r in study.readings]
        assert all(run.dribbles for run in runs), [(r.status, r.reason) for r in runs]
        force = [run.peak_hand_force for run in runs]
        assert force[0] < force[1] < force[2]
    for reading in study.readings:
        # The ideal robot moves the hand as commanded: the 1-DoF contact.
        assert reading.run("ideal").peak_hand_force == pytest.approx(
            reading.run("one_dof").peak_hand_force, rel=0.02)
    assert study.reference_model == "lwr" and study.closest_to_paper().fingers == 1
