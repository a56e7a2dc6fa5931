"""``dribble benchmark --simulate``: the wall time of each kind of tick, from
timed chunks of ticks (the benchmark itself runs in ``tests/test_full_robot.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.benchmark import tick_costs

#: Wall time of one tick of each contact mode [s]: flight, floor, fingers,
#: floor and fingers at once (which costs what a floor tick does).
COST = {0: 1e-6, 1: 5e-6, 2: 3e-6, 3: 5e-6}


def _timed(chunks):
    """(mode of every tick, stamps) of chunks timed at COST per tick."""
    mode = np.concatenate([np.asarray(c, dtype=float) for c in chunks])
    stamps, done, clock = [(0, 0.0)], 0, 0.0
    for c in chunks:
        done += len(c)
        clock += sum(COST[m] for m in c)
        stamps.append((done, clock))
    return mode, stamps


def test_floor_and_finger_ticks_are_floor_ticks_in_every_count():
    """Mode 3 (the floor and the fingers at once) is a floor tick in the tick
    count, in the class of its chunk and in the chunk's contact ticks, so the
    cost per tick of each kind comes out as it was timed."""
    chunks = [[0, 0, 0, 0], [0, 2, 2, 0], [0, 1, 3, 3], [3, 1, 0, 0], [0, 0, 0, 0], [2, 3, 0, 0]]
    mode, stamps = _timed(chunks)
    ticks, per_tick = tick_costs(mode, stamps)
    assert ticks == {"floor": 6, "fingers": 3, "flight": 15}
    assert sum(ticks.values()) == mode.size
    assert per_tick["flight"] == pytest.approx(COST[0], rel=1e-12)
    assert per_tick["floor"] == pytest.approx(COST[1], rel=1e-12)
    assert per_tick["fingers"] == pytest.approx(COST[2], rel=1e-12)
