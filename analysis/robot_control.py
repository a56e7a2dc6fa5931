"""The full robot's controller analysed: the linearised closed loop at a pose,
its poles and damping ratios (python-control), and the step response it
predicts (MODEL.md Section 6).

The map of one control tick, x⁺ = f(x, p_d), of the arm under its
impedance controller (:func:`sim.robot.lwr.controlled_arm_function`) is
linearised at the pose where it holds the hand at rest: a discrete-time
state-space model at the control rate, its input the commanded hand
position and its output the hand's position. Friction is left out of the
linearisation (its tanh has a slope of f_c/ω_f at rest, a stiction that a
linear model would read as damping).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from sim.parameters import ParameterSet
from sim.robot.lwr import arm_start, compliance_centre, controlled_arm_function

__all__ = ["LinearisedArm", "regulation_hand", "linearised_arm", "closed_loop_poles",
           "joint_modes", "stroke_tracking"]


@dataclass
class LinearisedArm:
    """The arm's closed loop linearised at a pose."""

    system: object
    """python-control ``StateSpace`` (discrete, dt = 1/f_s): command p_d (3) → p_E (3)."""
    state: np.ndarray
    """(4n,) the equilibrium x* [rad, rad/s]."""
    position: np.ndarray
    """(3,) the hand's position there [m]."""


def regulation_hand(params: ParameterSet) -> np.ndarray:
    """The hand above the set-point at the trajectory's offset, at rest: (12,)
    hand coordinates and rates, as ``regulation`` starts it (level, ψ = φ_B,des).

    Parameters
    ----------
    params : the parameter set (``lateral.distance``, ``lateral.azimuth``,
        ``trajectory.offset``, the hand's offsets).
    """
    hand = np.zeros(12)
    d = params.lateral.distance - params.hand.finger_middle_offset
    hand[0:3] = [-d * np.sin(params.lateral.azimuth), d * np.cos(params.lateral.azimuth),
                 params.trajectory.offset + params.hand.plane_offset]
    hand[3] = params.lateral.azimuth
    return hand


def linearised_arm(params: ParameterSet, hand: np.ndarray | None = None) -> LinearisedArm:
    """The closed loop of arm and impedance controller, linearised at rest.

    Parameters
    ----------
    params : the parameter set (``robot.motor_coulomb_friction`` is set to 0 here).
    hand : (12,) hand coordinates and rates of the pose (default: the
        ``regulation`` start, the hand above the set-point at the trajectory's offset).
    """
    import control

    params = params.replace(**{"robot.motor_coulomb_friction": 0.0})
    hand = regulation_hand(params) if hand is None else hand
    start = arm_start(params, hand)
    # The impedance where the closed loop puts it (the regulation's contact point).
    centre = compliance_centre(params, params.hand.finger_middle_offset)
    step = controlled_arm_function(params, start.posture, centre=centre)
    x = ca.SX.sym("x", start.state.size)
    p_d = ca.SX.sym("p_d", 3)
    zeros6, zeros7 = ca.DM.zeros(6), ca.DM.zeros(7)
    x_next, _, _, position = step(x, p_d, zeros6, zeros6, zeros7, zeros6, zeros6)
    jacobians = ca.Function("jacobians", [x, p_d],
                            [ca.jacobian(x_next, x), ca.jacobian(x_next, p_d),
                             ca.jacobian(position, x), position])
    x_eq = start.state.copy()
    x_eq[7:14] = x_eq[21:28] = 0.0
    target = np.array(step(x_eq, hand[0:3], zeros6, zeros6, zeros7, zeros6, zeros6)[3]).ravel()
    for _ in range(3000):  # settle the few-µm residual of q̄ ≈ q
        x_eq = np.array(step(x_eq, target, zeros6, zeros6, zeros7, zeros6, zeros6)[0]).ravel()
    a, b, c, pos = (np.array(m) for m in jacobians(x_eq, target))
    system = control.ss(a, b, c, np.zeros((3, 3)), 1.0 / params.sensor.rate)
    return LinearisedArm(system, x_eq, pos.ravel())


def closed_loop_poles(linear: LinearisedArm) -> list[dict]:
    """The discrete poles z of the linearised loop, slowest first, with the
    equivalent continuous s = ln z / Δt, frequency and damping ratio.

    Parameters
    ----------
    linear : the linearised loop (:func:`linearised_arm`).

    Returns
    -------
    list of dict: ``z`` (complex), ``magnitude`` |z| [-], ``frequency`` |Im s|/2π [Hz],
    ``natural_frequency`` |s|/2π [Hz], ``damping`` −Re s/|s| [-].
    """
    dt = linear.system.dt
    out = []
    for z in linear.system.poles():
        s = np.log(complex(z)) / dt
        out.append({"z": complex(z), "magnitude": abs(z), "frequency": abs(s.imag) / (2 * np.pi),
                    "natural_frequency": abs(s) / (2 * np.pi),
                    "damping": -s.real / abs(s) if abs(s) > 0 else 1.0})
    return sorted(out, key=lambda p: -p["magnitude"])


def joint_modes(params: ParameterSet, hand: np.ndarray | None = None) -> np.ndarray:
    """The link-side modes of the elastic joints with the motors held,
    ω = √eig(M(q)⁻¹·K_J), at a pose, ascending [rad/s]: what the arm's RK4
    substeps must resolve.

    Parameters
    ----------
    params : the parameter set.
    hand : (12,) hand coordinates and rates of the pose (default: as
        :func:`linearised_arm`).
    """
    from sim.robot.arm import arm_model
    from sim.robot.lwr import joint_parameters

    hand = regulation_hand(params) if hand is None else hand
    q = arm_start(params, hand).posture
    mass, _ = arm_model().functions["dynamics"](q, np.zeros(q.size), params.robot.base_height,
                                                params.gravity)
    stiffness = np.diag(joint_parameters(params).stiffness)
    return np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(np.array(mass), stiffness)).real))


def stroke_tracking(params: ParameterSet, accelerations, cycles: int = 3,
                    hand: np.ndarray | None = None) -> list[dict]:
    """What the arm can follow: a vertical sine stroke z_d = z_0 + A·sin(ωt)
    of the hand, without the ball, at the trajectory's period T (ω = 2π/T)
    and peak accelerations a = A·ω², through the closed loop's impedance
    controller (:func:`sim.robot.lwr.controlled_arm_function`).

    Parameters
    ----------
    params : the parameter set (``trajectory.period``, the arm and its controller).
    accelerations : peak hand accelerations a [m/s²] to try.
    cycles : periods simulated per acceleration [-]; the errors are taken
        over the last one, the torques over all.
    hand : (12,) hand coordinates at the stroke's middle (default: as
        :func:`linearised_arm`); the arm starts moving with the stroke.

    Returns
    -------
    list of dict per acceleration: ``acceleration`` [m/s²], ``amplitude`` A [m],
    ``tracking_error`` max |p_E − p_d| [m], ``height_error`` max |z_E − z_d| [m],
    ``tilt`` the largest orientation error [rad], ``peak_torque_share``
    (n,) max |τ_m|/τ_max per joint [-], ``limited_share`` the share of ticks
    with some joint at its torque limit [-].
    """
    from sim.robot.arm import arm_model

    period = params.trajectory.period
    omega = 2 * np.pi / period
    dt = 1.0 / params.sensor.rate
    hand = regulation_hand(params) if hand is None else np.asarray(hand, dtype=float)
    limits = arm_model().limits.torque
    ticks = int(round(cycles * period / dt))
    last = int(round(period / dt))
    out = []
    posture = arm_start(params, hand).posture
    step = controlled_arm_function(params, posture, centre=compliance_centre(
        params, params.hand.finger_middle_offset))
    zeros7 = np.zeros(7)
    for a in accelerations:
        amplitude = float(a) / omega ** 2
        moving = hand.copy()
        moving[8] = amplitude * omega
        x = arm_start(params, moving).state
        errors, heights, tilts, shares, limited = [], [], [], [], 0
        for k in range(ticks):
            t = (k + 1) * dt
            p_d = hand[0:3] + [0.0, 0.0, amplitude * np.sin(omega * t)]
            v_d = np.array([0, 0, amplitude * omega * np.cos(omega * t), 0, 0, 0])
            a_d = np.array([0, 0, -amplitude * omega ** 2 * np.sin(omega * t), 0, 0, 0])
            j_d = np.array([0, 0, -amplitude * omega ** 3 * np.cos(omega * t), 0, 0, 0])
            s_d = np.array([0, 0, amplitude * omega ** 4 * np.sin(omega * t), 0, 0, 0])
            x_next, torque, pose_error, _ = step(x, p_d, v_d, a_d, zeros7, j_d, s_d)
            torque = np.abs(np.array(torque).ravel())
            shares.append(torque / limits)
            limited += bool(np.any(torque >= limits * (1 - 1e-9)))
            x = np.array(x_next).ravel()
            if k >= ticks - last:
                e = np.array(pose_error).ravel()
                errors.append(np.linalg.norm(e[0:3]))
                heights.append(abs(e[2]))
                tilts.append(np.linalg.norm(e[3:6]))
        out.append({"acceleration": float(a), "amplitude": amplitude,
                    "tracking_error": float(max(errors)), "height_error": float(max(heights)),
                    "tilt": float(max(tilts)),
                    "peak_torque_share": np.max(shares, axis=0),
                    "limited_share": limited / ticks})
    return out
