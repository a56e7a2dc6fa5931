"""Reports: figures and tables of the analysis results (``dribble report``).

Architecture of the toolkit::

    sim  ->  analysis / controllers  ->  reports

Reports sit at the end of the chain and only *read* results: they call the
public API of :mod:`analysis` (e.g. :class:`analysis.FixedPointSolver`) and
:mod:`sim` to obtain orbits, time series and parameters, and turn them into
PNG figures, CSV/HTML tables and JSON data. Nothing in :mod:`sim`,
:mod:`analysis` or :mod:`controllers` depends on this package.

* :mod:`reports.figures` draws: result arrays in, matplotlib figures out.
* :mod:`reports.builder` computes the results once and writes the report
  directory (``index.html``, figures, tables, ``orbit.json``,
  ``manifest.json``).
"""

from reports.builder import build_report

__all__ = ["build_report"]
