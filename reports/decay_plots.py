"""The decay of a perturbation of the fixed point on the 6-DoF layer against
the 1-DoF analysis (:class:`analysis.validation.DecayComparison`): the
validation's figure.

The figure is made by :func:`reports.canvas.new_figure`; heights in mm,
speeds in mm/s, periods k of the strobe times kT.
"""

from __future__ import annotations

from reports.canvas import grid_kw, new_figure

__all__ = ["decay_figure"]


def decay_figure(decay):
    """A vertical perturbation of the fixed point, per period: the 6-DoF run,
    the 1-DoF map's iterates and the linear prediction M^k·δ.

    Left and middle: z − z* [mm] and v − v* [mm/s] at the strobe times kT;
    right: the 6-DoF deviation's amplitude along the slowest eigenvector of
    M, normalised, against ρ^k and the fitted rate^k (log scale).

    Parameters
    ----------
    decay : DecayComparison
        The deviations per period (:class:`analysis.validation.DecayComparison`).
    """
    k = decay.periods
    fig = new_figure((12.0, 3.6), layout=None)
    axes = fig.subplots(1, 3, gridspec_kw=grid_kw(fig, 1, 3, margins=(0.8, 0.2, 0.55, 0.5),
                                                  gaps=(0.8, 0.0)))
    for i, (name, unit, scale) in enumerate((("z − z*", "mm", 1e3), ("v − v*", "mm/s", 1e3))):
        ax = axes[i]
        ax.plot(k, decay.simulated[:, i] * scale, "o", ms=6, mfc="none", label="6-DoF simulation")
        ax.plot(k, decay.iterated[:, i] * scale, "x", ms=6, label="1-DoF return map")
        ax.plot(k, decay.linear[:, i] * scale, "-", lw=0.8, color="0.4", label="M^k·δ")
        ax.set_xlabel("period k [-]")
        ax.set_ylabel(f"{name} at kT [{unit}]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    amp = decay.modal_amplitude
    ax = axes[2]
    ax.semilogy(k, amp / amp[0], "o", mfc="none", label="6-DoF, slowest modal amplitude")
    ax.semilogy(k, decay.spectral_radius ** k, "-", color="k",
                label=f"ρ^k, ρ = {decay.spectral_radius:.4f}")
    ax.semilogy(k, decay.fitted_rate ** k, "--", color="C3",
                label=f"fitted (slowest mode) {decay.fitted_rate:.4f}")
    ax.set_xlabel("period k [-]")
    ax.set_ylabel("normalised amplitude [-]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.suptitle("vertical perturbation: 6-DoF decay against the 1-DoF multipliers")
    return fig
