"""The commanded hand motion's derivatives: exact from the trajectory's own
representation, one-sided at the joins of the paper's stroke, and what the
arm's feed-forward makes of them at those joins."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.trajectories import FourierTrajectory, PaperTrajectory, SineTrajectory
from sim.parameters import default_parameters
from sim.scenarios import loop_inputs, stroke_samples

A, T, Z0 = 0.1, 0.4, 0.5


def _paper(t, side):
    """z_H and its first four derivatives of paper eq. 22 in closed form, the
    piece chosen by hand: the rise [0, 4T/5], the push-down [4T/5, T]."""
    tau = t % T
    rise = tau < 0.8 * T if side == "after" else (0 < tau <= 0.8 * T)
    if side == "before" and tau == 0:
        tau = T
    if rise:
        w, a, shift = 5 * math.pi / (4 * T), A, 0.0
    else:
        w, a, shift = 5 * math.pi / T, -A / 4, 0.0
    phase = w * tau + shift
    return np.array([Z0 + a * math.sin(phase), a * w * math.cos(phase),
                     -a * w ** 2 * math.sin(phase), -a * w ** 3 * math.cos(phase),
                     a * w ** 4 * math.sin(phase)])


@pytest.mark.parametrize("side", ["before", "after"])
def test_the_paper_strokes_derivatives_are_exact_at_and_beside_its_joins(side):
    """At τ = 0 and 4T/5 (where the jerk jumps) each side is its own piece's;
    a microsecond away both sides agree with the closed form; up to the snap,
    to round-off."""
    trajectory = PaperTrajectory()
    joins = [0.0, 0.8 * T, T, 1.8 * T]
    times = joins + [j + d for j in joins for d in (-1e-6, 1e-6) if j + d >= 0] + [0.123, 0.777]
    got = trajectory.derivatives(np.array(times), A, T, Z0, 4, side)
    for k, t in enumerate(times):
        expected = _paper(t, side)
        scale = np.array([1, 1e1, 1e2, 1e4, 1e5])  # the size of each derivative
        assert np.all(np.abs(got[:, k] - expected) < 1e-9 * scale), (t, got[:, k], expected)
    # The jerk jumps at the joins: the two sides differ there, by the closed forms'.
    before = trajectory.derivatives(np.array([0.8 * T]), A, T, Z0, 4, "before")[:, 0]
    after = trajectory.derivatives(np.array([0.8 * T]), A, T, Z0, 4, "after")[:, 0]
    assert np.allclose(before[0:3], after[0:3], atol=1e-9)  # C²: height, rate, acceleration
    assert abs(before[3] - after[3]) > 1e3  # 94.6 against 1514 m/s³


def test_derivatives_agree_with_finite_differences_of_the_one_below():
    """Away from the joins each derivative is the central difference of the
    one below it (sine, paper, and a Fourier series as a trajectory file holds)."""
    fourier = FourierTrajectory(0.5, [0.02, -0.01, 0.004], [0.08, 0.01, -0.002])
    t = np.array([0.05, 0.11, 0.2, 0.29, 0.37])
    h = 1e-6
    for trajectory in (SineTrajectory(), PaperTrajectory(), fourier):
        d = trajectory.derivatives(t, A, T, Z0, 4)
        up = trajectory.derivatives(t + h, A, T, Z0, 4)
        down = trajectory.derivatives(t - h, A, T, Z0, 4)
        for n in range(4):
            fd = (up[n] - down[n]) / (2 * h)
            assert np.allclose(d[n + 1], fd, rtol=1e-5, atol=1e-6 * np.abs(d[n + 1]).max()), \
                (trajectory.name, n)


def test_a_fourier_series_has_the_closed_form_derivatives():
    fourier = FourierTrajectory(0.5, [0.02], [0.08])
    t = np.linspace(0, T, 7)
    w = 2 * math.pi / T
    d = fourier.derivatives(t, 0.0, T, 0.0, 4)
    z = 0.02 * np.cos(w * t) + 0.08 * np.sin(w * t)
    dz = w * (-0.02 * np.sin(w * t) + 0.08 * np.cos(w * t))
    assert np.allclose(d[0], 0.5 + z) and np.allclose(d[1], dz)
    assert np.allclose(d[2], -w ** 2 * z) and np.allclose(d[3], -w ** 2 * dz)
    assert np.allclose(d[4], w ** 4 * z)


def test_a_bad_side_is_refused():
    with pytest.raises(ValueError, match="side"):
        SineTrajectory().derivatives([0.0], A, T, Z0, 2, side="left")


def test_the_loop_inputs_carry_the_exact_stroke_of_each_tick():
    """The input rows of a run hold the stroke of the tick's own piece at its
    end: at the join ticks of the paper's stroke the left-hand jerk, and the
    snap stays at its true size (1.2e5 m/s⁴, not the 1.4e7 of differences
    across the join)."""
    params = default_parameters()
    inputs = loop_inputs(params, "regulation", duration=1.0)
    period = params.trajectory.period
    exact = stroke_samples(params, inputs.times[1:], side="before")
    assert np.array_equal(inputs.stroke[:, 1:], exact)
    snap = np.abs(inputs.stroke[4]).max()
    tr = params.trajectory
    assert snap <= tr.amplitude / 4 * (5 * math.pi / period) ** 4 * (1 + 1e-9)
    join = int(round(0.8 * period * params.sensor.rate))
    assert inputs.times[join] == pytest.approx(0.8 * period)
    rise_jerk = -tr.amplitude * (5 * math.pi / (4 * period)) ** 3 * math.cos(math.pi)
    assert inputs.stroke[3, join] == pytest.approx(rise_jerk, rel=1e-9)
