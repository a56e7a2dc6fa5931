"""Closed-loop scenarios of MODEL.md Section 8 and `dribble simulate`.

==============  ==============================================================
``vertical``    the 6-DoF ball started on the hand's axis (at the contact
                distance l of the 1-DoF model) in the 1-DoF fixed point, no
                spin, lateral control off: must reproduce the 1-DoF orbit
``planar``      a 3-DoF ball in the vertical plane of the set-point's azimuth
                (x along the radius, z, rotation about the plane's normal):
                started 4 cm off the set-point, the distance law brings it
                back (paper Sec. IV-B, Fig. 12)
``regulation``  the 6-DoF ball started 4 cm and 3° off the set-point, with
                spin, both tilt laws acting
``tracking``    the set-point turns by 45° in φ_B and moves 7 cm in d_B at
                the same time, along 4 s ramps, while the ball is dribbled
                (paper Fig. 15)
==============  ==============================================================

The ball starts at hand phase 0 in a given vertical state (z, v); the caller
passes the state of the 1-DoF fixed point (:func:`analysis.validation.orbit_start`),
so that only the lateral offsets are transients. The simulation layer does
not solve for it: it knows the models, not the analysis.
The observer starts from a guess 1 cm and 0.05 m/s off the true ball (none in
``vertical``, where it only watches). The planar ball stays in its plane by
symmetry: in ``planar`` the azimuth law is off and the yaw is held, so every
force lies in the plane.

A run ends early when the ball is lost (:func:`lost_reason`): it stops
bouncing, rests on the floor, leaves the hand's reach or the workspace, or
strikes the hand at the clamp instead of the fingers; or when the
integration fails (status ``failed``). A run that reaches its end is judged
(:mod:`sim.verdict`): ``kept`` or ``degraded``.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from controllers.hand_pose import euler_rotation
from sim.ball import BALL_KEYS, STATE_SIZE
from sim.closed_loop import INPUT_SIZE, LOG_FIELDS, ClosedLoop, LoopConfig, LoopLog, log_slices
from sim.integrator import FULL_STATE, TICK_STATUS
from sim.parameters import ParameterError, ParameterSet
from sim.sensor import sensor_noise
from sim.verdict import Check, judge, tracking_metrics
from sim.vertical import model_of

__all__ = ["SCENARIOS", "ROBOTS", "Scenario", "SimulationResult", "simulate", "scenario",
           "arm_metrics",
           "SetpointSchedule", "closed_loop_for"]

ROBOTS = ("ideal", "lwr")


@dataclass(frozen=True)
class SetpointSchedule:
    """Set-point (d_B,des, φ_B,des) over time: a start value and smooth
    (cubic smoothstep) ramps ``(t_start, t_end, Δd [m], Δφ [rad])``."""

    distance: float
    """d_B,des before the first ramp [m]."""
    azimuth: float
    """φ_B,des before the first ramp [rad]."""
    ramps: tuple[tuple[float, float, float, float], ...] = ()
    """Per ramp (t_start [s], t_end [s], Δd [m], Δφ [rad]): the change is added
    along the smoothstep 3σ² − 2σ³ of σ = (t − t_start)/(t_end − t_start)
    clipped to [0, 1]; the changes of several ramps add."""

    def at(self, times: np.ndarray) -> np.ndarray:
        """(n, 2) set-points at the given times."""
        d = np.full(times.shape, self.distance)
        phi = np.full(times.shape, self.azimuth)
        for t0, t1, dd, dphi in self.ramps:
            s = np.clip((times - t0) / (t1 - t0), 0.0, 1.0)
            smooth = s * s * (3 - 2 * s)
            d = d + dd * smooth
            phi = phi + dphi * smooth
        return np.column_stack([d, phi])

    def position(self, times: np.ndarray) -> np.ndarray:
        """(n, 2) horizontal positions (x, y) of the set-points at the given
        ``times`` [s], in m (eq. 2)."""
        sp = self.at(times)
        return np.column_stack([-sp[:, 0] * np.sin(sp[:, 1]), sp[:, 0] * np.cos(sp[:, 1])])

    def mean_velocity(self, times: np.ndarray, horizon: float) -> np.ndarray:
        """(n, 2) mean horizontal velocity (v_x, v_y) of the set-point over
        ``[t, t + horizon]`` [m/s]: the chord of its path.

        Parameters
        ----------
        times : numpy.ndarray
            The start times t [s].
        horizon : float
            The averaging horizon [s], > 0 (the hand period: the ball flies
            straight from one contact to the next).
        """
        return (self.position(times + horizon) - self.position(times)) / horizon

    def rate(self, times: np.ndarray) -> np.ndarray:
        """(n, 2) rates of the set-points [m/s, rad/s] at the given times."""
        rate = np.zeros((times.size, 2))
        for t0, t1, dd, dphi in self.ramps:
            s = np.clip((times - t0) / (t1 - t0), 0.0, 1.0)
            slope = 6 * s * (1 - s) / (t1 - t0)
            rate[:, 0] += dd * slope
            rate[:, 1] += dphi * slope
        return rate


@dataclass(frozen=True)
class Scenario:
    """A closed-loop experiment.

    Attributes
    ----------
    name, description : what it is.
    duration : default simulated time [s].
    lateral : whether the lateral laws act.
    planar : 3-DoF ball in a plane.
    offset : initial offset of the ball from the set-point (Δd [m], Δφ [rad]).
    spin : initial angular velocity of the ball [rad/s] (world frame).
    observer_error : initial error of the observer's guess (position [m], velocity [m/s]).
    ramps : set-point ramps of :class:`SetpointSchedule`.
    """

    name: str
    description: str
    duration: float
    lateral: bool
    planar: bool = False
    offset: tuple[float, float] = (0.0, 0.0)
    spin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    observer_error: tuple[float, float] = (0.0, 0.0)
    ramps: tuple = ()


SCENARIOS: dict[str, Scenario] = {s.name: s for s in (
    Scenario("vertical", "6-DoF ball on the hand's axis in the 1-DoF fixed point, lateral "
             "control off", 4.0, lateral=False),
    Scenario("planar", "3-DoF ball in a vertical plane, started 4 cm outside the set-point",
             8.0, lateral=True, planar=True, offset=(0.04, 0.0), observer_error=(0.01, 0.05)),
    Scenario("regulation", "6-DoF ball with spin, started 4 cm and 3 degrees off the set-point",
             10.0, lateral=True, offset=(0.04, math.radians(3.0)), spin=(0.3, -0.3, 3.0),
             observer_error=(0.01, 0.05)),
    Scenario("tracking", "set-point turned by 45 degrees in phi_B and moved 7 cm in d_B at "
             "the same time (4 s ramps) while dribbling", 12.0, lateral=True,
             observer_error=(0.01, 0.05), ramps=((3.0, 7.0, 0.07, math.radians(45.0)),)),
)}


def scenario(name: str) -> Scenario:
    """The scenario of a name.

    Parameters
    ----------
    name : str
        One of :data:`SCENARIOS` (``"vertical"``, ``"planar"``, ``"regulation"``,
        ``"tracking"``).

    Raises
    ------
    ParameterError
        For an unknown name (key ``--scenario``).
    """
    if name not in SCENARIOS:
        raise ParameterError("--scenario", f"got {name!r}; allowed: {', '.join(SCENARIOS)}")
    return SCENARIOS[name]


_LOOPS: dict[tuple, ClosedLoop] = {}


def closed_loop_for(params: ParameterSet, robot: str = "ideal") -> ClosedLoop:
    """The (cached) closed loop for a parameter set's observer structure.

    Parameters
    ----------
    params : ParameterSet
        The parameter set. One compiled loop is kept per robot, observer
        centre direction and sensor rate; other values reuse it through
        :meth:`ClosedLoop.with_parameters`.
    robot : str, optional
        One of :data:`ROBOTS`.
    """
    key = (params.observer.centre_direction, params.sensor.rate, robot)
    if key not in _LOOPS:
        _LOOPS[key] = ClosedLoop(params, robot=robot)
    loop = _LOOPS[key]
    # Same graph for other values: they are inputs.
    return loop if loop.params == params else loop.with_parameters(params)


@dataclass
class SimulationResult:
    """A run: its log, events, status and metrics."""

    scenario: Scenario
    """The scenario that was run."""
    params: ParameterSet
    """The parameter set of the run."""
    log: LoopLog
    """The per-tick log; its first row is the initial state."""
    setpoints: np.ndarray
    """(n, 2) set-points (d_B,des [m], φ_B,des [rad]) at the log times."""
    status: str
    """``"kept"`` (dribbled to the end on the commanded cycle, every check
    passed), ``"degraded"`` (dribbled to the end, a check failed), ``"lost"`` or
    ``"failed"`` (ended early, see :func:`lost_reason`); :mod:`sim.verdict`."""
    reason: str | None
    """Why the run ended early or which checks failed (None when kept)."""
    wall_seconds: float
    """Wall-clock time of the loop's run, without building or loading it [s]."""
    events: list[tuple[float, int]]
    """Contact events (time [s], code), codes as in :data:`sim.integrator.EVENT_NAMES`:
    +1/−1 floor contact starts/ends, +2/−2 finger contact starts/ends."""
    period: float
    """T, period of the vertical hand trajectory [s]."""
    noise: np.ndarray
    """(ticks, 6) sensor noise added to the wrench samples [N, N·m]."""
    schedule: SetpointSchedule
    """The set-point schedule of the run (its ramps, stretched by ``ramp_time``)."""
    task_apex: float | None = None
    """The apex of the commanded cycle [m] (the 1-DoF orbit's), None if not given."""
    checks: dict[str, Check] | None = None
    """The verdict's checks by name (:func:`sim.verdict.judge`)."""
    push: tuple | None = None
    """(t [s], Δv (3,) [m/s]) of the push on the ball, when it acted; None without one."""

    @property
    def duration(self) -> float:
        """Simulated time covered by the log [s] (less than asked for when the
        run ended early)."""
        return float(self.log.time[-1])

    def touchdowns(self) -> np.ndarray:
        """Times of the floor touchdowns (event code +1) [s]."""
        return np.array([t for t, c in self.events if c == 1])

    def cycles(self) -> list[tuple[float, float]]:
        """(start, end) of each cycle, from one floor touchdown to the next."""
        td = self.touchdowns()
        return list(zip(td[:-1], td[1:]))

    def cycle_metrics(self) -> list[dict]:
        """Per cycle: apex height, period, contact times, peak forces, hand
        work and floor dissipation, lateral and observer errors."""
        log = self.log
        t = log.time
        out = []
        energy = log["energy"]
        for t0, t1 in self.cycles():
            rows = (t > t0) & (t <= t1 + 1e-12)
            idx = np.flatnonzero(rows)
            if idx.size == 0:
                continue
            window = [(tt, c) for tt, c in self.events if t0 <= tt < t1]
            hand_time = _contact_time(self.events, 2, t0, t1)
            floor_time = _contact_time(self.events, 1, t0, t1)
            # Energies: interpolated at the touchdown times (linear in a tick is
            # exact away from contacts, where they are constant).
            e0 = np.array([np.interp(t0, t, energy[:, i]) for i in range(2)])
            e1 = np.array([np.interp(t1, t, energy[:, i]) for i in range(2)])
            ball = log["ball_state"][idx]
            apex_i = idx[np.argmax(log["max_height"][idx, 0])]
            sp = self.setpoints[apex_i]
            target = np.array([-sp[0] * math.sin(sp[1]), sp[0] * math.cos(sp[1])])
            est_err = np.linalg.norm(log["estimated_position"][idx] - ball[:, 0:3], axis=1)
            out.append({
                "start": t0, "period": t1 - t0,
                "apex_height": float(log["max_height"][idx, 0].max()),
                "hand_contact_time": hand_time, "floor_contact_time": floor_time,
                "peak_hand_force": float(log["peak_hand_force"][idx, 0].max()),
                "peak_floor_force": float(log["peak_floor_force"][idx, 0].max()),
                "hand_work": float(e1[0] - e0[0]), "floor_dissipation": float(e1[1] - e0[1]),
                "hand_contacts": sum(1 for _, c in window if c == 2),
                "floor_contacts": sum(1 for _, c in window if c == 1),
                "lateral_error": float(np.linalg.norm(log["ball_state"][apex_i, 0:2] - target)),
                "observer_error": float(est_err.max()),
            })
        return out

    def metrics(self, last: int = 5) -> dict:
        """INTERFACE.md metrics: means (errors: maxima) over the last cycles,
        and the errors' maxima after the first cycle."""
        every = self.cycle_metrics()
        cycles = every[-last:]
        if not cycles:
            return {"apex_height": None, "period": None, "peak_hand_force": None,
                    "lateral_error": None, "observer_error": None, "cycles": 0}
        mean = lambda k: float(np.mean([c[k] for c in cycles]))  # noqa: E731
        return {
            "apex_height": mean("apex_height"), "period": mean("period"),
            "peak_hand_force": mean("peak_hand_force"),
            "peak_floor_force": mean("peak_floor_force"),
            "hand_contact_time": mean("hand_contact_time"),
            "floor_contact_time": mean("floor_contact_time"),
            "hand_work": mean("hand_work"), "floor_dissipation": mean("floor_dissipation"),
            "lateral_error": float(max(c["lateral_error"] for c in cycles)),
            "observer_error": float(max(c["observer_error"] for c in cycles)),
            # The whole run after the first cycle (which starts from the guess):
            # the worst the observer and the lateral control did.
            "observer_error_after_first_cycle": _worst(every[1:], "observer_error"),
            "peak_lateral_error_after_first_cycle": _worst(every[1:], "lateral_error"),
            "cycles": len(every),
            "realtime_factor": self.duration / self.wall_seconds if self.wall_seconds > 0 else None,
        }

    def to_json(self, robot: str = "ideal", wall_split: dict | None = None) -> dict:
        """Summary of the run for JSON output (INTERFACE.md): scenario, robot,
        duration [s], wall time [s], status, reason, checks and :meth:`metrics`
        (with the tracking metrics of :func:`sim.verdict.tracking_metrics` for
        a run with set-point ramps).

        Parameters
        ----------
        robot : str, optional
            The robot model of the run, recorded as given (the result does not
            store it).
        wall_split : dict, optional
            {"startup", "simulation", "output"} wall times of the whole command
            [s]; ``wall_seconds`` is then their sum. Without it, ``wall_seconds``
            is the loop's run alone.
        """
        metrics = self.metrics()
        if self.schedule.ramps:
            metrics.update(tracking_metrics(self))
        if robot == "lwr":
            metrics.update(arm_metrics(self.log))
        out = {"scenario": self.scenario.name, "robot": robot, "duration": self.duration,
               "wall_seconds": self.wall_seconds if wall_split is None
               else float(sum(wall_split.values())),
               "status": self.status, "reason": self.reason,
               "checks": {k: c.to_json() for k, c in (self.checks or {}).items()},
               "metrics": metrics}
        if wall_split is not None:
            out["wall_split"] = {k: float(v) for k, v in wall_split.items()}
        return out

    def to_dataset(self):
        """The time series of INTERFACE.md as an xarray Dataset."""
        import xarray as xr

        log = self.log
        t = log.time
        ball = log["ball_state"]
        vec = ("time", "axis")
        hand = log["hand_coordinates"]
        ds = xr.Dataset(
            {
                "ball_position": (vec, ball[:, 0:3], {"units": "m", "frame": "world"}),
                "ball_velocity": (vec, ball[:, 3:6], {"units": "m/s", "frame": "world"}),
                "ball_quaternion": (("time", "quaternion"), ball[:, 6:10],
                                    {"units": "1", "convention": "scalar first"}),
                "ball_angular_velocity": (vec, ball[:, 10:13], {"units": "rad/s",
                                                                "frame": "world"}),
                "hand_position": (vec, hand[:, 0:3], {"units": "m", "frame": "world",
                                                      "point": "{EE} origin"}),
                "hand_angles": (("time", "euler"), hand[:, 3:6],
                                {"units": "rad", "convention": "R = Rz(psi) Rx(theta1) Ry(theta2)"}),
                "estimated_ball_position": (vec, log["estimated_position"],
                                            {"units": "m", "frame": "world"}),
                "estimated_ball_velocity": (vec, log["estimated_velocity"],
                                            {"units": "m/s", "frame": "world"}),
                "filtered_ball_position": (vec, log["filtered_position"],
                                           {"units": "m", "frame": "world",
                                            "note": "after the PT3, as fed back"}),
                "hand_force": (vec, log["hand_force"], {"units": "N", "frame": "hand",
                                                        "note": "finger force on the ball"}),
                "floor_force": (vec, log["floor_force"], {"units": "N", "frame": "world",
                                                          "note": "floor force on the ball"}),
                "measured_wrench": (("time", "wrench"), log["measured_wrench"],
                                    {"units": "N, N m", "frame": "hand",
                                     "note": "sensor sample of the previous tick, with noise"}),
                "filtered_wrench": (("time", "wrench"), log["filtered_wrench"],
                                    {"units": "N, N m", "frame": "hand"}),
                "observer_in_contact": ("time", log["in_contact"][:, 0].astype(np.int32)),
                "contact_mode": ("time", log["mode"][:, 0].astype(np.int32),
                                 {"meaning": "0 flight, 1 floor, 2 fingers, 3 both"}),
                "tilt": (("time", "tilt_axis"), log["tilt"], {"units": "rad"}),
                "setpoint_distance": ("time", self.setpoints[:, 0], {"units": "m"}),
                "setpoint_azimuth": ("time", self.setpoints[:, 1], {"units": "rad"}),
                "hand_work": ("time", log["energy"][:, 0], {"units": "J"}),
                "floor_dissipation": ("time", log["energy"][:, 1], {"units": "J"}),
                "event_time": ("event", np.array([e[0] for e in self.events], dtype=float),
                               {"units": "s"}),
                "event_code": ("event", np.array([e[1] for e in self.events], dtype=np.int32),
                               {"meaning": "+1/-1 floor contact starts/ends, "
                                           "+2/-2 finger contact starts/ends"}),
            },
            coords={"time": ("time", t, {"units": "s"}), "axis": ["x", "y", "z"],
                    "quaternion": ["q0", "q1", "q2", "q3"], "euler": ["psi", "theta1", "theta2"],
                    "wrench": ["fx", "fy", "fz", "mx", "my", "mz"],
                    "tilt_axis": ["theta1", "theta2"]},
            attrs={"scenario": self.scenario.name, "status": self.status,
                   "reason": self.reason or "", "control_period": 1.0 / self.params.sensor.rate,
                   "description": self.scenario.description},
        )
        if np.any(log["motor_torque"]):
            # The full robot: joints, torques, the command and the hand's load.
            joint = ("time", "joint")
            ds = ds.assign(
                commanded_hand_position=(vec, log["commanded_hand"][:, 0:3],
                                         {"units": "m", "frame": "world",
                                          "meaning": "the impedance controller's set-point"}),
                joint_position=(joint, log["joint_positions"], {"units": "rad"}),
                joint_torque=(joint, log["joint_torque"], {"units": "N m",
                                                           "meaning": "tau_J, at the tick's start"}),
                motor_torque=(joint, log["motor_torque"], {"units": "N m",
                                                           "meaning": "tau_m after the limits"}),
                sensor_wrench=(("time", "wrench"), log["wrench"] + log["true_load"],
                               {"units": "N, N m", "frame": "hand",
                                "meaning": "the wrist sensor's sample before noise: contact "
                                           "plus the hand's own load"}),
                load_estimate=(("time", "wrench"), log["load_estimate"],
                               {"units": "N, N m", "frame": "hand",
                                "meaning": "the hand's load as eq. 20-21 estimate it"}),
            ).assign_coords(joint=[f"q{i}" for i in range(1, 8)])
        return ds


def arm_metrics(log: LoopLog) -> dict:
    """What the full robot did: the hand against its command, the torques
    against their limits (the URDF's), the load compensation's residual.

    Parameters
    ----------
    log : the run's log (robot ``lwr``).

    Returns
    -------
    dict: ``hand_tracking_error`` (largest |p_E − p_E,cmd| [m]),
    ``hand_height_error`` (largest |z − z_cmd| [m]), ``peak_torque_share``
    (per joint, max |τ_m|/τ_max [-]), ``torque_limited_share`` (the share of
    ticks with a joint at its limit [-]), ``peak_joint_torque`` (per joint,
    max |τ_J| [N·m]), ``load_residual`` (RMS of the true minus the estimated
    hand load on the sensor, per force axis in {H} [N]).
    """
    from sim.robot.arm import arm_model

    limits = arm_model().limits.torque
    rows = slice(1, None)
    error = log["hand_coordinates"][rows, 0:3] - log["commanded_hand"][rows, 0:3]
    share = np.abs(log["motor_torque"][rows]) / limits
    residual = log["true_load"][rows, 0:3] - log["load_estimate"][rows, 0:3]
    return {"hand_tracking_error": float(np.linalg.norm(error, axis=1).max()),
            "hand_height_error": float(np.abs(error[:, 2]).max()),
            "peak_torque_share": [float(v) for v in share.max(axis=0)],
            "torque_limited_share": float(np.mean(np.any(share >= 1 - 1e-9, axis=1))),
            "peak_joint_torque": [float(v) for v in np.abs(log["joint_torque"][rows]).max(axis=0)],
            "load_residual": [float(v) for v in np.sqrt(np.mean(residual ** 2, axis=0))]}


def _worst(cycles: list[dict], key: str) -> float | None:
    return float(max(c[key] for c in cycles)) if cycles else None


def _contact_time(events, contact: int, t0: float, t1: float) -> float:
    """Total duration of one contact inside [t0, t1] from the event list."""
    total, start = 0.0, None
    for t, c in events:
        if abs(c) != contact:
            continue
        if c > 0:
            start = t
        elif start is not None:
            lo, hi = max(start, t0), min(t, t1)
            total += max(hi - lo, 0.0)
            start = None
    return total


def _initial(params: ParameterSet, sc: Scenario, model_state, ramp_time: float | None):
    """Initial ball state and the set-point schedule (ramps stretched to
    ``ramp_time`` from their starts)."""
    lat = params.lateral
    d0, phi0 = lat.distance, lat.azimuth
    d_ball, phi_ball = d0 + sc.offset[0], phi0 + sc.offset[1]
    z, v = model_state
    ball = np.zeros(FULL_STATE)
    ball[0:3] = [-d_ball * math.sin(phi_ball), d_ball * math.cos(phi_ball), z]
    ball[5] = v
    ball[6] = 1.0
    ball[10:13] = sc.spin
    ramps = sc.ramps if ramp_time is None else \
        tuple((t0, t0 + ramp_time, dd, dphi) for t0, _, dd, dphi in sc.ramps)
    return ball, SetpointSchedule(d0, phi0, ramps)


def _trajectory_samples(params: ParameterSet, times: np.ndarray):
    """z_H and dz_H/dt of the vertical trajectory (any shape, files included)."""
    model = model_of(params)
    sig = model.signals(times, np.zeros((2, times.size)), model.parameter_vector(params))
    return sig["hand_height"], sig["hand_velocity"]


#: A finger contact within this share of L_f from the clamp strikes the hand
#: itself (K_H(l) = c_H/l³ is 1000 times its value at l = L_f there).
CLAMP_SHARE = 0.1


def _finger_coordinate(row: np.ndarray, plane_offset: float) -> float:
    """l of the ball centre in a log row: its distance along the fingers from
    the clamp [m]."""
    sl = log_slices()
    hand = row[sl["hand_coordinates"]]
    psi, theta1, theta2 = hand[3:6]
    rot = np.array(euler_rotation(psi, theta1, theta2), dtype=float)
    clamp = hand[0:3] - plane_offset * rot[:, 2]
    return float((row[sl["ball_state"]][0:3] - clamp) @ rot[:, 1])


def lost_reason(params: ParameterSet, period: float):
    """The stop test of a run: a function of (log rows, their times)
    returning (row index, status, reason) or None."""
    slices = log_slices()
    reach = (params.robot.reach_min, params.robot.reach_max)
    h = params.hand
    state = {"last_hand": 0.0, "floor_since": None, "last_row": None}

    def check(rows: np.ndarray, times: np.ndarray):
        """Vectorised over the chunk: the first row with a reason, if any."""
        found = []
        status = rows[:, slices["status"]][:, 0]
        bad = np.flatnonzero(status != 0)
        if bad.size:
            i = int(bad[0])
            before = rows[i - 1] if i > 0 else state["last_row"]
            at = None if before is None else _finger_coordinate(before, h.plane_offset)
            if int(status[i]) == 2 and at is not None and at < CLAMP_SHARE * h.finger_length:
                # K_H(l) = c_H/l³: at the clamp the hand is rigid, the model's
                # elastic fingers end there. The ball struck the hand itself.
                found.append((i, "lost", f"the ball struck the hand at its clamp at t = "
                                         f"{times[i]:.4f} s (l = {1e3 * at:.1f} mm from it, "
                                         f"where the fingers are rigid), not the fingers"))
            else:
                found.append((i, "failed", f"integration failed at t = {times[i]:.4f} s: "
                                           f"{TICK_STATUS.get(int(status[i]), 'unknown')}"))
        ball = rows[:, slices["ball_state"]]
        mode = rows[:, slices["mode"]][:, 0]
        d = np.hypot(ball[:, 0], ball[:, 1])
        out = np.flatnonzero((ball[:, 2] > 3.0) | (np.abs(ball[:, 0]) > 2.0) |
                             (np.abs(ball[:, 1]) > 2.0))
        if out.size:
            i = int(out[0])
            found.append((i, "lost", f"the ball left the workspace at t = {times[i]:.3f} s"))
        reach_out = np.flatnonzero((d < reach[0]) | (d > reach[1]))
        if reach_out.size:
            i = int(reach_out[0])
            found.append((i, "lost", f"the ball left the hand's reach at t = {times[i]:.3f} s: "
                                     f"d_B = {d[i]:.3f} m outside [{reach[0]:g}, {reach[1]:g}] m"))
        # Time since the last finger contact and since the floor contact began.
        in_hand = mode >= 2
        on_floor = (mode == 1) | (mode == 3)
        last_hand = np.maximum.accumulate(np.where(in_hand, times, state["last_hand"]))
        gap = np.flatnonzero(times - last_hand > 3 * period)
        if gap.size:
            i = int(gap[0])
            found.append((i, "lost", f"the ball stopped reaching the hand: no finger contact "
                                     f"for {3 * period:g} s before t = {times[i]:.3f} s"))
        start = state["floor_since"]
        begin = np.where(on_floor & ~np.r_[start is not None, on_floor[:-1]], times, np.nan)
        if start is not None and on_floor[0]:
            begin[0] = start
        # Forward-fill the start time of each floor contact.
        filled = np.where(on_floor, begin, np.nan)
        idx = np.where(~np.isnan(filled), np.arange(times.size), 0)
        np.maximum.accumulate(idx, out=idx)
        since = np.where(on_floor, times - filled[idx], 0.0)
        rest = np.flatnonzero(on_floor & (since > 0.1))
        if rest.size:
            i = int(rest[0])
            found.append((i, "lost", f"the ball came to rest on the floor at t = {times[i]:.3f} s"))
        state["last_hand"] = float(last_hand[-1])
        state["last_row"] = rows[-1].copy()
        state["floor_since"] = float(filled[idx][-1]) if on_floor[-1] else None
        return min(found, key=lambda f: f[0]) if found else None

    return check


def simulate(params: ParameterSet, name: str, initial_state: tuple[float, float], *,
             duration: float | None = None, robot: str = "ideal", oracle: bool = False,
             progress: bool | None = None, task_apex: float | None = None,
             ramp_time: float | None = None, push=None) -> SimulationResult:
    """Run a scenario and judge it (:mod:`sim.verdict`).

    Parameters
    ----------
    params : the parameter set (trajectory, ball, hand, sensor, observer,
        lateral, verdict).
    name : one of :data:`SCENARIOS`.
    initial_state : (z [m], v [m/s]) of the ball at hand phase 0, e.g. the
        1-DoF fixed point (:func:`analysis.validation.orbit_start`).
    task_apex : the apex of the commanded cycle [m] (the 1-DoF orbit's,
        :func:`analysis.validation.task_apex`), which the verdict's
        ``apex_error`` compares with; None leaves that check out.
    ramp_time : the duration of each set-point ramp [s] (default: the
        scenario's, 4 s for ``tracking``); only for a scenario with ramps.
    duration : simulated time [s] (default: the scenario's).
    robot : ``"ideal"`` (the hand follows the command exactly) or ``"lwr"``
        (the flexible-joint LWR 4 of MODEL.md Section 6 under Cartesian
        impedance control moves the hand; :mod:`sim.robot`).
    oracle : the controllers see the true ball state instead of the estimate.
    progress : show a progress bar (default: when stderr is a terminal).
    push : (t [s], Δv (3,) [m/s]): a push on the ball, its velocity changed
        by Δv (world frame) at the first control chunk boundary (every 50
        ticks) at or after t; the time it acted is :attr:`SimulationResult.push`.
    """
    sc = scenario(name)
    if robot not in ROBOTS:
        raise ParameterError("--robot", f"got {robot!r}; allowed: {', '.join(ROBOTS)}")
    duration = sc.duration if duration is None else float(duration)
    if not duration > 0 or not math.isfinite(duration):
        raise ParameterError("--duration", f"got {duration!r} s; allowed: > 0")
    if ramp_time is not None:
        if not sc.ramps:
            raise ParameterError("--ramp-time", f"scenario {name!r} has no set-point ramp; "
                                                f"allowed only with: "
                                                f"{', '.join(n for n, s in SCENARIOS.items() if s.ramps)}")
        if not (ramp_time > 0 and math.isfinite(ramp_time)):
            raise ParameterError("--ramp-time", f"got {ramp_time!r} s; allowed: > 0")
    dt = 1.0 / params.sensor.rate
    ticks = int(round(duration / dt))
    times = np.arange(ticks + 1) * dt
    z_h, zdot_h = _trajectory_samples(params, times)
    zddot_h = np.zeros_like(times)
    zdddot_h = np.zeros_like(times)
    zddddot_h = np.zeros_like(times)
    if robot == "lwr":
        # d²z_H/dt² for the arm's feed-forward: central differences of the exact rate.
        step = 1e-5
        zddot_h = (_trajectory_samples(params, times + step)[1]
                   - _trajectory_samples(params, times - step)[1]) / (2 * step)
        # d³z_H/dt³ and d⁴z_H/dt⁴ for the flexible-joint feed-forward: central
        # differences of the exact rate on a wider step (round-off).
        wide = 1e-4
        rates = [_trajectory_samples(params, times + k * wide)[1] for k in (-2, -1, 0, 1, 2)]
        zdddot_h = (rates[3] - 2 * rates[2] + rates[1]) / wide ** 2
        zddddot_h = (rates[4] - 2 * rates[3] + 2 * rates[1] - rates[0]) / (2 * wide ** 3)
    period = params.trajectory.period
    ball, schedule = _initial(params, sc, initial_state, ramp_time)
    setpoints = schedule.at(times)
    h = params.hand
    # The hand: finger plane at z_H, the ball at the contact distance l
    # (vertical) or below the finger middle Δ (with lateral control).
    d_ball = math.hypot(ball[0], ball[1])
    phi_ball = math.atan2(-ball[0], ball[1])
    along = h.contact_distance if not sc.lateral else h.finger_middle_offset
    hand = np.zeros(12)
    hand[0] = -(d_ball - along) * math.sin(phi_ball)
    hand[1] = (d_ball - along) * math.cos(phi_ball)
    hand[2] = z_h[0] + h.plane_offset
    hand[3] = phi_ball
    hand[8] = zdot_h[0]
    loop = closed_loop_for(params, robot)
    start_arm = None
    if robot == "lwr":
        from sim.robot.lwr import IKError, arm_start

        try:
            start_arm = arm_start(params, hand, np.array([0, 0, zddot_h[0], 0, 0, 0]))
        except IKError as exc:
            raise ParameterError("--robot", f"lwr: {exc} (robot.base_height = "
                                            f"{params.robot.base_height:g} m)") from None
    from sim.robot.lwr import compliance_centre

    centre = compliance_centre(params, along)
    config = LoopConfig(lateral=sc.lateral, oracle=oracle,
                        fixed_pose=(hand[0], hand[1], hand[3]), planar=sc.planar,
                        posture=None if start_arm is None else tuple(start_arm.posture),
                        compliance_centre=centre)
    noise = sensor_noise(ticks, params.sensor.force_noise, params.sensor.torque_noise,
                         params.sensor.seed)
    inputs = np.zeros((ticks, INPUT_SIZE))
    inputs[:, 0:6] = noise
    inputs[:, 6:8] = setpoints[:-1]
    inputs[:, 8], inputs[:, 9] = z_h[:-1], zdot_h[:-1]
    inputs[:, 10], inputs[:, 11] = z_h[1:], zdot_h[1:]
    inputs[:, 12:14] = schedule.rate(times[:-1])
    inputs[:, 14:16] = schedule.mean_velocity(times[:-1], period)
    inputs[:, 16] = zddot_h[1:]
    inputs[:, 17] = zdddot_h[1:]
    inputs[:, 18] = zddddot_h[1:]
    inputs[:, 0:3] += params.sensor.force_bias
    inputs[:, 3:6] += params.sensor.torque_bias
    # Observer guess: off by the scenario's error, radially outward and up.
    guess_p = ball[0:3].copy()
    guess_v = ball[3:6].copy()
    err_p, err_v = sc.observer_error
    radial = np.array([-math.sin(phi_ball), math.cos(phi_ball), 0.0])
    guess_p += err_p * (radial + np.array([0, 0, 1.0])) / math.sqrt(2)
    guess_v += err_v * radial
    mode = 0.0
    config_vector = loop.config_vector(config)
    wrench, _, _ = loop.initial_wrench(ball[0:STATE_SIZE], mode, hand,
                                       config_vector[:len(BALL_KEYS)])
    robot_state = []
    sample = wrench
    if start_arm is not None:
        from sim.robot.lwr import static_hand_load

        sample = wrench + static_hand_load(params, hand)
        shaped = np.concatenate([hand[0:2], [hand[2] - z_h[0]], hand[3:6], np.zeros(6)])
        robot_state = [start_arm.state, start_arm.state[7:14], hand[0:6], shaped, wrench, wrench]
    acc0 = np.concatenate([ball, [mode], hand, sample,
                           loop.observer.initial_state(guess_p, guess_v), np.zeros(2),
                           *robot_state])
    check = lost_reason(params, period)
    outcome: dict = {}

    def stop(rows, tick0):
        res = check(rows, times[1 + tick0:1 + tick0 + rows.shape[0]])
        if res is None:
            return None
        outcome["status"], outcome["reason"] = res[1], res[2]
        return tick0 + res[0], res[2]

    show = sys.stderr.isatty() if progress is None else progress
    bar = None
    if show:
        from tqdm import tqdm
        bar = tqdm(total=ticks, unit="tick", desc=f"simulate {name}", file=sys.stderr,
                   leave=False)

    def advance(done):
        if bar is not None:
            bar.update(done - bar.n)

    kicks, push_done = {}, None
    if push is not None:
        push_time, push_dv = float(push[0]), np.asarray(push[1], dtype=float)
        if not (0 < push_time < duration) or push_dv.shape != (3,):
            raise ParameterError("push", f"got {push!r}; allowed: (t in (0, {duration:g}) s, "
                                         f"three velocity changes [m/s])")
        tick = -(-int(round(push_time / dt)) // loop.chunk) * loop.chunk
        kick = np.zeros(acc0.size)
        kick[3:6] = push_dv  # the ball's linear velocity
        kicks[tick] = kick
        push_done = (tick * dt, tuple(push_dv))
    loop.functions  # build or load before the clock starts
    start = time.perf_counter()
    _, rows, ended = loop.run(acc0, inputs, config_vector, stop, advance, kicks)
    wall = time.perf_counter() - start
    if bar is not None:
        bar.close()
    initial_row = _initial_row(loop, acc0, config, setpoints[0])
    all_rows = np.vstack([initial_row, rows])
    log = LoopLog(times[:all_rows.shape[0]], all_rows)
    events = _events(log)
    result = SimulationResult(sc, params, log, setpoints[:all_rows.shape[0]],
                              outcome.get("status", "kept"), outcome.get("reason"), wall, events,
                              period, noise, schedule, task_apex, push=push_done)
    result.checks, failing = judge(result, task_apex)
    if result.status == "kept" and failing:
        result.status = "degraded"
        result.reason = "; ".join(_failure_text(name, result.checks[name]) for name in failing)
    return result


def _failure_text(name: str, check: Check) -> str:
    relation = "<" if name == "judged_cycles" else ">"
    return f"{name} {check.value:.4g} {relation} {check.tolerance:.4g}"


def _initial_row(loop: ClosedLoop, acc0: np.ndarray, config: LoopConfig, setpoint) -> np.ndarray:
    """The log row of the initial state (what the loop knows at t = 0)."""
    sl = log_slices()
    row = np.zeros(sum(n for _, n in LOG_FIELDS))
    ball = acc0[0:FULL_STATE]
    row[sl["ball_state"]] = ball[0:17]
    row[sl["energy"]] = ball[17:19]
    row[sl["mode"]] = acc0[FULL_STATE]
    row[sl["hand_coordinates"]] = acc0[FULL_STATE + 1:FULL_STATE + 7]
    row[sl["hand_rates"]] = acc0[FULL_STATE + 7:FULL_STATE + 13]
    row[sl["wrench"]] = acc0[FULL_STATE + 13:FULL_STATE + 19]
    obs = acc0[FULL_STATE + 19:FULL_STATE + 19 + loop.observer.state_size]
    n2 = 6 * loop.observer.wrench_order
    row[sl["estimated_position"]] = obs[n2:n2 + 3]
    row[sl["estimated_velocity"]] = obs[n2 + 3:n2 + 6]
    row[sl["filtered_position"]] = obs[n2:n2 + 3]
    row[sl["filtered_velocity"]] = obs[n2 + 3:n2 + 6]
    row[sl["solidified_position"]] = np.nan
    row[sl["max_height"]] = ball[2]
    row[sl["commanded_hand"]] = row[sl["hand_coordinates"]]
    if loop.robot != "ideal":
        row[sl["joint_positions"]] = loop.split_state(acc0)["arm"][0:7]
    return row


def _events(log: LoopLog) -> list[tuple[float, int]]:
    """Contact events (time, code) from the per-tick event slots."""
    # Row k holds the events of the tick that began at time[k − 1], in order.
    offsets, codes = log["event_times"][1:], log["event_codes"][1:]
    rows, slots = np.nonzero(codes)
    at = log.time[rows] + offsets[rows, slots]
    return [(float(t), int(c)) for t, c in zip(at, codes[rows, slots])]
