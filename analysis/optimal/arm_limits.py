"""The arm's limits inside the optimal-control problem (``--robot lwr``).

The ideal robot bounds the hand by a hand-acceleration proxy
(``robot.hand_acceleration_limit``). The arm bounds its joints: the rated
joint torques τ_J,max (what the joints' torque sensors measure), the motors'
own bound τ_m,max (link side) and the joint speed limits q̇_max. This module
states those bounds as constraints of the NLP, on the stroke the arm plays:

* **the joint path.** The hand moves vertically at the task pose (level,
  above the set-point, as ``regulation`` holds it). The seven joints follow
  a curve q = Q(z_H) of the finger-plane height, fixed by the hand pose (six
  conditions) and by the redundancy held at its start, n₀ᵀ·(q − q₀) = 0, with
  n₀ the null-space direction of J at the set-point's posture q₀. Q is
  solved by Newton's method at Chebyshev nodes and interpolated by a
  Chebyshev series (:class:`StrokePath`), so that q̇ = Q′·ż_H and
  q̈ = Q″·ż_H² + Q′·z̈_H are exact derivatives of a smooth curve; its domain
  is where the arm reaches the pose within its joint ranges (the NLP's
  height bounds are tightened to it);
* **the torques** (:class:`ArmLimits`, its ``load`` function), from the
  URDF through adam's CasADi expressions (:mod:`sim.robot.arm`):
  τ_J = M(q)·q̈ + n(q, q̇) − J(q)ᵀ·w, with w the finger reaction, the force F
  up at the ball's contact point (Δ along the fingers, δ1 below the {EE}
  origin) and its moment; the motor torque of the flexible joint,
  τ_m = τ_J + B·θ̈ + d_m·θ̇ with θ = q + K_J⁻¹·τ_J, needs τ̇_J and τ̈_J, the
  exact time derivatives of τ_J along the stroke and the force (the
  series' jerk and snap are analytic, and the force's rates follow from the
  ball's state: Ḟ = K_H·(v − ż_H), F̈ = K_H·(−g − F/m − z̈_H));
* **the samples** (:func:`arm_limit_constraints`): the motion's torques
  (F = 0) at :attr:`ArmLimitSettings.samples` phases of the period, and the
  torques with the finger force at the hand contact's samples, each bound
  tightened by :attr:`ArmLimitSettings.tightening` so that a dense replay
  (:func:`arm_demand`) stays within the limits.

Left out, and why: the joints' structural damping (D_J = β_J·K_J, β_J =
0.7 ms) moves θ by β_J·τ̇_J/K_J, under 1 % of the deflection at the stroke's
frequencies; Coulomb friction (a constant few N·m) is covered by the
tightening. A sample of the period that falls inside the contact carries
the motion's torque without the force: a bound on a torque the arm does not
carry there, conservative where the force lowers |τ|.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np
from numpy.polynomial import chebyshev

from sim import ParameterSet

__all__ = ["ArmLimitSettings", "StrokePath", "stroke_path", "ArmLimits", "arm_limits_of",
           "arm_limit_constraints", "ArmDemand", "arm_demand", "played_arm_demand",
           "series_derivatives"]


@dataclass(frozen=True)
class ArmLimitSettings:
    """How the arm's limits are sampled and checked."""

    samples: int = 100
    """Phases of the period at which the motion's joint torques, motor
    torques and joint speeds are bounded [-]."""
    tightening: float = 0.03
    """Each bound is imposed this much (relatively) tighter at the samples, so
    that it holds between them (checked by :func:`arm_demand` on
    :attr:`check_samples` phases) [-]."""
    check_samples: int = 4000
    """Phases of the dense replay [-]."""
    joint_speeds: bool = True
    """Bound the joint speeds too (the data sheet's q̇_max, at which the real
    arm stops); False bounds the torques alone (to tell which limit decides)."""
    path_degree: int = 28
    """Degree of the Chebyshev series of the joint path Q(z_H) [-]: the
    hand within 1e-9 m of the stroke at the default point."""
    form_degree: int = 36
    """Degree of the series of the path form a, b, c, d [-]: τ_J within
    1e-8 N·m of the inverse dynamics at the default point (6.6e-8 at 32). Their product is
    most of the NLP's graph: each degree costs some 3 % of its build."""
    path_step: float = 0.005
    """Grid on which the path's domain (the arm's reach within its joint
    ranges) is searched [m]."""
    path_condition: float = 30.0
    """The domain ends where the condition number of [J; n₀ᵀ] exceeds this:
    short of the stretched arm's singularity, where Q turns sharply and its
    joint speeds grow without bound (about 9 at the default set-point,
    20 at 0.25 m, 120 at 0.20 m) [-]."""


@dataclass(frozen=True)
class StrokePath:
    """q = Q(z_H), the joints along the vertical stroke at the task pose, as a
    Chebyshev series on [lower, upper] (see the module's docstring)."""

    lower: float
    """Lowest finger-plane height of the domain [m]."""
    upper: float
    """Highest finger-plane height of the domain [m]."""
    coefficients: np.ndarray
    """(degree + 1, n) Chebyshev coefficients of Q on the mapped variable
    s = (2·z_H − lower − upper)/(upper − lower) ∈ [−1, 1] [rad]."""
    posture: np.ndarray
    """(n,) q₀, the set-point's posture [rad]."""
    null_direction: np.ndarray
    """(n,) n₀, the unit null-space direction of J(q₀) held fixed along the path."""
    hand_position: np.ndarray
    """(3,) the {EE} origin at the set-point, world frame [m] (its z is replaced
    by z_H + δ1 along the path)."""
    hand_rotation: np.ndarray
    """(3, 3) R, the hand's orientation along the path."""
    residual: float
    """Largest pose residual of the Newton solutions at the nodes [m, rad]."""

    def _mapped(self, z):
        return (2 * z - self.lower - self.upper) / (self.upper - self.lower)

    def positions(self, z):
        """Q(z_H) (n,) [rad] of a CasADi expression ``z`` (Clenshaw's recurrence)."""
        s = self._mapped(z)
        coeffs = [ca.DM(c) for c in self.coefficients]
        b1, b2 = ca.DM.zeros(coeffs[0].shape[0]), ca.DM.zeros(coeffs[0].shape[0])
        for c in reversed(coeffs[1:]):
            b1, b2 = 2 * s * b1 - b2 + c, b1
        return s * b1 - b2 + coeffs[0]

    def positions_numeric(self, z) -> np.ndarray:
        """Q at heights ``z`` [m]: (k, n) [rad]."""
        return chebyshev.chebval(self._mapped(np.asarray(z, float)), self.coefficients).T


def _pose_residual(arm, q, target, rotation, base_height):
    p, r, jac = (np.array(v) for v in arm.functions["kinematics"](q, base_height))
    tilt = 0.5 * sum(np.cross(r[:, i], rotation[:, i]) for i in range(3))
    return np.concatenate([target - p.ravel(), tilt]), jac


def _path_point(arm, q, target, rotation, base_height, posture, null, iterations: int = 40):
    """Newton's method on (pose, n₀ᵀ·(q − q₀) = 0) from q; (q, residual, the
    condition number of the system)."""
    for _ in range(iterations):
        res, jac = _pose_residual(arm, q, target, rotation, base_height)
        system = np.vstack([jac, null])
        step = np.linalg.solve(system, np.concatenate([res, [-(null @ (q - posture))]]))
        q = q + step
        if np.linalg.norm(step) < 1e-14:
            break
    res, jac = _pose_residual(arm, q, target, rotation, base_height)
    return (q, float(np.max(np.abs(np.concatenate([res, [null @ (q - posture)]])))),
            float(np.linalg.cond(np.vstack([jac, null]))))


def stroke_path(params: ParameterSet, arm=None,
                settings: ArmLimitSettings = ArmLimitSettings()) -> StrokePath:
    """The joint path of the vertical stroke at ``params``' task pose.

    Its domain: from the set-point's height (``trajectory.offset``) down and
    up in steps of :attr:`ArmLimitSettings.path_step`, as far as the hand
    limits allow (``robot.hand_clearance`` above a resting ball,
    ``robot.hand_height_max``) and the arm reaches the pose (Newton converges
    to 1e-10) within its joint ranges, away from its singularity
    (:attr:`ArmLimitSettings.path_condition`).

    Parameters
    ----------
    params : ParameterSet
        The set-point (``lateral.*``), the offset, the base height and the
        hand's offsets.
    arm : ArmModel, optional
        The rigid-body model (default: the shipped LWR 4).
    settings : ArmLimitSettings
        The path's degree and search grid.

    Raises
    ------
    sim.ParameterError
        Naming ``trajectory.offset`` when the arm cannot reach the set-point
        with room for a stroke (a domain under 2 cm).
    """
    from controllers.hand_pose import euler_rotation
    from sim import ParameterError
    from sim.robot.arm import arm_model
    from sim.robot.lwr import IKError, inverse_kinematics, regulation_hand

    arm = arm or arm_model()
    h0, delta1 = params.robot.base_height, params.hand.plane_offset
    hand = regulation_hand(params)
    rotation = np.array(euler_rotation(*hand[3:6]), float)
    position = hand[0:3].copy()
    try:
        posture = inverse_kinematics(position, rotation, h0, arm)
    except IKError as exc:
        raise ParameterError("trajectory.offset", f"the arm does not reach the set-point: {exc}") \
            from None
    _, jac = _pose_residual(arm, posture, position, rotation, h0)
    null = np.linalg.svd(jac)[2][-1]
    ranges = np.asarray(arm.limits.position, float)
    low = 2 * params.ball.radius + params.robot.hand_clearance
    high = params.robot.hand_height_max
    start = params.trajectory.offset

    def reach(direction: int) -> float:
        q, z, last = posture.copy(), start, start
        while low <= z + direction * settings.path_step <= high:
            z += direction * settings.path_step
            target = position.copy()
            target[2] = z + delta1
            q, residual, condition = _path_point(arm, q, target, rotation, h0, posture, null)
            if residual > 1e-10 or np.any(np.abs(q) >= ranges) \
                    or condition > settings.path_condition:
                break
            last = z
        return last

    lower, upper = reach(-1), reach(+1)
    if upper - lower < 0.02:
        raise ParameterError("trajectory.offset", f"the arm reaches the hand pose over only "
                                                  f"[{lower:.3f}, {upper:.3f}] m of finger-plane "
                                                  "height; allowed: a set-point with 2 cm of room")
    nodes = np.cos(np.pi * (np.arange(settings.path_degree + 1) + 0.5)
                   / (settings.path_degree + 1))
    heights = (lower + upper) / 2 + (upper - lower) / 2 * nodes
    values, worst = {}, 0.0
    # Continuation from the set-point outwards, so every node is on Q's branch.
    order = np.argsort(np.abs(heights - start))
    solved = [(start, posture)]
    for i in order:
        near = min(solved, key=lambda s: abs(s[0] - heights[i]))[1]
        q = near
        # Steps of at most path_step from the nearest solved point.
        z0 = min(solved, key=lambda s: abs(s[0] - heights[i]))[0]
        for z in np.linspace(z0, heights[i], int(np.ceil(abs(heights[i] - z0)
                                                         / settings.path_step)) + 1)[1:]:
            target = position.copy()
            target[2] = z + delta1
            q, residual, _ = _path_point(arm, q, target, rotation, h0, posture, null)
        worst = max(worst, residual)
        values[i] = q
        solved.append((heights[i], q))
    samples = np.array([values[i] for i in range(len(heights))])
    coefficients = chebyshev.chebfit(nodes, samples, settings.path_degree)
    return StrokePath(float(lower), float(upper), coefficients, posture, null, position,
                      rotation, worst)


def series_derivatives(trajectory, t, period, order: int = 4) -> list:
    """z_H and its time derivatives up to ``order`` at t (CasADi or numbers):
    exact, from the series' closed-form Taylor coefficients
    (:meth:`controllers.trajectories.FourierTrajectory.taylor`).

    Parameters
    ----------
    trajectory : FourierTrajectory
        The hand series (numbers or symbols).
    t : float or casadi expression
        The time(s) [s].
    period : float
        T [s].
    order : int
        The highest derivative [-].
    """
    coeffs = trajectory.taylor(t, None, order, None, period, None)
    return [coeffs[n] * float(np.prod(np.arange(1, n + 1))) for n in range(order + 1)]


@dataclass
class ArmLimits:
    """The arm's bounds and its load along the stroke at a parameter point
    (:func:`arm_limits_of`)."""

    path: StrokePath
    """Q(z_H), the joint path."""
    rated_torque: np.ndarray
    """(n,) τ_J,max [N·m]."""
    motor_torque: np.ndarray
    """(n,) τ_m,max, link side [N·m]."""
    speed_limit: np.ndarray
    """(n,) q̇_max [rad/s]."""
    joint_stiffness: np.ndarray
    """(n,) K_J [N·m/rad]."""
    motor_inertia: np.ndarray
    """(n,) B, the rotors' inertia through the gears, link side [kg·m²]."""
    motor_friction: float
    """d_m, the motors' viscous friction, link side [N·m·s/rad]."""
    contact_offset: float
    """Δ, the ball's contact point along the fingers from the {EE} origin [m]."""
    plane_offset: float
    """δ1, the finger plane below the {EE} origin [m]."""
    base_height: float
    """h_0 [m]."""
    gravity: float
    """g [m/s²]."""
    settings: ArmLimitSettings = field(default_factory=ArmLimitSettings)
    """How the limits are sampled and checked."""
    arm: object = None
    """The rigid-body model (:class:`sim.robot.arm.ArmModel`)."""

    #: Cached CasADi functions and the rigid-body model: rebuilt, not pickled
    #: (a comparison's rows come back from worker processes).
    _TRANSIENT = ("load", "shares", "_path_series", "arm")

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in self._TRANSIENT}

    def __setstate__(self, state: dict) -> None:
        from sim.robot.arm import arm_model
        self.__dict__.update(state)
        self.arm = arm_model()

    @cached_property
    def identity(self) -> str:
        """A digest of everything the NLP takes from the arm as constants (its
        path, limits and joint values): equal digests, equal constraints."""
        import hashlib
        digest = hashlib.sha1()
        for array in (self.path.coefficients, self.rated_torque, self.motor_torque,
                      self.speed_limit, self.joint_stiffness, self.motor_inertia,
                      np.array([self.path.lower, self.path.upper, self.motor_friction,
                                self.contact_offset, self.plane_offset, self.base_height,
                                self.gravity])):
            digest.update(np.ascontiguousarray(array, float).tobytes())
        digest.update(repr(self.settings).encode())
        return digest.hexdigest()

    @cached_property
    def path_form(self) -> tuple[np.ndarray, ...]:
        """The stroke's joint torques in path form,
        τ_J = a(z)·z̈_H + b(z)·ż_H² + c(z) + d(z)·F, as Chebyshev coefficients
        (degree + 1, n) of a, b, c, d on the path's mapped variable.

        With q = Q(z), q̇ = Q′·ż and q̈ = Q″·ż² + Q′·z̈: a = M(q)·Q′,
        b = M(q)·Q″ + C(q, Q′)·Q′ (the Coriolis and centrifugal torques are
        quadratic in q̇), c = g(q), d = −J(q)ᵀ·(e_z; r × e_z) with r the
        lever of the contact point. Each is evaluated from adam's expressions
        at the Chebyshev nodes and interpolated (as time-optimal path
        parameterisation states a robot's dynamics along a path): the NLP
        carries four short series instead of the rigid-body algorithm."""
        path, arm = self.path, self.arm
        degree = self.settings.form_degree
        nodes = np.cos(np.pi * (np.arange(degree + 1) + 0.5) / (degree + 1))
        q_nodes = chebyshev.chebval(nodes, path.coefficients).T
        scale = 2 / (path.upper - path.lower)
        d1 = chebyshev.chebval(nodes, chebyshev.chebder(path.coefficients, 1)).T * scale
        d2 = chebyshev.chebval(nodes, chebyshev.chebder(path.coefficients, 2)).T * scale ** 2
        dynamics, kinematics = arm.functions["dynamics"], arm.functions["kinematics"]
        lever_h = np.array([0.0, self.contact_offset, -self.plane_offset])
        rows = {"a": [], "b": [], "c": [], "d": []}
        zero = np.zeros(q_nodes.shape[1])
        for q, dq, ddq in zip(q_nodes, d1, d2):
            mass, bias = (np.array(v) for v in dynamics(q, dq, self.base_height, self.gravity))
            _, gravity = (np.array(v) for v in dynamics(q, zero, self.base_height, self.gravity))
            _, rotation, jac = (np.array(v) for v in kinematics(q, self.base_height))
            up = np.array([0.0, 0.0, 1.0])
            wrench = np.concatenate([up, np.cross(rotation @ lever_h, up)])
            rows["a"].append(mass @ dq)
            rows["b"].append(mass @ ddq + (bias - gravity).ravel())
            rows["c"].append(gravity.ravel())
            rows["d"].append(-jac.T @ wrench)
        return tuple(chebyshev.chebfit(nodes, np.array(rows[k]), degree) for k in "abcd")

    @cached_property
    def _stacked_series(self) -> np.ndarray:
        """(K + 1, 14·n) Chebyshev coefficients of a, a′, a″, b, b′, b″, c, c′,
        c″, d, d′, d″, Q′, Q″ (′ = d/dz_H), side by side."""
        path = self.path
        scale = 2 / (path.upper - path.lower)
        width = max(c.shape[0] for c in self.path_form)
        parts = []

        def padded(coeffs):
            out = np.zeros((width, coeffs.shape[1]))
            out[:coeffs.shape[0]] = coeffs
            return out

        for coeffs in self.path_form:
            parts += [padded(coeffs), padded(chebyshev.chebder(coeffs, 1) * scale),
                      padded(chebyshev.chebder(coeffs, 2) * scale ** 2)]
        parts += [padded(chebyshev.chebder(path.coefficients, 1) * scale),
                  padded(chebyshev.chebder(path.coefficients, 2) * scale ** 2)]
        return np.hstack(parts)

    @cached_property
    def load(self) -> ca.Function:
        """``(y, ẏ, ÿ) ↦ (τ_J, τ_m, q̇)`` with y = (z_H, ż_H, z̈_H, F): the
        joint torques [N·m], motor torques [N·m] and joint speeds [rad/s] of
        the stroke at finger-plane height z_H with the finger force F [N]
        up on the hand; ẏ = (ż_H, z̈_H, z⃛_H, Ḟ) and ÿ = (z̈_H, z⃛_H, z⃜_H, F̈).

        The time derivatives of τ_J = a·w + b·u² + c + d·F (u = ż_H,
        w = z̈_H, j = z⃛_H, σ = z⃜_H) written out, so that only one series
        product depends on z_H::

            τ̇_J = a′·u·w + a·j + b′·u³ + 2b·u·w + c′·u + d′·u·F + d·Ḟ
            τ̈_J = a″·u²·w + a′·w² + 2a′·u·j + a·σ + b″·u⁴ + 5b′·u²·w + 2b·w²
                  + 2b·u·j + c″·u² + c′·w + d″·u²·F + d′·w·F + 2d′·u·Ḟ + d·F̈
        """
        y, yd, ydd = (ca.SX.sym(n, 4) for n in ("y", "ydot", "yddot"))
        path = self.path
        n = self.path.coefficients.shape[1]
        s = (2 * y[0] - path.lower - path.upper) / (path.upper - path.lower)
        values = self._path_series(s)
        (a, a1, a2, b, b1, b2, c, c1, c2, d, d1, d2, q1, q2) = \
            (values[k * n:(k + 1) * n] for k in range(14))
        u, w, j, snap = y[1], y[2], yd[2], ydd[2]
        force, force_rate, force_acc = y[3], yd[3], ydd[3]
        tau = a * w + b * u ** 2 + c + d * force
        tau_rate = (a1 * u * w + a * j + b1 * u ** 3 + 2 * b * u * w + c1 * u
                    + d1 * u * force + d * force_rate)
        tau_acc = (a2 * u ** 2 * w + a1 * w ** 2 + 2 * a1 * u * j + a * snap + b2 * u ** 4
                   + 5 * b1 * u ** 2 * w + 2 * b * w ** 2 + 2 * b * u * j + c2 * u ** 2 + c1 * w
                   + d2 * u ** 2 * force + d1 * w * force + 2 * d1 * u * force_rate
                   + d * force_acc)
        dq = q1 * u
        q_acc = q2 * u ** 2 + q1 * w
        compliance = ca.DM(1 / self.joint_stiffness)
        motor_rate = dq + compliance * tau_rate
        motor_acc = q_acc + compliance * tau_acc
        tau_m = tau + ca.DM(self.motor_inertia) * motor_acc + self.motor_friction * motor_rate
        return ca.Function("arm_load", [y, yd, ydd], [tau, tau_m, dq],
                           ["y", "ydot", "yddot"], ["joint_torque", "motor_torque", "joint_speed"])

    @cached_property
    def _path_series(self) -> ca.Function:
        """s ↦ the 14 series at the mapped height s: the one part of the load
        that depends on z_H, through a long product (the NLP lifts z_H into a
        variable of its own at each sample, so that its derivatives pass
        through this product once, not once per decision)."""
        s = ca.SX.sym("s")
        return ca.Function("arm_path_series", [s], [self._series(self._stacked_series, s)])

    @staticmethod
    def _series(coefficients: np.ndarray, s):
        """Σ_k c_k·T_k(s) of (K + 1, m) coefficients: the basis once, then one product."""
        basis = [1, s]
        for _ in range(coefficients.shape[0] - 2):
            basis.append(2 * s * basis[-1] - basis[-2])
        return ca.mtimes(ca.DM(coefficients.T), ca.vertcat(*basis[:coefficients.shape[0]]))

    @cached_property
    def shares(self) -> ca.Function:
        """``(y, ẏ, ÿ) ↦ (|τ_J|/τ_J,max, |τ_m|/τ_m,max, |q̇|/q̇_max)`` per joint [-]."""
        y, yd, ydd = (ca.SX.sym(n, 4) for n in ("y", "ydot", "yddot"))
        tau, tau_m, dq = self.load(y, yd, ydd)
        return ca.Function("arm_shares", [y, yd, ydd],
                           [ca.fabs(tau) / ca.DM(self.rated_torque),
                            ca.fabs(tau_m) / ca.DM(self.motor_torque),
                            ca.fabs(dq) / ca.DM(self.speed_limit)])


def arm_limits_of(params: ParameterSet, arm=None,
                  settings: ArmLimitSettings = ArmLimitSettings()) -> ArmLimits:
    """The LWR 4's limits and load at a parameter point (its set-point, base
    height, joint keys ``robot.*``).

    Parameters
    ----------
    params : ParameterSet
        The parameter point.
    arm : ArmModel, optional
        The rigid-body model (default: the shipped LWR 4).
    settings : ArmLimitSettings
        Sampling and the path's degree.
    """
    from sim.robot.arm import arm_model
    from sim.robot.lwr import joint_parameters, motor_torque_limits

    arm = arm or arm_model()
    joints = joint_parameters(params)
    return ArmLimits(stroke_path(params, arm, settings), np.asarray(arm.limits.torque, float),
                     motor_torque_limits(params), np.asarray(arm.limits.velocity, float),
                     np.asarray(joints.stiffness, float), np.asarray(joints.motor_inertia, float),
                     float(params.robot.motor_viscous_friction),
                     float(params.hand.finger_middle_offset), float(params.hand.plane_offset),
                     float(params.robot.base_height), float(params.gravity), settings, arm)




def _bounded(opti: ca.Opti, shares, tightening: float) -> None:
    opti.subject_to(ca.vec(shares) <= 1 - tightening)


def arm_limit_constraints(opti: ca.Opti, limits: ArmLimits, trajectory, period: float,
                          contact: dict) -> list[tuple]:
    """The arm's bounds in the NLP: the motion's at the sampled phases, and
    with the finger force at the hand contact's samples.

    The heights z_H at the samples are lifted into variables of their own,
    equal to their expressions: the long series product of the load
    (:attr:`ArmLimits.load`) then depends on one variable per sample, and
    the symbolic derivatives pass through it once instead of once per
    decision (measured at the default point: the NLP's constraint Jacobian
    in 11 ms instead of 110 ms an iteration).

    Parameters
    ----------
    opti : casadi.Opti
        The NLP.
    limits : ArmLimits
        The arm's bounds and load.
    trajectory : FourierTrajectory
        The decision's series (symbolic coefficients).
    period : float
        T [s].
    contact : dict
        At the hand contact's samples: ``times`` [s], ``forces`` F [N],
        ``velocities`` v [m/s] of the ball, ``stiffness`` K_H [N/m] and
        ``mass`` m [kg] (expressions of the NLP).

    Returns
    -------
    list of (casadi.MX, casadi.MX)
        The lifted variables and the expressions they equal (their initial
        values follow from the other decisions').
    """
    settings = limits.settings
    n = settings.samples
    t = ca.DM(period * np.arange(n) / n).T
    z = series_derivatives(trajectory, t, period)
    motion = ca.vertcat(*z, ca.DM.zeros(3, n))
    columns = [motion]
    g = limits.gravity
    k_hand, m = contact["stiffness"], contact["mass"]
    for k in range(contact["times"].shape[0]):
        tk, force, v = contact["times"][k], contact["forces"][k], contact["velocities"][k]
        zk = series_derivatives(trajectory, tk, period)
        columns.append(ca.vertcat(*zk, force, k_hand * (v - zk[1]),
                                  k_hand * (-g - force / m - zk[2])))
    values = ca.horzcat(*columns)
    # Only the heights are lifted: the one input of the long series product
    # (lifting all eight values per sample, the exact-Hessian solve took
    # 1500 iterations instead of 91).
    heights = opti.variable(1, values.shape[1])
    opti.subject_to(heights.T == values[0, :].T)
    y = ca.vertcat(heights, values[1, :], values[2, :], values[5, :])
    yd = ca.vertcat(values[1, :], values[2, :], values[3, :], values[6, :])
    ydd = ca.vertcat(values[2, :], values[3, :], values[4, :], values[7, :])
    shares = limits.shares.map(values.shape[1])(y, yd, ydd)
    for share in shares if settings.joint_speeds else shares[:2]:
        _bounded(opti, share, settings.tightening)
    return [(heights, values[0, :])]


@dataclass(frozen=True)
class ArmDemand:
    """What a stroke with its finger force asks of the arm's joints
    (:func:`arm_demand`), per joint over the samples."""

    times: np.ndarray
    """(K,) sample times [s]."""
    joint_torques: np.ndarray
    """(K, n) τ_J [N·m]."""
    motor_torques: np.ndarray
    """(K, n) τ_m [N·m]."""
    joint_speeds: np.ndarray
    """(K, n) q̇ [rad/s]."""
    limits: ArmLimits
    """The limits the shares are taken against."""
    forces: np.ndarray | None = None
    """(K, 3) the finger force up on the hand and its rates (F, Ḟ, F̈) [N, N/s,
    N/s²]; None for the motion alone."""

    @property
    def peak_torque_share(self) -> float:
        """max |τ_J|/τ_J,max over joints and samples [-]."""
        return float(np.max(np.abs(self.joint_torques) / self.limits.rated_torque))

    @property
    def peak_motor_share(self) -> float:
        """max |τ_m|/τ_m,max over joints and samples [-]."""
        return float(np.max(np.abs(self.motor_torques) / self.limits.motor_torque))

    @property
    def peak_speed_share(self) -> float:
        """max |q̇|/q̇_max over joints and samples [-]."""
        return float(np.max(np.abs(self.joint_speeds) / self.limits.speed_limit))

    @property
    def within(self) -> bool:
        """Every share at most 1."""
        return max(self.peak_torque_share, self.peak_motor_share, self.peak_speed_share) <= 1

    def to_json(self) -> dict:
        """``peak_torque_share``, ``peak_motor_share``, ``peak_speed_share`` [-]
        and ``within``."""
        return {"peak_torque_share": self.peak_torque_share,
                "peak_motor_share": self.peak_motor_share,
                "peak_speed_share": self.peak_speed_share, "within": self.within}


def arm_demand(limits: ArmLimits, trajectory, period: float, times=None,
               force=None) -> ArmDemand:
    """The dense replay of a stroke: τ_J, τ_m and q̇ at ``times``.

    Parameters
    ----------
    limits : ArmLimits
        The arm's bounds and load.
    trajectory : FourierTrajectory
        The hand series (numbers).
    period : float
        T [s].
    times : array of float, optional
        Sample times [s] (default: :attr:`ArmLimitSettings.check_samples`
        phases of the period).
    force : tuple of arrays, optional
        (F, Ḟ, F̈) at ``times`` [N, N/s, N/s²], the finger force up on the hand
        and its rates (default: none, the motion alone).
    """
    if times is None:
        times = period * np.arange(limits.settings.check_samples) / limits.settings.check_samples
    times = np.asarray(times, float)
    z = [np.asarray(ca.evalf(ca.DM(v)) if isinstance(v, ca.DM) else v, float).ravel()
         * np.ones(times.size) for v in series_derivatives(trajectory, ca.DM(times).T, period)]
    f, fd, fdd = (np.zeros(times.size),) * 3 if force is None else \
        (np.asarray(a, float) for a in force)
    load = limits.load.map(times.size)
    tau, tau_m, dq = (np.array(v).T for v in load(np.vstack([z[0], z[1], z[2], f]),
                                                 np.vstack([z[1], z[2], z[3], fd]),
                                                 np.vstack([z[2], z[3], z[4], fdd])))
    return ArmDemand(times, tau, tau_m, dq, limits,
                     None if force is None else np.column_stack([f, fd, fdd]))


def played_arm_demand(limits: ArmLimits, params: ParameterSet, orbit,
                      samples: int = 64) -> ArmDemand:
    """The dense replay of an optimum as the 1-DoF engine plays it: τ_J, τ_m
    and q̇ over one cycle of its orbit, with the finger force of the played
    orbit (the event-located engine's dense output, ``samples`` per step)
    and its rates from the ball's state, Ḟ = K_H·(v − ż_H) and
    F̈ = K_H·(−g − F/m − z̈_H) in contact (z_H the hand's height, z_c + e on
    the arm-aware model).

    Parameters
    ----------
    limits : ArmLimits
        The arm's bounds and load.
    params : ParameterSet
        The parameter point as played back; its trajectory a file of a
        Fourier series (an optimum's).
    orbit : Orbit
        Its period-1 strobe orbit: of the ideal hand (z, v), or of the
        arm-aware model (z, v, e, ė).
    samples : int
        Dense-output samples per integration step.

    Raises
    ------
    ValueError
        When the trajectory is not a Fourier series (``trajectory.shape``).
    """
    from analysis.arm_aware import arm_aware_solver
    from analysis.fixed_points import FixedPointSolver
    from analysis.return_maps import TouchdownMap
    from controllers.trajectories import FourierTrajectory

    trajectory = params.trajectory.hand_trajectory()
    if not isinstance(trajectory, FourierTrajectory):
        raise ValueError(f"trajectory.shape: {params.trajectory.shape!r} is not a Fourier series; "
                         "allowed: a trajectory file of an optimum")
    # An orbit of four states is the arm-aware model's (the hand yielding).
    solver = arm_aware_solver(params) if np.size(orbit.strobe_state) == 4 \
        else FixedPointSolver(params)
    model, p, period = solver.model, solver.p, solver.period
    touchdown = TouchdownMap(model, p).from_strobe(orbit.strobe_state)
    traj = model.integrate(np.r_[params.ball.radius, touchdown[1:]], touchdown[0], p,
                           t_end=touchdown[0] + period, dense=True)
    _, k_hand, _ = model.contact_constants(p)
    poly = np.polynomial.polynomial
    grid = np.linspace(0.0, 1.0, samples + 1)
    times, force, rate, acc = [], [], [], []
    for k, seg in enumerate(traj.segments):
        s = seg.duration * (grid if k == 0 else grid[1:])
        times.append(seg.t0 + s)
        if seg.hand_coefficients is None:
            force.append(np.zeros(s.size))
            rate.append(np.zeros(s.size))
            acc.append(np.zeros(s.size))
            continue
        # The step's own polynomials: the ball's, and the hand's (z_c + e with
        # the arm's hand), so that F, Ḟ and F̈ are those the engine integrated.
        hand = seg.hand_coefficients
        f = k_hand * np.maximum(poly.polyval(s, seg.coefficients) + params.ball.radius
                                - poly.polyval(s, hand), 0.0)
        force.append(f)
        rate.append(k_hand * (seg.velocity(s) - poly.polyval(s, poly.polyder(hand))))
        acc.append(k_hand * (-params.gravity - f / params.ball.mass
                             - poly.polyval(s, poly.polyder(hand, 2))))
    times, force, rate, acc = (np.concatenate(a) for a in (times, force, rate, acc))
    return arm_demand(limits, trajectory, period, times, (force, rate, acc))
