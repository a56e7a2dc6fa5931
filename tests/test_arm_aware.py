"""The arm-aware 1-DoF model (hand model "arm"): the hand as the arm's
effective vertical mass behind its impedance, state (z, v, e, ė).

Checked against an independent integration (scipy's DOP853 with its events),
its own finite differences, the ideal hand in the limit of a stiff and heavy
one, the energy balance of an orbit and the two sections' multipliers.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from analysis.arm_aware import arm_aware_orbits, lifted_point
from analysis.fixed_points import FixedPointSolver
from analysis.return_maps import make_map
from sim import VerticalModel
from sim.contact import finger_stiffness
from sim.vertical.steps import ARM_KEYS, MODEL_KEYS
from tests.command_line import run_cli

ARM = slice(len(MODEL_KEYS), len(MODEL_KEYS) + len(ARM_KEYS))


@pytest.fixture(scope="module")
def arm_model(params):
    # The virtual machine: no compilation in the fast tier (the CLI test compiles).
    return VerticalModel(params.trajectory.hand_trajectory(), compile=False, hand_model="arm")


@pytest.fixture(scope="module")
def arm_p(params, arm_model):
    return arm_model.parameter_vector(params)


@pytest.fixture(scope="module")
def arm_orbit(params, arm_model, nominal_orbit):
    solver = FixedPointSolver(params, model=arm_model)
    orbit = solver.refine(lifted_point(nominal_orbit.strobe_state))
    assert orbit.status == "stable", orbit.reason
    return orbit


def _free(t, y, lam, k, d):
    return [y[1], -(d * y[1] + k * y[0]) / lam]


@pytest.mark.parametrize("ratio", [0.3, 0.95, 1.0, 1.7])
def test_the_free_hand_in_closed_form_matches_an_ode_solve(arm_model, arm_p, ratio):
    """e(s), ė(s) of the free impedance, under-, critically and overdamped,
    against DOP853 at rtol 1e-13: 1e-12 m and 1e-11 m/s over 0.3 s."""
    import casadi as ca
    from sim.vertical.steps import free_deflection

    lam, k = 1.7, 1500.0
    d = 2 * ratio * np.sqrt(k * lam)
    e0, s = ca.SX.sym("e0", 2), ca.SX.sym("s")
    sym = dict(zip(ARM_KEYS, (lam, k, d)))
    fn = ca.Function("free", [e0, s], [ca.vertcat(*free_deflection(e0[0], e0[1], sym)(s)[:2])])
    times = np.linspace(0.0, 0.3, 7)
    ref = solve_ivp(_free, (0, 0.3), [2e-3, -0.05], args=(lam, k, d), method="DOP853",
                    rtol=1e-13, atol=1e-16, t_eval=times)
    closed = np.hstack([np.array(fn([2e-3, -0.05], t)) for t in times])
    assert np.max(np.abs(closed[0] - ref.y[0])) < 1e-12
    assert np.max(np.abs(closed[1] - ref.y[1])) < 1e-11


def _reference_period(params, arm_model, p, x0):
    """One period of the hybrid 4-state model by DOP853, restarted at every
    contact switch (its events), from the same contact laws written out here."""
    from sim.contact import hunt_crossley_force

    g, m, r = params.gravity, params.ball.mass, params.ball.radius
    k_f, d_f = params.floor.stiffness, params.floor.damping
    h = params.hand
    k_h = finger_stiffness(h.fingers, h.youngs_modulus, h.finger_width, h.finger_thickness,
                           h.contact_distance)
    lam, k_z, d_z = p[ARM]

    motion = arm_model.steps.hand_motion_function

    def command(t):
        return [float(c) for c in motion(t, p)]

    def rhs(t, y):
        z, v, e, de = y
        pen_h = z + r - command(t)[0] - e
        pen_f = r - z
        f_h = k_h * pen_h if pen_h > 0 else 0.0
        f_f = float(hunt_crossley_force(pen_f, -v, k_f, d_f)) if pen_f > 0 else 0.0
        return [v, -g + (f_f - f_h) / m, de, (f_h - d_z * de - k_z * e) / lam]

    def floor(t, y):
        return r - y[0]

    def hand(t, y):
        return y[0] + r - command(t)[0] - y[2]

    floor.terminal = hand.terminal = True
    t, y, end = 0.0, np.asarray(x0, float), params.trajectory.period
    while t < end:
        sol = solve_ivp(rhs, (t, end), y, method="DOP853", rtol=1e-12, atol=1e-14,
                        events=(floor, hand))
        t, y = sol.t[-1], sol.y[:, -1]
        if sol.status == 1:
            # Step past the switch, so that the event does not stop the next leg at once.
            nudge = solve_ivp(rhs, (t, t + 1e-9), y, method="DOP853", rtol=1e-12, atol=1e-14)
            t, y = nudge.t[-1], nudge.y[:, -1]
    return y


def test_the_strobe_map_matches_an_independent_integration(params, arm_model, arm_p,
                                                           arm_orbit):
    """P_S from a start off the orbit (the ball 5 mm higher, the hand 1 mm
    deflected and moving): the Taylor/closed-form engine against DOP853 with
    events, 1e-8 in every state."""
    x0 = arm_orbit.strobe_state + np.array([5e-3, 0.0, 1e-3, 0.02])
    mine = arm_model.integrate(x0, 0.0, arm_p, periods=1).x_end
    ref = _reference_period(params, arm_model, arm_p, x0)
    assert np.max(np.abs(mine - ref)) < 1e-8


@pytest.mark.parametrize("section", ["strobe", "floor"])
def test_the_map_jacobians_match_finite_differences(params, arm_model, arm_p, arm_orbit,
                                                     section):
    """DP (4×4) and ∂P/∂p for Λ_z, K_z, D_z and the amplitude, against central
    differences, at the arm-aware orbit: relative 1e-6."""
    solver = FixedPointSolver(params, section, model=arm_model)
    point = arm_orbit.state if section == "strobe" else \
        solver.map.from_strobe(arm_orbit.strobe_state)
    ev = solver.map.evaluate(point, jacobian=True, parameters=True)
    steps = np.array([1e-6, 1e-5, 1e-7, 1e-5]) if section == "strobe" else \
        np.array([1e-7, 1e-5, 1e-7, 1e-5])
    fd = np.zeros((4, 4))
    for j in range(4):
        dp = np.zeros(4)
        dp[j] = steps[j]
        # The lifted image is residual + point (the phase not wrapped).
        fd[:, j] = ((solver.map.evaluate(point + dp).residual + point + dp)
                    - (solver.map.evaluate(point - dp).residual + point - dp)) / (2 * steps[j])
    scale = np.max(np.abs(ev.jacobian))
    assert np.max(np.abs(fd - ev.jacobian)) < 1e-6 * scale
    amplitude = MODEL_KEYS.index("trajectory.amplitude")
    for index in [amplitude, *range(ARM.start, ARM.stop)]:
        h = 1e-6 * max(abs(arm_p[index]), 1e-3)
        up, down = arm_p.copy(), arm_p.copy()
        up[index] += h
        down[index] -= h
        diff = (make_map(section, arm_model, up).evaluate(point).residual
                - make_map(section, arm_model, down).evaluate(point).residual) / (2 * h)
        exact = ev.parameter_jacobian[:, index]
        assert np.max(np.abs(diff - exact)) < 1e-6 * max(np.max(np.abs(exact)), 1e-9), index


def test_a_stiff_and_heavy_hand_is_the_ideal_hand(params, model, arm_model, arm_p,
                                                  nominal_orbit):
    """Λ_z, K_z and D_z scaled together by s (the hand's frequency and damping
    ratio kept, its deflection ∝ 1/s): at s = 1e12 the arm-aware model is the
    ideal hand's to 1e-9 (map image, fixed point and the ball's multipliers),
    and the difference falls like 1/s (the limit, not a coincidence)."""
    p_ideal = model.parameter_vector(params)
    x0 = nominal_orbit.strobe_state + np.array([2e-3, 0.01])
    ideal = model.integrate(x0, 0.0, p_ideal, periods=1).x_end
    gaps = {}
    for scale in (1e3, 1e6, 1e12):
        p = arm_p.copy()
        p[ARM] *= scale
        gaps[scale] = np.max(np.abs(arm_model.integrate(lifted_point(x0), 0.0, p,
                                                        periods=1).x_end[:2] - ideal))
    assert gaps[1e12] < 1e-9
    assert 3e2 < gaps[1e3] / gaps[1e6] < 3e3
    p = arm_p.copy()
    p[ARM] *= 1e12
    solver = FixedPointSolver(params, model=arm_model)
    solver.p, solver.map = p, make_map("strobe", arm_model, p)
    stiff = solver.refine(lifted_point(nominal_orbit.strobe_state))
    assert np.max(np.abs(stiff.strobe_state[:2] - nominal_orbit.strobe_state)) < 1e-9
    # Two multipliers are the ball's, the other two the hand's own free mode.
    ball = sorted(stiff.multipliers, key=lambda m: -abs(m))[:2]
    expected = sorted(nominal_orbit.multipliers, key=lambda m: m.imag)
    assert np.max(np.abs(np.sort_complex(np.array(ball)) - np.sort_complex(expected))) < 1e-8


def test_both_sections_give_the_same_multipliers(params, arm_model, arm_orbit):
    """The four multipliers on the strobe and on the touchdown section: 1e-8."""
    floor = FixedPointSolver(params, "floor", model=arm_model)
    orbit = floor.refine(floor.map.from_strobe(arm_orbit.strobe_state))
    assert orbit.status == "stable"
    assert np.max(np.abs(np.sort_complex(orbit.multipliers)
                         - np.sort_complex(arm_orbit.multipliers))) < 1e-8


def test_the_orbit_balances_its_energy_and_the_hand_yields(arm_orbit, nominal_orbit):
    """Over a period the fingers give the ball what the floor takes (1e-9
    relative); the yielding hand gives less than the ideal one and the ball
    rises less."""
    m = arm_orbit.metrics
    assert abs(m.hand_work - m.floor_dissipation) < 1e-9 * m.hand_work
    assert m.hand_work < nominal_orbit.metrics.hand_work
    assert m.apex_height < nominal_orbit.metrics.apex_height
    assert abs(arm_orbit.strobe_state[2]) < 5e-3  # deflection [m] at phase 0


def test_arm_aware_orbits_continue_the_ideal_hands(params, arm_orbit):
    """:func:`arm_aware_orbits` from the ideal hand's complete search reaches
    the same orbit as Newton from the lifted 1-DoF orbit."""
    result = arm_aware_orbits(params)
    assert result.orbits and result.explanation is None
    assert np.max(np.abs(result.orbits[0].state - arm_orbit.state)) < 1e-7


def test_fixed_point_robot_lwr_json(monkeypatch):
    """``dribble fixed-point --robot lwr --json``: four coordinates, four
    multipliers, the arm's hand; a wrong --guess is named with what is allowed."""
    monkeypatch.setenv("DRIBBLE_COMPILE", "0")
    proc = run_cli("fixed-point", "--robot", "lwr", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["status"] == "stable" and out["robot"] == "lwr"
    assert len(out["state"]) == 4 and len(out["multipliers"]) == 4
    assert set(out["arm_hand"]) == {"effective_mass", "stiffness", "damping", "damping_ratio",
                                    "natural_frequency"}
    bad = run_cli("fixed-point", "--robot", "lwr", "--guess", "0.1,2,3")
    assert bad.returncode == 2
    assert "--guess" in bad.stderr and "four numbers" in bad.stderr


def test_the_schur_conditions_are_the_eigenvalues_test():
    """The NLP's stability conditions for a 4×4 monodromy matrix (the bilinear
    map and Routh-Hurwitz) hold exactly when every eigenvalue lies inside the
    unit circle: 4000 random matrices, the characteristic polynomial's
    coefficients those of numpy to 1e-12."""
    import casadi as ca

    from analysis.optimal.constraints import (bilinear_coefficients, characteristic_coefficients,
                                              hurwitz_conditions)

    rng = np.random.default_rng(7)
    disagree = 0
    for _ in range(4000):
        matrix = rng.normal(size=(4, 4)) * rng.uniform(0.1, 0.6)
        coefficients = [float(c) for c in characteristic_coefficients(ca.DM(matrix))]
        np.testing.assert_allclose(coefficients[::-1], np.poly(matrix), atol=1e-12)
        conditions = [float(c) for c in hurwitz_conditions(bilinear_coefficients(coefficients))]
        stable = np.max(np.abs(np.linalg.eigvals(matrix))) < 1
        disagree += all(c > 0 for c in conditions) != stable
    assert disagree == 0


def test_the_boundary_conditions_in_four_dimensions():
    """The second compound matrix has the products λ_i·λ_j as eigenvalues, and
    the flip, fold and Neimark-Sacker conditions vanish for a 4×4 Jacobian
    with a multiplier at −1, at +1, and a pair on the unit circle."""
    from analysis.boundaries import _char, second_compound

    rng = np.random.default_rng(3)
    matrix = rng.normal(size=(4, 4))
    lam = np.linalg.eigvals(matrix)
    products = np.sort_complex(np.array([lam[i] * lam[j] for i in range(4) for j in range(i + 1, 4)]))
    assert np.allclose(np.sort_complex(np.linalg.eigvals(second_compound(matrix))), products)
    basis = rng.normal(size=(4, 4))

    def with_multipliers(block):
        return basis @ block @ np.linalg.inv(basis)

    rot = 0.3
    cases = {"flip": np.diag([-1.0, 0.5, 1e-5, 2e-5]),
             "fold": np.diag([1.0, 0.5, 1e-5, 2e-5]),
             "neimark-sacker": np.block([[np.array([[np.cos(rot), -np.sin(rot)],
                                                    [np.sin(rot), np.cos(rot)]]), np.zeros((2, 2))],
                                         [np.zeros((2, 2)), np.diag([1e-5, 2e-5])]])}
    for kind, block in cases.items():
        assert abs(_char(with_multipliers(block), kind)) < 1e-9, kind
        assert abs(_char(with_multipliers(0.9 * block), kind)) > 1e-3, kind


def test_a_region_spec_carries_its_robot(params):
    """``robot`` travels through the spec's JSON (the tasks of a sweep) and a
    wrong one is named with what is allowed."""
    from analysis.regions import Axis, GridError, RegionSpec

    spec = RegionSpec(params, Axis.parse("trajectory.amplitude=0.15:0.2:2", "--x"),
                      Axis.parse("trajectory.period=0.38:0.4:2", "--y"), robot="lwr")
    again = RegionSpec.from_json(spec.to_json())
    assert again.robot == "lwr" and again.states == 4
    solver = again.solver(again.point_params(0, 0))
    assert solver.model.n_x == 4
    with pytest.raises(GridError, match="--robot"):
        RegionSpec(params, spec.x, spec.y, robot="puma").validate()


@pytest.mark.slow
def test_region_robot_lwr_sweeps_the_arm_aware_model(tmp_path):
    """``dribble region --robot lwr`` on a 2×2 grid about the default point:
    every point stable, the dataset's fixed points (four coordinates) those
    of :func:`arm_aware_orbits` at each point to 1e-7."""
    import xarray as xr

    from sim import load_parameters

    out = tmp_path / "region"
    proc = run_cli("region", "--robot", "lwr", "--x", "trajectory.amplitude=0.18:0.2:2",
                   "--y", "trajectory.period=0.39:0.4:2", "--out", str(out), "--json",
                   timeout=1800)
    assert proc.returncode == 0, proc.stderr
    ds = xr.open_dataset(out / "region.nc")
    assert ds.attrs["robot"] == "lwr" and list(ds["coordinate"].values) == ["z", "v", "e", "de"]
    assert (ds["status"].values == 0).all()
    base = load_parameters()
    for j, period in enumerate(ds["y"].values):
        for i, amplitude in enumerate(ds["x"].values):
            point = base.replace(**{"trajectory.amplitude": float(amplitude),
                                    "trajectory.period": float(period)})
            expected = arm_aware_orbits(point).orbits[0].state
            assert np.max(np.abs(ds["state"].values[j, i, 0] - expected)) < 1e-7


def test_an_infinitely_stiff_impedance_is_the_ideal_hand(params, model, arm_model, arm_p,
                                                         nominal_orbit):
    """K_z alone raised to 1e12 N/m (D_z with √K_z, the damping ratio kept;
    Λ_z as it is): one period from a start off the orbit is the ideal hand's
    to 1e-9 in z and v, and the gap falls like 1/K_z (1e9 against 1e11 N/m),
    the limit and not a coincidence. The Taylor steps shrink like 1/√K_z
    (some 20 000 over the period at 1e12)."""
    x0 = nominal_orbit.strobe_state + np.array([2e-3, 0.01])
    ideal = model.integrate(x0, 0.0, model.parameter_vector(params), periods=1).x_end
    stiffness, damping = ARM.start + 1, ARM.start + 2
    gaps = {}
    for k_z in (1e9, 1e11, 1e12):
        p = arm_p.copy()
        p[damping] *= np.sqrt(k_z / p[stiffness])
        p[stiffness] = k_z
        end = arm_model.integrate(lifted_point(x0), 0.0, p, periods=1, max_steps=100000).x_end
        gaps[k_z] = np.max(np.abs(end[:2] - ideal))
    assert gaps[1e12] < 1e-9
    assert 30 < gaps[1e9] / gaps[1e11] < 300
