"""Directives of the site generated from the code (registered by dribble_docs).

* ``.. dribble-parameters::`` — every key of the parameter schema
  (:mod:`sim.parameters`: ``leaf_keys``, ``field_metadata``, ``provenance``,
  ``default_parameters``) with symbol, unit, default, allowed range, type and
  provenance, one table per group;
* ``.. dribble-cli::`` — every subcommand of the real argparse parser of
  ``cli/main.py`` with its usage and options;
* ``.. dribble-dataset:: NAME`` — the dimensions, coordinates, variables and
  attributes of the dataset that ``output_examples.NAME()`` builds at
  doc-build time;
* ``.. dribble-json:: NAME`` — the keys of the JSON file that
  ``output_examples.NAME()`` writes;
* ``.. dribble-report-files::`` — the file names of :mod:`reports.layout`.
"""

from __future__ import annotations

import argparse
import json

from docutils.parsers.rst import directives
from sphinx.util.docutils import SphinxDirective


def _cell(text) -> str:
    """One list-table cell (single line, reST-safe)."""
    text = " ".join(str(text).split())
    return text.replace("|", "\\|").replace("*", "\\*").replace("`", "'") if text else " "


def _literal(text) -> str:
    text = str(text)
    return f"``{text}``" if text.strip() else " "


def _table(header: list[str], rows: list[list[str]], widths: str | None = None) -> str:
    out = [".. list-table::", "   :header-rows: 1", "   :class: dribble-table"]
    if widths:
        out.append(f"   :widths: {widths}")
    out.append("")
    for row in [header] + rows:
        out.append(f"   * - {row[0]}")
        out += [f"     - {c}" for c in row[1:]]
    return "\n".join(out) + "\n"


class _Generated(SphinxDirective):
    has_content = False

    def text(self) -> str:
        raise NotImplementedError

    def run(self):
        from docutils import nodes
        from docutils.statemachine import StringList
        from sphinx.util.nodes import nested_parse_with_titles

        node = nodes.Element()
        source = f"<{self.name} in {self.env.docname}>"
        nested_parse_with_titles(self.state, StringList(self.text().splitlines(), source), node)
        return node.children


class ParameterTable(_Generated):
    """Every key of the parameter schema."""

    def text(self) -> str:
        from sim.parameters import default_parameters, field_metadata, leaf_keys, provenance

        defaults, comments = default_parameters(), provenance()
        groups: dict[str, list[str]] = {}
        for key in leaf_keys():
            groups.setdefault(key.rpartition(".")[0] or "(top level)", []).append(key)
        out = []
        for group, keys in groups.items():
            out.append(f"``{group}``\n" + "~" * (len(group) + 4) + "\n")
            rows = []
            for key in keys:
                meta = field_metadata(key)
                check = meta.get("check")
                comment = comments.get(key, "")
                if comment.startswith("["):
                    comment = comment.split("]", 1)[1].strip()
                value = defaults.get(key)
                rows.append([_literal(key), _cell(meta["symbol"]), _cell(meta["unit"]),
                             _literal(repr(value) if isinstance(value, str) else f"{value:g}"
                                      if isinstance(value, float) else value),
                             _cell(check[0] if check else "any"),
                             _cell(meta["kind"].__name__), _cell(comment)])
            out.append(_table(["key", "symbol", "unit", "default", "allowed", "type",
                               "provenance and reasoning"], rows, "14 6 7 8 8 5 52"))
        return "\n".join(out)


def _subcommands(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            for name, sub in action.choices.items():
                yield name, helps.get(name, ""), sub


class CommandLine(_Generated):
    """Every subcommand of ``dribble``, from its argparse parser."""

    def text(self) -> str:
        from cli.main import _DESCRIPTIONS, _parser

        parser = _parser()
        out = [parser.description or "", "",
               "::", "", "    " + parser.format_usage().strip().replace("\n", "\n    "), ""]
        for name, summary, sub in _subcommands(parser):
            title = f"``dribble {name}``"
            description, examples = _DESCRIPTIONS.get(name, (_cell(summary).capitalize() + ".",
                                                             []))
            out += [title, "-" * len(title), "", description, "", "::", "",
                    "    " + sub.format_usage().strip().replace("\n", "\n    "), ""]
            rows = []
            for action in sub._actions:
                if isinstance(action, argparse._HelpAction):
                    continue
                flags = ", ".join(action.option_strings) or action.dest
                metavar = action.metavar or (action.dest.upper() if action.nargs != 0 else "")
                if action.choices:
                    metavar = "|".join(map(str, action.choices))
                default = "" if action.default in (None, False, [], argparse.SUPPRESS) \
                    else action.default
                notes = []
                if action.required:
                    notes.append("required")
                if isinstance(action, argparse._AppendAction) and \
                        "repeatable" not in (action.help or ""):
                    notes.append("repeatable")
                rows.append([_literal(flags), _literal(metavar) if action.nargs != 0 else " ",
                             _literal(default) if default != "" else " ",
                             _cell("; ".join(filter(None, [action.help or "", *notes])))])
            out.append(_table(["option", "value", "default", "meaning"], rows, "18 18 10 54"))
            if examples:
                out += ["", "Examples::", ""] + [f"    {e}" for e in examples] + [""]
        return "\n".join(out)


def _attrs(attrs: dict, limit: int = 90) -> str:
    parts = []
    for k, v in attrs.items():
        v = " ".join(str(v).split())
        parts.append(f"{k}: {v[:limit] + ' …' if len(v) > limit else v}")
    return _cell("; ".join(parts))


class Dataset(_Generated):
    """The structure of a dataset built at doc-build time."""

    required_arguments = 1

    def text(self) -> str:
        import output_examples

        ds = getattr(output_examples, self.arguments[0])()
        dims = ", ".join(f"``{d}`` ({n} here)" for d, n in ds.sizes.items())
        out = [f"Dimensions: {dims}.", ""]
        rows = []
        for kind, items in (("coordinate", ds.coords.items()), ("variable", ds.data_vars.items())):
            for name, var in items:
                rows.append([_literal(name), kind, _cell(", ".join(var.dims) or "scalar"),
                             _literal(var.dtype), _attrs(var.attrs)])
        out.append(_table(["name", "kind", "dimensions", "type", "attributes"], rows,
                          "20 10 20 8 42"))
        out += ["", "Global attributes:", ""]
        out.append(_table(["attribute", "value (as built here, shortened)"],
                          [[_literal(k), _attrs({"": v})[2:]] for k, v in ds.attrs.items()],
                          "20 80"))
        return "\n".join(out)


class JsonKeys(_Generated):
    """The top-level keys of a JSON file written at doc-build time."""

    required_arguments = 1

    def text(self) -> str:
        import output_examples

        data = getattr(output_examples, self.arguments[0])()
        rows = []
        for key, value in data.items():
            if isinstance(value, list):
                shape = f"list of {len(value)}"
            elif isinstance(value, dict):
                shape = "object: " + ", ".join(list(value)[:12]) + (" …" if len(value) > 12 else "")
            else:
                shape = type(value).__name__ + f" ({json.dumps(value)[:40]})"
            rows.append([_literal(key), _cell(shape)])
        return _table(["key", "value (as written here)"], rows, "20 80")


class ReportFiles(_Generated):
    """The names of :mod:`reports.layout`."""

    def text(self) -> str:
        import reports.layout as layout

        rows = [[_literal(name), _literal(getattr(layout, name))] for name in layout.__all__]
        return _table(["constant", "file or folder"], rows, "40 60")


def register(app):
    app.add_directive("dribble-parameters", ParameterTable)
    app.add_directive("dribble-cli", CommandLine)
    app.add_directive("dribble-dataset", Dataset)
    app.add_directive("dribble-json", JsonKeys)
    app.add_directive("dribble-report-files", ReportFiles)
