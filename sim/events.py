"""Event detection and location as CasADi expressions.

The integration steps of :mod:`sim.vertical` locate contact switches inside
the CasADi functions themselves, so that one call advances a whole step,
event included, and the same expression graph serves the virtual machine,
compiled code and automatic differentiation. Every data-dependent choice is
an ``if_else`` or a mask:

* :func:`first_crossing` finds the first sampled sign change of a guard;
* :func:`past_extremum` moves the lower end of a bracket past an extremum
  of the guard, so that a contact entered a moment ago is not "located" at
  its own entry point;
* :func:`locate_root` runs a bisection-safeguarded Newton iteration in the
  bracket and finishes with one plain Newton step, whose derivative is the
  implicit-function-theorem derivative of the event time (exact derivatives
  through events, however the iterate was reached).
"""

from __future__ import annotations

from typing import Callable, Sequence

import casadi as ca

__all__ = ["first_crossing", "past_extremum", "locate_root", "hermite_graze", "maximum_on",
           "gauss_legendre"]


def first_crossing(times: Sequence, values: Sequence, crossed: Sequence,
                   highs: Sequence | None = None):
    """The first sampled interval in which a guard switches.

    Parameters
    ----------
    times : sample times s_0 < s_1 < ... < s_n (SX).
    values : the guard at the samples.
    crossed : for j = 1..n, an SX truth value: the switch happened in
        (s_{j-1}, s_j] (length n).
    highs : optional upper bracket ends per interval (default s_j), e.g. the
        peak of a graze inside the interval.

    Returns
    -------
    (found, lo, hi, value_lo, value_hi): whether any interval switched and
    that interval's ends and guard values (meaningless when not found).
    """
    none_yet = 1
    lo = hi = v_lo = v_hi = 0
    for j, c in enumerate(crossed, start=1):
        first = none_yet * c
        lo += first * times[j - 1]
        hi += first * (times[j] if highs is None else highs[j - 1])
        v_lo += first * values[j - 1]
        v_hi += first * values[j]
        none_yet = none_yet * (1 - c)
    return 1 - none_yet, lo, hi, v_lo, v_hi


def past_extremum(slope: Callable, curvature: Callable, lo, hi, rising_to_positive: bool,
                  iterations: int):
    """Lower end of a bracket moved past an extremum of the guard.

    A guard that switches from ≤ 0 to > 0 in [lo, hi] (``rising_to_positive``)
    may first fall (slope < 0 at lo): then the switch lies after its minimum.
    Symmetrically for a switch from > 0 to ≤ 0 with a rising start. The
    extremum is the zero of the slope, found by safeguarded Newton; without
    such a start, lo is returned unchanged.

    Parameters
    ----------
    slope : callable
        s ↦ dg/ds, the guard's derivative.
    curvature : callable
        s ↦ d²g/ds², the derivative of ``slope`` (Newton's method on the slope).
    lo, hi : casadi.SX
        The bracket [lo, hi] of the switch, in the guard's time variable.
    rising_to_positive : bool
        True for a switch from g ≤ 0 to g > 0, False for the reverse.
    iterations : int
        Safeguarded Newton iterations on the slope.

    Returns
    -------
    casadi.SX
        The new lower end: the extremum where the guard starts the wrong way,
        else ``lo``.
    """
    s_lo = slope(lo)
    wrong_way = s_lo < 0 if rising_to_positive else s_lo > 0
    s = _safeguarded_newton(slope, curvature, lo, hi, s_lo, 0.5 * (lo + hi), iterations,
                            closed=False)
    return ca.if_else(wrong_way, s, lo)


def _safeguarded_newton(f: Callable, df: Callable, a, b, fa, s, iterations: int, closed: bool):
    """Newton from s on f in the bracket [a, b] (f(a) = fa), shrinking the
    bracket at every iterate and bisecting where a step would leave it
    (``closed``: a step onto an end is kept)."""
    for _ in range(iterations):
        fs = f(s)
        same = ca.sign(fs) == ca.sign(fa)
        a, fa = ca.if_else(same, s, a), ca.if_else(same, fs, fa)
        b = ca.if_else(same, b, s)
        newton = s - fs / df(s)
        inside = (newton >= a) * (newton <= b) if closed else (newton > a) * (newton < b)
        s = ca.if_else(inside, newton, 0.5 * (a + b))
    return s


def locate_root(f: Callable, df: Callable, lo, hi, f_lo, f_hi, iterations: int):
    """Root of f in [lo, hi], where f(lo) and f(hi) have opposite signs (or f(lo) = 0).

    Starts from the secant point, keeps a bracket, takes Newton steps that stay
    inside it and bisects otherwise; a final plain Newton step makes the
    derivative of the result with respect to any input the implicit-function
    derivative ``−(∂f/∂·)/f'``.

    Parameters
    ----------
    f : callable
        s ↦ f(s), the guard (CasADi expressions in, out).
    df : callable
        s ↦ f'(s), its derivative.
    lo, hi : casadi.SX
        The bracket.
    f_lo, f_hi : casadi.SX
        f(lo) and f(hi), already evaluated; they give the secant start.
    iterations : int
        Safeguarded Newton iterations before the final plain Newton step.

    Returns
    -------
    casadi.SX
        The root (the final Newton step is not clipped to [lo, hi]).
    """
    denom = f_lo - f_hi
    s = ca.if_else(denom != 0, lo + (hi - lo) * f_lo / denom, 0.5 * (lo + hi))
    s = ca.fmin(ca.fmax(s, lo), hi)
    s = _safeguarded_newton(f, df, lo, hi, f_lo, s, iterations, closed=True)
    return s - f(s) / df(s)


def hermite_graze(y0, y1, d0, d1):
    """Whether the cubic Hermite interpolant through (0, y0), (1, y1) with slopes
    d0, d1 (per unit interval) rises above 0 between two non-positive ends, and
    where its interior maximum lies.

    Returns (grazes, s_peak) with s_peak ∈ (0, 1) as a fraction of the interval.
    """
    a = 2 * y0 - 2 * y1 + d0 + d1
    b = -3 * y0 + 3 * y1 - 2 * d0 - d1
    c = d0
    # Stationary points of a s³ + b s² + c s + y0: 3a s² + 2b s + c = 0; with
    # d0 > 0 > d1 the first one is the maximum.
    qa, qb = 3 * a, 2 * b
    disc = ca.fmax(qb * qb - 4 * qa * c, 0)
    # Numerically stable root of the quadratic nearest to the rising start.
    q = -0.5 * (qb + ca.sign(qb + (qb == 0)) * ca.sqrt(disc))
    r1 = ca.if_else(qa != 0, q / ca.if_else(qa != 0, qa, 1), -c / ca.if_else(qb != 0, qb, 1))
    r2 = ca.if_else(q != 0, c / ca.if_else(q != 0, q, 1), r1)
    inside1 = (r1 > 0) * (r1 < 1)
    inside2 = (r2 > 0) * (r2 < 1)
    s_peak = ca.if_else(inside1 * inside2, ca.fmin(r1, r2),
                        ca.if_else(inside1, r1, ca.if_else(inside2, r2, 0.5)))
    peak = ((a * s_peak + b) * s_peak + c) * s_peak + y0
    grazes = (y0 <= 0) * (y1 <= 0) * (d0 > 0) * (d1 < 0) * (peak > 0)
    return grazes, s_peak


def maximum_on(value: Callable, slope: Callable, curvature: Callable, length, samples: int,
               iterations: int, absolute: bool = False):
    """Maximum of a smooth function (of its modulus with ``absolute``) over
    [0, length]: the best of ``samples + 1`` equally spaced samples, refined by
    Newton's method on its slope (a local extremum is where the slope
    vanishes; the refinement is kept only if it improves on the samples).

    Parameters
    ----------
    value : callable
        x ↦ f(x), the function.
    slope : callable
        x ↦ f'(x).
    curvature : callable
        x ↦ f''(x); where it is zero the Newton iterate stays put.
    length : float or casadi.SX
        Right end of the interval [0, length].
    samples : int
        Number of sampling intervals.
    iterations : int
        Newton iterations from the best sample, each clipped to [0, length].
    absolute : bool, optional
        Maximise |f| instead of f.
    """
    pick = (lambda x: ca.fabs(x)) if absolute else (lambda x: x)
    best_x, best = 0, pick(value(0))
    for j in range(1, samples + 1):
        x = length * j / samples
        val = pick(value(x))
        better = val > best
        best_x, best = ca.if_else(better, x, best_x), ca.if_else(better, val, best)
    x = best_x
    for _ in range(iterations):
        c = curvature(x)
        newton = x - slope(x) / ca.if_else(c != 0, c, 1)
        x = ca.fmin(ca.fmax(ca.if_else(c != 0, newton, x), 0), length)
    return ca.fmax(best, pick(value(x)))


def gauss_legendre(points: int):
    """Nodes on [0, 1] and weights of the Gauss-Legendre rule with ``points``
    nodes (exact for polynomials of degree 2·points − 1)."""
    import numpy as np

    nodes, weights = np.polynomial.legendre.leggauss(points)
    return 0.5 * (nodes + 1), 0.5 * weights
