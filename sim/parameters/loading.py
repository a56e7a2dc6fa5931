"""Resolving a parameter set: the shipped defaults, a user's file, ``--set``.

The defaults ship with the package in ``sim/default_params.toml``, each key
commented with its unit and provenance (:func:`provenance`). A user's TOML
file may name only some keys: it is merged over the defaults; then single
keys are overridden (``--set KEY=VALUE``, read by :func:`parse_assignment`);
with ``trajectory.shape = "file"`` the trajectory file brings its period and
its co-designed finger parameters unless the user set them. The result is
checked once, as a whole (:meth:`sim.ParameterSet.from_dict`).
"""

from __future__ import annotations

import os
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from controllers.trajectory_file import TrajectoryFileError, read_trajectory_file
from sim.parameters.fields import ParameterError
from sim.parameters.parameter_set import ParameterSet, unknown_key

__all__ = ["default_parameters", "load_parameters", "parse_assignment", "SHIPPED_PARAMETER_FILES",
           "parameter_file"]

#: The parameter files the toolkit ships, by name: ``--params NAME`` finds
#: them from any directory (``dribble params --list``).
SHIPPED_PARAMETER_FILES = {
    "lwr-task": Path(__file__).resolve().parents[1] / "robot" / "lwr_task.toml",
}


def parameter_file(name_or_path: str | Path) -> Path:
    """The file ``--params`` names: an existing path as it is, else a shipped
    file by name (:data:`SHIPPED_PARAMETER_FILES`).

    Parameters
    ----------
    name_or_path : str or Path
        A path to a TOML file, or a shipped file's name (e.g. ``"lwr-task"``).

    Raises
    ------
    ParameterError
        Naming the path when it is neither a file nor a shipped name, with the
        shipped names.
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    if str(name_or_path) in SHIPPED_PARAMETER_FILES:
        return SHIPPED_PARAMETER_FILES[str(name_or_path)]
    raise ParameterError(str(name_or_path), "parameter file not found; shipped files by name: "
                                            + ", ".join(SHIPPED_PARAMETER_FILES))


def _assign(tree: dict, key: str, value: Any) -> None:
    parts = key.split(".")
    node = tree
    for i, part in enumerate(parts[:-1]):
        child = node.get(part) if isinstance(node, dict) else None
        if not isinstance(child, dict):
            raise unknown_key(key)
        node = child
    if not isinstance(node, dict) or parts[-1] not in node:
        raise unknown_key(key)
    if isinstance(node[parts[-1]], dict):
        raise ParameterError(key, "is a group, not a value")
    node[parts[-1]] = value


def _merge(base: dict, override: Mapping[str, Any], prefix: str = "") -> None:
    for name, value in override.items():
        key = prefix + name
        if name not in base:
            raise unknown_key(key)
        if isinstance(base[name], dict):
            if not isinstance(value, Mapping):
                raise ParameterError(key, "must be a table of values")
            _merge(base[name], value, key + ".")
        else:
            if isinstance(value, Mapping):
                raise ParameterError(key, "is a value, not a table")
            base[name] = value


def _default_text() -> str:
    """The shipped defaults, ``sim/default_params.toml``, as text."""
    return resources.files("sim").joinpath("default_params.toml").read_text(encoding="utf-8")


def _default_tree() -> dict:
    return tomllib.loads(_default_text())


def provenance() -> dict[str, str]:
    """The comment of every key in the shipped defaults: unit and source."""
    out, section = {}, ""
    for line in _default_text().splitlines():
        stripped = line.strip()
        if stripped.startswith("["):
            section = stripped.split("]")[0].strip("[") + "."
            continue
        if "=" in stripped and not stripped.startswith("#"):
            name = stripped.split("=")[0].strip()
            comment = stripped.split("#", 1)[1].strip() if "#" in stripped else ""
            out[(section + name) if section else name] = comment
    return out


def parse_assignment(text: str) -> tuple[str, Any]:
    """Parse ``KEY=VALUE`` of ``--set``; the value is read as a TOML value,
    falling back to a bare string (so ``trajectory.shape=sine`` works).

    Parameters
    ----------
    text : str
        The assignment ``KEY=VALUE``; spaces around the key and the value are
        dropped. The key is not checked here.

    Returns
    -------
    tuple of (str, value)
        The dotted key and the parsed value.

    Raises
    ------
    ParameterError
        Without ``=`` or with an empty key.
    """
    if "=" not in text:
        raise ParameterError(text, "expected KEY=VALUE, e.g. trajectory.amplitude=0.1")
    key, raw = (s.strip() for s in text.split("=", 1))
    if not key:
        raise ParameterError(text, "expected KEY=VALUE with a non-empty key")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def default_parameters() -> ParameterSet:
    """The shipped default set (docs/parameters.rst)."""
    return ParameterSet.from_dict(_default_tree())


def load_parameters(path: str | Path | None = None,
                    overrides: Mapping[str, Any] | None = None) -> ParameterSet:
    """Resolve a parameter set: defaults, then a partial TOML file, then overrides.

    Parameters
    ----------
    path : str or Path, optional
        TOML file merged over the defaults (it may name only some keys), or
        the name of a shipped one (:data:`SHIPPED_PARAMETER_FILES`).
    overrides : mapping of dotted key to value, optional
        Single values applied last, as ``--set`` does.

    Raises
    ------
    ParameterError
        For a malformed file, an unknown key, a wrong type or a value out of range.
    """
    tree = _default_tree()
    explicit: set[str] = set(overrides or {})
    if path is not None:
        path = parameter_file(path)
        try:
            user = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ParameterError(str(path), "parameter file not found") from None
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ParameterError(str(path), f"not a valid TOML file ({exc})") from None
        # A trajectory file named in a parameter file is relative to that file.
        named = user.get("trajectory", {}).get("file") if isinstance(user.get("trajectory"), Mapping) \
            else None
        if isinstance(named, str) and named and not os.path.isabs(named):
            user["trajectory"]["file"] = str(path.parent / named)
        _merge(tree, user)
        explicit |= set(_dotted_keys(user))
    for key, value in (overrides or {}).items():
        _assign(tree, key, value)
    _apply_trajectory_file(tree, explicit)
    return ParameterSet.from_dict(tree)


def _dotted_keys(tree: Mapping, prefix: str = "") -> list[str]:
    out = []
    for name, value in tree.items():
        if isinstance(value, Mapping):
            out += _dotted_keys(value, prefix + name + ".")
        else:
            out.append(prefix + name)
    return out


def _apply_trajectory_file(tree: dict, explicit: set[str]) -> None:
    """With trajectory.shape = "file": the file's period, and its co-designed
    finger parameters unless the user set them."""
    traj = tree.get("trajectory", {})
    if traj.get("shape") != "file" or not isinstance(traj.get("file"), str) or not traj["file"]:
        return
    try:
        loaded = read_trajectory_file(traj["file"])
    except TrajectoryFileError as exc:
        raise ParameterError("trajectory.file", str(exc)) from None
    traj["file"] = loaded.path
    if "trajectory.period" not in explicit:
        traj["period"] = loaded.period
    for key, value in (loaded.hand or {}).items():
        if f"hand.{key}" not in explicit:
            tree["hand"][key] = value
