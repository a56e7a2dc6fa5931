"""The force-only ball observer (docs/model.rst, "The sensor and the force-only observer", steps 1, 3 and 4; paper
Sec. III-A, eq. 18-19, Fig. 6-7).

The robot does not see the ball: it feels it. Each control tick the observer
takes the wrench measured at the wrist (the ball's contact wrench on the
hand, with sensor noise; the inertial load of step 2 is not part of this
model, whose robot is an ideal velocity source) and the hand's own pose,
and estimates the ball's position and velocity:

1. The raw wrench passes a PT2 low-pass (:func:`controllers.filters.pt2`).

3. While the filtered force exceeds a threshold, pushes the fingers up and
   acts along a line that meets them where they are elastic (from
   0.1·L_f to L_f along them), the ball touches the fingers: a wrench the
   ball cannot make, such as what the load compensation leaves of the
   hand's own inertia (its line passes within a few cm of the sensor), is
   neither a contact nor a force on the ball. *Solidification* (eq. 18) gives the contact point: the line of
   action ``r_S(λ) = (f × m)/|f|² + λ·f`` of the force, where ``m = r_S × f``,
   intersected with the finger plane as the ball bends it (δ above the
   undeformed plane: with friction the line is tilted, and the undeformed
   plane would put the point δ·F_t/F_n off). The ball centre follows (eq. 19): it
   lies ``r − δ`` from the contact point, δ = |F_n|/K_H(l) being the fingers'
   bending at the contact distance l. The direction is the plane's normal
   (``centre_direction = "normal"``: exact for a sphere on a plane, whatever
   the friction) or, as the paper writes it, the force's
   (``"force"``: the two agree without friction). The PT2's delay is
   compensated by the relative velocity times its group delay.
4. During hand contact the prediction with the measured contact force F
   (``dv/dt = g + F/m``) is corrected toward that position, by one of two
   laws (``observer.method``):

   * ``"kalman"`` (the default): a Kalman filter per axis. The injection
     gains come from the prediction's covariance carried through the flights
     and each sample's solidification noise (from the sensor's noise and the
     force: small forces solidify badly); the innovation is limited to
     ±e_max. So the velocity at the release, which the whole flight depends
     on, rests on every contact so far and not on the error a contact began
     with. The vertical velocity change the model predicts (F over the
     assumed mass, the assumed floor) counts as uncertain by the share κ,
     so that a plant unlike the model widens the gains instead of biasing
     the estimate.
   * ``"sliding_mode"``: the paper's sliding-mode observer (its ref. [20],
     Slotine, Hedrick and Misawa 1987), ``dp/dt = v + α_1·e + k_1·sgn(e)``,
     ``dv/dt = g + F/m + α_2·e + k_2·sgn(e)`` with fixed gains.

   The contact threshold and the force's dead band in flight rise with the
   sensor's noise (8 σ_F and 6 σ_F), so that noise is not taken for a
   contact. The spin follows from the measured moment. The force over each
   period is extrapolated linearly from the last two samples. Without
   contact the estimate is predicted: a ballistic flight, and at the floor
   the known Hunt-Crossley law with a rough (non-slipping) tangential
   contact. The estimate passes a PT3 (:func:`controllers.filters.pt3`)
   before it is fed back.

The observer is a control law: it takes the measurements as data and knows
the plant only through :class:`ObserverModel` (the values a user would
identify: ball, fingers, floor). Written with CasADi operations, it runs
inside the closed-loop graph of :mod:`sim.closed_loop` (``step``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Callable

import casadi as ca
import numpy as np

from controllers.filters import (coefficient_count, filter_step, group_delay, pt2, pt3,
                                 unpack_coefficients)
from controllers.hand_pose import euler_rotation
from controllers.ports import Layout

__all__ = ["ObserverSettings", "ObserverModel", "BallObserver", "solidify", "CLAMP_SHARE",
           "CENTRE_DIRECTIONS", "OBSERVER_METHODS", "OBSERVER_OUTPUTS"]

CENTRE_DIRECTIONS = ("normal", "force")
#: The two contact corrections: a Kalman filter per axis, the paper's sliding-mode observer.
OBSERVER_METHODS = ("kalman", "sliding_mode")
#: Names and sizes of the observer's outputs, in order.
OBSERVER_OUTPUTS = (("estimated_position", 3), ("estimated_velocity", 3),
                    ("filtered_position", 3), ("filtered_velocity", 3), ("in_contact", 1),
                    ("solidified_position", 3), ("filtered_wrench", 6), ("estimated_spin", 3))
_OUTPUTS = Layout("observer outputs", OBSERVER_OUTPUTS)


@dataclass(frozen=True)
class ObserverSettings:
    """Tuning of the observer (``observer.*`` parameters)."""

    wrench_cutoff: float
    """f_PT2, natural frequency of the wrench low-pass [Hz]."""
    wrench_damping: float
    """ζ_PT2, its damping ratio [-]."""
    estimate_cutoff: float
    """f_PT3, corner frequency of each of the three lags on the estimate [Hz]."""
    contact_threshold: float
    """|F| above which the ball counts as touching the fingers [N]."""
    innovation_limit: float
    """e_max, largest position innovation of the Kalman correction [m]:
    larger errors are injected saturated."""
    prior_position: float
    """σ_p0, deviation of the first guess of the position [m]."""
    prior_velocity: float
    """σ_v0, deviation of the first guess of the velocity [m/s]."""
    velocity_diffusion: float
    """σ_q, velocity random walk of what the prediction leaves out [m/s/√s]."""
    model_uncertainty: float = 0.0
    """κ, relative uncertainty of the modelled velocity change (the measured
    force over the assumed mass, the assumed floor law) [-]."""
    centre_direction: str = "normal"
    """Direction from the contact point to the ball centre: ``"normal"`` or ``"force"``."""
    method: str = "kalman"
    """The contact correction: ``"kalman"`` or ``"sliding_mode"`` (:data:`OBSERVER_METHODS`)."""
    sliding_position_gain: float = 0.1
    """k_1, switching gain of the sliding-mode observer on the position [m/s]."""
    sliding_velocity_gain: float = 0.3
    """k_2, its switching gain on the velocity [m/s²]."""
    linear_position_gain: float = 80.0
    """α_1, its linear gain on the position [1/s]."""
    linear_velocity_gain: float = 300.0
    """α_2, its linear gain on the velocity [1/s²]."""

    @property
    def sliding_mode(self) -> float:
        """1.0 for the sliding-mode correction, 0.0 for the Kalman one (a number,
        so that both share one compiled graph)."""
        if self.method not in OBSERVER_METHODS:
            raise ValueError(f"observer.method: got {self.method!r}; allowed: "
                             f"{', '.join(OBSERVER_METHODS)}")
        return float(self.method == "sliding_mode")


@dataclass(frozen=True)
class ObserverModel:
    """What the observer knows of the plant.

    Attributes
    ----------
    mass, radius, inertia_factor : m [kg], r [m], f_I [-] of the ball.
    gravity : g [m/s²].
    finger_constant : c_H = n_f·3·E·I_y, so that K_H(l) = c_H/l³ [N·m²].
    plane_offset : δ1, finger plane below the {EE} origin [m].
    finger_length : L_f [m].
    floor_stiffness, floor_damping : K_F [N/m], D_F [N·s/m²] of the floor's normal law.
    force_noise, torque_noise : the sensor's noise deviations σ_F [N], σ_M [N·m].
    dt : the control period [s].
    """

    mass: float
    radius: float
    inertia_factor: float
    gravity: float
    finger_constant: float
    plane_offset: float
    finger_length: float
    floor_stiffness: float
    floor_damping: float
    force_noise: float
    torque_noise: float
    dt: float


#: A solidified point nearer the clamp than this share of L_f is not a finger
#: contact: the fingers are rigid there (K_H(l) = c_H/l³ is 1000 times its
#: value at L_f), as the verdict counts a ball there as striking the clamp.
CLAMP_SHARE = 0.1


#: Newton steps of the solidification's bent-finger contact point (quadratic
#: convergence from the undeformed plane's point; 4 reach rounding for a
#: bending of a fifth of l).
_SOLIDIFY_NEWTON_STEPS = 4


def solidify(force, moment, model: ObserverModel, direction: str = "normal"):
    """Contact point and ball centre in the hand frame from the wrench on the
    hand (eq. 18-19).

    Parameters
    ----------
    force, moment : f [N] and m [N·m] at the {EE} origin, hand frame.
    model : the plant values used: the finger plane offset δ1, the finger
        constant c_H (K_H(l) = c_H/l³), the finger length L_f (l is kept at
        least 0.05·L_f) and the ball radius r.
    direction : from the contact point to the ball centre, ``"normal"`` (the
        plane's normal, −z of the hand) or ``"force"`` (against the force;
        any other value too) (:data:`CENTRE_DIRECTIONS`).

    Returns
    -------
    (contact point, ball centre, contact distance l) in the hand frame [m].
    """
    ff = ca.dot(force, force)
    safe = ca.fmax(ff, 1e-12)
    foot = ca.cross(force, moment) / safe
    # The finger plane is z = −δ1 in the hand frame; the force acts where the
    # bent finger carries the ball, δ above it (z = −δ1 + δ, δ = F_n·l³/c_H at
    # that point's own l): a line of action tilted by the friction meets the
    # undeformed plane δ·F_t/F_n away from it (some 2 cm for one beam at its
    # 25 mm bending). Newton's method on the cubic g(λ) = z(λ) + δ1 − δ(l(λ)),
    # from the undeformed plane's λ, finds that point.
    fz = ca.if_else(ca.fabs(force[2]) > 1e-9, force[2], 1e-9)
    normal_force = ca.fmax(force[2], 0)  # the ball pushes the hand up (+z_H)
    low = 0.05 * model.finger_length
    lam = (-model.plane_offset - foot[2]) / fz
    for _ in range(_SOLIDIFY_NEWTON_STEPS):
        along = foot[1] + lam * force[1]
        distance = ca.fmax(along, low)
        bend = normal_force * distance ** 3 / model.finger_constant
        residual = foot[2] + lam * force[2] + model.plane_offset - bend
        slope = force[2] - ca.if_else(along > low, 3 * normal_force * distance ** 2 * force[1]
                                      / model.finger_constant, 0)
        # The slope is f_z·(1 − 3·(δ/l)·F_y/F_z), near f_z for any hand that
        # bends less than a tenth of l; the guard only keeps a degenerate
        # wrench finite.
        slope = ca.if_else(ca.fabs(slope) > 0.1 * ca.fabs(fz), slope, fz)
        lam = lam - residual / slope
    loaded = foot + lam * force
    # The contact point reported on the undeformed plane (the finger's material
    # point under the ball), and the fingers' bending at its distance.
    point = ca.vertcat(loaded[0], loaded[1], -model.plane_offset)
    distance = ca.fmax(point[1], low)
    stiffness = model.finger_constant / distance ** 3
    bending = normal_force / stiffness
    if direction == "normal":
        towards_ball = ca.vertcat(0, 0, -1)
    else:
        towards_ball = -force / ca.sqrt(safe)
    centre = point + (model.radius - bending) * towards_ball
    return point, centre, distance


#: Settings and model values that enter the observer's step (in its parameter vector).
_STEP_SETTINGS = ("contact_threshold", "innovation_limit", "prior_position", "prior_velocity",
                  "velocity_diffusion", "model_uncertainty", "sliding_mode", "sliding_position_gain",
                  "sliding_velocity_gain", "linear_position_gain", "linear_velocity_gain")
_MODEL_VALUES = tuple(f.name for f in fields(ObserverModel))


class BallObserver:
    """The observer as a discrete-time law: ``step(state, wrench, hand) → (state, outputs)``.

    Build it with :meth:`design` (the filters are designed with python-control).
    :meth:`parameter_vector` and :meth:`symbolic` let one compiled closed loop
    serve every tuning: the step uses only values of that vector.

    Parameters
    ----------
    settings : :class:`ObserverSettings`; model : :class:`ObserverModel`.
    wrench_filter, estimate_filter : (A, B, C, D) of the discrete PT2 and PT3.
    delay : group delay of the PT2 [s].
    floor_law : the floor's normal force, (penetration, rate, K_F, D_F) → N;
        the plant's own law, handed over by the closed loop.
    wrench_order, estimate_order : the orders (states per channel) of the
        two realisations, 2 and 3 for a PT2 and a PT3; they fix the state
        layout and how :meth:`symbolic` splits its vector.
    """

    def __init__(self, settings: ObserverSettings, model: ObserverModel, wrench_filter,
                 estimate_filter, delay, floor_law: Callable, wrench_order: int = 2,
                 estimate_order: int = 3):
        if settings.centre_direction not in CENTRE_DIRECTIONS:
            raise ValueError(f"observer.centre_direction: got {settings.centre_direction!r}; "
                             f"allowed: {', '.join(CENTRE_DIRECTIONS)}")
        self.settings = settings
        self.model = model
        self.wrench_filter = wrench_filter
        self.estimate_filter = estimate_filter
        self.delay = delay
        self.floor_law = floor_law
        self.wrench_order = wrench_order
        self.estimate_order = estimate_order
        # 1 selects the sliding-mode correction; a symbol in a traced graph.
        self.sliding_flag = settings.sliding_mode

    @classmethod
    def design(cls, settings: ObserverSettings, model: ObserverModel,
               floor_law: Callable) -> "BallObserver":
        """The observer with its PT2 and PT3 designed and discretised at ``model.dt``.

        Parameters
        ----------
        settings : ObserverSettings
            The tuning: the filters' frequencies f_PT2, f_PT3 [Hz] and ζ_PT2,
            and the values of the step.
        model : ObserverModel
            What the observer knows of the plant, with the control period dt.
        floor_law : callable
            The floor's normal force (penetration [m], rate [m/s], K_F, D_F) →
            force [N], as in the class.
        """
        wrench = pt2(settings.wrench_cutoff, settings.wrench_damping, model.dt)
        estimate = pt3(settings.estimate_cutoff, model.dt)
        observer = cls(settings, model, (wrench.a, wrench.b, wrench.c, wrench.d),
                       (estimate.a, estimate.b, estimate.c, estimate.d), group_delay(wrench),
                       floor_law, wrench.order, estimate.order)
        observer.designed_filters = (wrench, estimate)
        return observer

    def parameter_vector(self) -> np.ndarray:
        """Every number the step uses, in the order :meth:`symbolic` reads them."""
        w_a, w_b, w_c, w_d = self.wrench_filter
        e_a, e_b, e_c, e_d = self.estimate_filter
        return np.concatenate([
            [float(getattr(self.settings, k)) for k in _STEP_SETTINGS],
            [float(getattr(self.model, k)) for k in _MODEL_VALUES],
            np.asarray(w_a).ravel(order="F"), np.asarray(w_b).ravel(), np.asarray(w_c).ravel(),
            [float(w_d)],
            np.asarray(e_a).ravel(order="F"), np.asarray(e_b).ravel(), np.asarray(e_c).ravel(),
            [float(e_d)], [float(self.delay)]])

    def symbolic(self, vector) -> "BallObserver":
        """The same observer with the values of :meth:`parameter_vector` replaced
        by the entries of ``vector`` (CasADi symbols)."""
        k = 0

        def take(n):
            nonlocal k
            out = vector[k:k + n]
            k += n
            return out

        values = {name: take(1) for name in _STEP_SETTINGS}
        flag = values.pop("sliding_mode")
        settings = replace(self.settings, **values)
        model = ObserverModel(**{name: take(1) for name in _MODEL_VALUES})
        filters = []
        for order in (self.wrench_order, self.estimate_order):
            coeffs = take(coefficient_count(order))
            filters.append(unpack_coefficients(coeffs, order))
        delay = take(1)
        out = BallObserver(settings, model, filters[0], filters[1], delay, self.floor_law,
                           self.wrench_order, self.estimate_order)
        out.sliding_flag = flag
        return out

    # --- state layout -------------------------------------------------------

    @property
    def state_layout(self) -> Layout:
        """The state vector's fields: the PT2 states (order × 6 wrench
        channels, column-major), the ball's ``position``, ``velocity`` and
        ``spin`` one PT2 delay ago (3 each), the ``covariance`` (P_pp, P_pv,
        P_vv per axis, 9), the ``previous_force`` on the ball (3) and the PT3
        states (order × 6 channels of position and velocity)."""
        return Layout("observer state", [
            ("wrench_filter", 6 * self.wrench_order), ("position", 3), ("velocity", 3),
            ("spin", 3), ("covariance", 9), ("previous_force", 3),
            ("estimate_filter", 6 * self.estimate_order)])

    @property
    def state_size(self) -> int:
        """Length of the state vector (:attr:`state_layout`)."""
        return self.state_layout.size

    def initial_state(self, position, velocity) -> np.ndarray:
        """The state for a first guess of the ball's position and velocity, at
        rest filters (no force, the estimate's filter settled on the guess).

        Parameters
        ----------
        position : (3,) the guessed ball position [m].
        velocity : (3,) the guessed ball velocity [m/s].
        """
        # The state holds the ball one PT2 delay ago, ballistically.
        tau = float(self.delay)
        position = np.asarray(position, dtype=float) - tau * np.asarray(velocity, dtype=float) + \
            np.array([0.0, 0.0, -0.5 * float(self.model.gravity) * tau * tau])
        velocity = np.asarray(velocity, dtype=float) + np.array([0.0, 0.0, float(self.model.gravity) * tau])
        guess = np.concatenate([position, velocity])
        a = np.asarray(self.estimate_filter[0], dtype=float)
        b = np.asarray(self.estimate_filter[1], dtype=float)
        settled = np.linalg.solve(np.eye(self.estimate_order) - a, b.reshape(-1, 1)).ravel()
        prior = [float(self.settings.prior_position) ** 2, 0.0,
                 float(self.settings.prior_velocity) ** 2] * 3
        return self.state_layout.pack(
            wrench_filter=np.zeros(6 * self.wrench_order), position=position, velocity=velocity,
            spin=np.zeros(3), covariance=prior, previous_force=np.zeros(3),
            estimate_filter=np.outer(settled, guess).ravel(order="F"))

    def estimate_in(self, state) -> tuple:
        """(position [m], velocity [m/s]) of the ball as a state holds them
        (one PT2 delay ago; at the start, the guess taken back by it).

        Parameters
        ----------
        state : the observer state (:attr:`state_layout`).
        """
        parts = self.state_layout.split(state)
        return parts["position"], parts["velocity"]

    def _split(self, state):
        parts = self.state_layout.split(state)
        wrench_state = ca.reshape(parts["wrench_filter"], self.wrench_order, 6)
        covariance = ca.reshape(parts["covariance"], 3, 3)  # per axis: P_pp, P_pv, P_vv
        estimate_state = ca.reshape(parts["estimate_filter"], self.estimate_order, 6)
        return (wrench_state, parts["position"], parts["velocity"], parts["spin"], covariance,
                parts["previous_force"], estimate_state)

    # --- one sample -----------------------------------------------------------

    def step(self, state, wrench, hand_coordinates, hand_rates):
        """One control period.

        The filtered wrench is about one PT2 group delay τ old, so the
        observer estimates the ball at t − τ from signals that are all that old
        (force, and the solidified position with the hand's pose taken back by
        τ) and predicts it forward by τ for its output.

        Parameters
        ----------
        state : the observer state (:attr:`state_size`).
        wrench : measured (f, m) on the hand at the {EE} origin, hand frame (6).
        hand_coordinates, hand_rates : the hand's (x, y, z, ψ, θ1, θ2) and rates.

        Returns
        -------
        (new state, outputs as in :data:`OBSERVER_OUTPUTS`, stacked); the
        estimate is that of the next sample time.
        """
        s, mdl = self.settings, self.model
        dt, g, m, r = mdl.dt, mdl.gravity, mdl.mass, mdl.radius
        inertia = mdl.inertia_factor * m * r * r
        tau = self.delay
        wrench_state, p, v, w, covariance, previous_force, estimate_state = self._split(state)
        wrench_state, filtered = filter_step(*self.wrench_filter, wrench_state, wrench)
        force_h, moment_h = filtered[0:3], filtered[3:6]
        rot = euler_rotation(hand_coordinates[3], hand_coordinates[4], hand_coordinates[5])
        hand_then = hand_coordinates[0:3] - tau * hand_rates[0:3]
        magnitude = ca.norm_2(force_h)
        # Both bounds rise with the sensor's noise (σ_F per axis; the PT2
        # passes most of it), so that noise is not taken for a contact.
        threshold = ca.fmax(s.contact_threshold, 8 * mdl.force_noise)
        point_h, centre_h, _ = solidify(force_h, moment_h, mdl, s.centre_direction)
        # A ball can only push the fingers up (+z_H), along a line that meets
        # them where they are elastic: a wrench that does neither is what the
        # load compensation left of the hand's own inertia (its line passes by
        # the hand's centre of mass, a few cm from the sensor), not the ball.
        on_fingers = ((force_h[2] > 0) * (point_h[1] >= CLAMP_SHARE * mdl.finger_length)
                      * (point_h[1] <= mdl.finger_length))
        in_contact = (magnitude > threshold) * on_fingers
        # The measured force moves the ball above a quarter of the threshold
        # (a dead band against integrating the noise in flight).
        pushing = (magnitude > ca.fmax(0.25 * s.contact_threshold, 6 * mdl.force_noise)) * on_fingers
        force_w = -ca.mtimes(rot, force_h) * pushing  # on the ball
        measured = hand_then + ca.mtimes(rot, centre_h)
        # Lever of the contact force about the ball centre: along the plane's
        # normal, so that the normal force turns nothing (the estimate's own
        # error would otherwise make it a torque of the friction's size).
        arm = ca.mtimes(rot, ca.vertcat(0, 0, mdl.radius))
        gvec = ca.vertcat(0, 0, -g)
        # Prediction with the measured hand force and the known floor, then the
        # correction toward the solidified position in contact (Kalman or
        # sliding mode). Correction at the sample's time (t − τ), then the
        # prediction to the next one. The Kalman injection gains are those of
        # a recursive least-squares fit over the contact, each sample weighted by its solidification
        # noise, σ² = (σ_M² + (|r_c|·σ_F)²)/|F|² (small forces solidify badly),
        # with the prediction's covariance carried through the flights (a
        # Kalman filter per axis with a velocity random walk σ_q for what the
        # prediction does not model: the floor's friction, the spin). So the
        # velocity at the release, which the whole flight depends on, rests
        # on all contacts so far and not on the error a contact began with.
        lever = ca.norm_2(point_h)
        noise = (mdl.torque_noise ** 2 + (lever * mdl.force_noise) ** 2) / ca.fmax(magnitude, 1e-3) ** 2
        noise = noise + (1e-4) ** 2  # a floor: the PT2 and the delay model are not exact either
        limit = s.innovation_limit
        diffusion = s.velocity_diffusion ** 2 * dt
        sliding = self.sliding_flag
        new_p, new_v, new_cov = [], [], []
        for i in range(3):
            pp, pv, vv = covariance[0, i], covariance[1, i], covariance[2, i]
            gain_p = pp / (pp + noise)
            gain_v = pv / (pp + noise)
            error = (measured[i] - p[i]) * in_contact
            gated = limit * ca.fmin(ca.fmax(error / limit, -1), 1)
            # The paper's sliding-mode observer (Slotine, Hedrick, Misawa 1987):
            # dp/dt = v + α_1·e + k_1·sgn(e), dv/dt = g + F/m + α_2·e + k_2·sgn(e);
            # its injection over one period (the model part is the prediction).
            switch = ca.sign(error)
            sliding_p = dt * (s.linear_position_gain * error + s.sliding_position_gain * switch)
            sliding_v = dt * (s.linear_velocity_gain * error + s.sliding_velocity_gain * switch)
            new_p.append(p[i] + (1 - sliding) * gain_p * gated + sliding * sliding_p)
            new_v.append(v[i] + (1 - sliding) * gain_v * gated + sliding * sliding_v)
            # Update (only in contact), then the prediction over one period.
            pp, pv, vv = (ca.if_else(in_contact, pp - gain_p * pp, pp),
                          ca.if_else(in_contact, pv - gain_p * pv, pv),
                          ca.if_else(in_contact, vv - gain_v * pv, vv))
            new_cov.append((pp, pv, vv))
        p = ca.vertcat(*new_p)
        v = ca.vertcat(*new_v)
        # The force over the coming period, extrapolated linearly from the last
        # two samples (held constant, it would act half a period late).
        p1, v1, w1 = self._predict(p, v, w, force_w / m, (force_w - previous_force) / (m * dt))
        # What the model adds to the velocity besides gravity (the measured
        # force over the assumed mass, the assumed floor) is uncertain by the
        # share κ: a wrong mass or floor then widens the gains instead of
        # biasing the release velocity that the whole flight rests on.
        # Vertical only: there the hand's push and the floor's bounce are the
        # motion; horizontally the model's share is the floor's friction,
        # which σ_q covers (κ there would open the gains after every bounce).
        modelled = v1[2] - v[2] + dt * g
        kappa = s.model_uncertainty
        covariance = ca.horzcat(*[
            ca.vertcat(pp + 2 * dt * pv + dt * dt * vv, pv + dt * vv,
                       vv + diffusion + (i == 2) * (kappa * modelled) ** 2)
            for i, (pp, pv, vv) in enumerate(new_cov)])
        w1 = w1 + dt * ca.cross(arm, force_w) / inertia
        # Forward by τ to the present (and one period on: the next sample).
        accel = gvec + force_w / m
        lead = tau
        p_now = p1 + lead * v1 + 0.5 * lead * lead * accel
        v_now = v1 + lead * accel
        estimate_state, smoothed = filter_step(*self.estimate_filter, estimate_state,
                                               ca.vertcat(p_now, v_now))
        new_state = self.state_layout.pack(
            wrench_filter=wrench_state, position=p1, velocity=v1, spin=w1, covariance=covariance,
            previous_force=force_w, estimate_filter=estimate_state)
        outputs = _OUTPUTS.pack(
            estimated_position=p_now, estimated_velocity=v_now, filtered_position=smoothed[0:3],
            filtered_velocity=smoothed[3:6], in_contact=in_contact, solidified_position=measured,
            filtered_wrench=filtered, estimated_spin=w1)
        return new_state, outputs

    def _predict(self, p, v, w, hand_acceleration, hand_jerk, substeps: int = 8):
        """Prediction over one period: gravity, the measured hand force (an
        acceleration a + j·s, linear over the period) and the Hunt-Crossley
        floor normal with a rough contact (the contact point's slip removed at
        once, conserving the angular momentum about it)."""
        mdl = self.model
        g, m, r = mdl.gravity, mdl.mass, mdl.radius
        h = mdl.dt / substeps

        def accel(z, vz, s):
            force = self.floor_law(r - z, -vz, mdl.floor_stiffness, mdl.floor_damping)
            return -g + hand_acceleration[2] + hand_jerk[2] * s + force * (z < r) / m

        z, vz = p[2], v[2]
        for i in range(substeps):
            s0 = i * h
            k1z, k1v = vz, accel(z, vz, s0)
            k2z, k2v = vz + 0.5 * h * k1v, accel(z + 0.5 * h * k1z, vz + 0.5 * h * k1v, s0 + h / 2)
            k3z, k3v = vz + 0.5 * h * k2v, accel(z + 0.5 * h * k2z, vz + 0.5 * h * k2v, s0 + h / 2)
            k4z, k4v = vz + h * k3v, accel(z + h * k3z, vz + h * k3v, s0 + h)
            z, vz = z + h / 6 * (k1z + 2 * k2z + 2 * k3z + k4z), \
                vz + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        on_floor = z < r
        # Rough floor: impulse J = −u/(1/m + r²/I) at the contact point.
        e_z = ca.vertcat(0, 0, 1)
        slip = v + ca.cross(w, -r * e_z)
        slip = ca.vertcat(slip[0], slip[1], 0)
        impulse = -slip / (1 / m + 1 / (mdl.inertia_factor * m)) * on_floor
        v_t = ca.vertcat(v[0], v[1], 0) + impulse / m
        w1 = w + ca.cross(-r * e_z, impulse) / (mdl.inertia_factor * m * r * r)
        dt = mdl.dt
        # x, y: exact for an acceleration linear in time.
        shift = [dt * v_t[i] + dt * dt * (hand_acceleration[i] / 2 + hand_jerk[i] * dt / 6)
                 for i in range(2)]
        gain = [dt * (hand_acceleration[i] + hand_jerk[i] * dt / 2) for i in range(2)]
        p1 = ca.vertcat(p[0] + shift[0], p[1] + shift[1], z)
        v1 = ca.vertcat(v_t[0] + gain[0], v_t[1] + gain[1], vz)
        return p1, v1, w1
