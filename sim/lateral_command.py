"""The hand's command of one tick: the observer and the lateral laws
between the measured wrench and the robot (steps 2-3 of :mod:`sim.closed_loop`).

From the wrench the robot measured, the observer estimates the ball; the
lateral laws (:mod:`controllers.lateral`) turn the filtered estimate (or,
only if asked for, the true ball: the *oracle*) and the set-point into the
hand's target pose for the tick's end, at the stroke's height. A run may
hold the hand level at a fixed pose (``lateral`` off), or in the vertical
plane of its azimuth (``planar``). While the ball is in the hand the
lateral pose is held.

Written with CasADi operations (SX), traced into the loop's graph.
"""

from __future__ import annotations

import casadi as ca

from controllers.hand_pose import euler_rotation
from controllers.lateral import (TiltController, ball_polar, hand_coordinates, radial_direction,
                                 wrap_angle)
from controllers.observer import OBSERVER_OUTPUTS, BallObserver
from controllers.ports import Layout

__all__ = ["hand_command"]

_OBSERVER_OUTPUTS = Layout("observer outputs", OBSERVER_OUTPUTS)


def hand_command(observer: BallObserver, tilt: TiltController, state: dict, inputs: dict,
                    config: dict, measured) -> dict:
    """The observer and the lateral laws over one tick (SX).

    Parameters
    ----------
    observer : the observer, its values symbolic (:meth:`BallObserver.symbolic`).
    tilt : the tilt laws, their gains symbolic (:meth:`TiltController.symbolic`).
    state : the loop state's fields (:attr:`sim.closed_loop.ClosedLoop.state_layout`):
        ``ball``, ``hand``, ``hand_rate``, ``command`` (the last command, which
        the new one continues), ``observer``, ``tilt``.
    inputs : the tick's input fields (:data:`sim.closed_loop.INPUTS`).
    config : the constant inputs' fields (:attr:`sim.closed_loop.ClosedLoop.config_layout`).
    measured : (6,) the wrench the robot measured, {H} [N, N·m].

    Returns
    -------
    dict: ``target`` (6,) the hand coordinates for the tick's end [m, rad],
    ``target_rate`` (6,) their rates [m/s, rad/s] (the stroke's exact vertical
    rate plus finite differences of everything the lateral laws add), and
    ``log``: the observer's outputs (:data:`controllers.observer.OBSERVER_OUTPUTS`),
    the ``measured_wrench``, the ``tilt`` angles [rad], the ``setpoint_error``
    (e_d [m], e_φ [rad]) and the new ``observer_state`` and ``tilt_state``.
    """
    plane_offset, middle_offset = config["plane_offset"], config["middle_offset"]
    dt, lateral_on = config["dt"], config["lateral"]
    oracle, planar, fixed = config["oracle"], config["planar"], config["fixed_pose"]
    setpoint = inputs["setpoint"]
    z_now = inputs["height_now"]
    z_next, zdot_next = inputs["stroke"][0], inputs["stroke"][1]
    reference = state["command"]
    obs_state, obs_out = observer.step(state["observer"], measured, state["hand"],
                                       state["hand_rate"])
    estimate = _OBSERVER_OUTPUTS.split(obs_out)
    ball_p, ball_v = state["ball"][0:3], state["ball"][3:6]
    use_p = ca.if_else(oracle, ball_p, estimate["filtered_position"])
    use_v = ca.if_else(oracle, ball_v, estimate["filtered_velocity"])
    # Planar: the estimate projected on the plane of azimuth ψ0.
    radial = radial_direction(fixed[2])
    flat_p = ca.vertcat(ca.dot(use_p[0:2], radial) * radial, use_p[2])
    flat_v = ca.vertcat(ca.dot(use_v[0:2], radial) * radial, use_v[2])
    use_p = ca.if_else(planar, flat_p, use_p)
    use_v = ca.if_else(planar, flat_v, use_v)
    tilt_state, angles, errors = tilt.step(state["tilt"], use_p, use_v, setpoint, dt,
                                           inputs["setpoint_rate"], inputs["setpoint_velocity"])
    angles = ca.vertcat(angles[0], angles[1] * (1 - planar))
    _, phi, _, _ = ball_polar(use_p, use_v)
    psi = reference[3] + wrap_angle(phi - reference[3])  # continuous yaw
    psi = ca.if_else(planar, fixed[2], psi)
    follow = hand_coordinates(use_p[0:2], z_next, psi, angles[0], angles[1], plane_offset,
                              middle_offset)
    # While the ball is in the hand (as the wrench says) the lateral pose is
    # held: moving the fingers under a sticking ball would drag it, and the
    # tilt laws would react to their own drag within the contact.
    in_hand = estimate["in_contact"]
    rot_now = euler_rotation(reference[3], reference[4], reference[5])
    held = hand_coordinates(reference[0:2] + plane_offset * (-rot_now[0:2, 2])
                            + middle_offset * rot_now[0:2, 1], z_next, reference[3],
                            reference[4], reference[5], plane_offset, middle_offset)
    follow = ca.if_else(in_hand, held, follow)
    tilt_state = ca.if_else(in_hand, state["tilt"], tilt_state)
    angles = ca.if_else(in_hand, reference[4:6], angles)
    level = ca.vertcat(fixed[0], fixed[1], z_next + plane_offset, fixed[2], 0, 0)
    target = ca.if_else(lateral_on, follow, level)
    tilt_state = ca.if_else(lateral_on, tilt_state, state["tilt"])
    angles = angles * lateral_on
    # Target rates: the trajectory's exact vertical rate plus finite
    # differences of everything the lateral laws add.
    target_rate = (target - reference) / dt
    offset_now = reference[2] - z_now
    offset_next = target[2] - z_next
    target_rate[2] = zdot_next + (offset_next - offset_now) / dt
    return {"target": target, "target_rate": target_rate,
            "log": {**estimate, "measured_wrench": measured, "tilt": angles,
                    "setpoint_error": errors, "observer_state": obs_state,
                    "tilt_state": tilt_state}}
