"""Truncated Taylor series of CasADi expressions, and Taylor-series integration.

The contact modes of the models are polynomial vector fields driven by the
hand motion, so their solutions are analytic within a contact and a Taylor
series of high order integrates them with few, long steps. The coefficients
are built *symbolically*: a :class:`Series` is a lazy node whose n-th
coefficient is an SX expression computed on demand and cached, so that the
vector field can be written once, with ordinary arithmetic, and evaluated
either on SX scalars (forces, guards) or on series (integration). Products
are Cauchy products, which makes the cost of order N grow like N² (Jorba and
Zou, "A software package for the numerical integration of ODEs by means of
high-order Taylor methods", Exp. Math. 14, 2005).

Inside one step the solution is the polynomial itself, so the state, the
guards and their derivatives are available at any time of the step: events
are located on that polynomial, and the dense output is exact to the step's
accuracy.
"""

from __future__ import annotations

from typing import Callable, Sequence

import casadi as ca

__all__ = ["Series", "constant", "known", "taylor_coefficients", "horner", "horner_derivative",
           "coefficients_of"]


class Series:
    """A truncated power series in the step variable s, built lazily.

    Subclasses define :meth:`_compute`; :meth:`coeff` caches the result.
    Arithmetic with numbers or SX scalars treats them as constant series.
    """

    __slots__ = ("_cache",)

    def __init__(self):
        self._cache: list = []

    def coeff(self, n: int):
        """The n-th Taylor coefficient (an SX expression or a float)."""
        while len(self._cache) <= n:
            self._cache.append(self._compute(len(self._cache)))
        return self._cache[n]

    def _compute(self, n: int):  # pragma: no cover - abstract
        raise NotImplementedError

    # --- arithmetic ---------------------------------------------------------

    def __add__(self, other):
        return _Sum(self, _lift(other), 1.0)

    def __radd__(self, other):
        return _Sum(_lift(other), self, 1.0)

    def __sub__(self, other):
        return _Sum(self, _lift(other), -1.0)

    def __rsub__(self, other):
        return _Sum(_lift(other), self, -1.0)

    def __neg__(self):
        return _Scaled(self, -1.0)

    def __mul__(self, other):
        other = _lift(other)
        if isinstance(other, _Constant):
            return _Scaled(self, other.value)
        if isinstance(self, _Constant):
            return _Scaled(other, self.value)
        return _Product(self, other)

    __rmul__ = __mul__

    def __truediv__(self, other):
        if isinstance(other, Series):
            raise TypeError("division by a series is not needed by the models and not supported")
        return _Scaled(self, 1.0 / other)


def _lift(x) -> Series:
    return x if isinstance(x, Series) else _Constant(x)


class _Constant(Series):
    __slots__ = ("value",)

    def __init__(self, value):
        super().__init__()
        self.value = value

    def _compute(self, n):
        return self.value if n == 0 else 0.0


class _Known(Series):
    """A series with given coefficients (zero beyond them)."""

    __slots__ = ("values",)

    def __init__(self, values):
        super().__init__()
        self.values = list(values)

    def _compute(self, n):
        return self.values[n] if n < len(self.values) else 0.0


class _State(Series):
    """A state whose coefficients are appended by the integration recurrence."""

    __slots__ = ()

    def __init__(self, initial):
        super().__init__()
        self._cache.append(initial)

    def _compute(self, n):
        raise RuntimeError(f"state coefficient {n} requested before it was computed "
                           "(the vector field must not depend on future coefficients)")


class _Sum(Series):
    __slots__ = ("a", "b", "sign")

    def __init__(self, a, b, sign):
        super().__init__()
        self.a, self.b, self.sign = a, b, sign

    def _compute(self, n):
        a, b = self.a.coeff(n), self.b.coeff(n)
        if _is_zero(b):
            return a
        if _is_zero(a):
            return b if self.sign > 0 else -b
        return a + b if self.sign > 0 else a - b


class _Scaled(Series):
    __slots__ = ("a", "factor")

    def __init__(self, a, factor):
        super().__init__()
        self.a, self.factor = a, factor

    def _compute(self, n):
        a = self.a.coeff(n)
        return 0.0 if _is_zero(a) else self.factor * a


class _Product(Series):
    __slots__ = ("a", "b")

    def __init__(self, a, b):
        super().__init__()
        self.a, self.b = a, b

    def _compute(self, n):
        total = 0.0
        for i in range(n + 1):
            x, y = self.a.coeff(i), self.b.coeff(n - i)
            if _is_zero(x) or _is_zero(y):
                continue
            total = x * y if _is_zero(total) else total + x * y
        return total


def _is_zero(x) -> bool:
    if isinstance(x, (int, float)):
        return x == 0
    return isinstance(x, ca.SX) and x.is_zero()


def constant(value) -> Series:
    """A constant series (value at order 0, zeros after)."""
    return _Constant(value)


def known(values: Sequence) -> Series:
    """A series with the given coefficients, e.g. those of the hand motion z_H.

    Parameters
    ----------
    values : sequence of float or casadi.SX
        Coefficients of orders 0, 1, ...; the series is zero beyond them.
    """
    return _Known(values)


def taylor_coefficients(field: Callable[..., Sequence[Series]], initial: Sequence,
                        order: int, inputs: Sequence[Series] = ()) -> list[list]:
    """Taylor coefficients of the solution of ``x' = field(x, *inputs)``.

    Parameters
    ----------
    field : the vector field, written with ordinary arithmetic on its
        arguments (it receives :class:`Series` and must return one per state).
    initial : x(t0), one SX scalar per state.
    order : N; coefficients 0..N of every state are returned.
    inputs : known series of time-dependent inputs (expanded at t0 in the
        same step variable).

    Returns
    -------
    list of lists: ``coeffs[i][n]`` is x_i^(n)(t0)/n!.
    """
    states = [_State(x) for x in initial]
    rhs = field(*states, *inputs)
    for n in range(order):
        for state, f in zip(states, rhs):
            # x_{n+1} = f_n / (n + 1): the coefficient recurrence of x' = f(x).
            state._cache.append(f.coeff(n) / (n + 1))
    return [list(s._cache) for s in states]


def coefficients_of(series: Series, order: int) -> list:
    """Coefficients 0..order of a series (e.g. a guard built from the states)."""
    return [series.coeff(n) for n in range(order + 1)]


def horner(coeffs: Sequence, s):
    """Value of Σ c_n s^n (SX or float), by Horner's scheme.

    Parameters
    ----------
    coeffs : sequence of float or casadi.SX
        c_0, ..., c_N in increasing powers (at least one).
    s : float or casadi.SX
        Where to evaluate.
    """
    out = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        out = out * s + c
    return out


def horner_derivative(coeffs: Sequence, s):
    """Value of d/ds Σ c_n s^n, by Horner's scheme.

    Parameters
    ----------
    coeffs : sequence of float or casadi.SX
        c_0, ..., c_N in increasing powers (at least one).
    s : float or casadi.SX
        Where to evaluate.
    """
    n = len(coeffs) - 1
    if n == 0:
        return 0.0 * s
    out = n * coeffs[n]
    for k in range(n - 1, 0, -1):
        out = out * s + k * coeffs[k]
    return out
