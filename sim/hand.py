"""The elastic hand: its pose, the finger plane and the contact geometry
(docs/model.rst, "The 6-DoF ball", paper eq. 10-14 and Fig. 4).

Hand frame {H}: origin at the {EE} origin; ``y_H`` along the fingers (from
the clamp to the tips), ``z_H`` pointing away from the fingers' contact side
(up when the hand points down), ``x_H = y_H × z_H`` across the fingers. Its
orientation is given by Euler angles ``(ψ, θ1, θ2)``::

    R = Rz(ψ)·Rx(θ1)·Ry(θ2)

first the yaw ψ about the base z-axis (it tracks the ball azimuth φ_B, so the
fingers point radially outward), then the tilt θ1 about the hand's x-axis
(it steers the ball along d_B) and the tilt θ2 about the finger axis (it
steers the ball along φ_B). With all three zero the hand is level, fingers
along +y.

The finger plane lies ``δ1`` (``hand.plane_offset``) below the {EE} origin
along ``−z_H``; its outward normal is ``n_H = −z_H``. The fingers are clamped
at the foot of the {EE} origin in that plane and extend ``L_f`` along
``y_H``; side by side they make a plane ``w`` wide (``hand.plane_width``),
however many beams ``n_f`` carry the ball in the stiffness (``hand.fingers``).

Written with CasADi operations, so every function accepts SX/MX expressions.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from controllers.hand_pose import euler_angular_velocity, euler_rotation
from sim.contact import finger_stiffness

__all__ = ["HandPose", "euler_rotation", "euler_angular_velocity", "FingerContact",
           "finger_contact"]


@dataclass
class HandPose:
    """The hand's pose and twist at one instant (world frame).

    Attributes
    ----------
    position : p_E, {EE} origin [m].
    rotation : R, hand orientation (columns x_H, y_H, z_H).
    velocity : dp_E/dt [m/s].
    angular_velocity : ω_E [rad/s].
    """

    position: ca.SX
    rotation: ca.SX
    velocity: ca.SX
    angular_velocity: ca.SX

    @classmethod
    def from_coordinates(cls, coords, rates) -> "HandPose":
        """Pose from the six hand coordinates and their rates.

        Parameters
        ----------
        coords : casadi.SX or sequence
            ``(x, y, z, ψ, θ1, θ2)``: the {EE} origin p_E [m] and the Euler
            angles of R = Rz(ψ)·Rx(θ1)·Ry(θ2) [rad].
        rates : casadi.SX or sequence
            Their time derivatives [m/s, rad/s]; the Euler rates give ω_E.
        """
        rotation = euler_rotation(coords[3], coords[4], coords[5])
        return cls(coords[0:3], rotation, rates[0:3],
                   euler_angular_velocity(coords[3], coords[4], rates[3:6]))

    @property
    def normal(self):
        """n_H = −z_H, the finger plane's outward normal (toward the ball)."""
        return -self.rotation[:, 2]

    def clamp(self, plane_offset):
        """Clamp point of the fingers: the foot of the {EE} origin in the finger plane [m].

        Parameters
        ----------
        plane_offset : float or casadi.SX
            δ1, distance of the finger plane below the {EE} origin along −z_H [m].
        """
        return self.position - plane_offset * self.rotation[:, 2]

    def point_velocity(self, point):
        """Velocity of the hand's material point at ``point`` [m/s]."""
        return self.velocity + ca.cross(self.angular_velocity, point - self.position)


@dataclass
class FingerContact:
    """Geometry of the ball against the finger plane.

    Attributes
    ----------
    penetration : δ_H = r − n_H·(p − p_clamp) [m].
    distance : l, contact point's distance along the fingers from the clamp [m].
    lateral : the contact point's offset across the fingers from their middle line [m].
    margin : min(δ_H, l, L_f − l, w/2 − |lateral|): positive exactly while
        the ball touches the fingers (the contact guard).
    point : contact point ``p − r·n_H`` [m].
    stiffness : K_H(l), the fingers' stiffness at the contact point [N/m].
    """

    penetration: ca.SX
    distance: ca.SX
    lateral: ca.SX
    margin: ca.SX
    point: ca.SX
    stiffness: ca.SX


def finger_contact(ball_position, radius, hand: HandPose, fingers, youngs_modulus, width,
                   thickness, length, plane_offset, plane_width) -> FingerContact:
    """The contact geometry of a ball with centre ``ball_position`` and the
    finger plane of ``hand`` (docs/model.rst, "The 6-DoF ball").

    Parameters
    ----------
    ball_position : casadi.SX
        p, the ball centre (world frame) [m].
    radius : float or casadi.SX
        r_B, ball radius [m].
    hand : HandPose
        The hand's pose.
    fingers : int, float or casadi.SX
        n_f, beams of width b in parallel under the ball (in K_H) [-].
    youngs_modulus : float or casadi.SX
        E, Young's modulus of the fingers [Pa].
    width : float or casadi.SX
        b, width of one finger [m].
    thickness : float or casadi.SX
        h, finger thickness [m].
    length : float or casadi.SX
        L_f, free finger length from the clamp [m].
    plane_offset : float or casadi.SX
        δ1, finger plane below the {EE} origin [m].
    plane_width : float or casadi.SX
        w, the finger plane's width across the fingers [m].

    Returns
    -------
    FingerContact
        The stiffness K_H(l) is taken at max(l, 10⁻³·L_f): outside the
        fingers the guard switches the force off, and l → 0 is singular.
    """
    n = hand.normal
    clamp = hand.clamp(plane_offset)
    penetration = radius - ca.dot(n, ball_position - clamp)
    point = ball_position - radius * n
    offset = point - clamp
    distance = ca.dot(offset, hand.rotation[:, 1])
    lateral = ca.dot(offset, hand.rotation[:, 0])
    half_width = 0.5 * plane_width
    margin = ca.fmin(ca.fmin(penetration, distance),
                     ca.fmin(length - distance, half_width - ca.fabs(lateral)))
    # K_H(l) is evaluated at a distance kept positive: outside the fingers the
    # force is switched off by the guard, and the clamp l -> 0 is a singularity.
    stiffness = finger_stiffness(fingers, youngs_modulus, width, thickness,
                                 ca.fmax(distance, 1e-3 * length))
    return FingerContact(penetration, distance, lateral, margin, point, stiffness)
