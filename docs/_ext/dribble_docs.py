"""Local Sphinx extension of the elastic-dribbling site.

* Docstrings: ``|x|`` in the toolkit's docstrings is an absolute value, not a
  reST substitution; it is escaped before docutils reads it. A constant
  re-exported by a package gets the ``#:`` comment of its own module.
* Cross-references: a reference to a name by its module (``analysis.sweep.
  run_region``) or relative to the module it is written in resolves to the
  page of the re-exported name (``analysis.run_region``). A reference that
  names no documented object is still checked: if it names an object that
  exists (imported at build time: a private helper, an infrastructure
  module's function, another library's class) it is shown as code without a
  link; if it names nothing at all it stays a warning, hence an error of the
  build (``-W``).
* Directives generated from the code, so that the pages cannot drift:
  ``dribble-parameters`` (the parameter schema), ``dribble-cli`` (the
  argparse parsers of ``cli/main.py``), ``dribble-dataset`` (the structure of
  a dataset built at doc-build time) and ``dribble-report-files``
  (``reports.layout``).
"""

from __future__ import annotations

import importlib
import inspect
import re

from docutils import nodes

import api_pages

_LITERAL = re.compile(r"(``.+?``|`[^`]+`)")
_BAR = re.compile(r"(?<!\\)\|")


def _escape_bars(line: str) -> str:
    """``|`` outside literals and roles escaped (an absolute value in the text)."""
    stripped = line.lstrip()
    if stripped == "|" or stripped.startswith(("| ", "+-", "+=")):  # line block, grid table
        return line
    parts = _LITERAL.split(line)
    return "".join(p if i % 2 else _BAR.sub(r"\\|", p) for i, p in enumerate(parts))


def _constant_doc(fullname: str) -> list[str] | None:
    """The ``#:`` comment of a re-exported constant in its own module."""
    from sphinx.pycode import ModuleAnalyzer

    module = _public().get(fullname)
    if module is None:
        return None
    try:
        docs = ModuleAnalyzer.for_module(module).find_attr_docs()
    except Exception:
        return None
    return list(docs.get(("", fullname.rpartition(".")[2]), [])) or None


def process_docstring(app, what, name, obj, options, lines):
    if what in ("data", "attribute"):
        own = _constant_doc(name)
        if own is not None:
            lines[:] = own + [""]
        elif what == "data" and lines and type(obj).__doc__ and \
                "\n".join(lines).strip() == inspect.cleandoc(type(obj).__doc__).strip():
            lines[:] = []       # the docstring of the value's type, not of the constant
    lines[:] = [_escape_bars(line) for line in lines]


# --- cross-references ---------------------------------------------------------------

_PUBLIC: dict[str, str] | None = None
_ALIASES: dict[tuple[str, str], str] | None = None


def _public() -> dict[str, str]:
    global _PUBLIC
    if _PUBLIC is None:
        _PUBLIC = api_pages.public_names()
        for module in api_pages.NAMESPACES:
            for name in getattr(importlib.import_module(module), "__all__", []):
                _PUBLIC[f"{module}.{name}"] = module
    return _PUBLIC


def _aliases() -> dict[tuple[str, str], str]:
    """(defining module, qualified name) of every documented class and function
    -> its documented name."""
    global _ALIASES
    if _ALIASES is None:
        _ALIASES = {}
        for public in _public():
            owner, _, attr = public.rpartition(".")
            obj = getattr(importlib.import_module(owner), attr, None)
            if inspect.isclass(obj) or inspect.isfunction(obj):
                _ALIASES.setdefault((obj.__module__, obj.__qualname__), public)
    return _ALIASES


def _locate(fullname: str):
    """(documented name or None, exists) of a dotted name."""
    parts = fullname.split(".")
    for i in range(len(parts) - 1, 0, -1):
        module = ".".join(parts[:i])
        package, _, sub = module.partition(".")
        if sub and parts[i] in api_pages.exports(package).get(sub, []) \
                if package in api_pages.PACKAGES else False:
            return ".".join([package, *parts[i:]]), True
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except Exception:
            continue
        chain = []          # every object along the name: all must exist
        for j in range(i, len(parts)):
            try:
                obj = inspect.getattr_static(obj, parts[j])
            except AttributeError:
                try:
                    obj = getattr(obj, parts[j])
                except Exception:
                    if j == len(parts) - 1 and inspect.isclass(obj) and _sets(obj, parts[j]):
                        return None, True       # an instance attribute set in a method
                    return None, False
            chain.append((j, obj))
        for j, obj in reversed(chain):   # the innermost object with a page
            key = (getattr(obj, "__module__", None), getattr(obj, "__qualname__", None))
            if key in _aliases() and key[1] and key[1].split(".")[-1] == parts[j]:
                return ".".join([_aliases()[key], *parts[j + 1:]]), True
        return None, True
    return None, False


def _sets(cls, name: str) -> bool:
    """Whether a method of ``cls`` (or of a base) assigns ``self.name``."""
    for base in cls.__mro__:
        try:
            if re.search(rf"self\.{name}\s*=", inspect.getsource(base)):
                return True
        except (OSError, TypeError):
            continue
    return False


def _candidates(target: str, module: str | None, cls: str | None) -> list[str]:
    target = target.lstrip("~.")
    out = []
    if module and cls:
        out.append(f"{module}.{cls}.{target}")
    if module:
        out.append(f"{module}.{target}")
        for name, owner in _public().items():  # a module's own names, re-exported
            if owner == module and target.split(".")[0] == name.rpartition(".")[2]:
                out.append(f"{owner}.{target}")
    out.append(target)
    package = (module or "").partition(".")[0]
    mods = _modules()
    # a module-level name written without its module, inside a re-exported
    # object's docstring (whose context is the package): every module,
    # the package's own first
    out += [f"{m}.{target}" for m in sorted(mods, key=lambda m: not m.startswith(package + "."))]
    # a member written without its class (an autosummary line has no class)
    out += [f"{name}.{target}" for name in _public() if name.rpartition(".")[2][:1].isupper()]
    return out


_MODULES: list[str] | None = None


def _modules() -> list[str]:
    global _MODULES
    if _MODULES is None:
        _MODULES = [m for p in api_pages.PACKAGES for m in api_pages.modules(p)]
    return _MODULES


def missing_reference(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    domain = env.get_domain("py")
    exists = False
    for candidate in _candidates(node["reftarget"], node.get("py:module"), node.get("py:class")):
        documented, found = _locate(candidate)
        exists = exists or found
        if documented:
            ref = domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                                      documented, node, contnode)
            if ref is None:
                ref = domain.resolve_xref(env, node["refdoc"], app.builder, "obj",
                                          documented, node, contnode)
            if ref is not None:
                return ref
    if exists:
        return contnode          # a real object without a page: code, no link
    return None                  # names nothing: Sphinx warns (an error with -W)


def setup(app):
    app.connect("autodoc-process-docstring", process_docstring)
    app.connect("missing-reference", missing_reference)
    from dribble_directives import register
    register(app)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
