"""The 6-DoF ball: free flight, friction on the floor, the finger stiffness
along the fingers, the 1-DoF model as its vertical restriction, and the tick
integrator against the 1-DoF engine."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis import FixedPointSolver, best_orbit
from sim.ball import STATE_SIZE, ball_derivatives, ball_parameter_vector, ball_symbols
from sim.contact import stribeck_coefficient
from sim.fastcall import PackedFunction
from sim.hand import HandPose
from sim.integrator import FULL_STATE, HAND_COEFFICIENTS, BallIntegrator

DT = 1e-3

# Tolerances, and why.
#: Free flight over 10 s: relative energy drift, quaternion norm and
#: orientation (RK4 substeps of the free rotation, round-off only).
FLIGHT_DRIFT = 1e-9
#: Angular momentum of the free flight [kg·m²/s]: no torque acts at all.
ANGULAR_MOMENTUM_DRIFT = 1e-12
#: Sliding friction against the steady LuGre force (relative): the bristles
#: lag the Stribeck curve by σ1·ds_ss/dt, kept below this share of g(v).
STEADY_FRICTION, BRISTLE_LAG_SHARE = 1e-3, 0.02
#: Rolling: the slip left [m/s] and the rolling speed against f_I·r·ω0/(1 + f_I) (relative).
ROLLING_SLIP, ROLLING_SPEED = 1e-6, 1e-4
#: Finger geometry [m] and the beam stiffness (relative): exact expressions,
#: round-off only; the stiffness by automatic differentiation (relative).
GEOMETRY, BEAM_STIFFNESS, STIFFNESS_AD = 1e-12, 1e-12, 1e-9
#: The 1-DoF model as the vertical restriction: the same laws [m/s²].
RESTRICTION = 1e-12
#: The tick integrator against the 1-DoF engine at kT [m, m/s], and their
#: energies (relative): two integrators, RK4 substeps and Taylor series.
MAP_AGREEMENT, ENERGY_AGREEMENT = 1e-9, 1e-8


@pytest.fixture(scope="module")
def tick():
    """The tick integrator in CasADi's virtual machine (no compilation)."""
    return PackedFunction(BallIntegrator().tick)


def hand_far_away() -> np.ndarray:
    """Hand coefficients that hold the hand 10 m up: no finger contact."""
    coef = np.zeros((6, 4))
    coef[2, 0] = 10.0
    return coef.ravel()


def run_ticks(tick, y, mode, p, coef, ticks: int):
    """Advance ``ticks`` ticks; returns the states after each and the last mode."""
    out = []
    for _ in range(ticks):
        tick.input[:] = np.concatenate([y, [mode, DT], coef, p])
        res = tick()
        assert res[FULL_STATE + 1] == 0, f"tick status {res[FULL_STATE + 1]}"
        y, mode = res[:FULL_STATE].copy(), res[FULL_STATE]
        out.append(y)
    return np.array(out), mode


def derivatives_function(params):
    """(x, hand coordinates, rates, flags) → (dx/dt, forces) for the ball."""
    x = ca.SX.sym("x", STATE_SIZE)
    coords = ca.SX.sym("c", 6)
    rates = ca.SX.sym("r", 6)
    floor_on, hand_on = ca.SX.sym("f"), ca.SX.sym("h")
    sym = ball_symbols(ca.DM(ball_parameter_vector(params)))
    hand = HandPose.from_coordinates(coords, rates)
    xdot, _, f = ball_derivatives(x, hand, sym, floor_on, hand_on)
    return ca.Function("d", [x, coords, rates, floor_on, hand_on],
                       [xdot, f.floor_force, f.hand_force, f.hand_normal, f.fingers.penetration,
                        f.fingers.distance, f.fingers.margin, f.floor_normal])


def test_free_flight_of_a_spinning_ball_conserves_energy_momentum_and_the_unit_quaternion(
        tick, params):
    p = np.array(ball_parameter_vector(params))
    m, r, g = params.ball.mass, params.ball.radius, params.gravity
    inertia = params.ball.inertia_factor * m * r * r
    y = np.zeros(FULL_STATE)
    y[0:3] = [0.1, -0.2, 600.0]  # 10 s of free fall stay far above the floor
    y[3:6] = [0.3, -0.1, 2.0]
    y[6:10] = Rotation.from_rotvec([0.2, -0.4, 0.1]).as_quat(scalar_first=True)
    omega = np.array([3.0, -7.0, 11.0])
    y[10:13] = omega
    states, _ = run_ticks(tick, y, 0, p, hand_far_away(), 10_000)

    def energy(s):
        return 0.5 * m * s[3:6] @ s[3:6] + 0.5 * inertia * s[10:13] @ s[10:13] + m * g * s[2]

    e0 = energy(y)
    assert max(abs(energy(s) - e0) for s in states[::97]) <= FLIGHT_DRIFT * abs(e0)
    assert np.max(np.abs(states[:, 10:13] * inertia - inertia * omega)) <= ANGULAR_MOMENTUM_DRIFT
    assert np.max(np.abs(np.linalg.norm(states[:, 6:10], axis=1) - 1)) <= FLIGHT_DRIFT
    # The orientation is the exact free rotation q(t) = exp(ω t / 2) ⊗ q0.
    exact = Rotation.from_rotvec(omega * 10.0) * Rotation.from_quat(y[6:10], scalar_first=True)
    q = states[-1, 6:10]
    assert min(np.abs(q - exact.as_quat(scalar_first=True)).max(),
               np.abs(q + exact.as_quat(scalar_first=True)).max()) <= FLIGHT_DRIFT


@pytest.mark.parametrize("sigma2", [0.0, 0.1])
def test_a_sliding_ball_reaches_the_lugre_steady_force_then_rolls(tick, params, sigma2):
    """On the floor, at rest vertically, spinning at 100 rad/s about x (7.5 m/s
    of slip): after the bristles' transient the friction is the steady LuGre
    force (g(v) + σ2·v)·|F_n| while the ball slides; the slip then vanishes and
    the ball rolls at f_I·r·ω0/(1 + f_I), the angular momentum about the
    contact point being conserved.

    (With the paper's σ1 the bristle damping stops a slow slip, below about
    1 m/s, within a millisecond, before the bristles reach their steady
    deflection; a fast slip saturates them first.)"""
    params = params.replace(**{"floor.friction.sigma2": sigma2})
    p = np.array(ball_parameter_vector(params))
    m, r, g = params.ball.mass, params.ball.radius, params.gravity
    f_i = params.ball.inertia_factor
    fr = params.floor.friction
    omega0 = 100.0
    y = np.zeros(FULL_STATE)
    y[2] = r - m * g / params.floor.stiffness  # static penetration
    y[6] = 1.0
    y[10] = omega0
    states, mode = run_ticks(tick, y, 1, p, hand_far_away(), 1600)
    assert mode == 1
    deriv = derivatives_function(params)

    def slip_speed(s):
        return np.linalg.norm(s[3:5] + np.cross(s[10:13], [0, 0, -r])[0:2])

    def g_of(s):
        return float(stribeck_coefficient(slip_speed(s), fr.mu_c, fr.mu_s, fr.v_s, fr.alpha))

    sliding = 0
    for k in range(3, states.shape[0] - 1):
        s = states[k]
        speed = slip_speed(s)
        if speed < 1.0:
            break
        _, floor_force, _, _, _, _, _, normal = (np.array(v).ravel() for v in
                                                 deriv(s[:STATE_SIZE], np.zeros(6), np.zeros(6),
                                                       1, 0))
        # The bristles follow s_ss = g(v)/σ0 as the slip slows along the
        # Stribeck curve, which adds σ1·ds_ss/dt (about 1 % here).
        lag = fr.sigma1 / fr.sigma0 * (g_of(states[k + 1]) - g_of(states[k - 1])) / (2 * DT)
        steady = (g_of(s) + lag + sigma2 * speed) * abs(normal[0])
        assert np.linalg.norm(floor_force[0:2]) == pytest.approx(steady, rel=STEADY_FRICTION)
        assert abs(lag) < BRISTLE_LAG_SHARE * g_of(s)
        sliding += 1
    assert sliding > 100  # a long steady slide (about 0.3 s)
    last = states[-1]
    slip = last[3:5] + np.cross(last[10:13], [0, 0, -r])[0:2]
    assert np.linalg.norm(slip) <= ROLLING_SLIP
    rolling = f_i * r * omega0 / (1 + f_i)
    assert np.linalg.norm(last[3:5]) == pytest.approx(rolling, rel=ROLLING_SPEED)
    assert last[10] * r == pytest.approx(rolling, rel=ROLLING_SPEED)


def test_the_finger_stiffness_at_the_contact_point_is_the_beam_formula(params):
    """A tilted, yawed hand; the contact distance l is computed independently
    (scipy rotations) and K = dF_n/dδ by automatic differentiation."""
    h = params.hand
    deriv = derivatives_function(params)
    x = ca.SX.sym("x", STATE_SIZE)
    angles = [0.4, 0.07, -0.05]
    rot = Rotation.from_euler("ZXY", angles).as_matrix()  # Rz·Rx·Ry (intrinsic z, x', y'')
    origin = np.array([0.1, 0.3, 0.6])
    coords = np.r_[origin, angles]
    normal = -rot[:, 2]
    clamp = origin - h.plane_offset * rot[:, 2]
    stiffness_fn = ca.Function("k", [x], [ca.jacobian(deriv(x, coords, np.zeros(6), 0, 1)[3], x)])
    for l in (0.03, 0.06, 0.09, 0.12, 0.149):
        for across in (0.0, 0.03):
            depth = 0.004
            contact = clamp + l * rot[:, 1] + across * rot[:, 0]
            centre = contact + (params.ball.radius - depth) * normal
            state = np.zeros(STATE_SIZE)
            state[0:3] = centre
            state[6] = 1.0
            out = [np.array(v).ravel() for v in deriv(state, coords, np.zeros(6), 0, 1)]
            assert out[4][0] == pytest.approx(depth, abs=GEOMETRY)
            assert out[5][0] == pytest.approx(l + depth * 0, abs=GEOMETRY)
            beam = h.fingers * 3 * h.youngs_modulus * h.finger_width * h.finger_thickness ** 3 \
                / 12 / l ** 3
            assert out[3][0] == pytest.approx(beam * depth, rel=BEAM_STIFFNESS)
            # dF_n/dδ along the normal: moving the ball by −n increases δ.
            grad = np.array(stiffness_fn(state)).ravel()[0:3]
            assert float(-grad @ normal) == pytest.approx(beam, rel=STIFFNESS_AD)
    # Beyond the tips, beside the fingers or at the clamp: no contact.
    for l, across in ((0.16, 0.0), (0.1, 0.05), (-0.01, 0.0)):
        contact = clamp + l * rot[:, 1] + across * rot[:, 0]
        state = np.zeros(STATE_SIZE)
        state[0:3] = contact + (params.ball.radius - 0.004) * normal
        state[6] = 1.0
        assert np.array(deriv(state, coords, np.zeros(6), 0, 1)[6]).item() < 0


def test_the_one_dof_model_is_the_vertical_restriction_of_the_six_dof_model(params, model):
    """Ball on the hand's axis at the contact distance, no spin, hand level:
    the 6-DoF vertical acceleration is the 1-DoF one, with no lateral force
    and no torque."""
    p1 = model.parameter_vector(params)
    deriv = derivatives_function(params)
    rng = np.random.default_rng(3)
    h = params.hand
    for _ in range(40):
        t = rng.uniform(0, params.trajectory.period)
        sig = model.signals(np.array([t]), np.zeros((2, 1)), p1)
        z_h, v_h = (float(np.ravel(sig[k])[0]) for k in ("hand_height", "hand_velocity"))
        mode = rng.integers(3)
        z = {0: rng.uniform(0.08, z_h - params.ball.radius - 0.01),
             1: params.ball.radius - rng.uniform(0, 0.012),
             2: z_h - params.ball.radius + rng.uniform(0, 0.012)}[mode]
        v = rng.uniform(-4, 4)
        s1 = model.signals(np.array([t]), np.array([[z], [v]]), p1)
        forces = float(np.ravel(s1["floor_force"])[0] + np.ravel(s1["hand_force"])[0])
        acc_1dof = -params.gravity + forces / params.ball.mass
        state = np.zeros(STATE_SIZE)
        state[1] = h.contact_distance
        state[2], state[5] = z, v
        state[6] = 1.0
        coords = np.array([0.0, 0.0, z_h + h.plane_offset, 0, 0, 0])
        rates = np.array([0.0, 0.0, v_h, 0, 0, 0])
        floor_on = int(z < params.ball.radius)
        hand_on = int(z + params.ball.radius > z_h)
        xdot = np.array(deriv(state, coords, rates, floor_on, hand_on)[0]).ravel()
        assert xdot[5] == pytest.approx(acc_1dof, rel=RESTRICTION, abs=RESTRICTION)
        np.testing.assert_allclose(xdot[3:5], 0, atol=RESTRICTION)
        np.testing.assert_allclose(xdot[10:13], 0, atol=RESTRICTION)


def test_the_tick_integrator_reproduces_the_one_dof_map(tick, params):
    """Three periods from the 1-DoF fixed point, with the hand following the
    trajectory (cubic per tick): the 6-DoF state at kT is the 1-DoF one to
    1e-9 (two integrators: RK4 substeps here, Taylor series there)."""
    solver = FixedPointSolver(params)
    orbit = best_orbit(solver)
    z0, v0 = orbit.strobe_state
    ticks = 3 * 400
    times = np.arange(ticks + 1) * DT
    sig = solver.model.signals(times, np.zeros((2, times.size)), solver.p)
    zh, vh = sig["hand_height"] + params.hand.plane_offset, sig["hand_velocity"]
    p = np.array(ball_parameter_vector(params))
    y = np.zeros(FULL_STATE)
    y[1], y[2], y[5], y[6] = params.hand.contact_distance, z0, v0, 1.0
    mode = 0
    states = []
    for k in range(ticks):
        c = np.zeros((6, 4))
        p0, p1, d0, d1 = zh[k], zh[k + 1], vh[k], vh[k + 1]
        c[2] = [p0, d0, (3 * (p1 - p0) / DT - 2 * d0 - d1) / DT,
                (2 * (p0 - p1) / DT + d0 + d1) / DT ** 2]
        out, mode = run_ticks(tick, y, mode, p, c.ravel(), 1)
        y = out[0]
        states.append(y)
    for k in (1, 2, 3):
        ref = solver.model.integrate([z0, v0], 0.0, solver.p, periods=k).x_end
        got = states[400 * k - 1]
        assert abs(got[2] - ref[0]) <= MAP_AGREEMENT and abs(got[5] - ref[1]) <= MAP_AGREEMENT
    # Energies: hand work equals floor dissipation over whole cycles.
    assert y[17] == pytest.approx(3 * orbit.metrics.hand_work, rel=ENERGY_AGREEMENT)
    assert y[18] == pytest.approx(3 * orbit.metrics.floor_dissipation, rel=ENERGY_AGREEMENT)
    assert HAND_COEFFICIENTS == 24


@pytest.mark.parametrize("fingers", [1, 3])
def test_the_finger_plane_is_as_wide_as_its_width_whatever_beams_carry_the_ball(fingers):
    """The contact guard ends at w/2 across the fingers (``hand.plane_width``),
    not at n_f·b/2: how many beams carry the ball sets K_H, not where the
    hand is."""
    from sim.hand import finger_contact

    width, plane_offset, radius = 0.09, 0.02, 0.1
    hand = HandPose.from_coordinates(ca.DM([0, 0, 0.5, 0, 0, 0]), ca.DM.zeros(6))
    margins = []
    for across in (0.040, 0.050):  # inside and outside w/2 = 45 mm
        ball = ca.DM([across, 0.07, 0.5 - plane_offset - radius + 0.001])
        geo = finger_contact(ball, radius, hand, fingers, 2.1e11, 0.03, 0.001, 0.15,
                             plane_offset, width)
        margins.append(float(ca.evalf(geo.margin)))
    assert margins[0] == pytest.approx(0.001, abs=1e-12)  # the penetration
    assert margins[1] == pytest.approx(0.045 - 0.050, abs=1e-12)
