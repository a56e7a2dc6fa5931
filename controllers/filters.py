"""Linear filters of the observer, designed and discretised with python-control.

* :func:`pt2` — the wrench low-pass of MODEL.md Section 7, step 1:
  ``G(s) = ω²/(s² + 2ζω·s + ω²)``.
* :func:`pt3` — the estimate filter of step 4, three equal first-order lags:
  ``G(s) = 1/(τs + 1)³`` with ``τ = 1/ω`` (a "PT3" element).

Both have unit DC gain. They are discretised at the control rate by the
bilinear (Tustin) transform with the cutoff pre-warped, so the discrete
filter has the continuous one's gain at its cutoff, and realised in the
observable canonical form of the discrete transfer function.
:class:`DiscreteFilter` applies one realisation to several channels at once,
with plain arithmetic, so that it also runs inside a CasADi graph.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

__all__ = ["DiscreteFilter", "pt2", "pt3", "group_delay", "filter_step", "unpack_coefficients",
           "coefficient_count"]


@dataclass(frozen=True)
class DiscreteFilter:
    """A single-input single-output discrete filter in state space,
    ``x' = A·x + B·u``, ``y = C·x + D·u``, applied channel by channel.

    Attributes
    ----------
    name : the filter's name, ``"PT2"`` or ``"PT3"``.
    continuous : the continuous transfer function (python-control).
    discrete : its discretisation (python-control, ``dt`` set).
    a, b, c : the state-space matrices A (order × order), B (order × 1) and
        C (1 × order) of the discrete realisation (observable canonical form).
    d : D, its direct feedthrough [-] (output per input: a filter of unit DC
        gain maps a quantity to the same quantity).
    """

    name: str
    continuous: control.TransferFunction
    discrete: control.TransferFunction
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: float

    @property
    def order(self) -> int:
        """Order of the filter (states per channel)."""
        return self.a.shape[0]

    @property
    def dt(self) -> float:
        """Sample time of the discrete filter [s]."""
        return float(self.discrete.dt)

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


def _realise(name: str, continuous: control.TransferFunction, cutoff: float,
             dt: float) -> DiscreteFilter:
    # Tustin with pre-warping at the cutoff [rad/s].
    discrete = control.sample_system(continuous, dt, method="tustin", prewarp_frequency=cutoff)
    num = np.atleast_1d(np.squeeze(discrete.num[0][0]))
    den = np.atleast_1d(np.squeeze(discrete.den[0][0]))
    num, den = num / den[0], den / den[0]
    n = den.size - 1
    num = np.concatenate([np.zeros(n + 1 - num.size), num])
    # Observable canonical form of y = (b0 + b1 z⁻¹ + ...)/(1 + a1 z⁻¹ + ...) u.
    d = num[0]
    a = np.zeros((n, n))
    a[:, 0] = -den[1:]
    a[:-1, 1:] = np.eye(n - 1)
    b = (num[1:] - den[1:] * d).reshape(n, 1)
    c = np.zeros((1, n))
    c[0, 0] = 1.0
    return DiscreteFilter(name, continuous, discrete, a, b, c, float(d))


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
    continuous = control.tf([w * w], [1.0, 2 * damping * w, w * w])
    return _realise("PT2", continuous, w, dt)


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
    lag = control.tf([1.0], [1.0 / w, 1.0])
    return _realise("PT3", lag * lag * lag, w, dt)


def group_delay(filt: DiscreteFilter) -> float:
    """Low-frequency group delay of the continuous filter [s]: −dφ/dω at ω → 0,
    which is ``Σ(den₁/den₀) − Σ(num₁/num₀)`` of its transfer function
    coefficients (2ζ/ω for the PT2, 3/ω for the PT3), for the filter ``filt``
    (a :class:`DiscreteFilter`; its ``continuous`` transfer function is used)."""
    num = np.atleast_1d(np.squeeze(filt.continuous.num[0][0]))
    den = np.atleast_1d(np.squeeze(filt.continuous.den[0][0]))
    return float(den[-2] / den[-1] - (num[-2] / num[-1] if num.size > 1 else 0.0))
