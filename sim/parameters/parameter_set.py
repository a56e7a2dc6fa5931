"""The complete parameter set: its groups, its dotted keys, its checks as a whole.

:class:`ParameterSet` holds one of each group of :mod:`sim.parameters.groups`.
A set is only ever built checked: :meth:`ParameterSet.from_dict` from a
nested tree (every key present, none other, each value checked by
:func:`sim.parameters.fields.check_value`) and :meth:`ParameterSet.replace`
for a copy with some keys replaced; both then check the constraints that
join several keys. The schema's dotted keys are listed by :func:`leaf_keys`
(file order), :func:`numeric_keys` (those a sweep may vary) and
:func:`field_metadata` (one key's symbol, unit, range and type).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from functools import lru_cache
from typing import Any, Mapping

from sim.parameters.fields import POSITIVE, ParameterError, check_value, parameter
from sim.parameters.groups import (BallParams, FloorParams, HandParams, ImpedanceParams,
                                   LateralParams, ObserverParams, RobotParams, SensorParams,
                                   TrajectoryParams, VerdictParams)

__all__ = ["ParameterSet"]


@dataclass(frozen=True)
class ParameterSet:
    """A complete, validated parameter set (docs/parameters.rst)."""

    gravity: float = parameter("g", "m/s²", POSITIVE)
    """g, gravitational acceleration along -z [m/s²]."""
    ball: BallParams = field(default_factory=BallParams)
    """The ball: mass, radius, inertia (``ball.*``)."""
    floor: FloorParams = field(default_factory=FloorParams)
    """Floor contact: Hunt-Crossley normal law and LuGre friction (``floor.*``)."""
    hand: HandParams = field(default_factory=HandParams)
    """The elastic hand: fingers, their geometry and friction (``hand.*``)."""
    trajectory: TrajectoryParams = field(default_factory=TrajectoryParams)
    """The periodic vertical hand trajectory z_H(t) (``trajectory.*``)."""
    robot: RobotParams = field(default_factory=RobotParams)
    """Mounting of the arm and the limits of the hand motion (``robot.*``)."""
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)
    """The full robot's Cartesian impedance controller (``impedance.*``)."""
    sensor: SensorParams = field(default_factory=SensorParams)
    """The wrist force/torque sensor: rate and noise (``sensor.*``)."""
    observer: ObserverParams = field(default_factory=ObserverParams)
    """The force-only ball observer: filters, contact correction and model (``observer.*``)."""
    lateral: LateralParams = field(default_factory=LateralParams)
    """Lateral set-point and PID tilt gains (``lateral.*``)."""
    verdict: VerdictParams = field(default_factory=VerdictParams)
    """Tolerances of a simulation run's checks (``verdict.*``)."""

    # --- access by dotted key ---------------------------------------------

    def get(self, key: str) -> Any:
        """Value of a dotted key, e.g. ``"trajectory.amplitude"``."""
        node: Any = self
        for part in key.split("."):
            if not dataclasses.is_dataclass(node) or part not in _field_names(node):
                raise unknown_key(key)
            node = getattr(node, part)
        if dataclasses.is_dataclass(node):
            raise ParameterError(key, "is a group, not a value")
        return node

    def replace(self, **dotted: Any) -> "ParameterSet":
        """A validated copy with dotted keys replaced, e.g.
        ``p.replace(**{"trajectory.amplitude": 0.1})``.

        Each new value is checked like a value of a file, and the constraints
        between keys are checked on the result (sweeps call this at every grid
        point, so it replaces along the dotted path instead of rebuilding)."""
        out = self
        for key, value in dotted.items():
            out = _replace_path(out, key.split("."), key, value)
        _check_cross_constraints(out)
        return out

    def to_dict(self) -> dict:
        """Nested plain dictionary, as in the TOML file."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, tree: Mapping[str, Any]) -> "ParameterSet":
        """Build and validate a complete set from a nested mapping.

        Parameters
        ----------
        tree : mapping
            Nested tables as in the TOML file; every key of the schema must be
            present, none other.

        Raises
        ------
        ParameterError
            For a missing or unknown key, a wrong type, a value out of range or
            a violated constraint between keys.
        """
        params = _build(cls, tree, prefix="")
        _check_cross_constraints(params)
        return params


# --- the dotted keys ---------------------------------------------------------


def leaf_keys(cls=ParameterSet, prefix: str = "") -> list[str]:
    """Every dotted value key of the schema, in file order.

    Parameters
    ----------
    cls : type
        The group whose keys are listed (default: the whole set).
    prefix : str
        Put before each key (the group's own dotted path and a dot).
    """
    keys = []
    for f in fields(cls):
        if f.default_factory is not dataclasses.MISSING and dataclasses.is_dataclass(f.default_factory):
            keys += leaf_keys(f.default_factory, prefix + f.name + ".")
        else:
            keys.append(prefix + f.name)
    return keys


def numeric_keys() -> list[str]:
    """Dotted keys whose values are numbers (the ones a sweep may vary)."""
    return [k for k in leaf_keys() if field_metadata(k)["kind"] in (int, float)]


@lru_cache(maxsize=None)
def field_metadata(key: str) -> Mapping[str, Any]:
    """Symbol, unit, range check and type of a dotted key."""
    cls: Any = ParameterSet
    parts = key.split(".")
    for i, part in enumerate(parts):
        known = {f.name: f for f in fields(cls)}
        if part not in known:
            raise unknown_key(key)
        f = known[part]
        if i < len(parts) - 1:
            if f.default_factory is dataclasses.MISSING or not dataclasses.is_dataclass(f.default_factory):
                raise unknown_key(key)
            cls = f.default_factory
        else:
            if f.default_factory is not dataclasses.MISSING and dataclasses.is_dataclass(f.default_factory):
                raise ParameterError(key, "is a group, not a value")
            return f.metadata
    raise ParameterError(key, "empty key")


def unknown_key(key: str) -> ParameterError:
    """The error of a dotted ``key`` that the schema does not have: the
    nearest keys it has (``dribble params`` lists them all)."""
    return ParameterError(key, f"unknown key; {_nearest(key, leaf_keys())}")


def _nearest(name: str, known) -> str:
    """'did you mean …' with the closest of ``known`` (difflib's ratio): the
    last part within its group where the group exists, else the whole key;
    without a close one, the group's keys or where to find them all."""
    import difflib
    known = list(known)
    group, _, last = name.rpartition(".")
    within = [k[len(group) + 1:] for k in known if group and k.startswith(group + ".")]
    if within:
        close = [f"{group}.{m}" for m in difflib.get_close_matches(last, within, n=2, cutoff=0.6)]
    else:
        close = difflib.get_close_matches(name, known, n=2, cutoff=0.75)
    if close:
        return "did you mean " + " or ".join(close) + "?"
    if within:
        return f"allowed in [{group}]: " + ", ".join(within)
    return f"none of the {len(known)} keys is close (dribble params lists them)"


# --- building and checking -------------------------------------------------


def _field_names(obj) -> set[str]:
    return {f.name for f in fields(obj)}


def _build(cls, tree: Mapping[str, Any], prefix: str):
    """The group ``cls`` of a nested tree, each value checked (``prefix``: the
    group's dotted path and a dot)."""
    if not isinstance(tree, Mapping):
        raise ParameterError(prefix.rstrip(".") or "<root>", "must be a table")
    known = {f.name: f for f in fields(cls)}
    for name in tree:
        if name not in known:
            key = prefix + name
            raise ParameterError(key, f"unknown key; {_nearest(key, leaf_keys())}")
    values = {}
    for name, f in known.items():
        key = prefix + name
        if name not in tree:
            raise ParameterError(key, "missing")
        value = tree[name]
        if dataclasses.is_dataclass(f.default_factory if f.default_factory is not dataclasses.MISSING else None):
            values[name] = _build(f.default_factory, value, key + ".")
        else:
            values[name] = check_value(key, value, f.metadata)
    return cls(**values)


def _replace_path(node, parts: list[str], key: str, value: Any):
    """A copy of a parameter group with the value at ``parts`` replaced and checked."""
    if not dataclasses.is_dataclass(node) or parts[0] not in _field_names(node):
        raise unknown_key(key)
    f = next(f for f in fields(node) if f.name == parts[0])
    child = getattr(node, parts[0])
    if len(parts) == 1:
        if dataclasses.is_dataclass(child):
            raise ParameterError(key, "is a group, not a value")
        return dataclasses.replace(node, **{parts[0]: check_value(key, value, f.metadata)})
    return dataclasses.replace(node, **{parts[0]: _replace_path(child, parts[1:], key, value)})


def _check_cross_constraints(p: ParameterSet) -> None:
    """Check the constraints that involve several keys of the set ``p``."""
    for group in ("floor", "hand"):
        fr = getattr(p, group).friction
        if fr.mu_s < fr.mu_c:
            raise ParameterError(f"{group}.friction.mu_s",
                                 f"got {fr.mu_s!r}; allowed: >= {group}.friction.mu_c = {fr.mu_c!r}")
    if p.robot.reach_min >= p.robot.reach_max:
        raise ParameterError("robot.reach_min", f"got {p.robot.reach_min!r} m; allowed: < "
                                                f"robot.reach_max = {p.robot.reach_max!r} m")
    if not p.robot.reach_min < p.lateral.distance < p.robot.reach_max:
        raise ParameterError("lateral.distance",
                             f"got {p.lateral.distance!r} m; allowed: inside the reach "
                             f"({p.robot.reach_min!r}, {p.robot.reach_max!r}) m")
    if p.hand.contact_distance > p.hand.finger_length:
        raise ParameterError("hand.contact_distance",
                             f"got {p.hand.contact_distance!r} m; allowed: (0, hand.finger_length "
                             f"= {p.hand.finger_length!r}] m")
    traj = p.trajectory
    if traj.shape == "file":
        loaded = traj.loaded_file()
        if abs(traj.period - loaded.period) > 1e-12 * loaded.period:
            raise ParameterError("trajectory.period",
                                 f"got {traj.period!r} s; a file trajectory keeps its own period "
                                 f"({loaded.period!r} s in {loaded.path})")
    elif traj.file:
        raise ParameterError("trajectory.file",
                             f"set to {traj.file!r} but trajectory.shape is {traj.shape!r}; "
                             "play a file back with trajectory.shape=file")
    # The hand must never press the ball into the floor: its lowest point stays
    # above the top of a ball lying on the floor.
    clearance = 2.0 * p.ball.radius
    if traj.lowest_height <= clearance and traj.shape == "file":
        raise ParameterError("trajectory.file",
                             f"{traj.file}: the hand goes down to {traj.lowest_height:.4g} m, into "
                             f"the ball lying on the floor; allowed: above 2*ball.radius = "
                             f"{clearance!r} m")
    if traj.lowest_height <= clearance:
        dip = 0.25 if traj.shape == "paper" else 1.0
        a_max = (traj.offset - clearance) / dip
        if a_max > 0:
            raise ParameterError(
                "trajectory.amplitude",
                f"got {traj.amplitude!r} m, which drives the {traj.shape!r} hand down to "
                f"{traj.lowest_height:.4g} m, into the ball lying on the floor; allowed: "
                f"< {a_max:.4g} m for trajectory.offset = {traj.offset!r} m and ball.radius "
                f"= {p.ball.radius!r} m")
        raise ParameterError(
            "trajectory.offset",
            f"got {traj.offset!r} m; allowed: > 2*ball.radius = {clearance!r} m")
