"""Orbit metrics (MODEL.md Section 3) of a periodic orbit over one orbit period kT."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from sim import HybridTrajectory, VerticalModel
from sim.vertical import FLOOR, HAND

__all__ = ["OrbitMetrics", "orbit_metrics", "refined_peak"]


@dataclass(frozen=True)
class OrbitMetrics:
    """Metrics of one period kT of an orbit (totals over the k hand periods)."""

    apex_height: float
    """Highest position of the ball centre [m]."""
    peak_hand_force: float
    """max |F_H|, peak finger force on the ball [N]."""
    peak_floor_force: float
    """max F_F, peak floor force [N]."""
    hand_contact_time: float
    """Total duration of hand contact [s]."""
    floor_contact_time: float
    """Total duration of floor contact [s]."""
    hand_work: float
    """W_H = ∫ (−F_H)(−dz_H/dt) dt, energy the hand injects [J]."""
    floor_dissipation: float
    """−∫ F_F·v dt, energy dissipated in the floor [J]."""
    peak_hand_power: float
    """max |F_H·dz_H/dt| [W]."""
    hand_contacts: int
    """Number of hand contacts."""
    floor_contacts: int
    """Number of floor contacts."""

    def to_dict(self) -> dict:
        return asdict(self)


def refined_peak(times: np.ndarray, values: np.ndarray) -> float:
    """Maximum of a sampled smooth signal, refined by a parabola through the
    largest sample and its neighbours (exact for a quadratic)."""
    i = int(np.argmax(values))
    if 0 < i < values.size - 1:
        t0, t1, t2 = times[i - 1:i + 2]
        y0, y1, y2 = values[i - 1:i + 2]
        # Vertex of the interpolating parabola (non-uniform spacing).
        d1 = (y1 - y0) / (t1 - t0)
        d2 = (y2 - y1) / (t2 - t1)
        curvature = (d2 - d1) / (t2 - t0)
        if curvature < 0:
            slope = d1 - curvature * (t1 - t0)
            t_star = t1 - slope / (2 * curvature)
            if t0 <= t_star <= t2:
                return float(y1 + slope * (t_star - t1) + curvature * (t_star - t1) ** 2)
    return float(values[i])


def orbit_metrics(model: VerticalModel, traj: HybridTrajectory) -> OrbitMetrics:
    """Metrics of a trajectory that spans exactly one period of an orbit."""
    # Peaks are refined segment by segment: each segment is smooth, so no
    # parabola spans a contact switch.
    apex = -np.inf
    peak_hand = peak_floor = peak_power = 0.0
    for seg in traj.segments:
        apex = max(apex, refined_peak(seg.times, seg.samples[0]))
        if not any(seg.mode):
            continue
        s = model.signals(seg.times, seg.samples, traj.p)
        if seg.mode[HAND]:
            peak_hand = max(peak_hand, refined_peak(seg.times, -s["hand_force"]))
            peak_power = max(peak_power, refined_peak(
                seg.times, np.abs(s["hand_force"] * s["hand_velocity"])))
        if seg.mode[FLOOR]:
            peak_floor = max(peak_floor, refined_peak(seg.times, s["floor_force"]))
    work, dissipation = traj.quadratures
    return OrbitMetrics(
        apex_height=float(apex),
        peak_hand_force=float(peak_hand),
        peak_floor_force=float(peak_floor),
        hand_contact_time=traj.contact_time(HAND),
        floor_contact_time=traj.contact_time(FLOOR),
        hand_work=float(work),
        floor_dissipation=float(dissipation),
        peak_hand_power=float(peak_power),
        hand_contacts=traj.entries(HAND) + _open_contact(traj, HAND),
        floor_contacts=traj.entries(FLOOR) + _open_contact(traj, FLOOR),
    )


def _open_contact(traj: HybridTrajectory, contact: int) -> int:
    """1 if the contact lasts through the whole trajectory without a switch
    (e.g. a ball resting on the floor), else 0."""
    switched = any(c == contact for _, c, _ in traj.events)
    return int(not switched and traj.segments[0].mode[contact])
