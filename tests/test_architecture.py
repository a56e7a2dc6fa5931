"""The architecture, read from the source: imports only run down the layers,
there is no import circle (lazy imports included), and the README's drawing
is the import graph.

Layers, highest first: ``cli → reports → analysis → sim → controllers``. A
module may import any module of its own or a lower layer; ``controllers``
imports none of the others.
"""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

import pytest

from tests.command_line import REPO

#: The packages, highest layer first.
LAYERS = ("cli", "reports", "analysis", "sim", "controllers")


def _module_name(path: Path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _project_modules() -> dict[str, Path]:
    return {_module_name(p): p for package in LAYERS for p in sorted((REPO / package).rglob("*.py"))}


MODULES = _project_modules()


def _resolve(name: str) -> str | None:
    """The project module an import names: the longest prefix that is one."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        candidate = ".".join(parts[:n])
        if candidate in MODULES:
            return candidate
    return None


def imports_of(module: str) -> set[str]:
    """Every project module that ``module`` imports, at the top or inside a
    function (lazy), as ``import a.b`` or ``from a.b import c`` (c a module
    or a name of a.b), or re-exports lazily (a package's ``_EXPORTS``)."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            # "from a import b": b is a submodule of a, or a name defined in a.
            names = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base
                     for alias in node.names]
        elif isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "_EXPORTS"
                                                  for t in node.targets):
            # A package's lazy re-exports (lazy_loader): {submodule: [names]}.
            names = [f"{module}.{key}" for key in ast.literal_eval(node.value)]
        else:
            continue
        for name in names:
            target = _resolve(name)
            if target is not None and target != module:
                found.add(target)
    return found


GRAPH = {module: imports_of(module) for module in MODULES}


def _layer(module: str) -> int:
    return LAYERS.index(module.split(".")[0])


def test_the_source_tree_has_the_five_packages():
    assert {m.split(".")[0] for m in MODULES} == set(LAYERS)
    assert len(MODULES) > 40


def test_no_import_runs_up_the_layers():
    upward = sorted(f"{a} imports {b}" for a, targets in GRAPH.items() for b in targets
                    if _layer(b) < _layer(a))
    assert not upward, "\n".join(upward)


def test_controllers_import_none_of_the_other_packages():
    outside = sorted(f"{a} imports {b}" for a, targets in GRAPH.items() if a.startswith("controllers")
                     for b in targets if not b.startswith("controllers"))
    assert not outside, "\n".join(outside)


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_circle_lazy_imports_included():
    assert _cycles(GRAPH) == []


def test_the_cycle_finder_finds_a_circle():
    # The test above can fail: a planted circle is found.
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]


def _function_imports(module: str) -> set[str]:
    """The project modules imported inside functions of a module."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    return {_resolve(node.module) for f in ast.walk(tree) if isinstance(f, ast.FunctionDef)
            for node in ast.walk(f) if isinstance(node, ast.ImportFrom) and node.module
            and _resolve(node.module)}


def test_lazy_imports_and_re_exports_are_read():
    # Imports inside functions count like top-level ones ...
    lazy = {m: _function_imports(m) for m in MODULES if _function_imports(m)}
    assert lazy, "no import inside a function: the reader's handling of them is untested"
    for module, targets in lazy.items():
        assert targets - {module} <= GRAPH[module], module
    # ... and so does a package's lazy re-export of its modules' names.
    assert "analysis.fixed_points" in GRAPH["analysis"]
    assert "sim.vertical.model" in GRAPH["sim"]


def package_graph() -> dict[str, set[str]]:
    """Which package imports which (the README's drawing)."""
    out = defaultdict(set)
    for a, targets in GRAPH.items():
        for b in targets:
            if a.split(".")[0] != b.split(".")[0]:
                out[a.split(".")[0]].add(b.split(".")[0])
    return {p: out.get(p, set()) for p in LAYERS}


def readme_graph() -> dict[str, set[str]]:
    """The package edges stated under the README's architecture drawing, lines
    ``package → other, other`` (``→ nothing`` for none)."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("## Architecture", 1)[1].split("\n## ", 1)[0]
    edges = {}
    for line in section.splitlines():
        m = re.fullmatch(r"\s*[-*]?\s*`?(\w+)`?\s+imports\s+(.+?)\.?\s*", line)
        if m and m.group(1) in LAYERS:
            names = re.findall(r"\w+", m.group(2))
            edges[m.group(1)] = {n for n in names if n in LAYERS}
    return edges


def test_the_readme_states_exactly_the_package_import_graph():
    assert readme_graph() == package_graph()


def _drawing_blocks() -> dict[str, str]:
    """The README's drawing cut into one block of text per package box
    (a line ``package/ ...`` starts a box)."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    drawing = text.split("## Architecture", 1)[1].split("```", 2)[1]
    blocks, current = {}, None
    for line in drawing.splitlines():
        m = re.match(r"(\w+)/\s", line)
        if m and m.group(1) in LAYERS:
            current = m.group(1)
        if current is not None:
            blocks[current] = blocks.get(current, "") + line + "\n"
    return blocks


@pytest.mark.parametrize("package", LAYERS)
def test_the_drawing_names_every_module_in_its_box(package):
    """Each package's box in the README's drawing names exactly its modules."""
    modules = {m.split(".")[1] for m in MODULES if m.startswith(package + ".")}
    named = set(re.findall(r"[a-z_]+", _drawing_blocks().get(package, ""))) & modules
    assert named == modules, f"{package}: missing from its box: {sorted(modules - named)}"


def test_the_drawing_shows_every_package_edge():
    """Below each package's box, the drawing's arrow says which packages it imports."""
    drawn = {}
    for package, block in _drawing_blocks().items():
        m = re.search(r"imports (.+)", block)
        drawn[package] = set(re.findall(r"\w+", m.group(1))) & set(LAYERS) if m else None
    assert drawn == package_graph()


#: The most lines a module of the toolkit may have.
MODULE_LINES = 700


def test_no_module_is_over_the_line_limit():
    long = sorted(f"{m}: {n} lines" for m, path in MODULES.items()
                  if (n := len(path.read_text(encoding="utf-8").splitlines())) > MODULE_LINES)
    assert not long, "\n".join(long)


#: The concrete robots: the loop and the scenarios hold a robot through its
#: interface (``sim.robot.interface``) and import none of these.
CONCRETE_ROBOTS = ("sim.robot.ideal", "sim.robot.lwr_robot", "sim.robot.lwr", "sim.robot.arm",
                   "sim.robot.joints")


def _robot_kind_comparisons(module: str) -> list[str]:
    """Comparisons in a module that ask which robot it is: a robot's name as
    a string on either side, or ``robot``/``robot.name`` compared with
    anything, and ``isinstance`` of a robot class."""
    from sim.robot.catalogue import robots

    names = set(robots())
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
            text = ast.unparse(node)
            if any(isinstance(o, ast.Constant) and o.value in names for o in operands) or \
                    re.search(r"\brobot(\.name)?\s*(==|!=|\bin\b|\bis\b)", text):
                found.append(f"line {node.lineno}: {text}")
        elif isinstance(node, ast.Call) and getattr(node.func, "id", "") == "isinstance" and \
                re.search(r"Robot\b", ast.unparse(node.args[1])):
            found.append(f"line {node.lineno}: {ast.unparse(node)}")
    return found


@pytest.mark.parametrize("module", ["sim.closed_loop", "sim.scenarios", "sim.results"])
def test_the_loop_never_asks_which_robot_it_holds(module):
    assert not _robot_kind_comparisons(module)
    concrete = sorted(GRAPH[module] & set(CONCRETE_ROBOTS))
    assert not concrete, f"{module} imports {concrete}"


def test_the_robot_kind_check_finds_a_comparison(tmp_path, monkeypatch):
    # The test above can fail: a planted comparison on the robot's name is found.
    planted = tmp_path / "planted.py"
    planted.write_text("def f(robot):\n    if robot == 'lwr':\n        return 1\n"
                       "    return robot.name != 'ideal'\n", encoding="utf-8")
    monkeypatch.setitem(MODULES, "planted", planted)
    assert len(_robot_kind_comparisons("planted")) == 2


def test_nothing_cites_a_file_the_repository_does_not_ship():
    """Code, docs and the README cite the site's own pages for the model and
    the contract, never the spec files outside the repository, and speak of
    no issue tracker."""
    import re
    import subprocess
    files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True,
                           check=True).stdout.split()
    outside = re.compile("|".join(re.escape(n) for n in ("MODEL" + ".md", "INTERFACE" + ".md",
                                                         "shared/" + "spec")))
    issue = re.compile(r"\b" + "issue" + r"s?\b", re.IGNORECASE)
    for name in files:
        if not name.endswith((".py", ".toml", ".rst", ".md")):
            continue
        text = (REPO / name).read_text(encoding="utf-8")
        assert not outside.search(text), name
        if not name.startswith("tests/"):
            assert not issue.search(text), name
