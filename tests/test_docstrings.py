"""The public API documents itself, in the spirit of python-control's
``control/tests/docstrings_test.py``: every module, public function, class,
method and property has a docstring; every parameter of a public function
is named in its docstring; every field of a public dataclass is documented,
a number with its unit in brackets; every field of the parameter set names
its symbol and SI unit; and each package re-exports its modules' public names.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import re
from collections import Counter
from pathlib import Path

import pytest

from tests.test_architecture import LAYERS, MODULES

#: Modules whose names their package does not re-export (infrastructure,
#: tools, and the studies, which stay a namespace: ``studies.region_maps``).
NOT_RE_EXPORTED = {"sim.taylor", "sim.events", "sim.fastcall", "sim.compiled",
                   "analysis.studies", "analysis.benchmark", "analysis.scipy_baseline",
                   "reports.layout", "cli.main"}


def _module(name: str):
    return importlib.import_module(name)


def _public_names(name: str) -> list[str]:
    return list(getattr(_module(name), "__all__", []))


def _own(module, obj) -> bool:
    """Defined in this module (not a re-export of another module's object)."""
    return getattr(obj, "__module__", None) == module.__name__


def public_callables():
    """(qualified name, object) of every public function and class of every
    module, and of the public methods and properties of those classes."""
    out = []
    for name in sorted(MODULES):
        module = _module(name)
        for attr in _public_names(name):
            obj = getattr(module, attr)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)) or not _own(module, obj):
                continue
            out.append((f"{name}.{attr}", obj))
            if inspect.isclass(obj):
                for member, value in vars(obj).items():
                    if member.startswith("_"):
                        continue
                    if isinstance(value, property):
                        out.append((f"{name}.{attr}.{member}", value.fget))
                    elif isinstance(value, (classmethod, staticmethod)):
                        out.append((f"{name}.{attr}.{member}", value.__func__))
                    elif inspect.isfunction(value):
                        out.append((f"{name}.{attr}.{member}", value))
    return out


CALLABLES = public_callables()


def test_every_module_has_a_docstring():
    missing = [name for name in MODULES if not (_module(name).__doc__ or "").strip()]
    assert not missing, missing


def test_every_module_lists_its_public_names():
    missing = [name for name, path in MODULES.items()
               if path.name != "__init__.py" and not hasattr(_module(name), "__all__")]
    assert not missing, missing


def test_every_public_function_class_and_method_has_a_docstring():
    assert len(CALLABLES) > 300
    missing = [name for name, obj in CALLABLES if not (obj.__doc__ or "").strip()]
    assert not missing, "\n".join(missing)


def _parameters(obj) -> list[str]:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p for p, v in signature.parameters.items()
            if p not in ("self", "cls") and not p.startswith("_")
            and v.kind not in (v.VAR_POSITIONAL, v.VAR_KEYWORD)]


def test_every_parameter_of_a_public_function_is_documented():
    """Each parameter is named in the docstring (of the class, for ``__init__``;
    a dataclass documents its fields instead)."""
    undocumented = []
    for name, obj in CALLABLES:
        if inspect.isclass(obj):
            if dataclasses.is_dataclass(obj) or "__init__" not in vars(obj):
                continue
            doc = (obj.__doc__ or "") + (vars(obj)["__init__"].__doc__ or "")
            params = _parameters(vars(obj)["__init__"])
        else:
            doc, params = obj.__doc__ or "", _parameters(obj)
        undocumented += [f"{name}: {p}" for p in params if not re.search(rf"\b{p}\b", doc)]
    assert not undocumented, "\n".join(undocumented)


def _field_docs(cls) -> dict[str, str]:
    """The attribute docstrings of a class's fields (the string after each
    annotated assignment in its body), read from the source."""
    tree = ast.parse(Path(inspect.getsourcefile(cls)).read_text(encoding="utf-8"))
    node = next(n for n in ast.walk(tree) if isinstance(n, ast.ClassDef) and n.name == cls.__name__)
    return {st.target.id: nxt.value.value for st, nxt in zip(node.body, node.body[1:])
            if isinstance(st, ast.AnnAssign) and isinstance(st.target, ast.Name)
            and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
            and isinstance(nxt.value.value, str)}


PUBLIC_DATACLASSES = [(name, obj) for name, obj in CALLABLES
                      if inspect.isclass(obj) and dataclasses.is_dataclass(obj)]


def test_every_field_of_a_public_dataclass_is_documented():
    """An attribute docstring after the field, or an entry in the class's
    docstring; a number (float) has its unit in brackets ([-] if none)."""
    problems = []
    assert len(PUBLIC_DATACLASSES) > 30
    for name, cls in PUBLIC_DATACLASSES:
        docs = _field_docs(cls)
        class_doc = cls.__doc__ or ""
        for f in dataclasses.fields(cls):
            text = docs.get(f.name)
            if text is None:
                entry = re.search(rf"^\s*(\w+\s*,\s*)*{f.name}\b.*?(?=^\s*\w+(\s*,\s*\w+)*\s*:|\Z)",
                                  class_doc, re.M | re.S)
                if entry is None:
                    problems.append(f"{name}.{f.name}: undocumented")
                    continue
                text = entry.group(0)
            if "float" in str(f.type) and "[" not in text:
                problems.append(f"{name}.{f.name}: a number without its unit in brackets")
    assert not problems, "\n".join(problems)


def _parameter_groups():
    from sim.parameters import ParameterSet
    out, todo = [], [ParameterSet]
    while todo:
        cls = todo.pop()
        out.append(cls)
        todo += [f.default_factory for f in dataclasses.fields(cls)
                 if dataclasses.is_dataclass(f.default_factory)]
    return out


def test_every_parameter_field_names_its_symbol_and_unit():
    """The fields of the parameter set (docs/parameters.rst): the docstring of a
    value names its symbol and its SI unit in brackets, as its metadata does."""
    problems = []
    groups = _parameter_groups()
    assert len(groups) >= 10
    for cls in groups:
        docs = _field_docs(cls)
        for f in dataclasses.fields(cls):
            text = docs.get(f.name)
            if text is None:
                problems.append(f"{cls.__name__}.{f.name}: no docstring")
                continue
            if dataclasses.is_dataclass(f.default_factory):
                continue  # a group: documented, its fields are checked on their own
            symbol, unit = f.metadata["symbol"], f.metadata["unit"]
            if symbol != "-" and symbol not in text:
                problems.append(f"{cls.__name__}.{f.name}: symbol {symbol} not named")
            if f.metadata["kind"] is not str and f"[{unit}]" not in text:
                problems.append(f"{cls.__name__}.{f.name}: unit [{unit}] not named")
    assert not problems, "\n".join(problems)


def _packages() -> list[str]:
    return sorted(m for m, path in MODULES.items() if path.name == "__init__.py")


@pytest.mark.parametrize("package", _packages())
def test_each_package_re_exports_the_public_names_of_its_modules(package):
    """``from analysis import FixedPointSolver``: every name of every module's
    ``__all__`` (names defined twice in a package stay module-qualified)."""
    if package not in LAYERS:
        return  # a subpackage: its names are re-exported by the top package
    modules = [m for m in MODULES if m.startswith(package + ".") and m not in NOT_RE_EXPORTED
               and Path(MODULES[m]).name != "__init__.py"]
    counts = Counter(n for m in modules for n in _public_names(m))
    expected = {n for n, c in counts.items() if c == 1}
    exported = set(getattr(_module(package), "__all__", []))
    assert exported == expected, (sorted(expected - exported), sorted(exported - expected))
    for m in modules:
        for n in _public_names(m):
            if counts[n] == 1:
                assert getattr(_module(package), n) is getattr(_module(m), n), f"{package}.{n}"


def test_no_re_exported_name_hides_a_module():
    for package in LAYERS:
        names = set(getattr(_module(package), "__all__", []))
        hidden = {m.split(".")[1] for m in MODULES if m.startswith(package + ".")} & names
        assert not hidden, (package, hidden)
