"""Every figure of the report is made in one place,
:func:`reports.canvas.new_figure`: no other module of ``reports`` builds a
:class:`~matplotlib.figure.Figure` or its canvas, nor uses pyplot.
"""

from __future__ import annotations

import ast

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from reports.canvas import fixed_grid, grid_kw, new_figure
from tests.test_architecture import MODULES

#: Names whose call makes a figure or its canvas.
_FACTORIES = {"Figure", "FigureCanvasAgg", "figure", "subplots"}


def _figure_makers(module: str) -> list[str]:
    """Where a module makes a figure itself: calls of ``Figure(...)``,
    ``FigureCanvasAgg(...)``, ``plt.figure``/``plt.subplots``, and imports of
    pyplot (line numbers)."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = node.func
            name = func.id if isinstance(func, ast.Name) else None
            if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name) \
                    and func.value.id in ("plt", "pyplot"):
                name = func.attr
            if name in _FACTORIES:
                found.append(f"line {node.lineno}: {name}(...)")
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names]
            base = getattr(node, "module", None) or ""
            if any("pyplot" in n for n in names) or "pyplot" in base:
                found.append(f"line {node.lineno}: imports pyplot")
    return found


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("reports.")
                                          and m != "reports.canvas"))
def test_only_the_canvas_makes_figures(module):
    assert _figure_makers(module) == []


def test_the_reader_finds_a_figure_made_by_hand(tmp_path, monkeypatch):
    # The test above can fail: a module that makes its own figure is found.
    path = tmp_path / "made_by_hand.py"
    path.write_text("from matplotlib.figure import Figure\n"
                    "from matplotlib.backends.backend_agg import FigureCanvasAgg\n"
                    "def _figure(size):\n"
                    "    fig = Figure(figsize=size)\n"
                    "    FigureCanvasAgg(fig)\n"
                    "    return fig\n", encoding="utf-8")
    monkeypatch.setitem(MODULES, "reports.made_by_hand", path)
    assert len(_figure_makers("reports.made_by_hand")) == 2


def test_new_figure_is_on_its_own_agg_canvas():
    fig = new_figure((7.0, 4.0))
    assert isinstance(fig.canvas, FigureCanvasAgg)
    assert tuple(fig.get_size_inches()) == (7.0, 4.0)
    assert fig.get_layout_engine() is not None  # constrained by default
    assert new_figure((9.0, 8.0), layout=None).get_layout_engine() is None


def test_a_fixed_grid_keeps_its_margins_in_inches():
    for size in ((6.0, 4.0), (12.0, 8.0)):
        fig = new_figure(size, layout=None)
        grid = fixed_grid(fig, 2, 3, margins=(0.8, 0.2, 0.5, 0.4), gaps=(0.6, 0.3))
        left = fig.add_subplot(grid[0, 0]).get_position()
        right = fig.add_subplot(grid[1, 2]).get_position()
        width, height = size
        assert left.x0 * width == pytest.approx(0.8)
        assert (1 - right.x1) * width == pytest.approx(0.2)
        assert right.y0 * height == pytest.approx(0.5)
        assert (1 - left.y1) * height == pytest.approx(0.4)
        kw = grid_kw(fig, 2, 3, margins=(0.8, 0.2, 0.5, 0.4), gaps=(0.6, 0.3))
        assert kw["left"] == pytest.approx(0.8 / width)
