"""sphinx-gallery image scraper for the toolkit's figures.

The plotting functions of :mod:`reports` return :class:`matplotlib.figure.Figure`
objects on their own Agg canvas, without pyplot (so sphinx-gallery's
matplotlib scraper, which asks pyplot for its figures, does not see them).
After each code block this scraper saves every figure that the tutorial's
namespace holds (directly, or in a list, tuple or dict) and that it has not
saved yet, in the order they were made, and puts them on the page.
"""

from __future__ import annotations

from matplotlib.figure import Figure
from sphinx_gallery.scrapers import figure_rst

_SEEN: dict[str, list[Figure]] = {}  # kept alive: an id could be reused


def _figures(namespace: dict) -> list[Figure]:
    found = []
    for value in namespace.values():
        items = value.values() if isinstance(value, dict) else \
            value if isinstance(value, (list, tuple)) else (value,)
        # figures made with pyplot are the matplotlib scraper's
        found += [f for f in items if isinstance(f, Figure)
                  and getattr(f.canvas, "manager", None) is None]
    return found


def scrape(block, block_vars, gallery_conf, **kwargs):
    """Save the new figures of the last code block; their reST."""
    src = str(block_vars["src_file"])
    seen = _SEEN.setdefault(src, [])
    paths = []
    for fig in _figures(block_vars["example_globals"]):
        if any(fig is old for old in seen):
            continue
        seen.append(fig)
        path = next(block_vars["image_path_iterator"])
        fig.savefig(path, dpi=110)
        paths.append(path)
    # One image each, full width: sphinx-gallery lays several out as thumbnails,
    # too small to read for the report's multi-panel figures.
    return "".join(figure_rst([path], gallery_conf["src_dir"]) for path in paths)
