"""Hand motion and control: what the robot commands.

Now: the periodic vertical hand trajectories (:mod:`controllers.trajectories`)
that drive the 1-DoF model. The lateral following control, the Cartesian
impedance controller and the force-only ball observer join here.
"""

from controllers.trajectories import HandTrajectory, PaperTrajectory, SineTrajectory, trajectory_for

__all__ = ["HandTrajectory", "PaperTrajectory", "SineTrajectory", "trajectory_for"]
