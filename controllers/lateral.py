"""Lateral control of the dribbled ball (docs/model.rst, "Lateral control", paper eq. 23-25, Fig. 7).

The vertical hand motion is the periodic trajectory; in the horizontal plane
the hand *follows* the (observed) ball and *tilts* to steer it:

* following (eq. 23): the finger middle stays above the ball, the fingers
  pointing radially outward: yaw ``ψ = φ_B``, and with the hand level
  ``x_E = −(d_B − Δ)·sin φ_B``, ``y_E = (d_B − Δ)·cos φ_B``. With the hand
  tilted the {EE} origin is placed so that the finger middle is still above
  the ball, at the trajectory's height: :func:`hand_coordinates` (eq. 23 is
  its level case);
* tilts (eq. 24-25): ``θ1`` (about the hand's x-axis) tips the finger plane's
  normal toward ``+d_B``; ``θ2`` (about the finger axis) toward ``+φ_B``. Each
  is a PID law on its set-point error,
  ``θ1 = K_P·e_d + K_I·∫e_d + K_D·de_d/dt`` with ``e_d = d_B,des − d_B``, and
  likewise ``θ2`` on ``e_φ = φ_B,des − φ_B`` (wrapped to (−π, π]), limited to
  ``±θ_max`` with the integrators clamped so they cannot wind up beyond it,
  and held while the set-point moves (they carry a steady disturbance, such
  as the arm's sideways push at each contact; a ramp is the feed-forward's);
* set-point feed-forward (not in the paper): a moving set-point adds the
  tilts ``k_ff·v_des·e_d`` and ``k_ff·v_des·e_φ`` that give the ball the
  set-point's own horizontal velocity ``v_des`` (its mean over the coming hand
  period: the ball flies straight between contacts, the set-point may turn),
  so that the ball follows the set-point instead of chasing it; ``k_ff = 0``
  leaves the paper's PID laws alone.

Ball coordinates (eq. 2): ``φ_B = atan2(−x_B, y_B)``, ``d_B = √(x_B² + y_B²)``.
The laws take the ball estimate as data (never the simulator's state) and
are written with CasADi operations so they run inside the closed-loop graph.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import casadi as ca
import numpy as np

from controllers.hand_pose import euler_rotation

__all__ = ["LateralGains", "TiltController", "ball_polar", "hand_coordinates", "wrap_angle",
           "radial_direction", "polar_position", "polar_coordinates"]


@dataclass(frozen=True)
class LateralGains:
    """Gains of the tilt laws (``lateral.*`` parameters)."""

    kp_distance: float
    """K_P,d, tilt θ1 per metre of distance error [rad/m]."""
    ki_distance: float
    """K_I,d [rad/(m·s)]."""
    kd_distance: float
    """K_D,d [rad·s/m]."""
    kp_azimuth: float
    """K_P,φ, tilt θ2 per radian of azimuth error [rad/rad]."""
    ki_azimuth: float
    """K_I,φ [1/s]."""
    kd_azimuth: float
    """K_D,φ [s]."""
    max_tilt: float
    """θ_max, largest tilt [rad]."""
    tilt_per_speed: float = 0.0
    """k_ff, feed-forward tilt per m/s of the set-point's horizontal velocity
    [rad·s/m] (0: the paper's PID laws alone)."""


def wrap_angle(angle):
    """The angle wrapped to (−π, π]."""
    return ca.atan2(ca.sin(angle), ca.cos(angle))


def radial_direction(azimuth):
    """(−sin φ, cos φ), the horizontal unit vector of the azimuth φ (eq. 2:
    φ = 0 along +y, growing toward −x).

    Parameters
    ----------
    azimuth : φ [rad]: a number, a numpy array (n,) or a CasADi expression.

    Returns
    -------
    (2,) numbers, (n, 2) rows for an array of azimuths, or a CasADi 2-vector.
    """
    if isinstance(azimuth, (ca.SX, ca.MX, ca.DM)):
        return ca.vertcat(-ca.sin(azimuth), ca.cos(azimuth))
    azimuth = np.asarray(azimuth, dtype=float)
    return np.stack([-np.sin(azimuth), np.cos(azimuth)], axis=-1)


def polar_position(distance, azimuth):
    """(x, y) = d·(−sin φ, cos φ), the horizontal position of a distance d
    from the base axis and an azimuth φ (eq. 2, the inverse of
    :func:`ball_polar`).

    Parameters
    ----------
    distance : d [m]; azimuth : φ [rad] (numbers, numpy arrays of one shape,
        or CasADi expressions).

    Returns
    -------
    As :func:`radial_direction`, scaled by d [m].
    """
    if isinstance(azimuth, (ca.SX, ca.MX, ca.DM)) or isinstance(distance, (ca.SX, ca.MX, ca.DM)):
        return distance * radial_direction(azimuth)
    return np.asarray(distance, dtype=float)[..., None] * radial_direction(azimuth)


def polar_coordinates(xy) -> tuple:
    """(d, φ) of horizontal points, d = √(x² + y²) [m] and φ = atan2(−x, y)
    [rad] in (−π, π] (eq. 2, the inverse of :func:`polar_position`; numbers).

    Parameters
    ----------
    xy : (n, 2 or more) points, x and y first [m] (or one point).
    """
    xy = np.asarray(xy, dtype=float)
    return np.hypot(xy[..., 0], xy[..., 1]), np.arctan2(-xy[..., 0], xy[..., 1])


def ball_polar(position, velocity):
    """(d_B, φ_B, dd_B/dt, dφ_B/dt) of a ball position and velocity (eq. 2)."""
    x, y = position[0], position[1]
    vx, vy = velocity[0], velocity[1]
    d2 = ca.fmax(x * x + y * y, 1e-12)
    d = ca.sqrt(d2)
    phi = ca.atan2(-x, y)
    d_rate = (x * vx + y * vy) / d
    phi_rate = (x * vy - y * vx) / d2
    return d, phi, d_rate, phi_rate


def hand_coordinates(ball_xy, plane_height, psi, theta1, theta2, plane_offset, middle_offset):
    """{EE} coordinates ``(x, y, z, ψ, θ1, θ2)`` that put the finger middle
    (Δ along the fingers from the clamp, in the finger plane) above the ball
    at the height ``plane_height`` (eq. 23 generalised to a tilted hand).

    Parameters
    ----------
    ball_xy : (x_B, y_B), the (estimated) ball position in the horizontal
        plane [m]; the finger middle is placed straight above it.
    plane_height : z_H, the height of the finger middle: the trajectory's
        finger-plane height [m].
    psi, theta1, theta2 : ψ, θ1, θ2, the hand orientation
        (:func:`~controllers.hand_pose.euler_rotation`) [rad].
    plane_offset : δ1, the finger plane below the {EE} origin along the
        hand's normal [m].
    middle_offset : Δ, the {EE} origin to the finger middle along the
        fingers [m].

    Returns
    -------
    The 6-vector (origin x, y, z [m], ψ, θ1, θ2 [rad]) (CasADi).
    """
    rot = euler_rotation(psi, theta1, theta2)
    middle = ca.vertcat(ball_xy[0], ball_xy[1], plane_height)
    origin = middle + plane_offset * rot[:, 2] - middle_offset * rot[:, 1]
    return ca.vertcat(origin, psi, theta1, theta2)


class TiltController:
    """The two PID tilt laws (eq. 24-25):
    ``step(state, position, velocity, setpoint, dt)``.

    State: the two error integrals [m·s, rad·s].

    Parameters
    ----------
    gains : LateralGains
        K_P, K_I, K_D of both laws and the tilt limit θ_max (numbers, or
        CasADi symbols from :meth:`symbolic`).
    """

    state_size = 2

    def __init__(self, gains: LateralGains):
        self.gains = gains

    def parameter_vector(self) -> list[float]:
        """The gains in field order (see :meth:`symbolic`)."""
        return [float(getattr(self.gains, f.name)) for f in fields(self.gains)]

    @classmethod
    def symbolic(cls, vector) -> "TiltController":
        """A controller whose gains are the entries of ``vector`` (CasADi symbols)."""
        names = [f.name for f in fields(LateralGains)]
        return cls(LateralGains(**{n: vector[i] for i, n in enumerate(names)}))

    def step(self, state, position, velocity, setpoint, dt, setpoint_rate=(0.0, 0.0),
             setpoint_velocity=(0.0, 0.0)):
        """One control period: PID on the errors, the D term on the errors'
        rates (eq. 24–25), plus the set-point feed-forward k_ff·v_des along the
        ball's radial and tangential directions.

        Parameters
        ----------
        state : (∫e_d [m·s], ∫e_φ [rad·s]), the error integrals.
        position, velocity : the ball estimate [m, m/s].
        setpoint : (d_B,des [m], φ_B,des [rad]).
        dt : the control period [s], the integration step of the integrals.
        setpoint_rate : their rates [m/s, rad/s] (smooth set-points: no kick).
        setpoint_velocity : (v_x, v_y), the set-point's mean horizontal velocity
            over the coming hand period [m/s]: the chord, not the tangent, so
            that the ball's straight flight between contacts follows an arc.

        Returns
        -------
        (new state, (θ1, θ2) [rad], (e_d [m], e_φ [rad])).
        """
        k = self.gains
        d, phi, d_rate, phi_rate = ball_polar(position, velocity)
        e_d = setpoint[0] - d
        e_phi = wrap_angle(setpoint[1] - phi)
        # The integrals hold while the set-point moves: they carry a steady
        # disturbance; following a moving set-point is the feed-forward's job,
        # and an integral wound up during a ramp overshoots after it.
        moving = ca.logic_or(setpoint_rate[0] != 0, setpoint_rate[1] != 0)
        int_d = state[0] + ca.if_else(moving, 0, dt * e_d)
        int_phi = state[1] + ca.if_else(moving, 0, dt * e_phi)
        # Anti-windup: an integral term never exceeds the tilt limit alone.
        bound_d = k.max_tilt / ca.fmax(k.ki_distance, 1e-12)
        bound_phi = k.max_tilt / ca.fmax(k.ki_azimuth, 1e-12)
        int_d = ca.fmin(ca.fmax(int_d, -bound_d), bound_d)
        int_phi = ca.fmin(ca.fmax(int_phi, -bound_phi), bound_phi)
        # Feed-forward: the tilts that give the ball the set-point's own
        # velocity over the coming cycle, along the ball's radial and
        # tangential directions (the tilts' axes), so that the PID laws
        # correct the error instead of making the motion.
        radial = radial_direction(phi)
        # d(radial)/dφ: the direction of growing azimuth.
        tangential = ca.vertcat(-radial[1], radial[0])
        v_ff = ca.vertcat(setpoint_velocity[0], setpoint_velocity[1])
        theta1 = (k.kp_distance * e_d + k.ki_distance * int_d
                  + k.kd_distance * (setpoint_rate[0] - d_rate)
                  + k.tilt_per_speed * ca.dot(v_ff, radial))
        theta2 = (k.kp_azimuth * e_phi + k.ki_azimuth * int_phi
                  + k.kd_azimuth * (setpoint_rate[1] - phi_rate)
                  + k.tilt_per_speed * ca.dot(v_ff, tangential))
        limit = k.max_tilt
        theta1 = ca.fmin(ca.fmax(theta1, -limit), limit)
        theta2 = ca.fmin(ca.fmax(theta2, -limit), limit)
        return ca.vertcat(int_d, int_phi), ca.vertcat(theta1, theta2), ca.vertcat(e_d, e_phi)
