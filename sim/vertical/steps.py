"""Symbolic construction of the 1-DoF model's integration steps (CasADi).

Model (docs/model.rst, "The 1-DoF hybrid system"): state ``x = (z, v)``, height of the ball centre
and its velocity; floor contact by Hunt-Crossley while ``δ_F = r − z > 0``;
hand contact by the cantilever fingers while ``δ_H = z + r − z_H(t) > 0``;
``m·dv/dt = −m·g + F_F + F_H``. Every physical value, the period T included,
is a symbolic parameter (:data:`MODEL_KEYS`), so one set of functions serves
every parameter point.

One CasADi function per contact mode advances one *step*
(:meth:`StepBuilder.step_function`):

* **flight** is a parabola in closed form; its floor touchdown is the root
  of a quadratic, and the hand is found by sampling δ_H along the parabola
  (with a Hermite test for grazes between samples) and Newton's method;
* **floor contact** (autonomous, polynomial) and **hand contact** (linear,
  driven by z_H) are integrated by Taylor series of high order
  (:mod:`sim.taylor`, :func:`contact_expansion`), whose steps are long (about
  one radian of the contact's fastest frequency) and whose polynomials give
  the state, the guard and its derivative anywhere in the step.

A step detects the first switch of a guard on samples, locates it
(:mod:`sim.events`) and returns the end state and time, what ended the step,
on request its derivatives chained onto those of the steps before, and its
metrics (:mod:`sim.contact_metrics`). Event location ends with a plain Newton
step, so the derivatives of event times are the implicit-function-theorem
ones: the derivatives of the map with respect to the initial state, the
start time and all parameters are exact derivatives of the discrete flow.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass
from functools import cached_property, lru_cache

import casadi as ca

from controllers.trajectories import HandTrajectory
from sim.contact import finger_stiffness, hunt_crossley_force, hunt_crossley_polynomial, spring_force
from sim.contact_metrics import floor_step_metrics, hand_step_metrics
from sim.events import first_crossing, hermite_graze, locate_root, past_extremum
from sim.taylor import horner, horner_derivative, known, taylor_coefficients
from sim.vertical.arm_hand import ARM_KEYS, arm_contact_expansion, free_deflection

__all__ = [
    "MODEL_KEYS",
    "HAND_MODELS",
    "STATE_NAMES",
    "CONTACTS",
    "FLOOR",
    "HAND",
    "SUMMARY",
    "TaylorSettings",
    "StepBuilder",
    "parameter_symbols",
    "hand_stiffness",
    "contact_step_limit",
    "contact_expansion",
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
PERIOD_INDEX = MODEL_KEYS.index("trajectory.period")
MODEL_GETTERS = tuple(operator.attrgetter(k) for k in MODEL_KEYS)
N_P = len(MODEL_KEYS)

#: Hand models: ``"ideal"``, a velocity source that is exactly where its
#: command puts it; ``"arm"``, the arm's hand behind its impedance, which
#: yields under the finger force (state ``(z, v, e, ė)``, e = z_H − z_c the
#: hand's deflection from its command z_c(t)).
HAND_MODELS = ("ideal", "arm")
#: Names of the state's entries per hand model.
STATE_NAMES = {"ideal": ("z", "v"), "arm": ("z", "v", "e", "de")}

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
    """Symbolic description of one step of a mode (see :meth:`StepBuilder.step_function`).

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
    hand_rates: object = None
    """``hand_rates(σ)``: (ė, ë) of the arm's hand (hand model ``"arm"``)."""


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
        """The highest Taylor order of the contact modes (and at least 2)."""
        return max(self.floor_order, self.hand_order, 2)


def contact_step_limit(mode: int, z, v, sym: dict, trajectory: HandTrajectory,
                       settings: TaylorSettings):
    """Longest Taylor step of a contact mode from (z, v) [s]: θ_F/(ω_F + (D_F/m)·a)
    in floor contact (a the amplitude of the contact), θ_H/max(ω_H, Ω) in hand
    contact (Ω the highest frequency of the hand motion; with the arm's hand,
    ω_H is √(K_H/m + (K_H + K_z)/Λ_z) + D_z/(2Λ_z), which bounds the coupled
    ball-hand frequencies).

    Parameters
    ----------
    mode : int
        :data:`FLOOR_MODE` or :data:`HAND_MODE` (any other mode is treated as hand).
    z, v : casadi.SX
        Start state: height [m] and velocity [m/s] of the ball centre.
    sym : dict
        Symbolic parameters by key (:func:`parameter_symbols`).
    trajectory : HandTrajectory
        The hand motion, which gives Ω.
    settings : TaylorSettings
        Step lengths θ_F, θ_H [rad].
    """
    m, r = sym["ball.mass"], sym["ball.radius"]
    if mode == FLOOR_MODE:
        k_floor, d_floor = sym["floor.stiffness"], sym["floor.damping"]
        omega = ca.sqrt(k_floor / m)
        amplitude = ca.sqrt((r - z) ** 2 + (v / omega) ** 2)
        return settings.floor_step / (omega + d_floor / m * amplitude)
    k_hand = hand_stiffness(sym)
    period = sym["trajectory.period"]
    if "arm.effective_mass" in sym:
        # Ball and hand coupled by the fingers: the square root of the trace of
        # the stiffness matrix bounds their frequencies, σ_z their decay.
        lam, k_arm, d_arm = (sym[k] for k in ARM_KEYS)
        natural = ca.sqrt(k_hand / m + (k_hand + k_arm) / lam) + d_arm / (2 * lam)
    else:
        natural = ca.sqrt(k_hand / m)
    omega = ca.fmax(natural, trajectory.max_frequency(
        sym["trajectory.amplitude"], period, sym["trajectory.offset"]))
    return settings.hand_step / omega


def contact_expansion(mode: int, z, v, t, h, sym: dict, trajectory: HandTrajectory,
                      settings: TaylorSettings):
    """Taylor expansion of a contact mode from (z, v) at time t, for a step of
    length h: the coefficients of z(t + s) and v(t + s), of z_H(t + s) (hand
    contact; None on the floor) and of the mode's guard (the penetration δ).

    This is the one place where the contact laws of :mod:`sim.contact` enter
    the integration; the optimal-control transcription expands the same way.

    Parameters
    ----------
    mode : int
        :data:`FLOOR_MODE` or :data:`HAND_MODE`.
    z, v : casadi.SX
        State at t: height [m] and velocity [m/s] of the ball centre.
    t : casadi.SX
        Start time of the step [s].
    h : casadi.SX
        Step length [s]; in hand contact it selects the trajectory piece that
        holds t + h/2.
    sym : dict
        Symbolic parameters by key (:func:`parameter_symbols`).
    trajectory : HandTrajectory
        The hand motion z_H(t).
    settings : TaylorSettings
        Taylor orders N_F, N_H.

    Returns
    -------
    zc, vc, zh, guard : list
        Coefficients (orders 0..N) of z, v, z_H (None on the floor) and of the
        penetration δ_F = r − z or δ_H = z + r − z_H.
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
    """The entries of a parameter vector (ordered as :data:`MODEL_KEYS`) by key.

    Parameters
    ----------
    p : casadi.SX
        The first ``len(MODEL_KEYS)`` entries of a parameter vector (entries
        beyond them are ignored).
    """
    return dict(zip(MODEL_KEYS, ca.vertsplit(p)))


def hand_stiffness(sym: dict):
    """K_H(l) of the symbolic parameters (eq. 12-14), at l = ``hand.contact_distance``.

    Parameters
    ----------
    sym : dict
        Symbolic parameters by key (:func:`parameter_symbols`).
    """
    return finger_stiffness(sym["hand.fingers"], sym["hand.youngs_modulus"],
                            sym["hand.finger_width"], sym["hand.finger_thickness"],
                            sym["hand.contact_distance"])


def _summary_row(hand=None, floor=None) -> list:
    """The :data:`SUMMARY` row of a step from its hand metrics (apex, peak
    force, peak power, work) or its floor metrics (top, peak force, dissipation)."""
    if hand is not None:
        return [*hand, 0, 0]
    top, peak, dissipation = floor
    return [top, 0, 0, 0, peak, dissipation]


class StepBuilder:
    """The symbolic step functions and signals of one model structure.

    Parameters
    ----------
    trajectory : the hand trajectory (its data, e.g. Fourier coefficients,
        are symbolic parameters after the values of :data:`MODEL_KEYS`).
    enabled : (floor, hand): which contacts exist.
    settings : orders, step lengths and sampling of the integration.
    hand_model : one of :data:`HAND_MODELS`: the ideal hand (state (z, v)) or
        the arm's hand behind its impedance (state (z, v, e, ė)).
    """

    def __init__(self, trajectory: HandTrajectory, enabled: tuple[bool, bool],
                 settings: TaylorSettings, hand_model: str = "ideal"):
        if hand_model not in HAND_MODELS:
            raise ValueError(f"hand_model: got {hand_model!r}; allowed: {', '.join(HAND_MODELS)}")
        self.trajectory = trajectory
        self.enabled = enabled
        self.settings = settings
        self.hand_model = hand_model
        self.arm = hand_model == "arm"
        #: Length of the state vector: (z, v), with the arm's hand also (e, ė).
        self.n_x = len(STATE_NAMES[hand_model])
        #: Parameter vector: the values of MODEL_KEYS, then the trajectory's data
        #: (Fourier coefficients of a trajectory file, none for the built-in
        #: shapes), then, for the arm's hand, the values of ARM_KEYS.
        self.n_p = N_P + trajectory.data_size + (len(ARM_KEYS) if self.arm else 0)
        #: Length of the coefficient vectors of the dense output.
        self.coefficient_length = settings.max_order + 1

    def symbols(self):
        """The symbolic parameter vector, its entries by key, and the trajectory
        on its symbolic data."""
        p = ca.SX.sym("p", self.n_p)
        sym = parameter_symbols(p[:N_P])
        data_end = N_P + self.trajectory.data_size
        if self.arm:
            sym.update(zip(ARM_KEYS, ca.vertsplit(p[data_end:])))
        return p, sym, self.trajectory.with_data(p[N_P:data_end])

    def columns(self, jacobian: str | None) -> int:
        """Columns of the chained Jacobian of a derivative variant.

        Parameters
        ----------
        jacobian : {None, "state", "parameters"}
            0 columns, n_x + 1 (x0, t0), or n_x + 1 + n_p (x0, t0, p); anything
            else is a ``ValueError``.
        """
        if jacobian not in JACOBIAN_VARIANTS:
            raise ValueError(f"jacobian: got {jacobian!r}; allowed: None, 'state', 'parameters'")
        rows = self.n_x + 1
        return {None: 0, "state": rows, "parameters": rows + self.n_p}[jacobian]

    def _deflection(self, x, sym):
        """(e, ė) of a state and the free hand's closed form s ↦ (e, ė, ë)
        (zero for the ideal hand)."""
        if not self.arm:
            return 0, 0, lambda s: (0, 0, 0)
        return x[2], x[3], free_deflection(x[2], x[3], sym)

    @staticmethod
    def _hand_height(t, sym, trajectory):
        return trajectory.height(t, sym["trajectory.amplitude"], sym["trajectory.period"],
                                 sym["trajectory.offset"])

    def signal_function(self) -> ca.Function:
        """``(x, t, p) ↦ (δ_F, δ_H, dδ_F/dt, dδ_H/dt, F_F, F_H, z_H, dz_H/dt)``:
        guards, their rates, the contact forces (F_H < 0: it pushes the ball
        down) and the hand motion at a state and time (with the arm's hand,
        z_H = z_c + e)."""
        x = ca.SX.sym("x", self.n_x)
        t = ca.SX.sym("t")
        p, sym, trajectory = self.symbols()
        z, v = x[0], x[1]
        e, de, _ = self._deflection(x, sym)
        r = sym["ball.radius"]
        k_floor, d_floor = sym["floor.stiffness"], sym["floor.damping"]
        k_hand = hand_stiffness(sym)
        command = self._hand_height(t, sym, trajectory)
        z_hand = command + e
        dz_hand = ca.jacobian(command, t) + de
        pen_floor, pen_hand = r - z, z + r - z_hand
        force_floor = hunt_crossley_force(pen_floor, -v, k_floor, d_floor)
        force_hand = -spring_force(pen_hand, k_hand)  # pushes the ball down
        return ca.Function(
            "aux", [x, t, p],
            [ca.vertcat(pen_floor, pen_hand, -v, v - dz_hand, force_floor, force_hand,
                        z_hand, dz_hand)])

    def stiffness_function(self) -> ca.Function:
        """``p ↦ (K_F, K_H, D_F)``."""
        p, sym, _ = self.symbols()
        return ca.Function("stiffness", [p], [ca.vertcat(sym["floor.stiffness"],
                                                         hand_stiffness(sym),
                                                         sym["floor.damping"])])

    @cached_property
    def hand_motion_function(self) -> ca.Function:
        """``(t, p) ↦ (z_H, dz_H/dt, d²z_H/dt²)``."""
        t = ca.SX.sym("t")
        p, sym, trajectory = self.symbols()
        zh = self._hand_height(t, sym, trajectory)
        dzh = ca.jacobian(zh, t)
        return ca.Function("hand_motion", [t, p], [zh, dzh, ca.jacobian(dzh, t)])

    def _flight_step(self, x, t, limit, sym, p, trajectory) -> _Step:
        s_cfg = self.settings
        z, v = x[0], x[1]
        _, _, free = self._deflection(x, sym)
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
        motion = self.hand_motion_function

        def position(s):
            return z + v * s - g * s * s / 2

        def pen(s):
            return position(s) + r - motion(t + s, p)[0] - free(s)[0]

        def rate(s):
            return v - g * s - motion(t + s, p)[1] - free(s)[1]

        def curvature(s):
            return -g - motion(t + s, p)[2] - free(s)[2]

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
            state=lambda s: (position(s), v - g * s, *free(s)[:2][:self.n_x - 2]),
            acceleration=lambda s: -g, hand_rates=lambda s: free(s)[1:][:self.n_x - 2],
            guards={HAND_SWITCH: pen, FLOOR_SWITCH: lambda s: r - position(s)},
            guard_rates={HAND_SWITCH: rate, FLOOR_SWITCH: lambda s: g * s - v},
            exact_end={FLOOR_SWITCH: r},
            coefficients=[z, v, -g / 2], hand_coefficients=None,
            summary=lambda sigma: [
                # The parabola's vertex where it lies inside the step.
                ca.if_else((v > 0) * (v < g * sigma), z + v * v / (2 * g),
                           ca.fmax(z, position(sigma))), 0, 0, 0, 0, 0])

    def _contact_step(self, mode, x, t, limit, sym, trajectory) -> _Step:
        s_cfg = self.settings
        z, v = x[0], x[1]
        r = sym["ball.radius"]
        t_limit = limit * sym["trajectory.period"]
        room = t_limit - t
        h_max = contact_step_limit(mode, z, v, sym, trajectory, s_cfg)
        h = ca.fmin(h_max, room)
        if self.arm and mode == HAND_MODE:
            zc, vc, ec, dec, zh, guard = arm_contact_expansion(
                *ca.vertsplit(x), t, h, sym, hand_stiffness(sym), trajectory, s_cfg.hand_order)
            dec_c = [n * dec[n] for n in range(1, len(dec))]

            def hand_state(s):
                return horner(ec, s), horner(dec, s)

            def hand_rates(s):
                return horner(dec, s), horner(dec_c, s)
        else:
            zc, vc, zh, guard = contact_expansion(mode, z, v, t, h, sym, trajectory, s_cfg)
            # On the floor the arm's hand moves freely.
            _, _, free = self._deflection(x, sym)

            def hand_state(s):
                return free(s)[:2][:self.n_x - 2]

            def hand_rates(s):
                return free(s)[1:][:self.n_x - 2]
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
        samples, iterations = s_cfg.contact_samples, s_cfg.iterations
        if mode == HAND_MODE:
            def summary(sigma):
                return _summary_row(hand=hand_step_metrics(
                    sigma, zc, zh, guard, hand_stiffness(sym), s_cfg.hand_order, samples,
                    iterations))
        else:
            def summary(sigma):
                return _summary_row(floor=floor_step_metrics(
                    sigma, zc, r, sym["floor.stiffness"], sym["floor.damping"], s_cfg.floor_order,
                    samples, iterations))
        return _Step(
            code=code, duration=duration, t_limit=t_limit, step_length=h_max, summary=summary,
            state=lambda s: (horner(zc, s), horner(vc, s), *hand_state(s)),
            acceleration=lambda s: horner(accel_c, s), hand_rates=hand_rates,
            guards={switch: lambda s: horner(guard, s)},
            guard_rates={switch: lambda s: horner(slope_c, s)},
            exact_end={FLOOR_SWITCH: r} if mode == FLOOR_MODE else {},
            coefficients=zc, hand_coefficients=zh)

    @lru_cache(maxsize=None)
    def step_function(self, mode: int, jacobian: str | None = None, dense: bool = False) -> ca.Function:
        """The CasADi function that advances one step of a mode.

        Packed input ``[x, t, limit, p, J]`` (x the state, (z, v) or with the
        arm's hand (z, v, e, ė); limit: stop time in periods; J: (n_x + 1)×c
        chained Jacobian of (x, t) with c = n_x + 1 state columns (x0, t0) or
        n_x + 1 + len(p) columns (x0, t0, p), column-major) and packed output
        ``[x, t, code, J_out, (duration, coefficients of z, of z_H, the step's
        SUMMARY)]``.

        The step's own Jacobian is built at the located end time σ* rather than
        through the detection and the Newton iterations: with the end state
        Φ(w, σ) as a function of the start w = (z, v, t), the parameters and a
        free duration σ, ``dΦ/dw = ∂Φ/∂w + ∂Φ/∂σ · dσ*/dw`` where dσ*/dw is
        ``−(∂g/∂w)/(∂g/∂σ)`` for an event of guard g (implicit-function theorem),
        ``−e_t`` (and ``limit·∂T/∂p``) at a fixed stop time, and the derivative
        of the step length otherwise.
        """
        cols = self.columns(jacobian)
        x = ca.vertcat(*(ca.SX.sym(n) for n in STATE_NAMES[self.hand_model]))
        t, limit = ca.SX.sym("t"), ca.SX.sym("limit")
        p, sym, trajectory = self.symbols()
        jac_in = ca.SX.sym("J", self.n_x + 1, cols)
        if mode == FLIGHT_MODE:
            step = self._flight_step(x, t, limit, sym, p, trajectory)
        else:
            step = self._contact_step(mode, x, t, limit, sym, trajectory)
        sigma = step.duration
        x1 = list(step.state(sigma))
        for code, value in step.exact_end.items():
            x1[0] = ca.if_else(step.code == code, value, x1[0])
        end = ca.vertcat(*x1, ca.if_else(step.code == LIMIT, step.t_limit, t + sigma))
        outputs = [end, step.code]
        if cols:
            outputs.append(ca.vec(self._step_jacobian(step, x, t, p, jac_in, jacobian)))
        if dense:
            pad = self.coefficient_length
            zc = list(step.coefficients) + [0.0] * (pad - len(step.coefficients))
            zh = [0.0] * pad if step.hand_coefficients is None else \
                list(step.hand_coefficients) + [0.0] * (pad - len(step.hand_coefficients))
            outputs += [sigma, ca.vertcat(*zc), ca.vertcat(*zh), ca.vertcat(*step.summary(sigma))]
        return ca.Function(self.function_name(mode, jacobian, dense),
                           [ca.vertcat(x, t, limit, p, ca.vec(jac_in))],
                           [ca.densify(ca.vertcat(*outputs))])

    @staticmethod
    def _step_jacobian(step: _Step, x, t, p, jac_in, jacobian):
        """The step's derivative chained onto the incoming Jacobian (see
        :meth:`step_function`)."""
        w = ca.vertcat(x, t)
        n_w = w.numel()
        wide = jacobian == "parameters"
        wrt = ca.vertcat(w, p) if wide else w
        free = ca.SX.sym("sigma")
        sigma = step.duration
        at = lambda e: ca.substitute(e, free, sigma)  # noqa: E731 - evaluate at σ*
        state = step.state(free)
        phi_w = at(ca.jacobian(ca.vertcat(*state), wrt))
        hand_rates = step.hand_rates(free) if step.hand_rates is not None else ()
        phi_s = at(ca.vertcat(state[1], step.acceleration(free), *hand_rates))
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
        e_t[n_w - 1] = 1
        d_end = ca.vertcat(d_state, e_t + d_sigma)
        d_w, d_p = d_end[:, :n_w], d_end[:, n_w:]
        out = ca.mtimes(d_w, jac_in)
        if wide:
            out = out + ca.horzcat(ca.SX.zeros(n_w, n_w), d_p)
        return out

    def function_name(self, mode: int, jacobian: str | None, dense: bool) -> str:
        """The name of a step function (also its symbol in compiled code):
        ``{trajectory}_{flight|floor|hand}_step[_{jacobian}][_dense]``.

        Parameters
        ----------
        mode : int
            Integration mode: 0 flight, 1 floor contact, 2 hand contact.
        jacobian : {None, "state", "parameters"}
            Derivative variant.
        dense : bool
            Whether the function has the dense output.
        """
        return (f"{self.trajectory.name}{'_arm' if self.arm else ''}"
                f"_{('flight', 'floor', 'hand')[mode]}_step"
                f"{'' if jacobian is None else '_' + jacobian}{'_dense' if dense else ''}")
