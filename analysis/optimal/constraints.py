"""The constraints of the nonlinear program beyond the orbit's own
(:mod:`analysis.optimal.shooting`): the hand's limits, a stable cycle, the
robust problem's corner orbits and deceleration window, and the co-designed
fingers' box and strength (the problem: :mod:`analysis.optimal.problem`).

* the **hand limits** (workspace, speed, and for the ideal robot the
  acceleration proxy; the arm's own are :mod:`analysis.optimal.arm_limits`) at
  :attr:`~analysis.optimal.transcription.Discretisation.limit_samples`
  phases of the period, slightly tightened so that they hold between the
  samples (the optimum is checked afterwards on a 20 times finer grid);
* **stability** by the Jury conditions of M/ρ for a 2×2 monodromy matrix M:
  ``|det M| ≤ ρ²`` and ``ρ·|tr M| ≤ ρ² + det M``; for the arm's hand's 4×4
  matrix by the Schur-Cohn conditions (the bilinear map and Routh-Hurwitz);
* the **corners** of :class:`~analysis.optimal.problem.RobustSettings`: an
  orbit per corner model under the same hand, each stable within ρ̄_c and
  near the task apex, and the hand decelerating around the contact;
* **co-design**: the fingers (thickness h, contact distance l) as logarithmic
  decisions relative to the given ones, inside their box, with the bending
  stress and the deflection bounded.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from analysis.optimal.problem import HandLimits, OptimalControlProblem
from analysis.optimal.shooting import Cycle, CycleDecisions, CycleFunctions, periodic_cycle
from sim.vertical.steps import MODEL_KEYS

__all__ = ["hand_limits", "jury_conditions", "characteristic_coefficients",
           "bilinear_coefficients", "hurwitz_conditions", "corner_cycles", "CodesignDecisions",
           "codesign_box", "codesign_constraints"]

_INDEX = {k: i for i, k in enumerate(MODEL_KEYS)}


def hand_limits(opti: ca.Opti, limits: HandLimits, disc, hand: ca.Function, c, period: float):
    """The hand's workspace, speed and acceleration at the sampled phases.

    Parameters
    ----------
    opti : casadi.Opti
        The NLP.
    limits : HandLimits
        The robot's limits.
    disc : Discretisation
        The samples and their tightening.
    hand : casadi.Function
        The hand's motion (:func:`~analysis.optimal.shooting.hand_motion_function`).
    c : casadi symbol
        The hand series' coefficients.
    period : float
        The task's period T [s].

    Returns
    -------
    casadi.MX
        The hand acceleration at the samples [m/s²] (for the regularisation).
    """
    phases = period * np.arange(disc.limit_samples) / disc.limit_samples
    hz, hv, ha = hand.map(disc.limit_samples)(ca.DM(phases).T, c, period)
    tight = 1 - disc.limit_tightening
    opti.subject_to(opti.bounded(limits.height_min / tight, hz.T, limits.height_max * tight))
    opti.subject_to(opti.bounded(-limits.speed * tight, hv.T, limits.speed * tight))
    if limits.acceleration_imposed:
        opti.subject_to(opti.bounded(-limits.acceleration * tight, ha.T,
                                     limits.acceleration * tight))
    return ha


def jury_conditions(opti: ca.Opti, monodromy, rho) -> None:
    """Every multiplier of the monodromy matrix inside the circle of radius ρ.

    For a 2×2 matrix, the Jury conditions of M/ρ: ``|det M| ≤ ρ²`` and
    ``ρ·|tr M| ≤ ρ² + det M``. For a larger one (the arm's hand: 4×4), the
    Schur-Cohn conditions through the bilinear map λ = (1 + w)/(1 − w): the
    characteristic polynomial q of M/ρ (its coefficients from the traces of
    the powers, Newton's identities) becomes Q(w) = (1 − w)ⁿ·q(λ), whose roots
    lie in the left half-plane exactly when those of q lie in the unit disc,
    and Q is tested by Routh-Hurwitz (:func:`hurwitz_conditions`).

    Parameters
    ----------
    opti : casadi.Opti
        The NLP.
    monodromy : casadi.MX
        The matrix M (n×n, n = 2 or 4).
    rho : float or casadi symbol
        The radius ρ [-] (a bound, or the epigraph of the ``stability`` objective).
    """
    n = monodromy.shape[0]
    if n == 2:
        det = monodromy[0, 0] * monodromy[1, 1] - monodromy[0, 1] * monodromy[1, 0]
        tr = monodromy[0, 0] + monodromy[1, 1]
        opti.subject_to(opti.bounded(-rho ** 2, det, rho ** 2))
        opti.subject_to(rho * tr <= rho ** 2 + det)
        opti.subject_to(-rho * tr <= rho ** 2 + det)
        return
    for condition in hurwitz_conditions(bilinear_coefficients(
            characteristic_coefficients(monodromy / rho))):
        opti.subject_to(condition >= 0)


def characteristic_coefficients(matrix) -> list:
    """a_0 … a_n of det(λI − A) = Σ a_k λ^k (a_n = 1), by Newton's identities
    on the traces of the powers of A (CasADi expressions or numbers).

    Parameters
    ----------
    matrix : n×n CasADi matrix A.
    """
    n = matrix.shape[0]
    traces, power = [], ca.MX.eye(n) if isinstance(matrix, ca.MX) else ca.DM.eye(n)
    for _ in range(n):
        power = ca.mtimes(power, matrix)
        traces.append(ca.trace(power))
    sums = [1]  # elementary symmetric functions e_k of the eigenvalues
    for k in range(1, n + 1):
        sums.append(sum((-1) ** (i - 1) * sums[k - i] * traces[i - 1]
                        for i in range(1, k + 1)) / k)
    return [(-1) ** (n - k) * sums[n - k] for k in range(n + 1)]


def bilinear_coefficients(coefficients: list) -> list:
    """B_0 … B_n of Q(w) = (1 − w)ⁿ·q((1 + w)/(1 − w)) for q = Σ a_k λ^k.

    Parameters
    ----------
    coefficients : a_0 … a_n.
    """
    n = len(coefficients) - 1
    out = [0] * (n + 1)
    for k, a in enumerate(coefficients):
        term = np.polynomial.polynomial.polymul(
            np.polynomial.polynomial.polypow([1, 1], k),
            np.polynomial.polynomial.polypow([1, -1], n - k))
        for j, b in enumerate(term):
            if b:
                out[j] = out[j] + float(b) * a
    return out


def hurwitz_conditions(coefficients: list) -> list:
    """Expressions that are all positive exactly when Σ B_j w^j (degree 4, or
    2) has every root in the open left half-plane: its coefficients, and for
    degree 4 also B_3·B_2·B_1 − B_4·B_1² − B_3²·B_0 (Routh-Hurwitz).

    Parameters
    ----------
    coefficients : B_0 … B_n, n = 2 or 4.
    """
    n = len(coefficients) - 1
    if n == 2:
        return list(coefficients)
    if n != 4:
        raise ValueError(f"the Hurwitz conditions are written for degree 2 or 4, not {n}")
    b0, b1, b2, b3, b4 = coefficients
    return [b0, b1, b2, b3, b4, b3 * b2 * b1 - b4 * b1 ** 2 - b3 ** 2 * b0]


def corner_cycles(opti: ca.Opti, problem: OptimalControlProblem, disc,
                  functions: CycleFunctions, c, d, p, apex) -> list[tuple]:
    """The robust variant (:class:`~analysis.optimal.problem.RobustSettings`):
    an orbit per parameter corner under the same hand, each stable within
    ρ̄_c and near the task apex, and the hand decelerating around the
    contact.

    Parameters
    ----------
    opti : casadi.Opti
        The NLP.
    problem : OptimalControlProblem
        The problem (its ``robust`` settings and task).
    disc : Discretisation
        Step counts and samples.
    functions : CycleFunctions
        The step and hand functions of the NLP.
    c : casadi symbol
        The hand series' coefficients.
    d : casadi symbol
        The nominal orbit's phase durations [s] (the window follows its contact).
    p : casadi symbol
        The nominal model parameters; a corner scales them.
    apex : casadi symbol
        The task apex [m].

    Returns
    -------
    list of (changes, CycleDecisions, Cycle)
        Per corner: its (key, factor) changes, decisions and orbit.
    """
    settings = problem.robust
    period = problem.task.period
    corners = []
    for changes in settings.corners:
        factors = np.ones(p.numel())
        for key, factor in changes:
            factors[_INDEX[key]] = factor
        decisions = CycleDecisions.variables(opti, disc, offset=True, states=functions.states)
        cycle = periodic_cycle(opti, problem, disc, functions, c, p * ca.DM(factors), decisions,
                               None)
        opti.subject_to(opti.bounded(-period / 4, decisions.offset, period / 4))
        jury_conditions(opti, cycle.monodromy, settings.corner_spectral_radius * (1 - 1e-6))
        if settings.corner_apex_tolerance is not None:
            opti.subject_to(opti.bounded(apex - settings.corner_apex_tolerance,
                                         cycle.apex_state[0],
                                         apex + settings.corner_apex_tolerance))
        corners.append((changes, decisions, cycle))
    # The hand decelerates over the window around the nominal contact,
    # which runs from the hand entry (d0 + d1 + d2) to the exit (T).
    entry = d[0] + d[1] + d[2]
    w = settings.contact_window
    span = period - entry + 2 * w
    for j in range(settings.window_samples):
        t = entry - w + span * j / (settings.window_samples - 1)
        opti.subject_to(functions.hand(t, c, period)[2] <= 0)
    return corners


class CodesignDecisions:
    """The co-designed fingers as decisions: the logarithms of the thickness h
    and the contact distance l relative to the given fingers (well scaled,
    K_H ∝ h³/l³ spans decades, and positive whatever the iterate), and the
    model parameters with them in place.

    Parameters
    ----------
    opti : casadi.Opti
        The NLP (the two variables are created in it).
    problem : OptimalControlProblem
        The problem; its parameters give the reference fingers.
    p : casadi symbol
        The model parameters (:data:`~sim.vertical.steps.MODEL_KEYS`).
    """

    def __init__(self, opti: ca.Opti, problem: OptimalControlProblem, p):
        hand = problem.params.hand
        #: The two decisions (log h/h₀, log l/l₀).
        self.variables = opti.variable(2)
        #: The given fingers (h₀, l₀) [m].
        self.reference = np.array([hand.finger_thickness, hand.contact_distance])
        thickness = self.reference[0] * ca.exp(self.variables[0])
        distance = self.reference[1] * ca.exp(self.variables[1])
        parts = ca.vertsplit(p)
        parts[_INDEX["hand.finger_thickness"]] = thickness
        parts[_INDEX["hand.contact_distance"]] = distance
        #: The model parameters with the co-designed fingers.
        self.parameters = ca.vertcat(*parts)
        #: (h, l) [m] as expressions of the decisions.
        self.values = ca.vertcat(thickness, distance)

    def fingers(self, solution) -> np.ndarray:
        """(h, l) [m] of decision values.

        Parameters
        ----------
        solution : array of float
            The values of :attr:`variables` at a solution.
        """
        return self.reference * np.exp(np.asarray(solution).ravel())


def codesign_box(problem: OptimalControlProblem) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds of (thickness, contact distance) [m]; the contact
    stays on the finger, :attr:`CodesignBounds.tip_margin` from its tip.

    Parameters
    ----------
    problem : OptimalControlProblem
        Its co-design bounds and finger length.
    """
    b = problem.bounds
    reach = min(b.contact_distance[1], problem.params.hand.finger_length - b.tip_margin)
    return (np.array([b.thickness[0], b.contact_distance[0]]),
            np.array([b.thickness[1], reach]))


def codesign_constraints(opti: ca.Opti, problem: OptimalControlProblem,
                         codesign: CodesignDecisions, forces, k_hand) -> None:
    """The fingers inside their box, the bending stress at the clamp below the
    allowed stress, σ = 6·F·l/(n_f·b·h²), and the deflection small.

    Parameters
    ----------
    opti : casadi.Opti
        The NLP.
    problem : OptimalControlProblem
        Its co-design bounds and hand.
    codesign : CodesignDecisions
        The finger decisions.
    forces : casadi.MX
        The hand force at the samples of the hand contact [N].
    k_hand : casadi.MX
        The hand stiffness K_H with the co-designed fingers [N/m].
    """
    bounds = problem.bounds
    ref = codesign.reference
    lo, hi = codesign_box(problem)
    # A millionth inside the box: IPOPT meets bounds to its tolerance only,
    # and the fingers written to the file must lie within the parameters'.
    inset = 1e-6
    lo_h, hi_h = np.log(np.array([lo[0], hi[0]]) / ref[0]) + [inset, -inset]
    lo_l, hi_l = np.log(np.array([lo[1], hi[1]]) / ref[1]) + [inset, -inset]
    opti.subject_to(opti.bounded(lo_h, codesign.variables[0], hi_h))
    opti.subject_to(opti.bounded(lo_l, codesign.variables[1], hi_l))
    h_f, l_c = codesign.values[0], codesign.values[1]
    hp = problem.params.hand
    # (as ratios: the constraints stay of order one, see Transcription.IPOPT_OPTIONS).
    stress = 6 * forces * l_c / (hp.fingers * hp.finger_width * h_f ** 2)
    opti.subject_to(stress / bounds.allowed_stress <= 1)
    opti.subject_to(forces / (k_hand * bounds.deflection_ratio * l_c) <= 1)
