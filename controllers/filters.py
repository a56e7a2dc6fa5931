"""Linear filters of the observer, designed and discretised with python-control.

* :func:`pt2` — the wrench low-pass of docs/model.rst, "The sensor and the force-only observer", step 1:
  ``G(s) = ω²/(s² + 2ζω·s + ω²)``.
* :func:`pt3` — the estimate filter of step 4, three equal first-order lags:
  ``G(s) = 1/(τs + 1)³`` with ``τ = 1/ω`` (a "PT3" element).

Both have unit DC gain. They are discretised at the control rate by the
bilinear (Tustin) transform with the cutoff pre-warped, so the discrete
filter has the continuous one's gain at its cutoff, and realised in the
observable canonical form of the discrete transfer function. The transform
is written out here (:func:`tustin`, a substitution of polynomials): the
simulation then starts without importing python-control, which takes a
second, a third of a short run's budget; :attr:`DiscreteFilter.continuous`
and :attr:`DiscreteFilter.discrete` are python-control systems for analysis,
and the tests hold the transform to ``control.sample_system``.
:class:`DiscreteFilter` applies one realisation to several channels at once,
with plain arithmetic, so that it also runs inside a CasADi graph.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DiscreteFilter", "pt2", "pt3", "group_delay", "filter_step", "unpack_coefficients",
           "coefficient_count", "tustin"]


@dataclass(frozen=True)
class DiscreteFilter:
    """A single-input single-output discrete filter in state space,
    ``x' = A·x + B·u``, ``y = C·x + D·u``, applied channel by channel.

    Attributes
    ----------
    name : the filter's name, ``"PT2"`` or ``"PT3"``.
    numerator, denominator : coefficients of the continuous transfer function
        in s, highest power first.
    discrete_numerator, discrete_denominator : those of its discretisation in
        z, highest power first, the denominator monic.
    dt : the sample time [s].
    a, b, c : the state-space matrices A (order × order), B (order × 1) and
        C (1 × order) of the discrete realisation (observable canonical form).
    d : D, its direct feedthrough [-] (output per input: a filter of unit DC
        gain maps a quantity to the same quantity).
    """

    name: str
    numerator: np.ndarray
    denominator: np.ndarray
    discrete_numerator: np.ndarray
    discrete_denominator: np.ndarray
    dt: float
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: float

    @property
    def order(self) -> int:
        """Order of the filter (states per channel)."""
        return self.a.shape[0]

    @property
    def continuous(self):
        """The continuous transfer function as a python-control system."""
        import control

        return control.tf(self.numerator, self.denominator)

    @property
    def discrete(self):
        """The discrete transfer function as a python-control system (``dt`` set)."""
        import control

        return control.tf(self.discrete_numerator, self.discrete_denominator, self.dt)

    def frequency_response(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """G(jω) of the continuous filter and of its discretisation at angular
        frequencies ω [rad/s] (python-control), as complex arrays.

        Parameters
        ----------
        omega : array of float
            ω, the angular frequencies [rad/s] (below the Nyquist frequency
            π/dt for a meaningful discrete response).

        Returns
        -------
        (continuous, discrete) : complex arrays, one value per frequency.
        """
        import control

        return tuple(np.squeeze(control.frequency_response(system, omega).complex)
                     for system in (self.continuous, self.discrete))

    def initial_state(self, value) -> np.ndarray:
        """Filter states (order × channels) at rest at a constant input ``value``."""
        value = np.atleast_1d(np.asarray(value, dtype=float))
        # Steady state: x = (I − A)⁻¹ B u.
        x = np.linalg.solve(np.eye(self.order) - self.a, self.b).ravel()
        return np.outer(x, value)

    def step(self, state, u):
        """One sample of every channel: ``state`` is (order × channels), ``u``
        the inputs (channels); returns (new state, outputs)."""
        return filter_step(self.a, self.b, self.c, self.d, state, u)

    def coefficients(self) -> np.ndarray:
        """The realisation as one vector: A (column-major), B, C, D."""
        return np.concatenate([self.a.ravel(order="F"), self.b.ravel(), self.c.ravel(),
                               [self.d]])


def filter_step(a, b, c, d, state, u):
    """``x' = A·x + B·u``, ``y = C·x + D·u`` for all channels at once (the
    matrices may be numbers or CasADi symbols).

    Parameters
    ----------
    a, b, c, d : A (n × n), B (n × 1), C (1 × n) and D (a number) of one
        single-input single-output realisation of order n.
    state : the filter states, (n × channels), one column per channel.
    u : the inputs, one per channel.

    Returns
    -------
    (new state (n × channels), outputs (channels × 1)), as CasADi values.
    """
    import casadi as ca

    if isinstance(state, np.ndarray):
        state = ca.DM(state)
    u = ca.reshape(u, 1, -1)
    x_next = ca.mtimes(a, state) + ca.mtimes(b, u)
    y = ca.mtimes(c, state) + d * u
    return x_next, ca.reshape(y, -1, 1)


def unpack_coefficients(vector, order: int):
    """(A, B, C, D) from :meth:`DiscreteFilter.coefficients` (numbers or symbols):
    the ``vector`` A (column-major), B, C, D of a filter of ``order`` n states,
    :func:`coefficient_count` values long."""
    import casadi as ca

    n = order
    a = ca.reshape(vector[0:n * n], n, n)
    b = vector[n * n:n * n + n]
    c = ca.reshape(vector[n * n + n:n * n + 2 * n], 1, n)
    return a, b, c, vector[n * n + 2 * n]


def coefficient_count(order: int) -> int:
    """Length of :meth:`DiscreteFilter.coefficients` for a filter of this order."""
    return order * order + 2 * order + 1


def tustin(numerator, denominator, dt: float, prewarp: float) -> tuple[np.ndarray, np.ndarray]:
    """The bilinear (Tustin) transform of a continuous transfer function with
    pre-warping: s → c·(z − 1)/(z + 1), c = ω/tan(ω·dt/2).

    Parameters
    ----------
    numerator, denominator : array_like
        Coefficients of G(s) in s, highest power first (proper: the
        numerator no longer than the denominator).
    dt : float
        The sample time [s].
    prewarp : float
        ω, the frequency where the discrete filter matches the continuous
        one exactly [rad/s].

    Returns
    -------
    (numerator, denominator) of G(z) in z, highest power first, the
    denominator monic and both of the denominator's length.
    """
    num = np.atleast_1d(np.asarray(numerator, dtype=float))
    den = np.atleast_1d(np.asarray(denominator, dtype=float))
    n = den.size - 1
    c = prewarp / np.tan(prewarp * dt / 2)
    # Σ p_k s^k over (z + 1)^n: each s^k becomes c^k (z − 1)^k (z + 1)^(n − k).
    def substitute(coefficients):
        out = np.zeros(n + 1)
        for power, value in enumerate(coefficients[::-1]):
            term = np.polymul(np.poly1d([1.0, -1.0]) ** power, np.poly1d([1.0, 1.0]) ** (n - power))
            out += value * c ** power * np.asarray(term.coeffs, dtype=float)
        return out
    num_z, den_z = substitute(num), substitute(den)
    return num_z / den_z[0], den_z / den_z[0]


def _realise(name: str, numerator, denominator, cutoff: float, dt: float) -> DiscreteFilter:
    # Tustin with pre-warping at the cutoff [rad/s].
    num, den = tustin(numerator, denominator, dt, cutoff)
    n = den.size - 1
    # Observable canonical form of y = (b0 + b1 z⁻¹ + ...)/(1 + a1 z⁻¹ + ...) u.
    d = num[0]
    a = np.zeros((n, n))
    a[:, 0] = -den[1:]
    a[:-1, 1:] = np.eye(n - 1)
    b = (num[1:] - den[1:] * d).reshape(n, 1)
    c = np.zeros((1, n))
    c[0, 0] = 1.0
    return DiscreteFilter(name, np.asarray(numerator, dtype=float),
                          np.asarray(denominator, dtype=float), num, den, float(dt), a, b, c,
                          float(d))


def pt2(cutoff_hz: float, damping: float, dt: float) -> DiscreteFilter:
    """The PT2 wrench low-pass: natural frequency ``cutoff_hz`` [Hz], damping ratio ζ.

    Parameters
    ----------
    cutoff_hz : float
        f_PT2, the natural frequency [Hz]; ω = 2π·f_PT2 is also the Tustin
        pre-warping frequency.
    damping : float
        ζ_PT2, the damping ratio [-].
    dt : float
        The sample time of the discretisation, the control period [s].
    """
    w = 2 * np.pi * cutoff_hz
    return _realise("PT2", [w * w], [1.0, 2 * damping * w, w * w], w, dt)


def pt3(cutoff_hz: float, dt: float) -> DiscreteFilter:
    """The PT3 estimate filter: three first-order lags at ``cutoff_hz`` [Hz].

    Parameters
    ----------
    cutoff_hz : float
        f_PT3, the corner frequency of each lag [Hz] (τ = 1/(2π·f_PT3)); also
        the Tustin pre-warping frequency.
    dt : float
        The sample time of the discretisation, the control period [s].
    """
    w = 2 * np.pi * cutoff_hz
    lag = np.array([1.0 / w, 1.0])
    return _realise("PT3", [1.0], np.polymul(np.polymul(lag, lag), lag), w, dt)


def group_delay(filt: DiscreteFilter) -> float:
    """Low-frequency group delay of the continuous filter [s]: −dφ/dω at ω → 0,
    which is ``Σ(den₁/den₀) − Σ(num₁/num₀)`` of its transfer function
    coefficients (2ζ/ω for the PT2, 3/ω for the PT3), for the filter ``filt``
    (a :class:`DiscreteFilter`; its ``continuous`` transfer function is used)."""
    num, den = filt.numerator, filt.denominator
    return float(den[-2] / den[-1] - (num[-2] / num[-1] if num.size > 1 else 0.0))
