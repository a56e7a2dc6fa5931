"""The robots of the closed loop (the interface, and the two robots behind it).

* :mod:`sim.robot.interface` — what a robot offers the loop
  (:class:`~sim.robot.interface.Robot`);
* :mod:`sim.robot.catalogue` — the shipped robots by name (``--robot``);
* :mod:`sim.robot.ideal` — the ideal robot: the hand follows its command;
* :mod:`sim.robot.lwr_robot` — the KUKA LWR 4 in the loop: load
  compensation, command shaper, impedance control and flexible joints over
  one tick;
* :mod:`sim.robot.arm` — the arm's rigid-body model from the shipped URDF
  (``lwr4.urdf``: kinematics, identified link dynamics, the hand), through
  adam-robotics as CasADi expressions;
* :mod:`sim.robot.joints` — the elastic joints (eq. 15-17) over one control tick;
* :mod:`sim.robot.lwr` — the LWR's set-up for a run: joint parameters,
  impedance gains, inverse kinematics, the arm at rest.

The controller that drives the arm (:mod:`controllers.impedance`) and the
observer of its acceleration (:mod:`controllers.load_compensation`) live
with the other control laws; the arm robot wires them to the plant once,
for the closed loop and for :mod:`analysis.robot_control` alike.
"""

__all__: list[str] = []
