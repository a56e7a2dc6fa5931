"""Frequency responses of the observer's filters: Bode plots of the PT2 on
the wrench and the PT3 on the estimate, continuous and as discretised at the
control rate (:func:`analysis.studies.observer_filters` computes them).

The figure is made by :func:`reports.canvas.new_figure`; frequencies in Hz.
"""

from __future__ import annotations

import numpy as np

from reports.canvas import AXES_TITLE, grid_kw, new_figure

__all__ = ["bode_figure"]


def bode_figure(responses):
    """Bode plots of the observer's PT2 (wrench) and PT3 (estimate), continuous
    and as discretised at the control rate (Fig. of the observer's filters).

    Parameters
    ----------
    responses : list
        The filters' frequency responses (:func:`analysis.studies.observer_filters`),
        each with ``name``, ``frequencies`` [Hz], ``continuous`` and
        ``discrete`` (complex) and ``sample_time`` [s].
    """
    fig = new_figure((7.0, 5.5), layout=None)
    axes = fig.subplots(2, 1, sharex=True, gridspec_kw=grid_kw(fig, 2, 1, margins=(
        0.8, 0.2, 0.5, 0.35), gaps=(0.0, 0.15)))
    for response, color in zip(responses, ("C0", "C1")):
        for values, ls, tag in ((response.continuous, "-", "continuous"),
                                (response.discrete, "--",
                                 f"Tustin, {1 / response.sample_time:g} Hz")):
            mag = np.abs(values)
            phase = np.unwrap(np.angle(values))
            axes[0].semilogx(response.frequencies, 20 * np.log10(mag), color=color, ls=ls,
                             label=f"{response.name} {tag}")
            axes[1].semilogx(response.frequencies, np.degrees(phase), color=color, ls=ls)
    axes[0].set_ylabel("gain [dB]")
    axes[0].set_ylim(-80, 5)
    axes[0].legend(fontsize=8)
    axes[1].set_ylabel("phase [deg]")
    axes[1].set_xlabel("frequency [Hz]")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    axes[0].set_title("observer filters", **AXES_TITLE)
    return fig
