"""The API reference's package pages, written from the packages themselves.

Each package of the toolkit re-exports the public names of its modules
through ``_EXPORTS`` (``{"module": [names...]}``, loaded lazily). Before the
build reads its sources, :func:`write_pages` writes one page per package
(``api/<package>.rst``): the package's docstring, then per module its
docstring and an ``autosummary`` table of the names it re-exports, from which
autosummary writes one page per name. Nothing is listed by hand, so a name
added to ``_EXPORTS`` appears in the reference and a name removed from it
disappears.
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

#: The packages, in the order of the reference (lowest layer last, as in the
#: README's drawing).
PACKAGES = ("sim", "analysis", "controllers", "reports", "cli")

#: Modules that the packages keep as namespaces (not re-exported), documented
#: with their own public names (``__all__``): the report's studies and the
#: report directory's file names.
NAMESPACES = ("analysis.studies", "reports.layout", "cli.main")

HEADER = ".. This file is written by docs/_ext/api_pages.py at every build; do not edit.\n\n"


def exports(package: str) -> dict[str, list[str]]:
    """``{submodule: [names]}`` that ``package`` re-exports (its ``_EXPORTS``)."""
    return dict(getattr(importlib.import_module(package), "_EXPORTS", {}))


def modules(package: str) -> list[str]:
    """Every module of ``package`` (sub-packages' modules included), sorted."""
    pkg = importlib.import_module(package)
    found = []
    for info in pkgutil.walk_packages(pkg.__path__, prefix=package + "."):
        found.append(info.name)
    return sorted(found)


def public_names() -> dict[str, str]:
    """``{"package.name": "package.module"}`` for every re-exported name."""
    out = {}
    for package in PACKAGES:
        for sub, names in exports(package).items():
            for name in names:
                out[f"{package}.{name}"] = f"{package}.{sub}"
    return out


def _title(text: str, char: str) -> str:
    return f"{text}\n{char * len(text)}\n\n"


def _autosummary(current: str, names: list[str]) -> str:
    body = "\n".join(f"   {n}" for n in names)
    return (f".. currentmodule:: {current}\n\n.. autosummary::\n   :toctree: ../generated/\n"
            f"   :nosignatures:\n\n{body}\n\n")


def package_page(package: str) -> str:
    """The reST page of one package."""
    table = exports(package)
    text = HEADER + _title(f"``{package}``", "=")
    text += f".. automodule:: {package}\n   :no-members:\n   :no-index:\n\n"
    text += (f"Every name below is imported as ``from {package} import NAME``; the page of a "
             "name gives its module.\n\n")
    mods = [m for m in modules(package)]
    for module in mods:
        sub = module[len(package) + 1:]
        text += _title(f"``{module}``", "-")
        text += f".. automodule:: {module}\n   :no-members:\n\n"
        if sub in table:
            text += _autosummary(package, table[sub])
        elif module in NAMESPACES:
            names = list(getattr(importlib.import_module(module), "__all__", []))
            text += (f"A namespace, not re-exported: ``from {package} import "
                     f"{sub.rpartition('.')[2]}``, then ``{sub.rpartition('.')[2]}.NAME``.\n\n")
            if names:
                text += _autosummary(module, names)
        elif module.count(".") > 1 or _is_package(module):
            text += "Its names are re-exported by the modules above.\n\n"
        else:
            text += "Infrastructure of the package: not re-exported.\n\n"
    return text


def _is_package(module: str) -> bool:
    return hasattr(importlib.import_module(module), "__path__")


def write_pages(api_dir: Path) -> None:
    """Write ``api_dir/packages/<package>.rst`` for every package, touching a
    file only when its text changes (so that Sphinx rebuilds only what did)."""
    out = Path(api_dir) / "packages"
    out.mkdir(parents=True, exist_ok=True)
    for package in PACKAGES:
        path = out / f"{package}.rst"
        text = package_page(package)
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
