"""Sphinx configuration of the elastic-dribbling documentation site.

Built offline (no intersphinx, no download at build time) with warnings as
errors (``make docs`` passes ``-W --keep-going``). ``DOCS_QUICK=1`` executes
only the fast tutorials (the others are shown without running them), as the
quick report does.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))

import api_pages  # noqa: E402  (docs/_ext: the API pages from the packages' _EXPORTS)

QUICK = os.environ.get("DOCS_QUICK", "") not in ("", "0")

project = "elastic-dribbling"
author = "the elastic-dribbling authors"
copyright = "the elastic-dribbling authors, MIT licence"
release = version = "0.1.0"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    # MathJax 3 copied into _static: the equations render without a network
    # (the default loads MathJax from a CDN in the reader's browser).
    "sphinx-mathjax-offline",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "dribble_docs",
]

templates_path = ["_templates"]
exclude_patterns = ["_build", "api/generated/*.examples", "tutorials/*.py", "tutorials/*.txt", "tutorials/*.rst",
                    "**/*.ipynb", "**/*.py.md5", "**/*.zip", "**/*.json"]
root_doc = "index"

# --- API reference -----------------------------------------------------------------
# The package pages are written from the packages' _EXPORTS before the build
# reads its sources (api_pages), autosummary then writes one page per name.
api_pages.write_pages(DOCS / "api")
autosummary_generate = True
autosummary_imported_members = True
autodoc_typehints = "none"          # the docstrings state the types, in numpydoc form
autodoc_default_options = {"member-order": "bysource"}
numpydoc_show_class_members = False  # the class template lists the members itself
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()
# A broken cross-reference (a :func: or :mod: that names nothing) is a warning,
# hence an error; names of other libraries, which intersphinx would resolve
# online, are listed in dribble_docs.EXTERNAL so that the build stays offline.
nitpicky = True

# --- tutorials (sphinx-gallery, executed at build time) -------------------------------
FAST_TUTORIALS = r"plot_1_orbit|plot_2_region|plot_3_optimal"
sphinx_gallery_conf = {
    "examples_dirs": ["tutorials"],
    "gallery_dirs": ["auto_tutorials"],
    "filename_pattern": FAST_TUTORIALS if QUICK else r"/plot_",
    # A full build executes every tutorial again: sphinx-gallery's own check
    # (the source's md5) would keep the unexecuted pages a quick build left.
    "run_stale_examples": not QUICK,
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "image_scrapers": ("figure_scraper.scrape", "matplotlib"),
    "reset_modules": ("matplotlib",),
    "abort_on_example_error": True,
    "show_memory": False,
    "show_signature": False,
    "min_reported_time": 0,
    "capture_repr": ("_repr_html_", "__repr__"),
    "plot_gallery": "True",
    "backreferences_dir": None,
    "doc_module": (),
    # Its timings page loads jQuery and DataTables from CDNs: the site must
    # work offline (the tutorials' times stay on each tutorial's page).
    "write_computation_times": False,
}

# A literal "--" stays two hyphens: with smart quotes, "--params" in running
# text became an en dash, and a command copied from the page failed.
smartquotes = False

# --- HTML ---------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = "elastic-dribbling"
html_static_path = ["_static"]
html_css_files = ["dribble.css"]
html_show_sourcelink = False
html_theme_options = {
    "navbar_end": ["theme-switcher", "navbar-icon-links"],
    "show_toc_level": 2,
    "navigation_with_keys": False,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    "secondary_sidebar_items": ["page-toc"],
}
html_context = {"default_mode": "light"}
# The top-level pages have no sub-pages: no empty "Section Navigation" column.
html_sidebars = {page: [] for page in ("index", "install", "model", "parameters", "cli",
                                       "outputs", "report")}
mathjax3_config = {"tex": {"macros": {"dd": r"\mathrm{d}"}}}
