"""Result records of the 1-DoF integration: steps, sensitivities, trajectories, failures.

:meth:`sim.vertical.VerticalModel.integrate` returns a :class:`HybridTrajectory`
(the events, the contact times and, on request, every step with its exact
polynomial and the derivatives of the end point), and
:meth:`~sim.vertical.VerticalModel.integrate_batch` a :class:`BatchResult`;
an integration that cannot go on raises :class:`IntegrationFailure` with the
reason.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["IntegrationFailure", "Segment", "Sensitivity", "HybridTrajectory", "BatchResult"]


class IntegrationFailure(RuntimeError):
    """The hybrid integration could not continue (with the reason)."""


@dataclass
class Segment:
    """One step of a hybrid trajectory, with its exact dense output.

    Attributes
    ----------
    mode : (floor_active, hand_active).
    t0, duration : start time and duration [s].
    x0, x1 : state (z [m], v [m/s], and with the arm's hand e [m], ė [m/s]) at
        its start and end.
    end : ``"event"`` (a contact switch), ``"time"`` (a breakpoint or the final
        time) or ``"step"`` (the step length).
    guard : index of the contact that switched (``end == "event"``).
    coefficients : z(t0 + s) = Σ c_n s^n [m] on [0, duration].
    hand_coefficients : z_H(t0 + s) [m] likewise in hand contact (the arm's hand:
        z_c + e), else None.
    summary : the step's metrics, :data:`sim.vertical.SUMMARY`.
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

    def position(self, s):
        """z [m] at times t0 + s (s in [0, duration] [s])."""
        return np.polynomial.polynomial.polyval(s, self.coefficients)

    def velocity(self, s):
        """v = dz/dt [m/s] at times t0 + s."""
        return np.polynomial.polynomial.polyval(
            s, np.polynomial.polynomial.polyder(self.coefficients))


@dataclass
class Sensitivity:
    """Derivatives of the end point of a hybrid trajectory.

    ``d x_end / d(x_start, t_start, p)`` and ``d t_end / d(...)``, where p is
    the parameter vector ordered as :data:`sim.vertical.MODEL_KEYS` (then the
    trajectory's data, for a trajectory file); the p derivatives are None
    when only state derivatives were asked for. The state x is (z, v), or
    (z, v, e, ė) with the arm's hand (n_x = 2 or 4).
    """

    dx_dx0: np.ndarray
    """(n_x, n_x) dx_end/dx_start (DP_S for the stroboscopic map)."""
    dx_dt0: np.ndarray
    """(n_x,) dx_end/dt_start."""
    dx_dp: np.ndarray | None
    """(n_x, n_p) dx_end/dp (with ``jacobian="parameters"``, else None)."""
    dt_dx0: np.ndarray
    """(n_x,) dt_end/dx_start (zero for a fixed stop time)."""
    dt_dt0: float
    """dt_end/dt_start [-] (zero for a fixed stop time)."""
    dt_dp: np.ndarray | None
    """(n_p,) dt_end/dp (with ``jacobian="parameters"``, else None)."""


@dataclass
class HybridTrajectory:
    """Result of :meth:`sim.vertical.VerticalModel.integrate`.

    Attributes
    ----------
    t_start, t_end : start and end times [s].
    x_start, x_end : start and end states (z [m], v [m/s], with the arm's hand
        also e [m], ė [m/s]).
    events : contact switches as ``(time [s], contact index, entering)``, the
        index :data:`sim.vertical.FLOOR` or :data:`sim.vertical.HAND`.
    contact_times : total time in floor and in hand contact [s].
    start_mode : the contact flags at the start.
    p : the parameter vector.
    segments : the steps with their dense output (only with ``dense=True``).
    sensitivity : derivatives of the end point (only with ``jacobian``).
    steps : the number of steps taken.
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
        """A copy of the end state (z [m], v [m/s])."""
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
    """Result of :meth:`sim.vertical.VerticalModel.integrate_batch` for n starts.

    Attributes
    ----------
    x_end : (n, n_x) end states (z [m], v [m/s], with the arm's hand e, ė).
    t_end : (n,) end times [s].
    jacobian : (n, n_x + 1, c) chained Jacobians of (x, t) (c columns as in
        :meth:`sim.vertical.StepBuilder.step_function`), or None.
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
