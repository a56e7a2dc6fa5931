"""The ``dribble`` command (:mod:`cli.main`; contract: ``shared/spec/INTERFACE.md``).

The top layer: it parses the options, calls :mod:`analysis`, :mod:`sim` and
:mod:`reports`, and prints JSON or text.
"""
