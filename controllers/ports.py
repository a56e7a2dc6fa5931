"""Named layouts of the vectors that cross between blocks of the loop.

The closed loop is traced into one CasADi graph whose blocks (sensor,
observer, lateral laws, robot, ball) meet through flat vectors: the per-tick
input row, the loop state, the constant configuration, the impedance gains.
A :class:`Layout` declares such a vector once, as named fields in order, and
every block reads and writes it by name::

    GAINS = Layout("gains", [("stiffness", 6), ("damping", 36), ("share", 1)])
    parts = GAINS.split(vector)        # {"stiffness": vector[0:6], ...}
    vector = GAINS.pack(stiffness=k, damping=d, share=0.5)

so that no bare index leaves the module that declares the vector. A layout
works alike on numbers (numpy; for a 2-D array, on the columns of each row)
and on CasADi expressions (SX, MX, DM).

The lowest layer holds it because the control laws declare layouts of their
own (:class:`controllers.impedance.ImpedanceGains`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import casadi as ca
import numpy as np

__all__ = ["Layout", "LayoutError"]

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


class LayoutError(ValueError):
    """A vector or a part that does not fit its layout; the message says which field."""


class Layout:
    """The named fields of a flat vector, in order.

    Parameters
    ----------
    name : str
        What the vector is (for messages), e.g. ``"loop state"``.
    fields : iterable of (str, int)
        Each field's name and size [-], in the vector's order; sizes may be 0.

    Raises
    ------
    LayoutError
        For a repeated name or a size that is not a non-negative integer.
    """

    def __init__(self, name: str, fields: Iterable[tuple[str, int]]):
        self.name = name
        self.fields: tuple[tuple[str, int], ...] = tuple((str(f), int(n)) for f, n in fields)
        self._slices: dict[str, slice] = {}
        offset = 0
        for field, size in self.fields:
            if field in self._slices:
                raise LayoutError(f"{name}: field {field!r} declared twice")
            if size < 0:
                raise LayoutError(f"{name}: field {field!r} has size {size}; allowed: >= 0")
            self._slices[field] = slice(offset, offset + size)
            offset += size
        self.size = offset

    def __repr__(self) -> str:
        inner = ", ".join(f"{f}[{n}]" for f, n in self.fields)
        return f"Layout({self.name!r}: {inner}; {self.size} values)"

    def __eq__(self, other) -> bool:
        return isinstance(other, Layout) and self.fields == other.fields

    def __hash__(self) -> int:
        return hash(self.fields)

    def __contains__(self, field: str) -> bool:
        return field in self._slices

    def __iter__(self):
        return iter(name for name, _ in self.fields)

    @property
    def names(self) -> tuple[str, ...]:
        """The field names, in order."""
        return tuple(name for name, _ in self.fields)

    def slice(self, field: str) -> slice:
        """The positions of a field in the vector.

        Parameters
        ----------
        field : one of :attr:`names`.

        Raises
        ------
        LayoutError
            For a name the layout does not have (the names it has are listed).
        """
        try:
            return self._slices[field]
        except KeyError:
            raise LayoutError(f"{self.name}: no field {field!r}; it has: "
                              f"{', '.join(self.names)}") from None

    def index(self, field: str) -> int:
        """The position of a field of size 1.

        Parameters
        ----------
        field : one of :attr:`names`, of size 1.
        """
        s = self.slice(field)
        if s.stop - s.start != 1:
            raise LayoutError(f"{self.name}: field {field!r} has {s.stop - s.start} values, "
                              f"not one")
        return s.start

    def size_of(self, field: str) -> int:
        """The number of values of a field.

        Parameters
        ----------
        field : one of :attr:`names`.
        """
        s = self.slice(field)
        return s.stop - s.start

    def then(self, name: str, other: "Layout") -> "Layout":
        """This layout's fields followed by those of ``other``.

        Parameters
        ----------
        name : the name of the joined layout.
        other : the layout appended (its names must differ from these).
        """
        return Layout(name, self.fields + other.fields)

    def _length(self, vector) -> int:
        if isinstance(vector, _CASADI_TYPES):
            if vector.shape[1] != 1:
                raise LayoutError(f"{self.name}: expected a column vector of {self.size} "
                                  f"values, got a {vector.shape[0]}x{vector.shape[1]} matrix")
            return vector.shape[0]
        return np.shape(vector)[-1]

    def split(self, vector) -> dict:
        """The fields of a vector by name (views, not copies, for numpy).

        Parameters
        ----------
        vector : (:attr:`size`,) numbers or a CasADi column, or a 2-D numpy
            array of rows of :attr:`size` values (each field then a block of
            columns).

        Raises
        ------
        LayoutError
            When the vector does not have :attr:`size` values.
        """
        n = self._length(vector)
        if n != self.size:
            raise LayoutError(f"{self.name}: expected {self.size} values, got {n}")
        if isinstance(vector, _CASADI_TYPES) or np.ndim(vector) == 1:
            return {field: vector[s] for field, s in self._slices.items()}
        return {field: vector[..., s] for field, s in self._slices.items()}

    def pack(self, parts: Mapping | None = None, **named):
        """The vector of given fields, in the layout's order.

        Parameters
        ----------
        parts : mapping of field name → value, optional.
        **named : more fields by keyword.

        Every field must be given exactly once with its size (a number for a
        field of size 1). With a CasADi expression among the parts the result
        is a CasADi column (``vertcat``), else a numpy vector.

        Raises
        ------
        LayoutError
            For a missing, unknown or wrongly sized field.
        """
        given = dict(parts or {})
        given.update(named)
        unknown = sorted(set(given) - set(self._slices))
        if unknown:
            raise LayoutError(f"{self.name}: no field {', '.join(map(repr, unknown))}; it has: "
                              f"{', '.join(self.names)}")
        missing = [f for f in self.names if f not in given]
        if missing:
            raise LayoutError(f"{self.name}: missing {', '.join(map(repr, missing))}")
        symbolic = any(isinstance(v, _CASADI_TYPES) for v in given.values())
        out = []
        for field, size in self.fields:
            value = given[field]
            if isinstance(value, _CASADI_TYPES):
                got = value.numel()
                value = ca.vec(value)
            else:
                value = np.ravel(np.asarray(value, dtype=float))
                got = value.size
            if got != size:
                raise LayoutError(f"{self.name}: field {field!r} takes {size} values, got {got}")
            out.append(value)
        if symbolic:
            return ca.vertcat(*out) if out else ca.DM.zeros(0)
        return np.concatenate(out) if out else np.zeros(0)

    def zeros(self, rows: int | None = None) -> np.ndarray:
        """A vector (or ``rows`` rows) of zeros of :attr:`size` values.

        Parameters
        ----------
        rows : the number of rows of a 2-D array (default: one 1-D vector).
        """
        return np.zeros(self.size if rows is None else (rows, self.size))

    def symbol(self, kind=ca.SX):
        """A symbolic column of :attr:`size` entries named after the layout.

        Parameters
        ----------
        kind : ``casadi.SX`` or ``casadi.MX``.
        """
        return kind.sym(self.name.replace(" ", "_"), self.size)
