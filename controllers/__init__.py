"""Hand motion and control: what the robot commands, from what it measures.

* :mod:`controllers.trajectories`, :mod:`controllers.trajectory_file` — the
  periodic vertical hand trajectories (paper eq. 22, sine, Fourier series of
  an optimum read from its file);
* :mod:`controllers.hand_pose` — the hand's Euler-angle convention;
* :mod:`controllers.lateral` — lateral following (eq. 23) and the PID tilt
  laws (eq. 24-25);
* :mod:`controllers.observer`, :mod:`controllers.filters` — the force-only
  ball observer and its PT2/PT3 filters (python-control).

Control laws take the plant's signals (the wrist wrench, the hand's pose) as
data and never import :mod:`sim`; they are written with CasADi operations so
that the closed loop of :mod:`sim.closed_loop` traces them into one compiled
graph. The Cartesian impedance controller of the full robot joins here.
"""

from controllers.trajectories import HandTrajectory, PaperTrajectory, SineTrajectory, trajectory_for

__all__ = ["HandTrajectory", "PaperTrajectory", "SineTrajectory", "trajectory_for"]
