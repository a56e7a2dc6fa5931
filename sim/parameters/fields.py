"""One parameter: its field metadata, the check of its value, the error.

Every value field of a parameter group is declared by :func:`parameter`,
which records the paper's symbol, the SI unit, the allowed range and the
value's type in the dataclass field's metadata. :func:`check_value` checks a
value against that metadata, for a file, a ``--set`` override and
:meth:`sim.ParameterSet.replace` alike; every violation raises
:class:`ParameterError` naming the dotted key and what is allowed.
"""

from __future__ import annotations

import math
from dataclasses import field
from typing import Any, Callable, Mapping

__all__ = ["ParameterError"]


class ParameterError(ValueError):
    """A parameter key or value that is not allowed.

    Parameters
    ----------
    key : str
        Dotted key of the offending parameter (or the file name for a
        malformed file).
    message : str
        What is wrong and what is allowed; the exception's text is
        ``"{key}: {message}"``.

    Attributes
    ----------
    key : str
        The ``key`` given.
    message : str
        The ``message`` given (the text without the key).
    """

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}")


#: A range check: (what is allowed, in words; the test of a value).
Check = tuple[str, Callable[[Any], bool]]

#: Range checks shared by many fields.
POSITIVE: Check = ("> 0", lambda x: x > 0)
NON_NEGATIVE: Check = (">= 0", lambda x: x >= 0)
SHARE: Check = ("in (0, 1]", lambda x: 0 < x <= 1)
UNIT_INTERVAL: Check = ("in [0, 1]", lambda x: 0 <= x <= 1)


def one_of(choices: tuple[str, ...]) -> Check:
    """The range check of a string field that takes one of ``choices``."""
    return f"one of {', '.join(choices)}", lambda x: x in choices


def parameter(symbol: str, unit: str, check: Check | None = None, kind: type = float):
    """A dataclass field of a parameter group, with its metadata.

    Parameters
    ----------
    symbol : str
        The paper's symbol (``"-"`` if none).
    unit : str
        The SI unit (``"-"`` for a number without one; a path or a name is
        ``"path"`` or ``"-"``).
    check : (str, callable), optional
        The allowed range in words and its test (None: any value of the type).
    kind : type
        ``float``, ``int`` or ``str``, the value's type.
    """
    return field(metadata={"symbol": symbol, "unit": unit, "check": check, "kind": kind})


def check_value(key: str, value: Any, meta: Mapping[str, Any]):
    """The value of a field, of its type and checked against its range.

    Parameters
    ----------
    key : str
        The dotted key, named in the error.
    value : object
        The value as read (a TOML value, a ``--set`` value or a Python one);
        an integer-valued float is taken for an ``int`` field, an ``int`` for
        a ``float`` one.
    meta : mapping
        The field's metadata (:func:`parameter`).

    Raises
    ------
    ParameterError
        For a value of the wrong type, a non-finite number or a value out of
        range.
    """
    kind = meta["kind"]
    unit = meta["unit"]
    if kind is str:
        if not isinstance(value, str):
            raise ParameterError(key, f"must be a string, got {value!r}")
    elif kind is int:
        if isinstance(value, bool) or not (isinstance(value, int) or
                                           (isinstance(value, float) and value.is_integer())):
            raise ParameterError(key, f"must be an integer, got {value!r}")
        value = int(value)
    else:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(key, f"must be a number [{unit}], got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(key, f"must be finite, got {value!r}")
    check = meta["check"]
    if check is not None and not check[1](value):
        unit_text = "" if unit == "-" else f" {unit}"
        raise ParameterError(key, f"got {value!r}; allowed: {check[0]}{unit_text}")
    return value
