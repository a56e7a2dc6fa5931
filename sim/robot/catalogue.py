"""The shipped robots by name: what a ``--robot`` value may be.

``ideal`` (:class:`sim.robot.ideal.IdealRobot`) and ``lwr``
(:class:`sim.robot.lwr_robot.LwrRobot`); :func:`robot_named` is the one
check of a name, for the command line and the library alike. A new robot
is a new :class:`~sim.robot.interface.Robot` subclass added here.
"""

from __future__ import annotations

from sim.parameters import ParameterError
from sim.robot.ideal import IdealRobot
from sim.robot.interface import Robot
from sim.robot.lwr_robot import LwrRobot

__all__ = ["robots", "robot_named"]


def robots() -> dict[str, type[Robot]]:
    """The shipped robots by name (``--robot``), in the order they are offered:
    ``ideal`` (:class:`sim.robot.ideal.IdealRobot`), ``lwr``
    (:class:`sim.robot.lwr_robot.LwrRobot`)."""
    return {cls.name: cls for cls in (IdealRobot, LwrRobot)}


def robot_named(robot: str | Robot) -> Robot:
    """The robot of a ``--robot`` value (a robot object passes through).

    Parameters
    ----------
    robot : a name of :func:`robots` or a :class:`~sim.robot.interface.Robot`.

    Raises
    ------
    ParameterError
        For an unknown name (key ``--robot``), naming the robots there are.
    """
    if isinstance(robot, Robot):
        return robot
    known = robots()
    if robot not in known:
        raise ParameterError("--robot", f"got {robot!r}; allowed: {', '.join(known)}")
    return known[robot]()
