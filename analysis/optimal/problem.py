"""The periodic optimal-control problem of the hand motion, stated apart from its
transcription (:mod:`analysis.optimal.transcription`).

**Decision.** The hand trajectory over one period as a Fourier series of K
harmonics (:class:`~controllers.trajectories.FourierTrajectory`):
``z_H(t) = c_0 + Σ_k a_k cos(kΩt) + b_k sin(kΩt)``, Ω = 2π/T. The series is
smooth and periodic by construction (the hand's periodicity needs no
constraint), its velocity, acceleration and jerk are exact, it has no
breakpoints, and the event-located engine plays it back exactly (its Taylor
coefficients are analytic). K bounds the fastest hand frequency KΩ; with the
default K = 10 that is 157 rad/s, above the fingers' ω_H = 127 rad/s. With
:attr:`OptimalControlProblem.codesign` the finger thickness h and the
clamp-to-contact distance l are decisions too.

**Dynamics.** The 1-DoF model of :mod:`sim.vertical` with its contact laws,
through a fixed contact sequence of five phases with free durations
(:data:`PHASES`), starting where the ball leaves the hand:

1. flight down, from the hand exit to the floor touchdown (z = r);
2. floor contact, to the lift-off (z = r);
3. flight up, to the hand entry (δ_H = 0);
4. hand contact while the ball still rises, to its apex (v = 0);
5. hand contact while it falls, to the hand exit (δ_H = 0).

The ball meets the hand on its way up, as with the paper's trajectory; the
apex of the cycle is the end of phase 4.

**Task.** Period T and apex height of the nominal ``paper`` orbit (or given).

**Constraints.** Periodicity of the ball (the state at the end of phase 5 is
the state at the start of phase 1, after T); no contact where a phase has
none and contact where it has one; the hand's workspace (above a resting
ball by :attr:`~sim.parameters.RobotParams.hand_clearance`, below
:attr:`~sim.parameters.RobotParams.hand_height_max`) and its speed and
acceleration limits (``robot.*``), or for the arm (``robot="lwr"``) the
LWR 4's joint torques, motor torques and joint speeds along the stroke in
place of the acceleration proxy (:mod:`analysis.optimal.arm_limits`); a
stable cycle: the monodromy matrix M of
the cycle (the Jacobian of the stroboscopic map) inside the circle of radius
1 − :attr:`OptimalControlProblem.stability_margin` by the Jury conditions
for a 2×2 matrix, ``|det M| ≤ ρ²`` and ``ρ·|tr M| ≤ ρ² + det M``. With
co-design: manufacturable finger thickness and contact distance
(:class:`CodesignBounds`), bending stress below the material's allowed
stress and deflection small enough for beam theory.

**Objectives** (:data:`OBJECTIVES`), each its own solve:

* ``energy`` — the work of the hand on the ball per cycle, W_H;
* ``peak-power`` — max |F_H·dz_H/dt|;
* ``peak-force`` — the peak force between hand and ball, max |F_H| (the load
  on the fingers, the wrist sensor and the arm; the floor's peak force follows
  from the touchdown speed alone);
* ``stability`` — the spectral radius ρ(M), through an epigraph ρ̄ and the
  Jury conditions of M/ρ̄. Liouville's formula gives ``det M =
  exp(−(D_F/m)∫δ_F dt)``, fixed by the floor contact alone, so ρ ≥ √det M,
  with equality for a complex pair of multipliers.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from analysis.fixed_points import FixedPointSolver
from analysis.orbit_search import best_orbit
from sim import ParameterError, ParameterSet

__all__ = ["OBJECTIVES", "PHASES", "DribblingTask", "HandLimits", "CodesignBounds",
           "OptimalControlProblem", "ObjectiveError", "RobustSettings", "ROBUST_CORNERS", "ROBOTS"]

#: The robots a problem is posed for (``--robot``): the ideal hand, bounded by
#: the hand-acceleration proxy, or the LWR 4 with its joint limits.
ROBOTS = ("ideal", "lwr")

#: Objective names (docs/cli.rst, ``dribble optimize --objective``).
OBJECTIVES = ("energy", "peak-power", "peak-force", "stability")

#: The fixed contact sequence: (name, contact during the phase, event that ends it).
PHASES = (
    ("flight down", None, "touchdown: z = r"),
    ("floor contact", "floor", "lift-off: z = r"),
    ("flight up", None, "hand entry: δ_H = 0"),
    ("hand contact, rising", "hand", "apex: v = 0"),
    ("hand contact, falling", "hand", "hand exit: δ_H = 0"),
)


class ObjectiveError(ValueError):
    """An unknown objective name (the message names the allowed ones)."""

    def __init__(self, name):
        super().__init__(f"--objective: unknown objective {name!r}; allowed: {', '.join(OBJECTIVES)}")


@dataclass(frozen=True)
class DribblingTask:
    """What the cycle must achieve."""

    period: float
    """T, period of the cycle [s]."""
    apex_height: float
    """Highest position of the ball centre over the cycle [m]."""

    @classmethod
    def of_baseline(cls, params: ParameterSet, robot: str = "ideal") -> "DribblingTask":
        """The task of the nominal orbit of the ``paper`` trajectory at the
        parameter point (its period and apex height).

        Parameters
        ----------
        params : ParameterSet
            The parameter point; its trajectory shape is replaced by ``"paper"``
            (amplitude A, period T and offset z0 kept).
        robot : {"ideal", "lwr"}
            ``"lwr"``: the paper's stroke as the arm plays it, the orbit of the
            arm-aware model (:mod:`analysis.arm_aware`), whose hand yields
            under the ball (its apex some 6 mm lower at the default point):
            what the paper's stroke does on the arm is the arm's task.

        Raises
        ------
        sim.ParameterError
            Naming ``trajectory`` when the ``paper`` trajectory has no orbit.
        """
        paper = params.replace(**{"trajectory.shape": "paper", "trajectory.file": ""})
        if robot == "lwr":
            from analysis.arm_aware import arm_aware_orbits

            found = arm_aware_orbits(paper)
            orbit = found.orbits[0] if found.orbits else found.explanation
        else:
            orbit = best_orbit(FixedPointSolver(paper))
        if not orbit.is_orbit:
            raise ParameterError("trajectory", f"the paper trajectory has no orbit to take the task "
                                               f"from: {orbit.reason}")
        return cls(paper.trajectory.period, orbit.metrics.apex_height)


@dataclass(frozen=True)
class HandLimits:
    """The robot's limits on the hand motion (from ``robot.*``, with their
    provenance in the parameter file)."""

    height_min: float
    """Lowest finger-plane height: top of a resting ball plus the clearance [m]."""
    height_max: float
    """Highest finger-plane height [m]."""
    speed: float
    """Largest |dz_H/dt| [m/s]."""
    acceleration: float
    """Largest |d²z_H/dt²| [m/s²]: the ideal robot's proxy for its joints."""
    acceleration_imposed: bool = True
    """The proxy is a constraint (the ideal robot); False where the arm's own
    limits replace it (:mod:`analysis.optimal.arm_limits`); it still scales
    the regularisation."""

    @classmethod
    def of(cls, params: ParameterSet, arm=None) -> "HandLimits":
        """The limits of a parameter point.

        Parameters
        ----------
        params : ParameterSet
            Its ``robot.*`` values (clearance c_H, z_H,max, v_max, a_max) and
            the ball radius r (``height_min = 2r + c_H``).
        arm : ArmLimits, optional
            The arm's limits (:func:`~analysis.optimal.arm_limits.arm_limits_of`):
            the heights narrowed to its joint path's domain, the acceleration
            proxy not imposed.
        """
        robot = params.robot
        low, high = 2 * params.ball.radius + robot.hand_clearance, robot.hand_height_max
        if arm is None:
            return cls(low, high, robot.hand_speed_limit, robot.hand_acceleration_limit)
        return cls(max(low, arm.path.lower), min(high, arm.path.upper), robot.hand_speed_limit,
                   robot.hand_acceleration_limit, acceleration_imposed=False)


@dataclass(frozen=True)
class CodesignBounds:
    """Manufacturable fingers (for co-design).

    Spring-steel strip (EN 10132, C75S/1.1248 hardened and tempered) is stocked
    from 0.1 mm to 3 mm thick; below 0.3 mm a 30 mm wide, 150 mm long finger
    buckles and twists out of plane under the ball, above 2 mm it no longer
    bends like a spring at the forces of dribbling. The contact must lie on
    the finger, clear its clamp by more than the ball's radius and stay
    :attr:`tip_margin` from its tip.
    """

    thickness: tuple[float, float] = (0.3e-3, 2.0e-3)
    """h, finger thickness range [m]."""
    contact_distance: tuple[float, float] = (0.08, 0.15)
    """l, clamp-to-contact distance range [m] (up to the finger length)."""
    allowed_stress: float = 6.0e8
    """Allowed bending stress [Pa]: about half the tensile strength of hardened
    spring steel (1.2 GPa), a usual fatigue allowance for millions of cycles."""
    deflection_ratio: float = 0.15
    """Largest finger deflection at the contact over l, for small-deflection
    beam theory (eq. 12-14) to hold [-]."""
    tip_margin: float = 0.03
    """The contact stays this far from the fingertip [m]: the lateral control
    holds the ball within 1 cm of its set-point (``verdict.lateral_tolerance``),
    and a finger loaded at its very tip would lose the ball over its edge; the
    6-DoF scenarios hold the ball under the finger middle, which co-design puts
    at the contact distance."""


#: The parameter corners of the robust problem: each a model of its own,
#: one parameter changed by ±10 % (K_H through Young's modulus).
ROBUST_CORNERS = tuple(((key, factor),) for key in ("floor.stiffness", "floor.damping",
                                                   "ball.mass", "hand.youngs_modulus")
                       for factor in (0.9, 1.1))


@dataclass(frozen=True)
class RobustSettings:
    """What makes an optimum one a robot can use (``--robust``).

    The measurements behind them: optima whose ten harmonics ride
    the acceleration limit, whose hand decelerates around the contact for
    19-28 ms instead of the sinusoids' 200-300 ms, and whose orbit a 2 %
    change of the floor makes unstable.
    """

    corners: tuple = ROBUST_CORNERS
    """Parameter corners, each ``((key, factor), ...)``: every corner model has
    its own periodic orbit under the shared hand trajectory."""
    corner_spectral_radius: float = 0.85
    """ρ̄_c, every corner orbit's multipliers inside this radius (the Jury
    conditions): away from folds (+1) and period doublings (−1) [-]."""
    corner_apex_tolerance: float | None = 0.02
    """Each corner's apex within this distance of the task's [m] (None: free)."""
    harmonics: int = 4
    """K of the robust problem's series: a bandwidth limit (4Ω = 63 rad/s)
    instead of chattering harmonics."""
    contact_window: float = 0.05
    """The hand decelerates, d²z_H/dt² ≤ 0, from this long before the hand
    entry to this long after the hand exit [s]: a 0.05 m/s error of the
    touchdown speed moves the ball's arrival by some 4 ms."""
    window_samples: int = 24
    """Samples of that window at which the deceleration is imposed."""


@dataclass(frozen=True)
class OptimalControlProblem:
    """One periodic optimal-control problem of the hand motion.

    Attributes
    ----------
    params : the parameter point (ball, floor, hand; its trajectory keys are
        not used: the trajectory is the decision).
    objective : one of :data:`OBJECTIVES`.
    task : period and apex height.
    limits : the hand's workspace and its speed and acceleration limits.
    codesign : optimise the finger thickness and contact distance too.
    bounds : the manufacturable fingers (co-design).
    harmonics : K of the Fourier series.
    stability_margin : every optimum keeps ρ(M) ≤ 1 − margin [-], in [0, 1).
    robust : the robust variant's settings (:class:`RobustSettings`), or None.
    arm : the arm's joint-torque, motor-torque and joint-speed limits along
        the stroke (:class:`~analysis.optimal.arm_limits.ArmLimits`), or None
        for the ideal robot.
    """

    params: ParameterSet
    objective: str
    task: DribblingTask
    limits: HandLimits
    codesign: bool = False
    bounds: CodesignBounds = field(default_factory=CodesignBounds)
    harmonics: int = 10
    stability_margin: float = 0.05
    robust: RobustSettings | None = None
    arm: object = None

    @property
    def robot(self) -> str:
        """``"lwr"`` with the arm's limits, else ``"ideal"``."""
        return "ideal" if self.arm is None else "lwr"

    def __post_init__(self):
        if self.objective not in OBJECTIVES:
            raise ObjectiveError(self.objective)
        if int(self.harmonics) != self.harmonics or self.harmonics < 1:
            raise ValueError(f"harmonics: got {self.harmonics!r}; allowed: integer >= 1")
        if not 0 <= self.stability_margin < 1:
            raise ValueError(f"stability_margin: got {self.stability_margin!r}; allowed: [0, 1)")

    @classmethod
    def for_baseline(cls, params: ParameterSet, objective: str, codesign: bool = False,
                     robust: "bool | RobustSettings" = False, robot: str = "ideal",
                     joint_speeds: bool = True, **changes) -> "OptimalControlProblem":
        """The problem of the paper's task at a parameter point.

        Parameters
        ----------
        params : ParameterSet
            The parameter point: it gives the task
            (:meth:`DribblingTask.of_baseline`) and the limits
            (:meth:`HandLimits.of`).
        objective : str
            One of :data:`OBJECTIVES`.
        codesign : bool
            Optimise the finger thickness h and contact distance l too.
        robust : bool or RobustSettings
            The robust variant: True for the :class:`RobustSettings` defaults,
            or the settings (the problem takes their harmonics).
        robot : {"ideal", "lwr"}
            ``"lwr"``: the arm's limits (:func:`~analysis.optimal.arm_limits.arm_limits_of`)
            instead of the hand-acceleration proxy.
        joint_speeds : bool
            With ``robot="lwr"``: bound the joint speeds by the data sheet's
            q̇_max too (the default); False bounds the torques alone and
            leaves the speeds to the dense replay's report.
        **changes
            Further fields (``bounds``, ``harmonics``, ``stability_margin``,
            ``robust`` settings).

        Raises
        ------
        ObjectiveError
            For an unknown ``objective``.
        sim.ParameterError
            When the ``paper`` trajectory has no orbit to take the task from.
        """
        if objective not in OBJECTIVES:
            raise ObjectiveError(objective)
        if isinstance(robust, RobustSettings):
            changes["robust"] = robust
        elif robust and "robust" not in changes:
            changes["robust"] = RobustSettings()
        if changes.get("robust") is not None:
            changes.setdefault("harmonics", changes["robust"].harmonics)
        if robot not in ROBOTS:
            raise ValueError(f"--robot: unknown robot {robot!r}; allowed: {', '.join(ROBOTS)}")
        arm = None
        if robot == "lwr":
            from analysis.optimal.arm_limits import ArmLimitSettings, arm_limits_of
            arm = arm_limits_of(params, settings=ArmLimitSettings(joint_speeds=joint_speeds))
        return cls(params, objective, DribblingTask.of_baseline(params, robot),
                   HandLimits.of(params, arm), codesign, arm=arm, **changes)

    def with_task(self, **changes) -> "OptimalControlProblem":
        """The same problem with other task values, e.g. ``apex_height=0.6``
        (fields of :class:`DribblingTask`)."""
        return replace(self, task=replace(self.task, **changes))

    def describe(self) -> str:
        """One line for messages: objective, task, hand limits, ρ bound and K."""
        extra = (" with finger co-design" if self.codesign else "") + \
            (f", robust over {len(self.robust.corners)} corners" if self.robust else "")
        if self.arm is None:
            reach = f"|d2z_H/dt2| <= {self.limits.acceleration:g} m/s^2"
        elif self.arm.settings.joint_speeds:
            reach = "the LWR 4's joint torques, motor torques and joint speeds"
        else:
            reach = "the LWR 4's joint and motor torques (joint speeds not bounded)"
        return (f"{self.objective}{extra}: T = {self.task.period:g} s, apex "
                f"{self.task.apex_height:.4g} m, |dz_H/dt| <= {self.limits.speed:g} m/s, "
                f"{reach}, z_H in "
                f"[{self.limits.height_min:.3g}, {self.limits.height_max:.3g}] m, "
                f"rho <= {1 - self.stability_margin:g}, K = {self.harmonics}")
