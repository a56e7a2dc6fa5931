"""The ``dribble`` command (:mod:`cli.main`; contract: docs/cli.rst).

The top layer: it parses the options, calls :mod:`analysis`, :mod:`sim` and
:mod:`reports`, and prints JSON or text.
"""
