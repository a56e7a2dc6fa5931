"""The same 1-DoF model solved the way a user without this toolkit would.

A plain scipy implementation, written independently of :mod:`sim`: one
right-hand side with the contact laws inlined, ``solve_ivp`` with terminal
events at every contact switch (restarted after each), the stroboscopic map
iterated from a generic start until it settles, and a central
finite-difference Jacobian. It serves as the benchmark baseline and as an
independent cross-check of the toolkit's orbit and multipliers.

:meth:`ScipyDribbler.strobe_jacobian` gives the Jacobian a second,
independent way: the variational equations integrated along the flow. Both
contact forces vanish on their switching surfaces, so the vector field is
continuous there, the saltation matrix is the identity and the state-transition
matrix only switches its right-hand side at the events.

:func:`brute_force_orbits` finds the attracting orbits the brute-force way:
many starts settled by iterating the stroboscopic map, each settled start
polished by Newton's method with the variational Jacobian.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from sim import ParameterSet

__all__ = ["BaselineResult", "ScipyDribbler", "brute_force_orbits", "touchdown_starts"]


@dataclass
class BaselineResult:
    """Fixed point found by settling, with finite-difference multipliers."""

    state: np.ndarray
    """The last strobe state (z, v) [m, m/s]: the fixed point of P_S when ``settled``."""
    multipliers: np.ndarray
    """Eigenvalues of the central finite-difference Jacobian of P_S at ``state``
    (step 1e-6), largest modulus first [-]."""
    iterations: int
    """Iterations of the stroboscopic map performed."""
    settled: bool
    """Whether two successive iterates agreed to the tolerance."""


class ScipyDribbler:
    """Direct scipy model of docs/model.rst, "The 1-DoF hybrid system" (no CasADi).

    Parameters
    ----------
    params : ParameterSet
        The parameter set: ball, floor, hand (K_H from the cantilever formula at
        the contact distance) and the hand trajectory (``paper``, ``sine`` or
        ``file``).
    rtol : float
        Relative tolerance of DOP853 [-].
    atol : float
        Absolute tolerance of DOP853 [m, m/s].
    max_step_fraction : float
        Largest step as a fraction of the hand period T [-]: on a flight's
        parabola DOP853's steps would otherwise grow past a short hand contact.
    """

    def __init__(self, params: ParameterSet, rtol: float = 1e-11, atol: float = 1e-13,
                 max_step_fraction: float = 0.01):
        self.g = params.gravity
        self.m = params.ball.mass
        self.r = params.ball.radius
        self.kf = params.floor.stiffness
        self.df = params.floor.damping
        h = params.hand
        self.kh = h.fingers * 3 * h.youngs_modulus * (h.finger_width * h.finger_thickness**3 / 12) \
            / h.contact_distance**3
        tr = params.trajectory
        self.shape, self.a, self.period, self.z0 = tr.shape, tr.amplitude, tr.period, tr.offset
        self._fourier = None
        if tr.shape == "file":
            # The file's Fourier series, summed here term by term (numpy).
            loaded = tr.loaded_file().trajectory
            self._fourier = (loaded.mean, np.array(loaded.cosines), np.array(loaded.sines),
                             np.arange(1, loaded.harmonics + 1))
        self.rtol, self.atol = rtol, atol
        # A flight is a parabola, on which DOP853's error estimate vanishes and its
        # steps grow to the whole interval: a hand contact that starts and ends
        # inside one step would go unseen by the event detection. Steps of T/100
        # see every contact longer than that.
        self.max_step = max_step_fraction * self.period

    def hand_height(self, t: float) -> float:
        """Finger-plane height z_H(t) [m] at time t [s] (docs/model.rst, "The 1-DoF hybrid system", or
        the file's Fourier series)."""
        tau = t % self.period
        a, T, z0 = self.a, self.period, self.z0
        if self._fourier is not None:
            mean, cos, sin, k = self._fourier
            w = 2 * math.pi * k * tau / T
            return float(mean + np.dot(cos, np.cos(w)) + np.dot(sin, np.sin(w)))
        if self.shape == "sine":
            return z0 + a * math.sin(2 * math.pi * tau / T)
        if tau <= 0.8 * T:
            return z0 + a * math.sin(5 * math.pi * tau / (4 * T))
        return z0 - a / 4 * math.sin(5 * math.pi * tau / T)

    def _rhs(self, t, x, floor_on, hand_on):
        z, v = x
        f = -self.m * self.g
        if floor_on:
            d = self.r - z
            f += max(0.0, self.kf * d - self.df * d * v)
        if hand_on:
            f -= self.kh * (z + self.r - self.hand_height(t))
        return [v, f / self.m]

    def _switched(self, rhs, y, t: float, t1: float) -> np.ndarray:
        """Integrate ``rhs(t, y, floor_on, hand_on)`` from t to t1 (y[0] is the
        height), restarting DOP853 at every contact switch."""
        def floor_event(t, y, *_):
            return self.r - y[0]

        def hand_event(t, y, *_):
            return y[0] + self.r - self.hand_height(t)

        floor_event.terminal = hand_event.terminal = True
        y = np.asarray(y, dtype=float)
        floor_on = floor_event(t, y) > 0
        hand_on = hand_event(t, y) > 0
        while t < t1:
            sol = solve_ivp(rhs, (t, t1), y, method="DOP853", rtol=self.rtol, atol=self.atol,
                            events=(floor_event, hand_event), args=(floor_on, hand_on),
                            max_step=self.max_step)
            t, y = sol.t[-1], sol.y[:, -1]
            if sol.status == 1:
                if sol.t_events[0].size:
                    floor_on = not floor_on
                if sol.t_events[1].size:
                    hand_on = not hand_on
                # Step past the located root so the same event does not fire again.
                t_next = min(t + 1e-12, t1)
                y = np.asarray(rhs(t, y, floor_on, hand_on)) * (t_next - t) + y
                t = t_next
            elif sol.status < 0:
                raise RuntimeError(sol.message)
        return y

    def flow(self, x0, t0: float, t1: float) -> np.ndarray:
        """State at t1 from x0 at t0, restarting the integrator at every switch."""
        return self._switched(self._rhs, x0, t0, t1)

    def strobe(self, x0) -> np.ndarray:
        """P_S: the state (z, v) [m, m/s] at t = T from x0 = (z, v) at t = 0."""
        return self.flow(x0, 0.0, self.period)

    def _jacobian_rhs(self, t, y, floor_on, hand_on):
        z, v = y[:2]
        phi = y[2:].reshape(2, 2)
        dforce_dz = dforce_dv = 0.0
        if floor_on:
            d = self.r - z
            if self.kf * d - self.df * d * v > 0:
                dforce_dz += -self.kf + self.df * v
                dforce_dv += -self.df * d
        if hand_on:
            dforce_dz -= self.kh
        a = np.array([[0.0, 1.0], [dforce_dz / self.m, dforce_dv / self.m]])
        return np.concatenate([self._rhs(t, y[:2], floor_on, hand_on), (a @ phi).ravel()])

    def strobe_jacobian(self, x0, periods: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """State after ``periods``·T from x0 = (z, v) [m, m/s] at t = 0, and its
        Jacobian with respect to x0 from the variational equations."""
        y0 = np.concatenate([np.asarray(x0, dtype=float), np.eye(2).ravel()])
        y = self._switched(self._jacobian_rhs, y0, 0.0, periods * self.period)
        return y[:2], y[2:].reshape(2, 2)

    def settle(self, x0, tol: float = 1e-10, max_iterations: int = 400) -> BaselineResult:
        """Iterate the stroboscopic map until successive states agree to ``tol``,
        then take the central finite-difference Jacobian.

        Parameters
        ----------
        x0 : array_like, shape (2,)
            The start (z, v) [m, m/s] at t = 0.
        tol : float
            Largest change of either coordinate between iterates [m, m/s].
        max_iterations : int
            Map iterations at most [-]; the Jacobian is taken at the last
            iterate whether or not it settled.
        """
        x = np.asarray(x0, dtype=float)
        settled = False
        for n in range(1, max_iterations + 1):
            x_new = self.strobe(x)
            if np.max(np.abs(x_new - x)) < tol:
                x, settled = x_new, True
                break
            x = x_new
        eps = 1e-6
        jac = np.zeros((2, 2))
        for j in range(2):
            e = np.zeros(2)
            e[j] = eps
            jac[:, j] = (self.strobe(x + e) - self.strobe(x - e)) / (2 * eps)
        mult = np.linalg.eigvals(jac)
        return BaselineResult(x, mult[np.argsort(-np.abs(mult))], n, settled)


def touchdown_starts(params: ParameterSet, phases: int, speeds) -> list[tuple[float, np.ndarray]]:
    """(start time, state) of touchdowns at ``phases`` phases and the given speeds.

    The phases jT/phases cover [0, T) of the hand period of ``params``; the state
    is (r, −s) [m, m/s] for each speed s [m/s] of ``speeds``.
    """
    r = params.ball.radius
    period = params.trajectory.period
    return [(period * i / phases, np.array([r, -s])) for i in range(phases) for s in speeds]


def brute_force_orbits(params: ParameterSet, period_multiple: int, starts,
                       max_periods: int = 150, settle: float = 1e-6) -> list[dict]:
    """Distinct attracting period-k orbits reached from the starts.

    Each start is settled by iterating ``P_S^k``, abandoned when its energy
    ``v²/2 + g·(z − r)`` at a strobe time falls below what it takes to reach the
    hand's lowest point, polished by up to 6 Newton steps with the variational
    Jacobian, and kept when its residual is below 1e-9.

    Parameters
    ----------
    params : ParameterSet
        The parameter point (a :class:`ScipyDribbler` with rtol 1e-11, atol 1e-13).
    period_multiple : int
        k >= 1, the orbit's period in hand periods [-].
    starts : iterable of (float, numpy.ndarray)
        (start time [s], state (z, v) [m, m/s]) pairs, e.g. :func:`touchdown_starts`;
        the state is first carried to the next multiple of T with the baseline's flow.
    max_periods : int
        Iterations of ``P_S^k`` allowed for settling [-].
    settle : float
        Settled when successive iterates agree to this [m, m/s].

    Returns
    -------
    list of {"state": strobe state, "multipliers": eigenvalues of DP^k, "starts": n}.
    """
    base = ScipyDribbler(params, rtol=1e-11, atol=1e-13)
    k, period = period_multiple, base.period
    r, g = params.ball.radius, params.gravity
    # A ball with less energy than it takes to reach the hand never gains any.
    dead = g * (params.trajectory.lowest_height - 2 * r)
    found: list[dict] = []
    for t0, x0 in starts:
        t_next = period * math.ceil(t0 / period + 1e-12)
        x = base.flow(x0, t0, t_next)
        settled = False
        for _ in range(max_periods):
            x_new = base.flow(x, 0.0, k * period)
            energy = 0.5 * x_new[1] ** 2 + g * (x_new[0] - r)
            if energy < dead:
                break
            if np.max(np.abs(x_new - x)) < settle:
                x, settled = x_new, True
                break
            x = x_new
        if not settled:
            continue
        for _ in range(6):  # Newton with the variational Jacobian
            image, jac = base.strobe_jacobian(x, k)
            step = np.linalg.solve(jac - np.eye(2), image - x)
            x = x - step
            if np.max(np.abs(step)) < 1e-13:
                break
        image, jac = base.strobe_jacobian(x, k)
        if np.max(np.abs(image - x)) > 1e-9:
            continue
        known = next((o for o in found if _same_cycle(base, o["state"], x, k)), None)
        if known is None:
            found.append({"state": x, "multipliers": np.linalg.eigvals(jac), "starts": 1})
        else:
            known["starts"] += 1
    return found


def _same_cycle(base: ScipyDribbler, a, b, k: int) -> bool:
    """Whether strobe state b lies on the period-k cycle through a."""
    point = np.asarray(a)
    for _ in range(k):
        if np.max(np.abs(point - b)) < 1e-7:
            return True
        point = base.flow(point, 0.0, base.period)
    return False
