"""The arm's limits in the optimal-control problem (analysis.optimal.arm_limits):
the joint path, the torques in path form against Pinocchio's inverse
dynamics, the motor torques' time derivatives against finite differences,
and (slow) an optimum for the arm replayed densely within its limits."""

import casadi as ca
import numpy as np
import pytest

from analysis.optimal.arm_limits import arm_demand, arm_limits_of, series_derivatives
from controllers.trajectories import FourierTrajectory
from sim import ParameterError


@pytest.fixture(scope="module")
def limits(params):
    return arm_limits_of(params)


#: A smooth stroke of two harmonics about the set-point's height [m].
STROKE = FourierTrajectory(0.45, [0.01, -0.004], [0.06, 0.012])


def _synthetic_force(times, period):
    """A contact-like force pulse F(t) ≥ 0 with its exact rates (F, Ḟ, F̈)."""
    w = 2 * np.pi / period
    x = np.cos(w * times - 1.0)
    f = 20.0 * (1 + x) ** 2 / 4
    fd = 20.0 * (1 + x) / 2 * (-w * np.sin(w * times - 1.0))
    fdd = 20.0 / 2 * ((w * np.sin(w * times - 1.0)) ** 2 - (1 + x) * w ** 2 * x)
    return f, fd, fdd


def _pinocchio(params):
    pin = pytest.importorskip("pinocchio")
    from sim.robot.arm import URDF_PATH
    model = pin.buildModelFromUrdf(str(URDF_PATH))
    model.gravity.linear = np.array([0.0, 0.0, params.gravity])  # the base hangs z down
    return pin, model, model.createData()


def test_the_joint_path_holds_the_hand_on_the_stroke(params, limits):
    """Q(z_H) puts the {EE} origin at (x, y, z_H + δ1) with the hand's
    orientation, to 1e-9 m and rad, and keeps n₀ᵀ·(q − q₀) = 0, over its
    domain, which contains the set-point's height."""
    from sim.robot.arm import arm_model
    path = limits.path
    assert path.lower < params.trajectory.offset < path.upper
    kinematics = arm_model().functions["kinematics"]
    for z in np.linspace(path.lower, path.upper, 17):
        q = path.positions_numeric([z])[0]
        p, r, _ = (np.array(v) for v in kinematics(q, params.robot.base_height))
        target = path.hand_position.copy()
        target[2] = z + params.hand.plane_offset
        assert np.max(np.abs(p.ravel() - target)) < 1e-9
        assert np.max(np.abs(r - path.hand_rotation)) < 1e-9
        assert abs(path.null_direction @ (q - path.posture)) < 1e-9


def _pinocchio_torques(params, limits, trajectory, period, times, force):
    """τ_J of Pinocchio's recursive Newton-Euler algorithm along the stroke at
    q = Q(z_H), with the finger wrench through its own frame Jacobian, and
    our q̇ there: ((K, n) torques, (K, n) joint speeds)."""
    from numpy.polynomial import chebyshev
    pin, model, data = _pinocchio(params)
    frame = model.getFrameId("hand_ee")
    base = np.diag([1.0, -1.0, -1.0])  # world axes in {0}
    lever = limits.path.hand_rotation @ np.array([0.0, limits.contact_offset,
                                                  -limits.plane_offset])
    z = [np.array(v, float).ravel() * np.ones(len(times)) for v in
         series_derivatives(trajectory, ca.DM(times).T, period, 2)]
    path = limits.path
    scale = 2 / (path.upper - path.lower)
    torques, speeds = [], []
    for k in range(len(times)):
        s = (2 * z[0][k] - path.lower - path.upper) / (path.upper - path.lower)
        q = chebyshev.chebval(s, path.coefficients)
        d1 = chebyshev.chebval(s, chebyshev.chebder(path.coefficients, 1)) * scale
        d2 = chebyshev.chebval(s, chebyshev.chebder(path.coefficients, 2)) * scale ** 2
        dq, ddq = d1 * z[1][k], d2 * z[1][k] ** 2 + d1 * z[2][k]
        tau = pin.rnea(model, data, q, dq, ddq)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        f = np.array([0.0, 0.0, force[0][k]])
        wrench = np.concatenate([base.T @ f, base.T @ np.cross(lever, f)])
        torques.append(tau - jac.T @ wrench)
        speeds.append(dq)
    return np.array(torques), np.array(speeds)


def test_the_path_form_is_pinocchios_inverse_dynamics(params, limits):
    """τ_J = a·z̈ + b·ż² + c + d·F, the NLP's torques, against Pinocchio's
    recursive Newton-Euler algorithm with the finger wrench through its own
    frame Jacobian, along a stroke with a contact-like force: equal to 1e-8
    N·m (the interpolated a, b, c, d are exact at their nodes)."""
    period = params.trajectory.period
    times = np.linspace(0, period, 41)
    force = _synthetic_force(times, period)
    demand = arm_demand(limits, STROKE, period, times, force)
    torques, speeds = _pinocchio_torques(params, limits, STROKE, period, times, force)
    np.testing.assert_allclose(demand.joint_speeds, speeds, atol=1e-12)
    assert np.max(np.abs(demand.joint_torques)) > 10.0
    assert np.max(np.abs(torques - demand.joint_torques)) < 1e-8


def test_the_motor_torque_uses_exact_torque_rates(params, limits):
    """τ_m = τ_J + B·(q̈ + K_J⁻¹·τ̈_J) + d_m·(q̇ + K_J⁻¹·τ̇_J): the AD rates
    τ̇_J and τ̈_J against central differences of τ_J(t) along the stroke and
    the force (step 1e-4 s): τ_m rebuilt from them agrees to 1e-6 of its peak."""
    period = params.trajectory.period
    times = np.linspace(0.01, period - 0.01, 25)
    h = 1e-4

    def at(ts):
        return arm_demand(limits, STROKE, period, ts, _synthetic_force(ts, period))

    mid, before, after = at(times), at(times - h), at(times + h)
    rate = (after.joint_torques - before.joint_torques) / (2 * h)
    acc = (after.joint_torques - 2 * mid.joint_torques + before.joint_torques) / h ** 2
    q_acc = (after.joint_speeds - before.joint_speeds) / (2 * h)
    compliance = 1 / limits.joint_stiffness
    rebuilt = mid.joint_torques + limits.motor_inertia * (q_acc + compliance * acc) \
        + limits.motor_friction * (mid.joint_speeds + compliance * rate)
    peak = np.max(np.abs(mid.motor_torques))
    assert np.max(np.abs(rebuilt - mid.motor_torques)) < 1e-6 * peak
    # The rotors' share is visible: the check is not of τ_J against itself.
    assert np.max(np.abs(mid.motor_torques - mid.joint_torques)) > 1e-3 * peak


def test_a_set_point_out_of_reach_is_named(params):
    """A set-point the arm cannot reach names ``trajectory.offset``."""
    with pytest.raises(ParameterError, match="trajectory.offset"):
        arm_limits_of(params.replace(**{"trajectory.offset": 0.05}))


def test_the_problem_for_the_arm_drops_the_acceleration_proxy(params):
    """``robot="lwr"``: the heights narrowed to the path's domain, the
    acceleration proxy not imposed, and the description says so; an unknown
    robot is named with the allowed ones."""
    from analysis.optimal import OptimalControlProblem
    problem = OptimalControlProblem.for_baseline(params, "peak-force", robot="lwr")
    assert problem.robot == "lwr" and not problem.limits.acceleration_imposed
    assert problem.limits.height_min >= problem.arm.path.lower
    assert problem.limits.height_max <= problem.arm.path.upper
    assert "joint torques" in problem.describe()
    with pytest.raises(ValueError, match="allowed: ideal, lwr"):
        OptimalControlProblem.for_baseline(params, "peak-force", robot="puma")


def test_joint_speeds_can_be_left_to_the_report(params, capsys):
    """``joint_speeds=False``: the arm's limits without the speed bounds, and
    the problem's description says so; ``--joint-speeds`` without ``--robot
    lwr`` is a usage error naming the option."""
    from analysis.optimal import OptimalControlProblem
    from cli.main import main
    free = OptimalControlProblem.for_baseline(params, "peak-force", robot="lwr",
                                              joint_speeds=False)
    assert not free.arm.settings.joint_speeds
    assert "joint speeds not bounded" in free.describe()
    assert OptimalControlProblem.for_baseline(params, "peak-force", robot="lwr") \
        .arm.settings.joint_speeds
    assert main(["optimize", "--objective", "peak-force", "--joint-speeds", "free"]) == 2
    assert "--joint-speeds needs --robot lwr" in capsys.readouterr().err


@pytest.mark.slow
def test_a_robust_optimum_for_the_arm(params, tmp_path):
    """The robust ``peak-force`` problem on the arm-aware model under the
    arm's torques (the joint speeds left to the report), from the plain
    optimum of its four harmonics: optimal, verified in playback, every
    corner's orbit within ρ̄_c and 2 cm of the task's apex, the dense
    replay within the joint and motor torques, and on the arm kept, with at
    least 6 of the 7 perturbed starts back on the task cycle."""
    from analysis.optimal import OptimalControlProblem
    from analysis.optimal.arm_limits import played_arm_demand
    from analysis.optimal.workflow import optimize, playback_parameters, verify, write_optimum
    problem = OptimalControlProblem.for_baseline(params, "peak-force", robust=True, robot="lwr",
                                                 joint_speeds=False)
    result = optimize(problem)
    assert result.ok, result.reason
    check = verify(result, write_optimum(result, tmp_path / "trajectory.json"))
    assert check.verified, check.reason
    settings = problem.robust
    for corner in result.predicted["corners"]:
        assert corner["spectral_radius"] <= settings.corner_spectral_radius + 1e-6
        assert abs(corner["apex_height"] - problem.task.apex_height) \
            <= settings.corner_apex_tolerance + 1e-6
    played = playback_parameters(result, tmp_path / "trajectory.json")
    demand = played_arm_demand(problem.arm, played, check.orbit)
    assert max(demand.peak_torque_share, demand.peak_motor_share) <= 1, demand.to_json()
    # Played on the arm (regulation, from its cycle and the seven perturbed starts).
    from analysis.trajectory_measures import measure_trajectory
    arm = measure_trajectory(played, None, None, task_apex=problem.task.apex_height,
                             recovery=False, attractors=False, arm=True).arm
    assert arm.status == "kept", arm.reason
    assert arm.recovery.on_task >= 6


@pytest.mark.slow
def test_an_optimum_for_the_arm_keeps_its_limits(params, tmp_path):
    """``peak-force`` under the arm's limits, on the arm-aware model (nodes
    (z, v, e, ė), the hand yielding behind the impedance): optimal, verified
    in playback on the arm-aware engine (state and 4×4 monodromy), its joint
    torques at the played orbit's samples those of Pinocchio to 1e-8 N·m, a
    dense replay (64 samples per engine step, the played force) within every
    limit, and a warm re-solve 5 mm lower in under 40 iterations."""
    from analysis.optimal import OptimalControlProblem
    from analysis.optimal.arm_limits import played_arm_demand
    from analysis.optimal.workflow import optimize, playback_parameters, verify, write_optimum
    problem = OptimalControlProblem.for_baseline(params, "peak-force", robot="lwr")
    result = optimize(problem)
    assert result.ok, result.reason
    path = write_optimum(result, tmp_path / "trajectory.json")
    check = verify(result, path)
    assert check.verified, check.reason
    assert result.state.size == 4 and result.monodromy.shape == (4, 4)
    played = playback_parameters(result, path)
    demand = played_arm_demand(problem.arm, played, check.orbit)
    assert demand.within, demand.to_json()
    picked = np.arange(0, demand.times.size, 37)
    assert np.count_nonzero(demand.forces[picked, 0]) > 3  # some samples in contact
    torques, _ = _pinocchio_torques(params, problem.arm, played.trajectory.hand_trajectory(),
                                    problem.task.period, demand.times[picked],
                                    demand.forces[picked].T)
    assert np.max(np.abs(torques - demand.joint_torques[picked])) < 1e-8
    warm = optimize(problem.with_task(apex_height=problem.task.apex_height - 0.005), result.values)
    assert warm.ok and warm.iterations < 40


def test_the_limits_travel_to_worker_processes(limits):
    """Pickled (a comparison's rows come back from worker processes) without
    their CasADi functions, rebuilt on arrival: the same identity and loads."""
    import pickle
    copy = pickle.loads(pickle.dumps(limits))
    assert copy.identity == limits.identity
    y = [0.5, 1.0, -20.0, 10.0]
    for ours, theirs in zip(copy.load(y, y, y), limits.load(y, y, y)):
        np.testing.assert_array_equal(np.array(ours), np.array(theirs))


def test_a_row_with_nothing_to_play_is_a_failed_arm_replay():
    """A failed solve's row still carries the contract's ``arm`` keys: status
    ``failed``, none of the starts on task, no torque share."""
    from analysis.trajectory_measures import RECOVERY_STARTS, ArmReplay
    data = ArmReplay.failed("the optimisation ended infeasible").to_json()
    assert {k: data[k] for k in ("status", "on_task", "starts", "peak_torque_share")} == \
        {"status": "failed", "on_task": 0, "starts": len(RECOVERY_STARTS),
         "peak_torque_share": None}
