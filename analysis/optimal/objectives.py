"""The objectives of :data:`~analysis.optimal.problem.OBJECTIVES` in the
nonlinear program: the hand's work, the peaks through epigraphs, and the
spectral radius through an epigraph of the Jury conditions; and the small
regularisation that makes each optimum unique.
"""

from __future__ import annotations

import casadi as ca

__all__ = ["OBJECTIVE_SCALES", "spectral_radius_bound", "objective_cost", "regularised"]

#: Typical size of each objective (the paper's values at the default point,
#: in J, W, N and -): the scale of the regularisation.
OBJECTIVE_SCALES = {"energy": 0.7, "peak-power": 44.0, "peak-force": 38.0, "stability": 0.64}


def spectral_radius_bound(opti: ca.Opti, objective: str, stability_margin: float):
    """The radius ρ the cycle's multipliers must lie within (the Jury
    conditions, :func:`analysis.optimal.constraints.jury_conditions`).

    Parameters
    ----------
    opti : casadi.Opti
        The NLP.
    objective : str
        The problem's objective: for ``stability``, ρ is the epigraph variable
        ρ̄ (the objective), in [10⁻³, 1 − margin].
    stability_margin : float
        The least distance of ρ from 1 [-].

    Returns
    -------
    (rho, epigraph)
        ρ (1 − margin, a millionth inside, or the variable ρ̄) and the
        epigraph variable or None.
    """
    # A millionth inside: IPOPT meets constraints only to its tolerance.
    rho_max = (1 - stability_margin) * (1 - 1e-6)
    if objective != "stability":
        return rho_max, None
    rho = opti.variable()
    opti.subject_to(opti.bounded(1e-3, rho, rho_max))
    return rho, rho


def objective_cost(opti: ca.Opti, objective: str, work, powers, forces, rho):
    """The objective's value as an expression of the decisions.

    Parameters
    ----------
    opti : casadi.Opti
        The NLP (a peak objective adds its epigraph variable and constraints).
    objective : str
        One of :data:`~analysis.optimal.problem.OBJECTIVES`.
    work : casadi.MX
        The hand's work per cycle W_H [J] (``energy``).
    powers : casadi.MX
        The hand power at the samples [W] (``peak-power``: max |F_H·dz_H/dt|).
    forces : casadi.MX
        The hand force at the samples [N] (``peak-force``: max |F_H|).
    rho : casadi symbol
        The epigraph ρ̄ of :func:`spectral_radius_bound` (``stability``).

    Returns
    -------
    (cost, epigraph)
        The cost and the peak's epigraph variable (None for ``energy`` and
        ``stability``, whose epigraph is ρ̄).
    """
    if objective == "energy":
        return work, None
    if objective == "peak-power":
        epigraph = opti.variable()
        opti.subject_to(opti.bounded(-epigraph, powers, epigraph))
        return epigraph, epigraph
    if objective == "peak-force":
        epigraph = opti.variable()
        opti.subject_to(forces <= epigraph)
        return epigraph, epigraph
    return rho, None


def regularised(cost, objective: str, accelerations, disc, limits):
    """The cost with a small penalty on the hand's mean square acceleration.

    The task leaves directions along which no objective changes (the
    energy, for one, depends on the touchdown speed alone): the penalty makes
    the optimum unique and smooth without moving the objective beyond its
    solver tolerance.

    Parameters
    ----------
    cost : casadi.MX
        The objective (:func:`objective_cost`).
    objective : str
        Its name (its :data:`OBJECTIVE_SCALES` entry scales the penalty).
    accelerations : casadi.MX
        The hand acceleration at the limit samples [m/s²].
    disc : Discretisation
        The sample count and the weight
        (:attr:`~analysis.optimal.transcription.Discretisation.regularisation`).
    limits : HandLimits
        The acceleration limit, the penalty's unit.
    """
    effort = ca.sumsqr(accelerations) / (disc.limit_samples * limits.acceleration ** 2)
    return cost + disc.regularisation * OBJECTIVE_SCALES[objective] * effort
