"""Periodic vertical hand trajectories z_H(t) of the finger plane (MODEL.md Section 3).

A trajectory is symbolic (CasADi) in time and in its parameters (amplitude
A, period T, offset z0), so that return maps can be differentiated with
respect to them. Each trajectory also lists the phases where it is only
piecewise smooth; integrators stop there to keep their order.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

__all__ = ["HandTrajectory", "PaperTrajectory", "SineTrajectory", "trajectory_for"]


@dataclass(frozen=True)
class HandTrajectory:
    """Base of the periodic hand trajectories.

    Subclasses implement :meth:`height_in_phase`, the height of the finger plane
    as a function of the phase ``τ = t mod T``.
    """

    name = "base"
    #: Phase fractions τ/T in [0, 1) where a higher derivative jumps.
    breakpoints: tuple[float, ...] = ()

    def height_in_phase(self, tau, amplitude, period, offset):  # pragma: no cover - abstract
        raise NotImplementedError

    def height(self, t, amplitude, period, offset):
        """z_H(t) [m] at time ``t`` [s]; periodic with period T."""
        tau = t - period * ca.floor(t / period)
        return self.height_in_phase(tau, amplitude, period, offset)


@dataclass(frozen=True)
class PaperTrajectory(HandTrajectory):
    """The feed-forward of paper eq. 22 (reconstructed in MODEL.md, Section 3).

    ``z_H = z0 + A·sin(5π·τ/(4T))`` for ``τ ∈ [0, 4T/5]`` (slow rise to z0 + A and
    return), ``z_H = z0 − (A/4)·sin(5π·τ/T)`` for ``τ ∈ [4T/5, T]`` (short push down
    to z0 − A/4). C² and periodic; the third derivative jumps at τ = 0 and 4T/5.
    """

    name = "paper"
    breakpoints: tuple[float, ...] = (0.0, 0.8)

    def height_in_phase(self, tau, amplitude, period, offset):
        rise = offset + amplitude * ca.sin(5 * ca.pi * tau / (4 * period))
        push = offset - amplitude / 4 * ca.sin(5 * ca.pi * tau / period)
        return ca.if_else(tau <= 0.8 * period, rise, push)


@dataclass(frozen=True)
class SineTrajectory(HandTrajectory):
    """Plain sinusoid ``z_H = z0 + A·sin(2π·τ/T)`` (smooth everywhere)."""

    name = "sine"
    breakpoints: tuple[float, ...] = ()

    def height_in_phase(self, tau, amplitude, period, offset):
        return offset + amplitude * ca.sin(2 * ca.pi * tau / period)


_SHAPES = {"paper": PaperTrajectory(), "sine": SineTrajectory()}


def trajectory_for(shape: str) -> HandTrajectory:
    """The trajectory object for ``trajectory.shape``."""
    try:
        return _SHAPES[shape]
    except KeyError:
        raise ValueError(f"trajectory.shape: unknown shape {shape!r}; allowed: "
                         f"{', '.join(_SHAPES)}") from None
