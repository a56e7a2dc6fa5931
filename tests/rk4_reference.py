"""The toolkit's first engine, kept as an independent cross-check (tests only).

This is the 1-DoF integration that the toolkit used before the Taylor-series
engine of :mod:`sim.vertical`: every contact mode integrated by classical
RK4 (``steps`` per window of a quarter of the contact's natural period), free
flight by its parabola, every switch located by safeguarded Newton on the
segment duration, and derivatives propagated segment by segment with the
implicit-function theorem. It shares only the contact laws and the hand
trajectories with the current engine. Its own error at 64 steps is about
5e-9 in the state (it converges like steps⁻⁴), so the comparison tests run
it with 256 steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np

from controllers.trajectories import HandTrajectory, trajectory_for
from sim.contact import finger_stiffness, hunt_crossley_force, spring_force
from sim.fastcall import FastFunction, dense_function
from sim.parameters import ParameterSet
# The parameter vector's order and the contacts are the engine's: both take the same p.
from sim.vertical import CONTACTS, FLOOR, HAND, MODEL_KEYS

__all__ = [
    "MODEL_KEYS",
    "CONTACTS",
    "VerticalModel",
    "Segment",
    "HybridTrajectory",
    "Sensitivity",
    "IntegrationFailure",
]

_PERIOD_INDEX = MODEL_KEYS.index("trajectory.period")

_MODES = ((False, False), (True, False), (False, True), (True, True))


class IntegrationFailure(RuntimeError):
    """The hybrid integration could not continue (with the reason)."""


@dataclass
class Segment:
    """One smooth piece of a hybrid trajectory.

    Attributes
    ----------
    mode : (floor_active, hand_active).
    t0, duration : start time and duration [s].
    x0, x1 : state and quadratures ``(z, v, W_H, E_F)`` at its start and end.
    end : ``"event"`` (a contact switch), ``"time"`` (a breakpoint or the final
        time, a fixed multiple of T) or ``"window"`` (an interior step end).
    guard : index of the contact that switched (``end == "event"``).
    period_fraction : for ``end == "time"``: the end time divided by T.
    times, samples : the RK grid inside the segment and the states on it.
    """

    mode: tuple[bool, bool]
    t0: float
    duration: float
    x0: np.ndarray
    x1: np.ndarray
    end: str
    guard: int | None = None
    period_fraction: float | None = None
    times: np.ndarray | None = None
    samples: np.ndarray | None = None


@dataclass
class HybridTrajectory:
    """Result of :meth:`VerticalModel.integrate`: segments and contact events."""

    segments: list[Segment]
    events: list[tuple[float, int, bool]] = field(default_factory=list)
    """Contact switches as ``(time, contact index, entering)``."""
    p: np.ndarray | None = None

    @property
    def t_start(self) -> float:
        return self.segments[0].t0

    @property
    def t_end(self) -> float:
        s = self.segments[-1]
        return s.t0 + s.duration

    @property
    def final_state(self) -> np.ndarray:
        return self.segments[-1].x1[:2].copy()

    @property
    def quadratures(self) -> np.ndarray:
        """``(W_H, E_F)``: work of the hand on the ball and floor dissipation [J]."""
        return self.segments[-1].x1[2:] - self.segments[0].x0[2:]

    def dense(self) -> tuple[np.ndarray, np.ndarray]:
        """Times [s] and states ``(z, v, W_H, E_F)`` on the integration grid."""
        ts = [self.segments[0].times[:1]]
        xs = [self.segments[0].samples[:, :1]]
        for s in self.segments:
            ts.append(s.times[1:])
            xs.append(s.samples[:, 1:])
        return np.concatenate(ts), np.concatenate(xs, axis=1)

    def entries(self, contact: int) -> int:
        """Number of contact starts of one contact."""
        return sum(1 for _, c, entering in self.events if c == contact and entering)

    def contact_time(self, contact: int) -> float:
        """Total time spent in one contact [s]."""
        return float(sum(s.duration for s in self.segments if s.mode[contact]))


@dataclass
class Sensitivity:
    """Derivatives of the end point of a hybrid trajectory.

    ``d x_end / d(x_start, t_start, p)`` and ``d t_end / d(...)``, where p is
    the parameter vector ordered as :data:`MODEL_KEYS`.
    """

    dx_dx0: np.ndarray
    dx_dt0: np.ndarray
    dx_dp: np.ndarray
    dt_dx0: np.ndarray
    dt_dt0: float
    dt_dp: np.ndarray


class VerticalModel:
    """Symbolic 1-DoF hybrid model with its event-located integrator.

    The CasADi functions are built once in the constructor and reused for every
    parameter point: parameters are inputs, not constants.

    Parameters
    ----------
    shape : str
        Hand trajectory family (``"paper"`` or ``"sine"``), or a
        :class:`~controllers.trajectories.HandTrajectory`.
    contacts : tuple of str
        The contacts that exist; ``("floor",)`` removes the hand.
    steps : int
        RK4 steps per segment. A contact segment is at most a quarter of the
        contact's natural period long, so 64 steps keep the relative error of
        a contact near 1e-9.
    """

    def __init__(self, shape: str | HandTrajectory = "paper",
                 contacts: tuple[str, ...] = CONTACTS, steps: int = 64):
        self.trajectory = trajectory_for(shape) if isinstance(shape, str) else shape
        unknown = set(contacts) - set(CONTACTS)
        if unknown:
            raise ValueError(f"contacts: unknown {sorted(unknown)}; allowed: {CONTACTS}")
        self.enabled = tuple(c in contacts for c in CONTACTS)
        self.steps = int(steps)
        self._build()

    # --- symbolic model ---------------------------------------------------

    def _build(self) -> None:
        x = ca.SX.sym("x", 2)
        t = ca.SX.sym("t")
        p = ca.SX.sym("p", len(MODEL_KEYS))
        sym = dict(zip(MODEL_KEYS, ca.vertsplit(p)))
        z, v = x[0], x[1]
        g, m, r = sym["gravity"], sym["ball.mass"], sym["ball.radius"]
        k_floor, d_floor = sym["floor.stiffness"], sym["floor.damping"]
        k_hand = finger_stiffness(sym["hand.fingers"], sym["hand.youngs_modulus"],
                                  sym["hand.finger_width"], sym["hand.finger_thickness"],
                                  sym["hand.contact_distance"])
        amplitude, period, offset = (sym["trajectory.amplitude"], sym["trajectory.period"],
                                     sym["trajectory.offset"])
        z_hand = self.trajectory.height(t, amplitude, period, offset)
        dz_hand = ca.jacobian(z_hand, t)

        pen_floor = r - z
        pen_hand = z + r - z_hand
        rate_floor = -v
        rate_hand = v - dz_hand
        force_floor = hunt_crossley_force(pen_floor, rate_floor, k_floor, d_floor)
        force_hand = -spring_force(pen_hand, k_hand)  # pushes the ball down

        guards = ca.vertcat(pen_floor, pen_hand)
        # Auxiliary signals on samples: guards, their rates, forces (as if in
        # contact, the caller masks by mode), hand height and velocity.
        self._aux_sx = ca.Function(
            "aux", [x, t, p],
            [ca.vertcat(pen_floor, pen_hand, rate_floor, rate_hand,
                        force_floor, force_hand, z_hand, dz_hand)])
        self._aux = FastFunction(self._aux_sx)
        self._guard_jac = FastFunction(dense_function(
            "guard_jac", [x, t, p],
            [guards, ca.jacobian(guards, x), ca.jacobian(guards, t), ca.jacobian(guards, p)]))
        self._stiffness = FastFunction(
            ca.Function("stiffness", [p], [ca.vertcat(k_floor, k_hand)]))

        self._aux_maps: dict[int, FastFunction] = {}
        self._segment = {}
        self._probe = {}
        self._segment_jac = {}
        self._segment_jac_state = {}
        n = self.steps
        for mode in _MODES:
            if (mode[0] and not self.enabled[0]) or (mode[1] and not self.enabled[1]):
                continue
            f_floor = force_floor if mode[0] else 0
            f_hand = force_hand if mode[1] else 0
            accel = -g + (f_floor + f_hand) / m
            # State augmented by the quadratures W_H (hand work, eq. of docs/model.rst
            # Section 3) and E_F (energy dissipated at the floor).
            xq = ca.SX.sym("xq", 4)
            rhs = ca.Function("rhs", [x, t, p], [ca.vertcat(v, accel, f_hand * dz_hand, -f_floor * v)])
            t0 = ca.SX.sym("t0")
            h = ca.SX.sym("h")
            if any(mode):
                dt = h / n
                state = xq
                samples = [state]
                for i in range(n):
                    ti = t0 + i * dt
                    k1 = rhs(state[:2], ti, p)
                    k2 = rhs(state[:2] + dt / 2 * k1[:2], ti + dt / 2, p)
                    k3 = rhs(state[:2] + dt / 2 * k2[:2], ti + dt / 2, p)
                    k4 = rhs(state[:2] + dt * k3[:2], ti + dt, p)
                    state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
                    samples.append(state)
            else:
                # Free flight is a parabola, which RK4 reproduces exactly with any
                # step: take its closed form, so flights cost almost nothing.
                def flight(s):
                    return ca.vertcat(xq[0] + xq[1] * s - g * s**2 / 2, xq[1] - g * s, xq[2], xq[3])
                samples = [flight(h * i / n) for i in range(n + 1)]
                state = samples[-1]
            sample_mat = ca.horzcat(*samples)
            sample_times = t0 + h * ca.DM(np.linspace(0.0, 1.0, n + 1)).T
            sample_guards = self._aux_sx.map(n + 1)(sample_mat[:2, :], sample_times, p)[:4, :]
            self._segment[mode] = FastFunction(dense_function(
                "segment", [xq, t0, h, p], [state, sample_mat, sample_guards]))
            end = state[:2]
            self._probe[mode] = FastFunction(dense_function(
                "probe", [xq, t0, h, p], [self._aux_sx(end, t0 + h, p)[:4]]))
            self._segment_jac[mode] = FastFunction(dense_function(
                "segment_jac", [xq, t0, h, p],
                [end, ca.jacobian(end, xq[:2]), ca.jacobian(end, t0), ca.jacobian(end, h),
                 ca.jacobian(end, p)]))
            # Without the 13 parameter directions: what Newton's method needs.
            self._segment_jac_state[mode] = FastFunction(dense_function(
                "segment_jac_state", [xq, t0, h, p],
                [end, ca.jacobian(end, xq[:2]), ca.jacobian(end, t0), ca.jacobian(end, h)]))

    # --- numeric helpers --------------------------------------------------

    def parameter_vector(self, params: ParameterSet) -> np.ndarray:
        """The parameter vector p (ordered as :data:`MODEL_KEYS`) of a set."""
        return np.array([float(params.get(k)) for k in MODEL_KEYS])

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
        return self._stiffness(p)

    @cached_property
    def _breakpoints(self) -> np.ndarray:
        return np.array(sorted(set(self.trajectory.breakpoints) | {0.0}))

    def _next_breakpoint(self, t: float, period: float) -> float:
        """Smallest breakpoint time strictly after t (as a multiple of T)."""
        cycle = np.floor(t / period)
        for c in (cycle, cycle + 1):
            for b in self._breakpoints:
                tb = (c + b) * period
                if tb > t + 1e-12 * period:
                    return tb
        return (cycle + 2) * period

    def _initial_mode(self, x: np.ndarray, t: float, p: np.ndarray) -> tuple[bool, bool]:
        aux = self._aux(x, t, p)
        mode = []
        for c in (FLOOR, HAND):
            pen, rate = aux[c], aux[2 + c]
            active = pen > 0 or (pen == 0 and rate > 0)
            mode.append(bool(active and self.enabled[c]))
        return tuple(mode)

    # --- integration ------------------------------------------------------

    def integrate(self, x0, t0: float, p: np.ndarray, *, t_end: float | None = None,
                  floor_entries: int | None = None, t_max: float | None = None,
                  max_segments: int = 20000) -> HybridTrajectory:
        """Integrate the hybrid model with every contact switch located.

        Parameters
        ----------
        x0 : (z, v) at ``t0``.
        t0 : start time [s].
        p : parameter vector (:data:`MODEL_KEYS`).
        t_end : stop at this time [s] (it must be a multiple of T for the
            sensitivities to treat it as fixed in phase; the maps use kT).
        floor_entries : alternatively, stop at the n-th floor touchdown.
        t_max : with ``floor_entries``, give up after this time.

        Raises
        ------
        IntegrationFailure
            If ``floor_entries`` touchdowns do not happen before ``t_max``, or the
            segment budget is exhausted.
        """
        if (t_end is None) == (floor_entries is None):
            raise ValueError("give exactly one of t_end and floor_entries")
        p = np.asarray(p, dtype=float)
        period = p[_PERIOD_INDEX]
        stiff = self.stiffnesses(p)
        mass = p[MODEL_KEYS.index("ball.mass")]
        # Contact segments span at most a quarter of the natural period 2π·sqrt(m/K).
        quarter = [0.5 * np.pi * np.sqrt(mass / k) for k in stiff]
        horizon = t_end if t_end is not None else t_max
        if horizon is None:
            raise ValueError("floor_entries needs t_max")

        xq = np.concatenate([np.asarray(x0, dtype=float).ravel(), [0.0, 0.0]])
        t = float(t0)
        mode = self._initial_mode(xq[:2], t, p)
        segments: list[Segment] = []
        events: list[tuple[float, int, bool]] = []
        touchdowns = 0
        n = self.steps
        grid = np.linspace(0.0, 1.0, n + 1)
        while True:
            if len(segments) >= max_segments:
                raise IntegrationFailure(f"more than {max_segments} segments before t = {t:.6g} s")
            t_hard = min(self._next_breakpoint(t, period), horizon)
            h = t_hard - t
            end_kind = "time"
            active = [c for c in (FLOOR, HAND) if mode[c]]
            if active:
                h_window = min(quarter[c] for c in active)
                if h_window < h:
                    h, end_kind = h_window, "window"
            if h <= 0:
                raise IntegrationFailure(f"non-positive step at t = {t:.6g} s")
            seg_fn = self._segment[mode]
            xq1, samples, guards = seg_fn(xq, t, h, p)
            times = t + h * grid
            hit = self._first_switch(guards, times, mode)
            if hit is not None:
                contact, j = hit
                h_event = self._locate(self._probe[mode], xq, t, h, p, contact, j, guards, period)
                xq1, samples, _ = seg_fn(xq, t, h_event, p)
                seg = Segment(mode, t, h_event, xq, xq1, "event", contact,
                              times=t + h_event * grid, samples=samples)
                entering = not mode[contact]
                events.append((t + h_event, contact, entering))
                mode = tuple((not m) if c == contact else m for c, m in enumerate(mode))
                if contact == FLOOR and entering:
                    touchdowns += 1
            else:
                seg = Segment(mode, t, h, xq, xq1, end_kind,
                              period_fraction=(t_hard / period) if end_kind == "time" else None,
                              times=times, samples=samples)
            segments.append(seg)
            t = seg.t0 + seg.duration
            if end_kind == "time" and seg.end == "time":
                t = t_hard  # no drift of the breakpoint grid
            xq = seg.x1
            if not np.all(np.isfinite(xq)):
                raise IntegrationFailure(f"non-finite state at t = {t:.6g} s")
            if floor_entries is not None and touchdowns >= floor_entries:
                break
            if t >= horizon - 1e-12 * period:
                if floor_entries is not None:
                    raise IntegrationFailure(
                        f"only {touchdowns} of {floor_entries} floor touchdowns before "
                        f"t = {horizon:.6g} s")
                break
        return HybridTrajectory(segments, events, p)

    def _first_switch(self, guards, times, mode):
        """First contact switch on the RK grid: (contact, interval index) or None.

        ``guards`` holds δ_F, δ_H, dδ_F/dt, dδ_H/dt on the samples.
        """
        best = None
        for c in (FLOOR, HAND):
            if not self.enabled[c]:
                continue
            pen, rate = guards[c], guards[2 + c]
            if mode[c]:
                idx = np.flatnonzero(pen[1:] <= 0)
            else:
                idx = np.flatnonzero(pen[1:] > 0)
                # A graze inside one interval: the cubic Hermite interpolant of δ
                # rises above zero between two non-positive samples.
                graze = _hermite_grazes(pen, rate, times)
                if graze.size:
                    idx = np.union1d(idx, graze)
            if idx.size and (best is None or idx[0] < best[1]):
                best = (c, int(idx[0]))
        return best

    def _locate(self, probe, xq, t, h_search, p, contact, j, guards, period):
        """Duration from t to the zero of the contact's penetration in interval j.

        Safeguarded Newton on the segment duration, started from the root of
        the cubic Hermite interpolant of δ on the interval.
        """
        n = self.steps
        step = h_search / n
        lo, hi = step * j, step * (j + 1)
        y0, y1 = guards[contact, j], guards[contact, j + 1]
        d0, d1 = guards[2 + contact, j] * step, guards[2 + contact, j + 1] * step

        def pen_and_rate(hh):
            out = probe(xq, t, hh, p)
            return out[contact], out[2 + contact]

        f_lo = y0
        if np.sign(y1) == np.sign(y0) or y1 == 0.0:
            # Graze: δ crosses zero twice inside the interval; bracket the first
            # crossing below the extremum.
            s_peak = _hermite_extremum(y0, y1, d0, d1)
            hi = lo + step * s_peak
            f_hi, _ = pen_and_rate(hi)
            if np.sign(f_hi) == np.sign(f_lo) or f_hi == 0.0:
                hi = self._extremum(pen_and_rate, lo, lo + step)
                f_hi, _ = pen_and_rate(hi)
                if np.sign(f_hi) == np.sign(f_lo) or f_hi == 0.0:
                    return float(hi)  # touches without crossing: end at the touch
            s_root = _hermite_root(y0, y1, d0, d1, 0.0, s_peak)
        else:
            s_root = _hermite_root(y0, y1, d0, d1, 0.0, 1.0)
        hh = lo + step * s_root
        # Event times are resolved to a few ulps of the absolute time.
        tol = 4e-16 * (abs(t) + h_search + period)
        for _ in range(30):
            f, rate = pen_and_rate(hh)
            if f == 0.0:
                break
            if np.sign(f) == np.sign(f_lo):
                lo = hh
            else:
                hi = hh
            new = hh - f / rate if rate != 0 else 0.5 * (lo + hi)
            if not lo <= new <= hi:
                new = 0.5 * (lo + hi)
            converged = abs(new - hh) <= tol or hi - lo <= tol
            hh = new
            if converged:
                break
        # Land on the new side of the switch so the next segment starts in its mode.
        f, rate = pen_and_rate(hh)
        for _ in range(8):
            if f == 0.0 or np.sign(f) != np.sign(f_lo):
                break
            hh = hh + max(2 * abs(f / rate) if rate else 0.0, tol)
            f, rate = pen_and_rate(hh)
        return float(hh)

    @staticmethod
    def _extremum(pen_and_rate, lo, hi):
        """Time of the penetration extremum (zero rate) in [lo, hi] by bisection."""
        r_lo = pen_and_rate(lo)[1]
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            r_mid = pen_and_rate(mid)[1]
            if np.sign(r_mid) == np.sign(r_lo):
                lo, r_lo = mid, r_mid
            else:
                hi = mid
            if hi - lo <= 1e-15 * hi:
                break
        return 0.5 * (lo + hi)

    # --- sensitivities ----------------------------------------------------

    def sensitivity(self, traj: HybridTrajectory, parameters: bool = True) -> Sensitivity:
        """Exact derivatives of the end point of a trajectory (see module doc).

        Event times move with the initial state and the parameters; their
        derivatives follow from the implicit-function theorem on the guard.
        Breakpoints and the final time are fixed multiples of T.

        Parameters
        ----------
        traj : a trajectory from :meth:`integrate`.
        parameters : also differentiate with respect to p (costs about three
            times more); without it the ``dx_dp`` and ``dt_dp`` are None.
        """
        p = traj.p
        n_p = p.size if parameters else 0
        n_w = 2 + 1 + n_p  # x0, t0, p
        dx = np.zeros((2, n_w))
        dx[:, :2] = np.eye(2)
        dt = np.zeros(n_w)
        dt[2] = 1.0
        dp = np.zeros((n_p, n_w))
        dp[:, 3:] = np.eye(n_p)
        for seg in traj.segments:
            if parameters:
                xb, fx, ft, fh, fp = self._segment_jac[seg.mode](seg.x0, seg.t0, seg.duration, p)
                base = fx @ dx + np.outer(ft, dt) + fp @ dp
            else:
                xb, fx, ft, fh = self._segment_jac_state[seg.mode](seg.x0, seg.t0, seg.duration, p)
                base = fx @ dx + np.outer(ft, dt)
            if seg.end == "event":
                g, gx, gt, gp = self._guard_jac(xb, seg.t0 + seg.duration, p)
                c = seg.guard
                num = gx[c] @ base + gt[c] * dt
                if parameters:
                    num = num + gp[c] @ dp
                den = float(gx[c] @ fh + gt[c])
                dh = -num / den
            elif seg.end == "time":
                dt_end = np.zeros(n_w)
                if parameters:
                    dt_end[3 + _PERIOD_INDEX] = seg.period_fraction
                dh = dt_end - dt
            else:
                dh = np.zeros(n_w)
            dx = base + np.outer(fh, dh)
            dt = dt + dh
        if not parameters:
            return Sensitivity(dx[:, :2], dx[:, 2], None, dt[:2], float(dt[2]), None)
        return Sensitivity(dx[:, :2], dx[:, 2], dx[:, 3:], dt[:2], float(dt[2]), dt[3:])


def _hermite_grazes(pen, rate, times):
    """Intervals where the cubic Hermite interpolant of δ has an interior
    maximum above zero while both end samples are non-positive."""
    # Candidates: δ rising at the left sample and falling at the right one.
    candidate = np.flatnonzero((rate[:-1] > 0) & (rate[1:] < 0) & (pen[:-1] <= 0) & (pen[1:] <= 0))
    if not candidate.size:
        return candidate
    h = np.diff(times)
    y0, y1 = pen[:-1], pen[1:]
    d0, d1 = rate[:-1] * h, rate[1:] * h
    out = []
    for j in candidate:
        a, b, c, d = _hermite_coefficients(y0[j], y1[j], d0[j], d1[j])
        s_peak = _hermite_extremum(y0[j], y1[j], d0[j], d1[j])
        if ((a * s_peak + b) * s_peak + c) * s_peak + d > 1e-13:
            out.append(j)
    return np.array(out, dtype=int)


def _hermite_coefficients(y0, y1, d0, d1):
    """Cubic a s³ + b s² + c s + d through (0, y0), (1, y1) with slopes d0, d1."""
    return 2 * y0 - 2 * y1 + d0 + d1, -3 * y0 + 3 * y1 - 2 * d0 - d1, d0, y0


def _hermite_extremum(y0, y1, d0, d1):
    """First interior stationary point s in (0, 1) of the Hermite cubic (0.5 if none)."""
    a, b, c, _ = _hermite_coefficients(y0, y1, d0, d1)
    # Roots of 3a s² + 2b s + c.
    qa, qb, qc = 3 * a, 2 * b, c
    if qa == 0:
        roots = [-qc / qb] if qb != 0 else []
    else:
        disc = qb * qb - 4 * qa * qc
        if disc < 0:
            roots = []
        else:
            sq = disc ** 0.5
            roots = [(-qb - sq) / (2 * qa), (-qb + sq) / (2 * qa)]
    inside = [r for r in roots if 0 < r < 1]
    return min(inside) if inside else 0.5


def _hermite_root(y0, y1, d0, d1, s_lo, s_hi):
    """Root in [s_lo, s_hi] of the Hermite cubic, which changes sign there
    (safeguarded Newton; a few float operations, no polynomial solver)."""
    a, b, c, d = _hermite_coefficients(y0, y1, d0, d1)
    f_lo = ((a * s_lo + b) * s_lo + c) * s_lo + d
    s = 0.5 * (s_lo + s_hi)
    for _ in range(50):
        f = ((a * s + b) * s + c) * s + d
        if f == 0:
            return s
        if (f > 0) == (f_lo > 0):
            s_lo, f_lo = s, f
        else:
            s_hi = s
        df = (3 * a * s + 2 * b) * s + c
        new = s - f / df if df != 0 else 0.5 * (s_lo + s_hi)
        if not s_lo <= new <= s_hi:
            new = 0.5 * (s_lo + s_hi)
        if abs(new - s) < 1e-14:
            return new
        s = new
    return s
