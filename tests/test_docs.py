"""The documentation site builds, warnings as errors (a broken reference, a
docstring docutils cannot read, a tutorial that raises: each fails the
build), and the landing page, an API page and a tutorial page exist with
their figures.

``make docs-check`` (run by ``.ci/run`` after ``make test``) builds the full
site with every tutorial executed and points these tests at it
(``DOCS_SITE``); run alone, ``pytest -m docs tests/test_docs.py`` builds the
quick site (tutorials 1-3 executed) in a temporary directory. They are not
part of ``make test``, which they would lengthen by minutes.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.command_line import REPO

pytestmark = pytest.mark.docs


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    if os.environ.get("DOCS_SITE"):
        built = Path(os.environ["DOCS_SITE"])
        assert (built / "index.html").exists(), f"no site at {built}"
        return built
    out = tmp_path_factory.mktemp("docs")
    env = dict(os.environ, DOCS_QUICK="1", MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q",
                           "-d", str(out / "doctrees"), "docs", str(out / "html")],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    return out / "html"


def _images(page) -> list[str]:
    return re.findall(r'<img[^>]+src="([^"]+)"', page.read_text(encoding="utf-8"))


def test_landing_page(site):
    text = (site / "index.html").read_text(encoding="utf-8")
    for page in ("model.html", "parameters.html", "cli.html", "outputs.html", "report.html",
                 "auto_tutorials/index.html", "api/index.html"):
        assert page in text, page
        assert (site / page).exists(), page


def test_api_page_of_a_re_exported_name(site):
    page = site / "api" / "generated" / "analysis.FixedPointSolver.html"
    text = page.read_text(encoding="utf-8")
    assert "analysis.FixedPointSolver" in text and "newton" in text


def test_tutorial_page_with_its_figures(site):
    page = site / "auto_tutorials" / "plot_1_orbit.html"
    images = [src for src in _images(page) if "sphx_glr_plot_1_orbit_0" in src]
    assert len(images) >= 2, images
    for src in images:
        assert (page.parent / src).resolve().stat().st_size > 10_000, src


def test_generated_reference_pages(site):
    params = (site / "parameters.html").read_text(encoding="utf-8")
    assert "hand.finger_thickness" in params and "observer.model_uncertainty" in params
    cli = (site / "cli.html").read_text(encoding="utf-8")
    assert "--period-multiple" in cli and "--scenario" in cli and "--resume" in cli
    outputs = (site / "outputs.html").read_text(encoding="utf-8")
    assert "estimated_ball_position" in outputs and "spectral_radius" in outputs


def test_the_report_page_links_the_built_report(site):
    """The report page links the report that ``make report`` writes beside the
    site (``report/`` next to ``docs/``); where one was built (CI: the quick
    report, ``DRIBBLE_REPORT_DIR``, which the slow tier's report checks read
    too) the link opens its index."""
    page = site / "report.html"
    links = re.findall(r'href="([^"]*report/index\.html)"', page.read_text(encoding="utf-8"))
    assert links, "the report page does not link report/index.html"
    built = os.environ.get("DRIBBLE_REPORT_DIR")
    if built:
        target = (page.parent / links[0]).resolve()
        assert target == (REPO / built).resolve() / "index.html", (target, built)
        assert target.is_file() and target.stat().st_size > 10_000


def test_no_command_option_is_turned_into_a_dash(site):
    """A literal ``--`` stays two hyphens on every page (smart quotes off): an
    en or em dash before an option's name would make a copied command fail;
    no page loads anything from the network."""
    for page in site.rglob("*.html"):
        text = page.read_text(encoding="utf-8")
        dashed = re.findall(r"(?<!\w)[\u2013\u2014](?:params|set|robot|section|json|out|quick"
                            r"|all|scenario|objective|robust)(?=[\s=<])", text)
        assert not dashed, (page, dashed[:3])
        remote = re.findall(r'<(?:script|link)[^>]+(?:src|href)="(https?://[^"]+)"', text)
        assert not remote, (page, remote[:3])
