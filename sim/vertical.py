"""The 1-DoF vertical ball-hand-floor model and its event-located integration.

Model (MODEL.md Section 3): state ``x = (z, v)``, height of the ball centre
and its velocity; floor contact by Hunt-Crossley while ``δ_F = r − z > 0``;
hand contact by the cantilever fingers while ``δ_H = z + r − z_H(t) > 0``;
``m·dv/dt = −m·g + F_F + F_H``. It is the 6-DoF ball of :mod:`sim.ball`
restricted to the hand's axis, without spin, touching the fingers at the
contact distance l: both evaluate the same laws of :mod:`sim.contact`
(``tests/test_ball.py`` checks the accelerations agree).

The integration exploits the structure of the three contact modes (both
contacts at once cannot happen: the parameter checks keep the hand's lowest
point above a ball lying on the floor):

* **flight** is a parabola, in closed form; its floor touchdown is the root
  of a quadratic, and the hand is found by sampling δ_H along the parabola
  (with a Hermite test for grazes between samples) and Newton's method;
* **floor contact** is autonomous and polynomial; **hand contact** is linear
  with the hand motion as input. Both are integrated by Taylor series of high
  order (:mod:`sim.taylor`), whose steps are long (about one radian of the
  contact's fastest frequency) and whose polynomials give the state, the
  guard and its derivative anywhere in the step.

One CasADi function per mode advances one *step*: it integrates, detects the
first switch of a guard on samples, locates it (:mod:`sim.events`) and
returns the end state and time, what ended the step, and on request the
step's derivatives chained onto those of the steps before. Event location
ends with a plain Newton step, so the derivatives of event times are the
implicit-function-theorem ones: the derivatives of the map with respect to
the initial state, the start time and all parameters are exact derivatives
of the discrete flow. The driver in Python only picks the mode's function
and keeps the record, one call per step.

All physical values, the period T included, are symbolic parameters
(:data:`MODEL_KEYS`), so one set of functions serves every parameter point.
"""

from __future__ import annotations

import math
import operator
import sys
from dataclasses import dataclass
from functools import cached_property, lru_cache

import casadi as ca
import numpy as np

from controllers.trajectories import HandTrajectory, trajectory_for
from sim.compiled import compilation_enabled, compile_functions, source_digest
from sim.contact import finger_stiffness, hunt_crossley_force, hunt_crossley_polynomial, spring_force
from sim.events import (first_crossing, gauss_legendre, hermite_graze, locate_root, maximum_on,
                        past_extremum)
from sim.fastcall import FastFunction, PackedFunction
from sim.parameters import ParameterSet
from sim.taylor import horner, horner_derivative, known, taylor_coefficients

__all__ = [
    "BatchResult",
    "MODEL_KEYS",
    "CONTACTS",
    "TaylorSettings",
    "VerticalModel",
    "Segment",
    "HybridTrajectory",
    "Sensitivity",
    "IntegrationFailure",
]

#: Parameters of the vertical model, in the order of its parameter vector p.
MODEL_KEYS = (
    "gravity",
    "ball.mass",
    "ball.radius",
    "floor.stiffness",
    "floor.damping",
    "hand.fingers",
    "hand.youngs_modulus",
    "hand.finger_width",
    "hand.finger_thickness",
    "hand.contact_distance",
    "trajectory.amplitude",
    "trajectory.period",
    "trajectory.offset",
)
_PERIOD_INDEX = MODEL_KEYS.index("trajectory.period")
_MODEL_GETTERS = tuple(operator.attrgetter(k) for k in MODEL_KEYS)
_N_P = len(MODEL_KEYS)

#: Contact names, in the order of the guard vector (δ_F, δ_H).
CONTACTS = ("floor", "hand")
FLOOR, HAND = 0, 1

#: Integration modes and their contact flags (floor, hand).
FLIGHT_MODE, FLOOR_MODE, HAND_MODE = 0, 1, 2
MODE_CONTACTS = ((False, False), (True, False), (False, True))

#: What ended a step (the ``code`` output of a step function).
CONTINUE, FLOOR_SWITCH, HAND_SWITCH, LIMIT = 0, 1, 2, 3

#: Per-step quantities of the dense output (the orbit metrics are their
#: maxima and sums over the steps of an orbit).
SUMMARY = ("max_height", "peak_hand_force", "peak_hand_power", "hand_work", "peak_floor_force",
           "floor_dissipation")

#: Derivative variants of the step functions (the chained Jacobian has rows
#: z, v, t and 3 columns x0, t0, or 3 + len(p) with the parameters).
JACOBIAN_VARIANTS = (None, "state", "parameters")


@dataclass
class _Step:
    """Symbolic description of one step of a mode (see :meth:`VerticalModel.step_function`).

    ``state(σ)``, ``acceleration(σ)`` and the guards are expressions in a
    duration σ from the step's start; ``duration`` is the located end σ*.
    """

    code: object
    duration: object
    t_limit: object
    step_length: object
    state: object
    acceleration: object
    guards: dict
    guard_rates: dict
    exact_end: dict
    coefficients: list
    hand_coefficients: list | None
    summary: object = None
    """``summary(σ)``: the step's :data:`SUMMARY` quantities over [0, σ]."""


def _derivatives(coeffs: list) -> list:
    """Coefficients of the derivative of Σ c_n s^n (at least one term)."""
    return [n * coeffs[n] for n in range(1, len(coeffs))] or [0.0]


class IntegrationFailure(RuntimeError):
    """The hybrid integration could not continue (with the reason)."""


@dataclass(frozen=True)
class TaylorSettings:
    """Orders and step lengths of the integration.

    With the defaults, maps and their Jacobians agree with a reference of
    orders 30/32 and steps of 0.3/0.6 rad to about 2e-12 (state) and 6e-12
    (relative, Jacobian) over soft, nominal and stiff hands, a 100 times
    stiffer floor and both trajectory shapes.

    Step lengths are in radians of the fastest frequency of the mode: for the
    floor ``ω_F + (D_F/m)·a`` (its linear frequency plus the nonlinear term at
    the amplitude a of the contact), for the hand ``max(ω_H, Ω)`` with Ω the
    highest frequency of the hand motion.
    """

    floor_order: int = 24
    """N_F, Taylor order in floor contact."""
    floor_step: float = 1.1
    """θ_F, floor step [rad]."""
    hand_order: int = 32
    """N_H, Taylor order in hand contact (linear dynamics: the cost grows like N)."""
    hand_step: float = 3.0
    """θ_H, hand step [rad]."""
    contact_samples: int = 8
    """Samples of the guard per contact step (event detection)."""
    flight_samples: int = 24
    """Samples of δ_H per flight step."""
    flight_spacing: float = 0.3
    """Sample spacing in flight, in radians of Ω [rad]."""
    iterations: int = 6
    """Safeguarded Newton iterations of an event location (plus a final step)."""

    @property
    def max_order(self) -> int:
        return max(self.floor_order, self.hand_order, 2)


@dataclass
class Segment:
    """One step of a hybrid trajectory, with its exact dense output.

    Attributes
    ----------
    mode : (floor_active, hand_active).
    t0, duration : start time and duration [s].
    x0, x1 : state (z, v) at its start and end.
    end : ``"event"`` (a contact switch), ``"time"`` (a breakpoint or the final
        time) or ``"step"`` (the step length).
    guard : index of the contact that switched (``end == "event"``).
    coefficients : z(t0 + s) = Σ c_n s^n on [0, duration].
    hand_coefficients : z_H(t0 + s) likewise in hand contact, else None.
    """

    mode: tuple[bool, bool]
    t0: float
    duration: float
    x0: np.ndarray
    x1: np.ndarray
    end: str
    guard: int | None
    coefficients: np.ndarray
    hand_coefficients: np.ndarray | None = None
    summary: np.ndarray | None = None
    """The step's :data:`SUMMARY` quantities."""

    def position(self, s):
        """z at times t0 + s (s in [0, duration])."""
        return np.polynomial.polynomial.polyval(s, self.coefficients)

    def velocity(self, s):
        return np.polynomial.polynomial.polyval(
            s, np.polynomial.polynomial.polyder(self.coefficients))


@dataclass
class Sensitivity:
    """Derivatives of the end point of a hybrid trajectory.

    ``d x_end / d(x_start, t_start, p)`` and ``d t_end / d(...)``, where p is
    the parameter vector ordered as :data:`MODEL_KEYS` (None when only state
    derivatives were asked for).
    """

    dx_dx0: np.ndarray
    dx_dt0: np.ndarray
    dx_dp: np.ndarray | None
    dt_dx0: np.ndarray
    dt_dt0: float
    dt_dp: np.ndarray | None


@dataclass
class HybridTrajectory:
    """Result of :meth:`VerticalModel.integrate`.

    Attributes
    ----------
    t_start, t_end : times [s]; x_start, x_end : states (z, v).
    events : contact switches as ``(time, contact index, entering)``.
    contact_times : total time in floor and in hand contact [s].
    start_mode : the contact flags at the start.
    segments : the steps with their dense output (only with ``dense=True``).
    sensitivity : derivatives of the end point (only with ``jacobian``).
    p : the parameter vector.
    """

    t_start: float
    t_end: float
    x_start: np.ndarray
    x_end: np.ndarray
    events: list[tuple[float, int, bool]]
    contact_times: tuple[float, float]
    start_mode: tuple[bool, bool]
    p: np.ndarray
    segments: list[Segment] | None = None
    sensitivity: Sensitivity | None = None
    steps: int = 0

    @property
    def final_state(self) -> np.ndarray:
        return self.x_end.copy()

    def entries(self, contact: int) -> int:
        """Number of contact starts of one contact."""
        return sum(1 for _, c, entering in self.events if c == contact and entering)

    def contact_time(self, contact: int) -> float:
        """Total time spent in one contact [s]."""
        return float(self.contact_times[contact])

    def state_at(self, t: float) -> np.ndarray:
        """(z, v) at time t [s], from the dense output."""
        if self.segments is None:
            raise ValueError("integrate with dense=True for the dense output")
        for seg in self.segments:
            if seg.t0 <= t <= seg.t0 + seg.duration:
                s = t - seg.t0
                return np.array([seg.position(s), seg.velocity(s)])
        raise ValueError(f"t = {t!r} s is outside [{self.t_start}, {self.t_end}] s")

    def dense(self, per_segment: int = 32) -> tuple[np.ndarray, np.ndarray]:
        """Times [s] and states (z, v) on a grid of ``per_segment`` intervals per step."""
        if self.segments is None:
            raise ValueError("integrate with dense=True for the dense output")
        ts, zs, vs = [], [], []
        grid = np.linspace(0.0, 1.0, per_segment + 1)
        for k, seg in enumerate(self.segments):
            s = seg.duration * (grid if k == 0 else grid[1:])
            ts.append(seg.t0 + s)
            zs.append(seg.position(s))
            vs.append(seg.velocity(s))
        return np.concatenate(ts), np.vstack([np.concatenate(zs), np.concatenate(vs)])


@dataclass
class BatchResult:
    """Result of :meth:`VerticalModel.integrate_batch` for n starts.

    Attributes
    ----------
    x_end : (n, 2) end states; t_end : (n,) end times [s].
    jacobian : (n, 3, c) chained Jacobians of (z, v, t) (c columns as in
        :meth:`VerticalModel.step_function`), or None.
    ok : (n,) whether the start reached its stop.
    failure : (n,) reason of a failed start ("" where ok).
    hand_entries, floor_entries : (n,) contact starts on the way.
    """

    x_end: np.ndarray
    t_end: np.ndarray
    jacobian: np.ndarray | None
    ok: np.ndarray
    failure: np.ndarray
    hand_entries: np.ndarray
    floor_entries: np.ndarray


def _batch_sizes(n: int, largest: int) -> list[int]:
    """Chunk sizes (powers of two up to ``largest``) that cover n items."""
    sizes = []
    while n > 0:
        size = largest
        while size // 2 >= n:
            size //= 2
        sizes.append(size)
        n -= min(size, n)
    return sizes


def contact_step_limit(mode: int, z, v, sym: dict, trajectory: HandTrajectory,
                       settings: TaylorSettings):
    """Longest Taylor step of a contact mode from (z, v) [s]: θ_F/(ω_F + (D_F/m)·a)
    in floor contact (a the amplitude of the contact), θ_H/max(ω_H, Ω) in hand
    contact (Ω the highest frequency of the hand motion)."""
    m, r = sym["ball.mass"], sym["ball.radius"]
    if mode == FLOOR_MODE:
        k_floor, d_floor = sym["floor.stiffness"], sym["floor.damping"]
        omega = ca.sqrt(k_floor / m)
        amplitude = ca.sqrt((r - z) ** 2 + (v / omega) ** 2)
        return settings.floor_step / (omega + d_floor / m * amplitude)
    k_hand = hand_stiffness(sym)
    period = sym["trajectory.period"]
    omega = ca.fmax(ca.sqrt(k_hand / m), trajectory.max_frequency(
        sym["trajectory.amplitude"], period, sym["trajectory.offset"]))
    return settings.hand_step / omega


def contact_expansion(mode: int, z, v, t, h, sym: dict, trajectory: HandTrajectory,
                      settings: TaylorSettings):
    """Taylor expansion of a contact mode from (z, v) at time t, for a step of
    length h: the coefficients of z(t + s) and v(t + s), of z_H(t + s) (hand
    contact; None on the floor) and of the mode's guard (the penetration δ).

    This is the one place where the contact laws of :mod:`sim.contact` enter
    the integration; the optimal-control transcription expands the same way.
    """
    g, m, r = sym["gravity"], sym["ball.mass"], sym["ball.radius"]
    if mode == FLOOR_MODE:
        k_floor, d_floor = sym["floor.stiffness"], sym["floor.damping"]

        def field(zs, vs):
            return vs, -g + hunt_crossley_polynomial(r - zs, -vs, k_floor, d_floor) / m

        zc, vc = taylor_coefficients(field, [z, v], settings.floor_order)
        return zc, vc, None, [r - zc[0]] + [-c for c in zc[1:]]
    k_hand = hand_stiffness(sym)
    period = sym["trajectory.period"]
    # The piece that holds the middle of the step (a step that starts on a
    # breakpoint expands the piece it enters).
    zh = trajectory.taylor(t, t + h / 2, settings.hand_order, sym["trajectory.amplitude"], period,
                           sym["trajectory.offset"])

    def field(zs, vs, zhs):
        return vs, -g - spring_force(zs + r - zhs, k_hand) / m

    zc, vc = taylor_coefficients(field, [z, v], settings.hand_order, [known(zh)])
    return zc, vc, zh, [zc[0] + r - zh[0]] + [c - d for c, d in zip(zc[1:], zh[1:])]


def parameter_symbols(p) -> dict:
    """The entries of a parameter vector (ordered as :data:`MODEL_KEYS`) by key."""
    return dict(zip(MODEL_KEYS, ca.vertsplit(p)))


def hand_stiffness(sym: dict):
    """K_H(l) of the symbolic parameters (eq. 12-14)."""
    return finger_stiffness(sym["hand.fingers"], sym["hand.youngs_modulus"],
                            sym["hand.finger_width"], sym["hand.finger_thickness"],
                            sym["hand.contact_distance"])


class VerticalModel:
    """Symbolic 1-DoF hybrid model with its event-located integrator.

    The CasADi functions are built on first use and reused for every parameter
    point: parameters are inputs, not constants.

    Parameters
    ----------
    shape : str
        Hand trajectory family (``"paper"`` or ``"sine"``), or a
        :class:`~controllers.trajectories.HandTrajectory`.
    contacts : tuple of str
        The contacts that exist; ``("floor",)`` removes the hand.
    settings : TaylorSettings
        Orders, step lengths and sampling of the integration.
    compile : bool, optional
        Evaluate compiled step functions (default: unless ``DRIBBLE_COMPILE=0``
        or no C compiler is found; see :mod:`sim.compiled`).
    """

    def __init__(self, shape: str | HandTrajectory = "paper",
                 contacts: tuple[str, ...] = CONTACTS, settings: TaylorSettings | None = None,
                 compile: bool | None = None):
        self.trajectory = trajectory_for(shape) if isinstance(shape, str) else shape
        #: Parameter vector: the values of MODEL_KEYS, then the trajectory's data
        #: (Fourier coefficients of a trajectory file, none for the built-in shapes).
        self.n_p = _N_P + self.trajectory.data_size
        self._head = 4 + self.n_p  # packed step input: z, v, t, limit (in periods), p
        unknown = set(contacts) - set(CONTACTS)
        if unknown:
            raise ValueError(f"contacts: unknown {sorted(unknown)}; allowed: {CONTACTS}")
        self.enabled = tuple(c in contacts for c in CONTACTS)
        self.settings = settings or TaylorSettings()
        self.compile = compilation_enabled() if compile is None else bool(compile)
        self._coefficient_length = self.settings.max_order + 1
        self._build_signals()

    # --- symbolic model ---------------------------------------------------

    def _symbols(self):
        """The symbolic parameter vector, its entries by key, and the trajectory
        on its symbolic data."""
        p = ca.SX.sym("p", self.n_p)
        return p, parameter_symbols(p[:_N_P]), self.trajectory.with_data(p[_N_P:])

    def columns(self, jacobian: str | None) -> int:
        """Columns of the chained Jacobian of a derivative variant."""
        if jacobian not in JACOBIAN_VARIANTS:
            raise ValueError(f"jacobian: got {jacobian!r}; allowed: None, 'state', 'parameters'")
        return {None: 0, "state": 3, "parameters": 3 + self.n_p}[jacobian]


    @staticmethod
    def _hand_height(t, sym, trajectory):
        return trajectory.height(t, sym["trajectory.amplitude"], sym["trajectory.period"],
                                 sym["trajectory.offset"])

    def _build_signals(self) -> None:
        """Guards, rates, forces and hand motion at given (x, t): for the start
        mode, signals on time grids and plots."""
        x = ca.SX.sym("x", 2)
        t = ca.SX.sym("t")
        p, sym, trajectory = self._symbols()
        z, v = x[0], x[1]
        r = sym["ball.radius"]
        k_floor, d_floor = sym["floor.stiffness"], sym["floor.damping"]
        k_hand = hand_stiffness(sym)
        z_hand = self._hand_height(t, sym, trajectory)
        dz_hand = ca.jacobian(z_hand, t)
        pen_floor, pen_hand = r - z, z + r - z_hand
        force_floor = hunt_crossley_force(pen_floor, -v, k_floor, d_floor)
        force_hand = -spring_force(pen_hand, k_hand)  # pushes the ball down
        self._aux_sx = ca.Function(
            "aux", [x, t, p],
            [ca.vertcat(pen_floor, pen_hand, -v, v - dz_hand, force_floor, force_hand,
                        z_hand, dz_hand)])
        self._aux = FastFunction(self._aux_sx)
        self._aux_maps: dict[int, FastFunction] = {}
        self._stiffness = FastFunction(
            ca.Function("stiffness", [p], [ca.vertcat(k_floor, k_hand, d_floor)]))

    @cached_property
    def _hand_motion(self) -> ca.Function:
        """``(t, p) ↦ (z_H, dz_H/dt, d²z_H/dt²)``."""
        t = ca.SX.sym("t")
        p, sym, trajectory = self._symbols()
        zh = self._hand_height(t, sym, trajectory)
        dzh = ca.jacobian(zh, t)
        return ca.Function("hand_motion", [t, p], [zh, dzh, ca.jacobian(dzh, t)])

    def _flight_step(self, z, v, t, limit, sym, p, trajectory) -> "_Step":
        s_cfg = self.settings
        g, r = sym["gravity"], sym["ball.radius"]
        period = sym["trajectory.period"]
        t_limit = limit * period
        room = t_limit - t
        # Touchdown: the later root of z + v s − g s²/2 = r.
        s_floor = (v + ca.sqrt(ca.fmax(v * v + 2 * g * (z - r), 0))) / g
        omega = trajectory.max_frequency(sym["trajectory.amplitude"], period,
                                         sym["trajectory.offset"])
        n = s_cfg.flight_samples
        length_max = n * s_cfg.flight_spacing / omega
        length = ca.fmin(ca.fmin(s_floor, room), length_max)
        motion = self._hand_motion

        def position(s):
            return z + v * s - g * s * s / 2

        def pen(s):
            return position(s) + r - motion(t + s, p)[0]

        def rate(s):
            return v - g * s - motion(t + s, p)[1]

        def curvature(s):
            return -g - motion(t + s, p)[2]

        if self.enabled[HAND]:
            ds = length / n
            times = [length * j / n for j in range(n + 1)]
            pens = [pen(s) for s in times]
            rates = [rate(s) for s in times]
            crossed, highs = [], []
            for j in range(1, n + 1):
                direct = pens[j] > 0
                grazes, frac = hermite_graze(pens[j - 1], pens[j], rates[j - 1] * ds, rates[j] * ds)
                crossed.append(direct + (1 - direct) * grazes)
                highs.append(ca.if_else(direct, times[j], times[j - 1] + frac * ds))
            found, lo, hi, _, _ = first_crossing(times, pens, crossed, highs)
            f_hi = pen(hi)
            # A graze of the interpolant that the exact guard does not confirm is no contact.
            found = found * (f_hi > 0)
            lo = past_extremum(rate, curvature, lo, hi, True, s_cfg.iterations)
            s_hand = locate_root(pen, rate, lo, hi, pen(lo), f_hi, s_cfg.iterations)
        else:
            found, s_hand = 0, 0
        floor_first = s_floor <= ca.fmin(room, length_max)
        limit_first = (room < s_floor) * (room <= length_max)
        code = ca.if_else(found, HAND_SWITCH,
                          ca.if_else(floor_first, FLOOR_SWITCH,
                                     ca.if_else(limit_first, LIMIT, CONTINUE)))
        duration = ca.if_else(found, s_hand, ca.if_else(floor_first, s_floor,
                                                        ca.if_else(limit_first, room, length)))
        return _Step(
            code=code, duration=duration, t_limit=t_limit, step_length=length_max,
            state=lambda s: (position(s), v - g * s),
            acceleration=lambda s: -g,
            guards={HAND_SWITCH: pen, FLOOR_SWITCH: lambda s: r - position(s)},
            guard_rates={HAND_SWITCH: rate, FLOOR_SWITCH: lambda s: g * s - v},
            exact_end={FLOOR_SWITCH: r},
            coefficients=[z, v, -g / 2], hand_coefficients=None,
            summary=lambda sigma: [
                # The parabola's vertex where it lies inside the step.
                ca.if_else((v > 0) * (v < g * sigma), z + v * v / (2 * g),
                           ca.fmax(z, position(sigma))), 0, 0, 0, 0, 0])

    def _contact_step(self, mode, z, v, t, limit, sym, trajectory) -> "_Step":
        s_cfg = self.settings
        r = sym["ball.radius"]
        t_limit = limit * sym["trajectory.period"]
        room = t_limit - t
        h_max = contact_step_limit(mode, z, v, sym, trajectory, s_cfg)
        h = ca.fmin(h_max, room)
        zc, vc, zh, guard = contact_expansion(mode, z, v, t, h, sym, trajectory, s_cfg)
        switch = FLOOR_SWITCH if mode == FLOOR_MODE else HAND_SWITCH
        slope_c = [n * guard[n] for n in range(1, len(guard))]
        accel_c = [n * vc[n] for n in range(1, len(vc))]
        n = s_cfg.contact_samples
        times = [h * j / n for j in range(n + 1)]
        values = [guard[0]] + [horner(guard, s) for s in times[1:]]
        found, lo, hi, _, f_hi = first_crossing(times, values, [val <= 0 for val in values[1:]])
        lo = past_extremum(lambda s: horner(slope_c, s), lambda s: horner_derivative(slope_c, s),
                           lo, hi, False, s_cfg.iterations)
        s_event = locate_root(lambda s: horner(guard, s), lambda s: horner(slope_c, s),
                              lo, hi, horner(guard, lo), f_hi, s_cfg.iterations)
        at_limit = room <= h_max
        code = ca.if_else(found, switch, ca.if_else(at_limit, LIMIT, CONTINUE))
        duration = ca.if_else(found, s_event, h)
        summary = self._hand_summary if mode == HAND_MODE else self._floor_summary
        return _Step(
            code=code, duration=duration, t_limit=t_limit, step_length=h_max,
            summary=lambda sigma: summary(sigma, zc, vc, zh, guard, sym),
            state=lambda s: (horner(zc, s), horner(vc, s)),
            acceleration=lambda s: horner(accel_c, s),
            guards={switch: lambda s: horner(guard, s)},
            guard_rates={switch: lambda s: horner(slope_c, s)},
            exact_end={FLOOR_SWITCH: r} if mode == FLOOR_MODE else {},
            coefficients=zc, hand_coefficients=zh)

    def _hand_summary(self, sigma, zc, vc, zh, guard, sym):
        """Peak height, force and power, and the work of the hand over [0, σ]."""
        s_cfg = self.settings
        k_hand = hand_stiffness(sym)
        d = _derivatives
        z1, z2 = d(zc), d(d(zc))
        g0, g1, g2 = guard, d(guard), d(d(guard))
        u0 = d(zh)
        u1, u2 = d(u0), d(d(u0))
        n, its = s_cfg.contact_samples, s_cfg.iterations

        def power(x):
            return k_hand * horner(g0, x) * horner(u0, x)

        def power_slope(x):
            return k_hand * (horner(g1, x) * horner(u0, x) + horner(g0, x) * horner(u1, x))

        def power_curvature(x):
            return k_hand * (horner(g2, x) * horner(u0, x) + 2 * horner(g1, x) * horner(u1, x)
                             + horner(g0, x) * horner(u2, x))

        apex = maximum_on(lambda x: horner(zc, x), lambda x: horner(z1, x),
                          lambda x: horner(z2, x), sigma, n, its)
        peak = k_hand * maximum_on(lambda x: horner(g0, x), lambda x: horner(g1, x),
                                   lambda x: horner(g2, x), sigma, n, its)
        peak_power = maximum_on(power, power_slope, power_curvature, sigma, n, its, absolute=True)
        nodes, weights = gauss_legendre(s_cfg.hand_order)
        # W_H = ∫ F_H·ż_H dt with F_H = −K_H·δ_H: the hand pushes the ball down.
        work = -sigma * sum(w * power(sigma * x) for x, w in zip(nodes, weights))
        return [apex, peak, peak_power, work, 0, 0]

    def _floor_summary(self, sigma, zc, vc, zh, guard, sym):
        """Peak force and the dissipation of the floor over [0, σ]."""
        s_cfg = self.settings
        r = sym["ball.radius"]
        k_floor, d_floor = sym["floor.stiffness"], sym["floor.damping"]
        d = _derivatives
        z1 = d(zc)
        z2, z3 = d(z1), d(d(z1))

        def force(x):
            return (r - horner(zc, x)) * (k_floor - d_floor * horner(z1, x))

        def slope(x):
            v, a = horner(z1, x), horner(z2, x)
            return -v * (k_floor - d_floor * v) - (r - horner(zc, x)) * d_floor * a

        def curvature(x):
            v, a, j = horner(z1, x), horner(z2, x), horner(z3, x)
            return -a * (k_floor - d_floor * v) + 2 * d_floor * v * a - (r - horner(zc, x)) * d_floor * j

        peak = maximum_on(force, slope, curvature, sigma, s_cfg.contact_samples, s_cfg.iterations)
        # F_F·v has degree about 3N: this rule integrates it exactly.
        nodes, weights = gauss_legendre((3 * s_cfg.floor_order) // 2 + 1)
        dissipation = -sigma * sum(w * force(sigma * x) * horner(z1, sigma * x)
                                   for x, w in zip(nodes, weights))
        top = ca.fmax(zc[0], horner(zc, sigma))  # below r: never the apex of an orbit
        return [top, 0, 0, 0, peak, dissipation]

    @lru_cache(maxsize=None)
    def step_function(self, mode: int, jacobian: str | None = None, dense: bool = False) -> ca.Function:
        """The CasADi function that advances one step of a mode.

        Packed input ``[z, v, t, limit, p, J]`` (limit: stop time in periods;
        J: 3×c chained Jacobian of (z, v, t) with c = 3 state columns
        (x0, t0) or 3 + len(p) columns (x0, t0, p), column-major) and packed
        output ``[z, v, t, code, J_out, (duration, coefficients of z, of z_H,
        the step's SUMMARY)]``.

        The step's own Jacobian is built at the located end time σ* rather than
        through the detection and the Newton iterations: with the end state
        Φ(w, σ) as a function of the start w = (z, v, t), the parameters and a
        free duration σ, ``dΦ/dw = ∂Φ/∂w + ∂Φ/∂σ · dσ*/dw`` where dσ*/dw is
        ``−(∂g/∂w)/(∂g/∂σ)`` for an event of guard g (implicit-function theorem),
        ``−e_t`` (and ``limit·∂T/∂p``) at a fixed stop time, and the derivative
        of the step length otherwise.
        """
        cols = self.columns(jacobian)
        z, v, t, limit = (ca.SX.sym(n) for n in ("z", "v", "t", "limit"))
        p, sym, trajectory = self._symbols()
        jac_in = ca.SX.sym("J", 3, cols)
        if mode == FLIGHT_MODE:
            step = self._flight_step(z, v, t, limit, sym, p, trajectory)
        else:
            step = self._contact_step(mode, z, v, t, limit, sym, trajectory)
        sigma = step.duration
        z1, v1 = step.state(sigma)
        for code, value in step.exact_end.items():
            z1 = ca.if_else(step.code == code, value, z1)
        end = ca.vertcat(z1, v1, t + sigma)
        end = ca.vertcat(end[0], end[1], ca.if_else(step.code == LIMIT, step.t_limit, end[2]))
        outputs = [end, step.code]
        if cols:
            outputs.append(ca.vec(self._step_jacobian(step, z, v, t, limit, p, jac_in, jacobian)))
        if dense:
            pad = self._coefficient_length
            zc = list(step.coefficients) + [0.0] * (pad - len(step.coefficients))
            zh = [0.0] * pad if step.hand_coefficients is None else \
                list(step.hand_coefficients) + [0.0] * (pad - len(step.hand_coefficients))
            outputs += [sigma, ca.vertcat(*zc), ca.vertcat(*zh), ca.vertcat(*step.summary(sigma))]
        return ca.Function(self._function_name(mode, jacobian, dense), [ca.vertcat(z, v, t, limit, p, ca.vec(jac_in))],
                           [ca.densify(ca.vertcat(*outputs))])

    @staticmethod
    def _step_jacobian(step: "_Step", z, v, t, limit, p, jac_in, jacobian):
        """The step's derivative chained onto the incoming Jacobian (see
        :meth:`step_function`)."""
        w = ca.vertcat(z, v, t)
        wide = jacobian == "parameters"
        wrt = ca.vertcat(w, p) if wide else w
        free = ca.SX.sym("sigma")
        sigma = step.duration
        at = lambda e: ca.substitute(e, free, sigma)  # noqa: E731 - evaluate at σ*
        zf, vf = step.state(free)
        phi_w = at(ca.jacobian(ca.vertcat(zf, vf), wrt))
        phi_s = ca.vertcat(at(vf), at(step.acceleration(free)))
        # dσ*/d(w, p) of each way the step can end.
        d_sigma = at(ca.jacobian(step.step_length, wrt))
        d_limit = ca.jacobian(step.t_limit - t, wrt)
        d_sigma = ca.if_else(step.code == LIMIT, d_limit, d_sigma)
        for code, guard in step.guards.items():
            g_w = at(ca.jacobian(guard(free), wrt))
            g_s = at(step.guard_rates[code](free))
            d_sigma = ca.if_else(step.code == code, -g_w / g_s, d_sigma)
        d_state = phi_w + ca.mtimes(phi_s, d_sigma)
        e_t = ca.DM.zeros(1, wrt.numel())
        e_t[2] = 1
        d_end = ca.vertcat(d_state, e_t + d_sigma)
        d_w, d_p = d_end[:, :3], d_end[:, 3:]
        out = ca.mtimes(d_w, jac_in)
        if wide:
            out = out + ca.horzcat(ca.SX.zeros(3, 3), d_p)
        return out

    #: Step-function variants compiled together: those every map evaluation
    #: uses, and those needed once per orbit (metrics, parameter derivatives).
    _COMPILE_GROUPS = {"core": ((None, False), ("state", False)),
                       "dense": ((None, True), ("state", True)),
                       "parameters": (("parameters", False), ("parameters", True))}

    def _function_name(self, mode: int, jacobian: str | None, dense: bool) -> str:
        return (f"{self.trajectory.name}_{('flight', 'floor', 'hand')[mode]}_step"
                f"{'' if jacobian is None else '_' + jacobian}{'_dense' if dense else ''}")

    @lru_cache(maxsize=None)
    def _compiled_group(self, group: str) -> dict | None:
        if not self.compile:
            return None
        variants = [(mode, jac, dense) for mode in range(3)
                    for jac, dense in self._COMPILE_GROUPS[group]]
        import controllers.trajectories
        import sim.contact
        import sim.events
        import sim.taylor
        recipe = (f"{source_digest(sys.modules[__name__], sim.taylor, sim.events, sim.contact, controllers.trajectories)}"
                  f"|{self.trajectory.template_identity()}|{self.enabled}|{self.settings}|{group}")
        label = (f"vertical-{self.trajectory.template_identity()}"
                 f"{'' if self.enabled[HAND] else '-nohand'}-{group}")
        return compile_functions([self._function_name(*v) for v in variants],
                                 lambda: [self.step_function(*v) for v in variants], label, recipe)

    def evaluator(self, mode: int, jacobian: str | None = None, dense: bool = False) -> ca.Function:
        """The step function as it is evaluated: compiled when possible
        (:mod:`sim.compiled`), else in CasADi's virtual machine."""
        group = next(g for g, variants in self._COMPILE_GROUPS.items()
                     if (jacobian, dense) in variants)
        compiled = self._compiled_group(group)
        if compiled is None:
            return self.step_function(mode, jacobian, dense)
        return compiled[self._function_name(mode, jacobian, dense)]

    @lru_cache(maxsize=None)
    def _packed(self, mode: int, jacobian: str | None, dense: bool,
                batch: int | None = None) -> PackedFunction:
        return PackedFunction(self.evaluator(mode, jacobian, dense), batch)

    # --- numeric helpers --------------------------------------------------

    def parameter_vector(self, params: ParameterSet) -> np.ndarray:
        """The parameter vector p of a set: the values of :data:`MODEL_KEYS`, then
        the data of its trajectory (the coefficients of a trajectory file)."""
        values = np.array([float(get(params)) for get in _MODEL_GETTERS])
        if not self.trajectory.data_size:
            return values
        data = params.trajectory.loaded_file().trajectory.data() \
            if params.trajectory.shape == "file" else self.trajectory.data()
        if data.size != self.trajectory.data_size:
            raise ValueError(f"the trajectory of the parameter set has {data.size} data values, "
                             f"this model takes {self.trajectory.data_size}")
        return np.concatenate([values, data])

    def signals(self, times: np.ndarray, states: np.ndarray, p: np.ndarray) -> dict:
        """Contact forces and hand motion on a time grid.

        Returns a dict of arrays: ``floor_force`` F_F [N] (upward),
        ``hand_force`` F_H [N] (negative: pushes down), ``hand_height`` z_H [m],
        ``hand_velocity`` dz_H/dt [m/s], ``floor_penetration`` and
        ``hand_penetration`` [m].
        """
        times = np.asarray(times, dtype=float)
        aux = self._aux_on(times.size)(states[:2], times, p)
        in_floor = (aux[0] > 0) & self.enabled[0]
        in_hand = (aux[1] > 0) & self.enabled[1]
        return {
            "floor_penetration": aux[0],
            "hand_penetration": aux[1],
            "floor_force": np.where(in_floor, aux[4], 0.0),
            "hand_force": np.where(in_hand, aux[5], 0.0),
            "hand_height": aux[6],
            "hand_velocity": aux[7],
        }

    def _aux_on(self, size: int) -> FastFunction:
        """The auxiliary signals mapped over ``size`` samples (cached per size)."""
        if size not in self._aux_maps:
            self._aux_maps[size] = FastFunction(self._aux_sx.map("aux_map", "serial", size, [2], []))
        return self._aux_maps[size]

    def stiffnesses(self, p: np.ndarray) -> np.ndarray:
        """(K_F, K_H) [N/m] at the parameter vector p."""
        return self._stiffness(p)[:2]

    def contact_constants(self, p: np.ndarray) -> tuple[float, float, float]:
        """(K_F [N/m], K_H [N/m], D_F [N·s/m²]) at the parameter vector p."""
        k_floor, k_hand, d_floor = self._stiffness(p)
        return float(k_floor), float(k_hand), float(d_floor)

    @cached_property
    def _breakpoint_offsets(self) -> np.ndarray:
        """Breakpoint phases of this and the next cycle, as fractions of T."""
        base = np.array(sorted(set(self.trajectory.breakpoints) | {0.0}))
        return np.concatenate([base, base + 1.0, [2.0]])

    def _next_breakpoint(self, t: float, period: float) -> float:
        """Smallest breakpoint strictly after t, in periods."""
        c = t / period
        base = math.floor(c)
        for b in self._breakpoint_offsets:
            if base + b > c + 1e-12:
                return base + b
        return base + 2.0  # pragma: no cover - the offsets reach 2

    def next_breakpoints(self, t: np.ndarray, period: float) -> np.ndarray:
        """:meth:`_next_breakpoint` for an array of times."""
        c = np.asarray(t) / period
        cand = np.floor(c)[:, None] + self._breakpoint_offsets[None, :]
        cand[cand <= c[:, None] + 1e-12] = np.inf
        return cand.min(axis=1)

    def initial_mode(self, x: np.ndarray, t: float, p: np.ndarray) -> int:
        """Integration mode at a start state (a contact on its boundary counts
        as active when the ball moves into it)."""
        aux = self._aux(x, t, p)
        active = []
        for c in (FLOOR, HAND):
            pen, rate = aux[c], aux[2 + c]
            active.append(bool((pen > 0 or (pen == 0 and rate > 0)) and self.enabled[c]))
        if active[FLOOR] and active[HAND]:
            raise IntegrationFailure("the ball touches the floor and the hand at once")
        if active[FLOOR]:
            k_floor, _, d_floor = self.contact_constants(p)
            if d_floor > 0 and x[1] >= k_floor / d_floor:
                raise IntegrationFailure(
                    f"start state inside the floor moving up at v = {x[1]:.4g} m/s >= K_F/D_F "
                    f"= {k_floor / d_floor:.4g} m/s, where the Hunt-Crossley force is clamped "
                    "to zero; such a state is not reached from any touchdown")
            return FLOOR_MODE
        return HAND_MODE if active[HAND] else FLIGHT_MODE

    def floor_bounce(self, speed: float, p: np.ndarray) -> tuple[float, float]:
        """One floor contact entered at ``speed`` [m/s]: its duration [s] and the
        lift-off speed [m/s] (the contact is autonomous: nothing else matters)."""
        p = np.asarray(p, dtype=float)
        r = p[MODEL_KEYS.index("ball.radius")]
        k_floor = self.contact_constants(p)[0]
        mass = p[MODEL_KEYS.index("ball.mass")]
        # The contact lasts about half a period of the floor spring; stop well after.
        bound = 4 * math.pi * math.sqrt(mass / k_floor)
        traj = self.integrate([r, -abs(speed)], 0.0, p, t_end=bound, dense=True)
        for seg in traj.segments:
            if seg.end == "event" and seg.mode[FLOOR]:
                return seg.t0 + seg.duration, float(seg.x1[1])
        raise IntegrationFailure(f"the floor contact entered at {speed:.4g} m/s did not end "
                                 f"within {bound:.3g} s")

    # --- integration ------------------------------------------------------

    def integrate(self, x0, t0: float, p: np.ndarray, *, t_end: float | None = None,
                  periods: float | None = None, floor_entries: int | None = None,
                  t_max: float | None = None, jacobian: str | None = None,
                  dense: bool = False, max_steps: int = 20000) -> HybridTrajectory:
        """Integrate the hybrid model with every contact switch located.

        Parameters
        ----------
        x0 : (z, v) at ``t0``.
        t0 : start time [s].
        p : parameter vector (:data:`MODEL_KEYS`).
        t_end : stop at this time [s]; or ``periods``: stop at ``periods·T``
            exactly (how the stroboscopic map stops at kT, so that its
            derivative with respect to T is exact).
        floor_entries : alternatively, stop at the n-th floor touchdown.
        t_max : with ``floor_entries``, give up after this time [s].
        jacobian : None, ``"state"`` (derivatives with respect to x0 and t0) or
            ``"parameters"`` (also with respect to p).
        dense : keep every step with its polynomial (for metrics and plots).

        Raises
        ------
        IntegrationFailure
            If ``floor_entries`` touchdowns do not happen before ``t_max``, or the
            step budget is exhausted, or the state becomes non-finite.
        """
        if sum(a is not None for a in (t_end, periods, floor_entries)) != 1:
            raise ValueError("give exactly one of t_end, periods and floor_entries")
        p = np.asarray(p, dtype=float)
        period = float(p[_PERIOD_INDEX])
        if floor_entries is not None:
            if t_max is None:
                raise ValueError("floor_entries needs t_max")
            stop = t_max / period
        else:
            stop = periods if periods is not None else t_end / period
        cols = self.columns(jacobian)
        head = self._head
        fns = [self._packed(mode, jacobian, dense) for mode in range(3)]
        for fn in fns:
            fn.input[4:head] = p
        x = np.array(x0, dtype=float).ravel()[:2]
        t = float(t0)
        mode = self.initial_mode(x, t, p)
        start_mode = MODE_CONTACTS[mode]
        jac = np.eye(3, cols).ravel(order="F") if cols else None
        events: list[tuple[float, int, bool]] = []
        contact_time = [0.0, 0.0]
        segments: list[Segment] | None = [] if dense else None
        touchdowns = 0
        n_jac = 3 * cols
        pad = self._coefficient_length
        z, v = float(x[0]), float(x[1])
        stop_time = stop * period - 4 * math.ulp(stop * period)
        isfinite = math.isfinite
        jac_slice = slice(4, 4 + n_jac)
        for step in range(max_steps):
            fn = fns[mode]
            buf = fn.input
            buf[0] = z
            buf[1] = v
            buf[2] = t
            limit = min(stop, self._next_breakpoint(t, period)) if mode == HAND_MODE else stop
            buf[3] = limit
            if cols:
                buf[head:] = jac
            out = fn()
            z1, v1, t1, code = float(out[0]), float(out[1]), float(out[2]), int(out[3])
            if not (isfinite(z1) and isfinite(v1) and isfinite(t1)):
                raise IntegrationFailure(f"non-finite state at t = {t:.6g} s")
            if mode != FLIGHT_MODE:
                contact_time[mode - 1] += t1 - t
            if cols:
                jac = out[jac_slice].copy()
            if dense:
                k = 4 + n_jac
                segments.append(Segment(
                    MODE_CONTACTS[mode], t, t1 - t, np.array([z, v]), np.array([z1, v1]),
                    "event" if code in (FLOOR_SWITCH, HAND_SWITCH) else
                    ("time" if code == LIMIT else "step"),
                    (FLOOR if code == FLOOR_SWITCH else HAND) if code in (FLOOR_SWITCH, HAND_SWITCH)
                    else None,
                    out[k + 1:k + 1 + pad].copy(),
                    out[k + 1 + pad:k + 1 + 2 * pad].copy() if mode == HAND_MODE else None,
                    out[k + 1 + 2 * pad:k + 1 + 2 * pad + len(SUMMARY)].copy()))
            z, v, t = z1, v1, t1
            if code == CONTINUE:
                continue
            # An event exactly at the stop time: the step functions report the
            # switch without advancing, so the stop is checked here as well.
            at_end = t >= stop_time
            if code == FLOOR_SWITCH:
                entering = mode == FLIGHT_MODE
                events.append((t, FLOOR, entering))
                mode = FLOOR_MODE if entering else FLIGHT_MODE
                if entering:
                    touchdowns += 1
                    if floor_entries is not None and touchdowns >= floor_entries:
                        break
            elif code == HAND_SWITCH:
                entering = mode == FLIGHT_MODE
                events.append((t, HAND, entering))
                mode = HAND_MODE if entering else FLIGHT_MODE
            if (code == LIMIT and limit == stop) or at_end:
                if floor_entries is not None:
                    raise IntegrationFailure(
                        f"only {touchdowns} of {floor_entries} floor touchdowns before "
                        f"t = {t_max:.6g} s")
                break
        else:
            raise IntegrationFailure(f"more than {max_steps} steps before t = {t:.6g} s")
        sens = None
        if cols:
            jm = jac.reshape((3, cols), order="F")
            has_p = jacobian == "parameters"
            sens = Sensitivity(jm[:2, :2].copy(), jm[:2, 2].copy(),
                               jm[:2, 3:].copy() if has_p else None,
                               jm[2, :2].copy(), float(jm[2, 2]), jm[2, 3:].copy() if has_p else None)
        return HybridTrajectory(float(t0), t, np.array(x0, dtype=float).ravel()[:2],
                                np.array([z, v]), events,
                                (contact_time[0], contact_time[1]), start_mode, p, segments,
                                sens, step + 1)

    def integrate_batch(self, x0: np.ndarray, t0: np.ndarray, p: np.ndarray, *,
                         floor_entries: int | None = None, floor_exits: int | None = None,
                         periods: float | None = None, t_max: np.ndarray | None = None,
                         jacobian: str | None = "state",
                         jacobian0: np.ndarray | None = None, max_steps: int = 5000,
                         chunk: int = 256) -> BatchResult:
        """Integrate many starts in lockstep until their n-th floor touchdown.

        Every start advances by one step per sweep; the starts of one mode are
        evaluated together by the mode's step function mapped over a batch
        (CasADi ``map``), so the cost per start is the arithmetic, not the Python
        around it. The steps are the same as those of :meth:`integrate`, so the
        results agree with it to the last digit.

        Parameters
        ----------
        x0 : (n, 2) start states; t0 : (n,) start times [s]; p : parameters.
        floor_entries : stop at this touchdown; or ``floor_exits``: at this lift-off;
            or ``periods``: at the time periods·T (the stroboscopic map).
        t_max : (n,) give up at these times [s] (with floor_entries or floor_exits).
        jacobian : None or ``"state"`` (derivatives with respect to x0, t0).
        jacobian0 : (n, 3, 3) Jacobians to chain onto (default: identity), e.g.
            those of a floor bounce shared by many starts.
        """
        if sum(a is not None for a in (floor_entries, floor_exits, periods)) != 1:
            raise ValueError("give exactly one of floor_entries, floor_exits and periods")
        p = np.asarray(p, dtype=float)
        period = float(p[_PERIOD_INDEX])
        x = np.array(x0, dtype=float).reshape(-1, 2)
        n = x.shape[0]
        t = np.array(t0, dtype=float).reshape(n)
        if periods is not None:
            stop = np.full(n, float(periods))
        else:
            stop = np.broadcast_to(np.asarray(t_max, dtype=float), (n,)) / period
        stop_time = stop * period - 4 * np.spacing(stop * period)
        cols = self.columns(jacobian)
        if jacobian == "parameters":
            raise ValueError("jacobian: 'parameters' is not offered for batches; use integrate")
        if cols and jacobian0 is not None:
            jac = np.asarray(jacobian0, dtype=float).transpose(0, 2, 1).reshape(n, 3 * cols).copy()
        else:
            jac = np.tile(np.eye(3, cols).ravel(order="F"), (n, 1)) if cols else None
        mode = self._initial_modes(x, t, p)
        active = np.ones(n, dtype=bool)
        ok = np.zeros(n, dtype=bool)
        failure = np.full(n, "", dtype=object)
        hand_entries = np.zeros(n, dtype=int)
        touchdowns = np.zeros(n, dtype=int)
        lift_offs = np.zeros(n, dtype=int)
        head = self._head
        width = head + 3 * cols
        for _ in range(max_steps):
            if not active.any():
                break
            for md in (FLIGHT_MODE, FLOOR_MODE, HAND_MODE):
                idx = np.flatnonzero(active & (mode == md))
                if idx.size == 0:
                    continue
                limit = stop[idx]
                if md == HAND_MODE:
                    limit = np.minimum(limit, self.next_breakpoints(t[idx], period))
                out = np.empty((idx.size, 4 + 3 * cols))
                start = 0
                for size in _batch_sizes(idx.size, chunk):
                    part = slice(start, min(start + size, idx.size))
                    rows = idx[part]
                    fn = self._packed(md, jacobian, False, size)
                    buf = fn.input
                    m = rows.size
                    buf[:m, 0:2] = x[rows]
                    buf[:m, 2] = t[rows]
                    buf[:m, 3] = limit[part]
                    buf[:m, 4:head] = p
                    if cols:
                        buf[:m, head:width] = jac[rows]
                    if m < size:
                        buf[m:] = buf[0]
                    out[part] = fn()[:m]
                    start += m
                code = out[:, 3].astype(int)
                x[idx] = out[:, :2]
                t[idx] = out[:, 2]
                if cols:
                    jac[idx] = out[:, 4:4 + 3 * cols]
                bad = ~np.all(np.isfinite(out[:, :3]), axis=1)
                floor_switch = code == FLOOR_SWITCH
                hand_switch = code == HAND_SWITCH
                entering = md == FLIGHT_MODE
                if entering:
                    touchdowns[idx[floor_switch]] += 1
                    hand_entries[idx[hand_switch]] += 1
                    mode[idx[floor_switch]] = FLOOR_MODE
                    mode[idx[hand_switch]] = HAND_MODE
                else:
                    mode[idx[floor_switch | hand_switch]] = FLIGHT_MODE
                    if md == FLOOR_MODE:
                        lift_offs[idx[floor_switch]] += 1
                # (an event exactly at the stop time is reported without advancing)
                at_stop = ((code == LIMIT) & (limit == stop[idx])) | (t[idx] >= stop_time[idx])
                if periods is not None:
                    done = at_stop
                elif floor_exits is None:
                    done = touchdowns[idx] >= floor_entries
                else:
                    done = lift_offs[idx] >= floor_exits
                timed_out = at_stop & ~done
                ok[idx[done & ~bad]] = True
                failure[idx[bad]] = "non-finite state"
                failure[idx[timed_out & ~bad]] = "the stop was not reached before t_max"
                active[idx[done | bad | timed_out]] = False
        failure[active] = f"more than {max_steps} steps"
        return BatchResult(x, t, None if jac is None else jac.reshape(n, cols, 3).transpose(0, 2, 1),
                           ok, failure, hand_entries, touchdowns)

    def _initial_modes(self, x: np.ndarray, t: np.ndarray, p: np.ndarray) -> np.ndarray:
        """:meth:`initial_mode` of many starts at once."""
        aux = np.asarray(self._aux_on(x.shape[0])(x.T, t, p)).reshape(8, -1)
        active = []
        for c in (FLOOR, HAND):
            pen, rate = aux[c], aux[2 + c]
            active.append(((pen > 0) | ((pen == 0) & (rate > 0))) & self.enabled[c])
        if np.any(active[FLOOR] & active[HAND]):
            raise IntegrationFailure("a start touches the floor and the hand at once")
        k_floor, _, d_floor = self.contact_constants(p)
        if d_floor > 0 and np.any(active[FLOOR] & (x[:, 1] >= k_floor / d_floor)):
            i = int(np.flatnonzero(active[FLOOR] & (x[:, 1] >= k_floor / d_floor))[0])
            self.initial_mode(x[i], t[i], p)  # raises with the full reason
        return np.where(active[FLOOR], FLOOR_MODE, np.where(active[HAND], HAND_MODE, FLIGHT_MODE))
