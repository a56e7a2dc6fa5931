"""The ideal robot: the hand is a velocity source that follows its command exactly.

At every tick's end the hand is at the pose the lateral laws commanded, with
the rates they commanded (the lateral laws' own finite differences, the
vertical rate the stroke's); in between, the closed loop joins the two ends
by a cubic per coordinate. The wrist sensor feels the ball's wrench alone.
The analysis of the 1-DoF model assumes this robot.
"""

from __future__ import annotations

import numpy as np

from sim.parameters import ParameterSet
from sim.robot.interface import HandStart, Robot, RobotMotion, RobotStart, TickSignals

__all__ = ["IdealRobot"]


class IdealRobot(Robot):
    """The hand follows the command exactly (a velocity source); no state of its own."""

    name = "ideal"
    description = "the hand follows the command exactly (a velocity source)"

    def start(self, params: ParameterSet, hand: HandStart) -> RobotStart:
        """Nothing to set up: the hand is where the run puts it.

        Parameters
        ----------
        params : the parameter set (not used).
        hand : the hand's start (not used).
        """
        return RobotStart(np.zeros(0), None, np.zeros(6))

    def advance(self, signals: TickSignals, command, command_rate, carried: dict) -> RobotMotion:
        """The hand at the command with the commanded rates.

        Parameters
        ----------
        signals : the tick's signals (not used).
        command : (6,) the commanded hand coordinates [m, rad].
        command_rate : (6,) their rates [m/s, rad/s].
        carried : not used.
        """
        return RobotMotion(command, command_rate, {}, command)
