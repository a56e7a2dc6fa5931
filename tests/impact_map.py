"""An independent rigid-impact dribbling map (docs/model.rst, "The 1-DoF hybrid system", rigid limit).

Written for the tests, without the toolkit's model: parabolic flights, a
floor impact with the Hunt-Crossley restitution e(v) of the gravity-free
contact (which depends only on (D/K)·v, so it stays fixed when K and D are
scaled together), and an elastic impact on the moving massless-spring hand,
whose rigid limit reverses the relative velocity: v⁺ = 2·ż_H − v⁻.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq


class ImpactDribbler:
    def __init__(self, params):
        self.g = params.gravity
        self.r = params.ball.radius
        self.alpha = params.floor.damping / params.floor.stiffness
        tr = params.trajectory
        assert tr.shape == "paper"
        self.a, self.T, self.z0 = tr.amplitude, tr.period, tr.offset

    def hand(self, t):
        tau = t % self.T
        a, T, z0 = self.a, self.T, self.z0
        if tau <= 0.8 * T:
            w = 5 * math.pi / (4 * T)
            return z0 + a * math.sin(w * tau), a * w * math.cos(w * tau)
        w = 5 * math.pi / T
        return z0 - a / 4 * math.sin(w * tau), -a / 4 * w * math.cos(w * tau)

    @lru_cache(maxsize=4096)
    def restitution(self, speed):
        """e(v) from u'' = −u (1 + α v u'), u(0) = 0, u'(0) = 1 (normalised δ)."""
        k = self.alpha * speed

        def rhs(s, y):
            return [y[1], -y[0] * (1 + k * y[1])]

        def out(s, y):
            return y[0]
        out.terminal, out.direction = True, -1
        sol = solve_ivp(rhs, (0, 20), [0.0, 1.0], method="DOP853", rtol=1e-12, atol=1e-14,
                        events=out, first_step=1e-6)
        return -sol.y_events[0][0][1]

    def strobe(self, x0, t_end=None):
        t_end = self.T if t_end is None else t_end
        t, (z, v) = 0.0, (float(x0[0]), float(x0[1]))
        while True:
            # Next floor impact: z + v s − g s²/2 = r, the root after s = 0.
            disc = v * v + 2 * self.g * (z - self.r)
            s_floor = (v + math.sqrt(max(disc, 0.0))) / self.g
            if s_floor < 1e-12:
                s_floor = math.inf
            # Next hand impact: first sign change of the gap on a fine scan.
            gap = lambda s: self.hand(t + s)[0] - (z + v * s - 0.5 * self.g * s * s + self.r)  # noqa
            s_hand = math.inf
            horizon = min(s_floor, t_end - t)
            grid = np.linspace(1e-10, horizon, max(3, int(horizon / 2e-4)))
            values = [gap(s) for s in grid]
            for i in range(len(grid) - 1):
                if values[i] > 0 >= values[i + 1]:
                    s_hand = brentq(gap, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-15)
                    break
            s = min(s_floor, s_hand)
            if t + s >= t_end:
                s = t_end - t
                return np.array([z + v * s - 0.5 * self.g * s * s, v - self.g * s])
            z, v, t = z + v * s - 0.5 * self.g * s * s, v - self.g * s, t + s
            if s == s_floor:
                z, v = self.r, self.restitution(-v) * (-v)
            else:
                v = 2 * self.hand(t)[1] - v

    def fixed_point(self, guess):
        from scipy.optimize import fsolve
        x, info, ok, msg = fsolve(lambda x: self.strobe(x) - x, guess, xtol=1e-13, full_output=True)
        assert ok == 1, msg
        eps = 1e-7
        jac = np.column_stack([(self.strobe(x + e) - self.strobe(x - e)) / (2 * eps)
                               for e in (np.array([eps, 0]), np.array([0, eps]))])
        mult = np.linalg.eigvals(jac)
        return x, mult[np.argsort(-np.abs(mult))]
