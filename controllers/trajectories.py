"""Periodic vertical hand trajectories z_H(t) of the finger plane (docs/model.rst, "The 1-DoF hybrid system").

A trajectory is symbolic (CasADi) in time and in its parameters (amplitude
A, period T, offset z0), so that return maps can be differentiated with
respect to them. It is made of *pieces*, each analytic on its interval of
the phase ``τ = t mod T``; the phases where one piece hands over to the next
are the breakpoints, where integrators end their steps to keep their order.
Inside a piece the trajectory also gives its Taylor coefficients, which the
Taylor-series integration of the hand contact needs.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import casadi as ca
import numpy as np

__all__ = ["HandTrajectory", "PaperTrajectory", "SineTrajectory", "FourierTrajectory", "trajectory_for",
           "Piece"]


@dataclass(frozen=True)
class Piece:
    """One analytic piece of a trajectory on the phase interval [start, end)·T."""

    start: float
    """Start of the piece as a fraction of the period [-]."""
    end: float
    """End of the piece as a fraction of the period [-]."""
    height: Callable
    """``height(τ, A, T, z0)``: z_H [m] at phase τ [s]; any CasADi type."""


class HandTrajectory:
    """Base of the periodic hand trajectories.

    Subclasses define :attr:`pieces` (covering [0, 1) in order) and
    :meth:`max_frequency`.
    """

    name = "base"
    pieces: tuple[Piece, ...] = ()

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Phase fractions τ/T in [0, 1) where one piece hands over to the next."""
        return tuple(p.start for p in self.pieces)

    def max_frequency(self, amplitude, period, offset):
        """Highest angular frequency in the pieces [rad/s]: sets the step length
        of the integrators that sample or expand z_H. The arguments are
        numbers or CasADi symbols; a shape uses those that enter its pieces.

        Parameters
        ----------
        amplitude : A, the amplitude of the hand motion [m].
        period : T, the period of the hand motion [s].
        offset : z0, the offset (height of the finger plane) [m].
        """
        raise NotImplementedError  # pragma: no cover

    def identity(self) -> str:
        """What distinguishes this trajectory's expressions from another's (the
        name for the built-in shapes; data-defined trajectories add their data)."""
        return self.name

    # --- trajectories defined by data (coefficients) --------------------------

    #: Number of data values (e.g. Fourier coefficients) that define the shape.
    data_size = 0

    def data(self):
        """The numeric data values (a numpy vector of :attr:`data_size`)."""
        return np.zeros(0)

    def with_data(self, values) -> "HandTrajectory":
        """The same kind of trajectory with other data (symbols or numbers): a
        model built on symbolic data serves every trajectory of the kind.

        Parameters
        ----------
        values : the :attr:`data_size` data values (a sequence or a CasADi
            vector); the built-in shapes have none and return themselves.
        """
        return self

    def template_identity(self) -> str:
        """What distinguishes the expressions of a model built on symbolic data."""
        return self.identity()

    def height_in_phase(self, tau, amplitude, period, offset):
        """z_H [m] at phase τ ∈ [0, T) [s]; the arguments may be of any CasADi
        type (or floats), the piece that holds τ is chosen with ``if_else``.

        Parameters
        ----------
        tau : τ = t mod T, the phase [s], in [0, T).
        amplitude : A, the amplitude of the hand motion [m].
        period : T, the period of the hand motion [s].
        offset : z0, the offset (height of the finger plane) [m].
        """
        out = self.pieces[-1].height(tau, amplitude, period, offset)
        for piece in reversed(self.pieces[:-1]):
            out = ca.if_else(tau < piece.end * period,
                             piece.height(tau, amplitude, period, offset), out)
        return out

    def height(self, t, amplitude, period, offset):
        """z_H(t) [m] at time ``t`` [s]; periodic with period T.

        Parameters
        ----------
        t : the time [s] (t = 0 is phase 0 of the hand).
        amplitude : A, the amplitude of the hand motion [m].
        period : T, the period of the hand motion [s].
        offset : z0, the offset (height of the finger plane) [m].
        """
        tau = t - period * ca.floor(t / period)
        return self.height_in_phase(tau, amplitude, period, offset)

    def taylor(self, t0, t_select, order: int, amplitude, period, offset) -> list:
        """Taylor coefficients z_H^(n)(t0)/n!, n = 0..order, of the piece that
        holds the time ``t_select`` (an interior time of the step, so that a
        step starting exactly at a breakpoint expands the piece it enters).

        Parameters
        ----------
        t0 : the expansion time, the start of the step [s].
        t_select : a time inside the step [s]; t0 is taken in the same cycle.
        order : the highest derivative n.
        amplitude : A, the amplitude of the hand motion [m].
        period : T, the period of the hand motion [s].
        offset : z0, the offset (height of the finger plane) [m].

        Returns
        -------
        The ``order`` + 1 coefficients [m/s^n] (CasADi expressions).
        """
        cycle = ca.floor(t_select / period)
        tau_select = t_select - cycle * period
        tau0 = t0 - cycle * period
        per_piece = [self._derivatives(k, order)(tau0, amplitude, period, offset)
                     for k in range(len(self.pieces))]
        coeffs = []
        for n in range(order + 1):
            c = per_piece[-1][n]
            for k in range(len(self.pieces) - 2, -1, -1):
                c = ca.if_else(tau_select < self.pieces[k].end * period, per_piece[k][n], c)
            coeffs.append(c / math.factorial(n))
        return coeffs

    def derivatives(self, times, amplitude, period, offset, order: int = 4,
                    side: str = "before") -> np.ndarray:
        """z_H and its time derivatives d^n z_H/dt^n, n = 0..``order``, at
        numeric times, each exact from the analytic piece that holds the
        motion on one side of the time.

        At a join of two pieces (a breakpoint) the stroke may not be smooth
        (the paper's stroke: its jerk jumps at τ = 0 and 4T/5), and the
        derivatives there are one-sided: ``side="before"`` takes the piece
        that ends at the time (the motion up to it), ``"after"`` the piece
        that starts there. A time within 1e-9·T of a join counts as on it.
        Away from the joins both sides give the same values.

        Parameters
        ----------
        times : the times t [s] (any shape; t = 0 is phase 0).
        amplitude : A, the amplitude of the hand motion [m].
        period : T, the period of the hand motion [s].
        offset : z0, the offset (height of the finger plane) [m].
        order : the highest derivative n [-].
        side : ``"before"`` or ``"after"``, as above.

        Returns
        -------
        numpy.ndarray
            (order + 1, times.size): z_H [m], dz_H/dt [m/s], … [m/s^n].
        """
        if side not in ("before", "after"):
            raise ValueError(f"side: got {side!r}; allowed: 'before', 'after'")
        t = np.asarray(times, dtype=float).ravel()
        period = float(period)
        phase = t - period * np.floor(t / period)
        joins = np.array([p.start for p in self.pieces] + [1.0]) * period
        # Snap to a join within round-off of it, so that the side decides.
        nearest = np.abs(phase[:, None] - joins[None, :])
        at = np.argmin(nearest, axis=1)
        on_join = nearest[np.arange(t.size), at] < 1e-9 * period
        phase = np.where(on_join, joins[at], phase)
        if side == "before":
            # The piece ending at the phase: a phase of 0 is the end of the last one.
            phase = np.where(phase <= 0.0, period, phase)
            piece = np.searchsorted(joins[1:], phase, side="left")
        else:
            phase = np.where(phase >= period, 0.0, phase)
            piece = np.searchsorted(joins[1:], phase, side="right")
        piece = np.minimum(piece, len(self.pieces) - 1)
        out = np.empty((order + 1, t.size))
        for k in np.unique(piece):
            chosen = piece == k
            values = self._derivatives(int(k), order).map(int(chosen.sum()))(
                phase[chosen][None, :], amplitude, period, offset)
            for n, value in enumerate(values):
                out[n, chosen] = np.asarray(value, dtype=float).ravel()
        return out

    @lru_cache(maxsize=None)
    def _derivatives(self, k: int, order: int) -> ca.Function:
        """``(τ, A, T, z0) ↦ [d^n z_H/dτ^n for n = 0..order]`` of piece k."""
        tau, a, t, z0 = (ca.SX.sym(n) for n in ("tau", "A", "T", "z0"))
        expr = self.pieces[k].height(tau, a, t, z0)
        out = [expr]
        for _ in range(order):
            expr = ca.jacobian(expr, tau)
            out.append(expr)
        return ca.Function(f"{self.name}_piece{k}_taylor", [tau, a, t, z0], out)


class PaperTrajectory(HandTrajectory):
    """The feed-forward of paper eq. 22 (reconstructed in docs/model.rst, "Hand trajectories").

    ``z_H = z0 + A·sin(5π·τ/(4T))`` for ``τ ∈ [0, 4T/5]`` (slow rise to z0 + A and
    return), ``z_H = z0 − (A/4)·sin(5π·τ/T)`` for ``τ ∈ [4T/5, T]`` (short push down
    to z0 − A/4). C² and periodic; the third derivative jumps at τ = 0 and 4T/5.
    """

    name = "paper"
    pieces = (
        Piece(0.0, 0.8, lambda tau, a, t, z0: z0 + a * ca.sin(5 * ca.pi * tau / (4 * t))),
        Piece(0.8, 1.0, lambda tau, a, t, z0: z0 - a / 4 * ca.sin(5 * ca.pi * tau / t)),
    )

    def max_frequency(self, amplitude, period, offset):
        """5π/T, the angular frequency of the push-down piece [rad/s], for the
        ``period`` T [s]; the ``amplitude`` A and ``offset`` z0 do not enter."""
        return 5 * ca.pi / period


class SineTrajectory(HandTrajectory):
    """Plain sinusoid ``z_H = z0 + A·sin(2π·τ/T)`` (smooth everywhere)."""

    name = "sine"
    pieces = (Piece(0.0, 1.0, lambda tau, a, t, z0: z0 + a * ca.sin(2 * ca.pi * tau / t)),)

    def max_frequency(self, amplitude, period, offset):
        """2π/T [rad/s], for the ``period`` T [s]; the ``amplitude`` A and
        ``offset`` z0 do not enter."""
        return 2 * ca.pi / period


_SHAPES = {"paper": PaperTrajectory(), "sine": SineTrajectory()}


def trajectory_for(shape: str) -> HandTrajectory:
    """The built-in trajectory of a ``trajectory.shape`` name (``"paper"`` or
    ``"sine"``); a trajectory file's motion is
    ``read_trajectory_file(path).trajectory`` (:mod:`controllers.trajectory_file`)."""
    try:
        return _SHAPES[shape]
    except KeyError:
        raise ValueError(f"trajectory.shape: unknown built-in shape {shape!r}; allowed: "
                         f"{', '.join(_SHAPES)} (a trajectory file is read by "
                         "controllers.trajectory_file.read_trajectory_file)") from None


class FourierTrajectory(HandTrajectory):
    """A periodic hand motion as a Fourier series of K harmonics:

    ``z_H(τ) = c_0 + Σ_k (a_k·cos(kΩτ) + b_k·sin(kΩτ))``, ``Ω = 2π/T``.

    The form of the optimal trajectories (:mod:`analysis.optimal`): smooth
    and periodic by construction, with exact derivatives of every order, one
    analytic piece (no breakpoints). The coefficients may be numbers (a
    trajectory played back from a file) or CasADi symbols (the decision of an
    optimal-control problem); the amplitude and offset arguments of the base
    class do not apply.

    Parameters
    ----------
    mean : c_0 [m].
    cosines, sines : a_k, b_k for k = 1..K [m].
    """

    name = "fourier"

    def __init__(self, mean, cosines, sines):
        if len(cosines) != len(sines) or len(cosines) < 1:
            raise ValueError("cosines and sines: give the same number K >= 1 of coefficients")
        self.mean = mean
        self.cosines = list(cosines)
        self.sines = list(sines)
        self.pieces = (Piece(0.0, 1.0, self._height),)

    @property
    def harmonics(self) -> int:
        """K, the number of harmonics."""
        return len(self.cosines)

    @property
    def data_size(self) -> int:
        """Number of coefficients, 2K + 1 (c_0, a_k, b_k)."""
        return 2 * self.harmonics + 1

    def data(self):
        """The coefficients ``[c_0, a_1..a_K, b_1..b_K]`` [m] (numpy)."""
        return np.array([self.mean, *self.cosines, *self.sines], dtype=float)

    def with_data(self, values) -> "FourierTrajectory":
        """The series of K harmonics with other coefficients ``[c_0, a_k, b_k]``.

        Parameters
        ----------
        values : the 2K + 1 coefficients [c_0, a_1..a_K, b_1..b_K] [m], numbers,
            CasADi symbols or a CasADi vector.

        Raises
        ------
        ValueError
            When ``values`` does not hold 2K + 1 coefficients.
        """
        k = self.harmonics
        if hasattr(values, "nnz"):  # a CasADi vector
            values = ca.vertsplit(values)
        values = list(values)
        if len(values) != 2 * k + 1:
            raise ValueError(f"a Fourier trajectory of {k} harmonics takes {2 * k + 1} values, "
                             f"got {len(values)}")
        return FourierTrajectory(values[0], values[1:k + 1], values[k + 1:])

    def template_identity(self) -> str:
        """``fourier-K<harmonics>``: one model serves every series of K harmonics."""
        return f"fourier-K{self.harmonics}"

    def series(self, tau, period, derivative: int = 0, math_module=ca):
        """z_H (``derivative`` 0), dz_H/dt (1) or d²z_H/dt² (2) at phases τ [s].

        The one definition of the series: with ``math_module=casadi`` (the
        default) for symbols, with ``math_module=numpy`` for arrays of phases.

        Parameters
        ----------
        tau : τ, the phase (or any time: the series is periodic) [s].
        period : T, the period [s].
        derivative : 0, 1 or 2, the order of the time derivative.
        math_module : the module that provides ``pi``, ``cos`` and ``sin``.
        """
        if derivative not in (0, 1, 2):
            raise ValueError(f"derivative: got {derivative!r}; allowed: 0, 1, 2")
        omega = 2 * math_module.pi / period
        out = self.mean if derivative == 0 else 0.0
        for k, (a, b) in enumerate(zip(self.cosines, self.sines), start=1):
            w = k * omega
            c, s = math_module.cos(w * tau), math_module.sin(w * tau)
            if derivative == 0:
                out = out + (a * c + b * s)
            elif derivative == 1:
                out = out + w * (-a * s + b * c)
            else:
                out = out + -w * w * (a * c + b * s)
        return out

    def motion(self, tau, period) -> tuple:
        """(z_H [m], dz_H/dt [m/s], d²z_H/dt² [m/s²]) at a phase τ [s] (CasADi),
        for ``tau`` τ and ``period`` T [s]."""
        return tuple(self.series(tau, period, n) for n in range(3))

    def _height(self, tau, amplitude, period, offset):
        return self.series(tau, period)

    def max_frequency(self, amplitude, period, offset):
        """KΩ = 2πK/T, the highest harmonic's frequency [rad/s], for the
        ``period`` T [s]; the ``amplitude`` and ``offset`` of the base class do
        not apply."""
        return 2 * ca.pi * self.harmonics / period

    def taylor(self, t0, t_select, order: int, amplitude, period, offset) -> list:
        """Taylor coefficients at t0 in closed form: the n-th derivative of
        cos(wτ) is w^n·cos(wτ + nπ/2), so each harmonic costs one cosine and one
        sine, whatever the order (the coefficients may be symbols).

        Parameters
        ----------
        t0 : the expansion time [s].
        t_select : not used: the series is one piece.
        order : the highest derivative n.
        amplitude, offset : not used (base-class arguments).
        period : T [s].

        Returns
        -------
        The ``order`` + 1 coefficients z_H^(n)(t0)/n! [m/s^n].
        """
        omega = 2 * ca.pi / period
        coeffs = [self.mean] + [0] * order
        for k, (a, b) in enumerate(zip(self.cosines, self.sines), start=1):
            w = k * omega
            c, s = ca.cos(w * t0), ca.sin(w * t0)
            # (cos, sin) of wτ + nπ/2 cycle through (c, s), (−s, c), (−c, −s), (s, −c).
            cycle = ((c, s), (-s, c), (-c, -s), (s, -c))
            power = 1.0
            for n in range(order + 1):
                cn, sn = cycle[n % 4]
                coeffs[n] = coeffs[n] + power * (a * cn + b * sn) / math.factorial(n)
                power = power * w
        return coeffs

    def identity(self) -> str:
        """``fourier-`` and a digest of the coefficients."""
        values = [self.mean, *self.cosines, *self.sines]
        return "fourier-" + hashlib.sha256(repr([float(c) for c in values]).encode()).hexdigest()[:16]

    def evaluate(self, tau, period: float, derivative: int = 0) -> np.ndarray:
        """z_H and its time derivatives of the numeric series at phases τ [s]
        (numpy): ``derivative`` 0, 1 or 2 for height [m], velocity [m/s],
        acceleration [m/s²].

        Parameters
        ----------
        tau : τ, the phases [s] (a number or an array; any time works).
        period : T, the period [s].
        derivative : 0, 1 or 2.

        Returns
        -------
        An array of the shape of ``tau``.
        """
        tau = np.asarray(tau, dtype=float)
        return np.broadcast_to(self.series(tau, period, derivative, np), tau.shape).copy()

    def shifted(self, shift: float, period: float) -> "FourierTrajectory":
        """The numeric series with its time origin moved to ``shift`` [s]: the new
        series at t is the old one at ``t + shift``, each harmonic k rotated by
        k·Ω·shift, Ω = 2π/T for the ``period`` T [s]."""
        k = np.arange(1, self.harmonics + 1)
        angle = 2 * np.pi * k * shift / period
        a, b = np.asarray(self.cosines, dtype=float), np.asarray(self.sines, dtype=float)
        return FourierTrajectory(float(self.mean), (a * np.cos(angle) + b * np.sin(angle)).tolist(),
                                 (b * np.cos(angle) - a * np.sin(angle)).tolist())

    @classmethod
    def fit(cls, height: Callable, period: float, harmonics: int,
            samples: int = 4096) -> "FourierTrajectory":
        """Least-squares series of K harmonics of a periodic function
        ``height(t)`` [m] of period T [s], on ``samples`` uniform times."""
        t = period * np.arange(samples) / samples
        w = 2 * np.pi / period
        columns = [np.ones_like(t)] + [np.cos(k * w * t) for k in range(1, harmonics + 1)] + \
            [np.sin(k * w * t) for k in range(1, harmonics + 1)]
        coeffs = np.linalg.lstsq(np.column_stack(columns), height(t), rcond=None)[0]
        return cls(float(coeffs[0]), coeffs[1:harmonics + 1].tolist(),
                   coeffs[harmonics + 1:].tolist())
