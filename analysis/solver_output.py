"""Solver output kept off the terminal: what CasADi and IPOPT print during a
solve is captured, counted and logged once.

IPOPT steps into regions where the Taylor steps are undefined (a square root
of a negative penetration, say) and backs off; CasADi then prints one
``WARNING("... NaN detected ...")`` line per evaluation. Those lines are a
normal part of a line search, not a failure, and a report build printed 46
of them. :func:`captured_solver_output` collects them; the caller keeps the
count and the first line, and the log (logger ``analysis.solver_output``, at
INFO) gets one line per solve.
"""

from __future__ import annotations

import contextlib
import io
import logging
from dataclasses import dataclass

__all__ = ["SolverOutput", "captured_solver_output"]

_LOG = logging.getLogger(__name__)


@dataclass
class SolverOutput:
    """What one solve printed (:func:`captured_solver_output`)."""

    text: str = ""
    """Everything written to stdout and stderr during the solve."""

    @property
    def warnings(self) -> int:
        """The number of CasADi ``WARNING`` lines [-]."""
        return sum("WARNING" in line for line in self.text.splitlines())

    @property
    def first_warning(self) -> str | None:
        """The first ``WARNING`` line, or None."""
        return next((line.strip() for line in self.text.splitlines() if "WARNING" in line), None)


@contextlib.contextmanager
def captured_solver_output(label: str):
    """Capture what a solve prints (CasADi writes through Python's streams);
    on exit, log the count of its warnings and the first one.

    Parameters
    ----------
    label : str
        What is solved, for the log line.

    Yields
    ------
    SolverOutput
        Filled when the block ends.
    """
    out, buffer = SolverOutput(), io.StringIO()
    try:
        with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(buffer):
            yield out
    finally:
        out.text = buffer.getvalue()
        if out.warnings:
            _LOG.info("%s: %d solver warning(s), the first: %s", label, out.warnings,
                      out.first_warning)
