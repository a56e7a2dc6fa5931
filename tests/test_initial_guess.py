"""The starts of the optimiser: the plain sine tuned to a task."""

from __future__ import annotations

import numpy as np

from analysis import FixedPointSolver, best_orbit
from analysis.optimal.initial_guess import sine_for_task


def test_a_sine_of_the_amplitude_grid_on_the_task_keeps_its_offset(params):
    """The task's apex is that of the sine at the first amplitude of the grid
    with an orbit: that sine comes back, at the one offset asked for. (The
    bracket from that amplitude to the next has an end exactly on the task;
    its secant search lost the sign change, failed, and dropped the offset:
    no sine at all.)"""
    z0 = 0.55
    # sine_for_task's amplitude grid at z0, whose top is 0.3 m there (below
    # z0 - 2r - c_H - 1 mm).
    assert z0 - 2 * params.ball.radius - params.robot.hand_clearance - 1e-3 > 0.3
    amplitudes = np.linspace(0.02, 0.3, 10)
    base = params.replace(**{"trajectory.shape": "sine", "trajectory.offset": z0})
    orbits = [best_orbit(FixedPointSolver(base.replace(**{"trajectory.amplitude": a})))
              for a in amplitudes[:4]]
    assert [o.is_orbit for o in orbits] == [False, False, True, True]
    sine = sine_for_task(params, orbits[2].metrics.apex_height, offsets=np.array([z0]))
    assert sine is not None
    assert sine.trajectory.offset == z0 and sine.trajectory.amplitude == amplitudes[2]
    assert sine.trajectory.shape == "sine" and sine.trajectory.period == params.trajectory.period
