"""The record of a closed-loop run and what is measured on it: per-cycle
metrics, the summary of ``dribble simulate --json``, the time series as an
xarray Dataset.

A :class:`SimulationResult` comes out of :func:`sim.scenarios.simulate`; it
carries its scenario, its parameter set and its robot, so that whatever
reads it (the verdict, the report, a user) needs nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.lateral import polar_position
from sim.closed_loop import LoopLog
from sim.parameters import ParameterSet
from sim.robot.interface import Robot
from sim.verdict import Check, tracking_metrics

__all__ = ["SimulationResult", "contact_events"]


@dataclass
class SimulationResult:
    """A run: its log, events, status and metrics."""

    scenario: "Scenario"
    """The scenario that was run (:class:`sim.scenarios.Scenario`)."""
    params: ParameterSet
    """The parameter set of the run."""
    robot: Robot
    """The robot that moved the hand (:mod:`sim.robot`)."""
    log: LoopLog
    """The per-tick log; its first row is the initial state."""
    setpoints: np.ndarray
    """(n, 2) set-points (d_B,des [m], φ_B,des [rad]) at the log times."""
    status: str
    """``"kept"`` (dribbled to the end on the commanded cycle, every check
    passed), ``"degraded"`` (dribbled to the end, a check failed), ``"lost"`` or
    ``"failed"`` (ended early, see :func:`sim.verdict.lost_reason`); :mod:`sim.verdict`."""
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
    schedule: "SetpointSchedule"
    """The set-point schedule of the run (:class:`sim.scenarios.SetpointSchedule`:
    its ramps, stretched by ``ramp_time``)."""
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
        """Per cycle: apex height, period, contact times, peak forces, the
        peak hand power |F_H·ṗ_H| at the ticks, hand work and floor
        dissipation, lateral and observer errors."""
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
            target = polar_position(*self.setpoints[apex_i])
            est_err = np.linalg.norm(log["estimated_position"][idx] - ball[:, 0:3], axis=1)
            out.append({
                "start": t0, "period": t1 - t0,
                "apex_height": float(log["max_height"][idx, 0].max()),
                "hand_contact_time": hand_time, "floor_contact_time": floor_time,
                "peak_hand_force": float(log["peak_hand_force"][idx, 0].max()),
                "peak_floor_force": float(log["peak_floor_force"][idx, 0].max()),
                # F·ṗ_H of the hand on the ball at the ticks (a 1 kHz sampling
                # of the 20-40 ms contact, not the within-tick peak).
                "peak_hand_power": float(np.max(np.abs(np.sum(
                    log["hand_force"][idx] * log["hand_rates"][idx, 0:3], axis=1)))),
                "hand_work": float(e1[0] - e0[0]), "floor_dissipation": float(e1[1] - e0[1]),
                "hand_contacts": sum(1 for _, c in window if c == 2),
                "floor_contacts": sum(1 for _, c in window if c == 1),
                "lateral_error": float(np.linalg.norm(log["ball_state"][apex_i, 0:2] - target)),
                "observer_error": float(est_err.max()),
            })
        return out

    def metrics(self, last: int = 5) -> dict:
        """docs/cli.rst metrics: means (errors: maxima) over the last cycles,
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
            "peak_hand_power": mean("peak_hand_power"),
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

    def robot_metrics(self) -> dict:
        """The robot's own metrics of the run (the arm's torques and tracking;
        none for the ideal robot: :meth:`sim.robot.interface.Robot.metrics`)."""
        return self.robot.metrics(self.log)

    def to_json(self, wall_split: dict | None = None) -> dict:
        """Summary of the run for JSON output: scenario, robot, duration [s],
        wall time [s], status, reason, checks and :meth:`metrics` (with the
        tracking metrics of :func:`sim.verdict.tracking_metrics` for a run with
        set-point ramps, and the robot's own, :meth:`robot_metrics`).

        Parameters
        ----------
        wall_split : dict, optional
            {"startup", "simulation", "output"} wall times of the whole command
            [s]; ``wall_seconds`` is then their sum. Without it, ``wall_seconds``
            is the loop's run alone.
        """
        metrics = self.metrics()
        if self.schedule.ramps:
            metrics.update(tracking_metrics(self))
        metrics.update(self.robot_metrics())
        out = {"scenario": self.scenario.name, "robot": self.robot.name,
               "duration": self.duration,
               "wall_seconds": self.wall_seconds if wall_split is None
               else float(sum(wall_split.values())),
               "status": self.status, "reason": self.reason,
               "checks": {k: c.to_json() for k, c in (self.checks or {}).items()},
               "metrics": metrics}
        if wall_split is not None:
            out["wall_split"] = {k: float(v) for k, v in wall_split.items()}
        return out

    def to_dataset(self):
        """The time series of docs/outputs.rst as an xarray Dataset."""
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
        # The robot's own series (the arm's joints, torques and load).
        extra = self.robot.dataset_variables(log)
        ds = ds.assign(extra)
        joints = [np.shape(values)[dims.index("joint")] for dims, values, _ in extra.values()
                  if "joint" in dims]
        if joints:
            ds = ds.assign_coords(joint=[f"q{i}" for i in range(1, joints[0] + 1)])
        return ds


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


def contact_events(log: LoopLog) -> list[tuple[float, int]]:
    """Contact events (time [s], code) of a run from its log's per-tick event slots.

    Parameters
    ----------
    log : the run's log; row k holds the events of the tick that began at
        ``log.time[k − 1]``, in order (codes as in :data:`sim.integrator.EVENT_NAMES`).
    """
    offsets, codes = log["event_times"][1:], log["event_codes"][1:]
    rows, slots = np.nonzero(codes)
    at = log.time[rows] + offsets[rows, slots]
    return [(float(t), int(c)) for t, c in zip(at, codes[rows, slots])]
