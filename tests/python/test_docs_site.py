"""The built documentation site (target/docs), as a reader without network sees it.

scripts/test.sh builds the site (``python -m sphinx -W --keep-going -b html docs
target/docs``) before the Python suite; without a built site these tests skip (and fail
under ROBODYN_REQUIRE_OPTIONAL=1, as in that script's main run). A guide page is opened in
headless Chromium with the network off: its equations must be typeset by the MathJax
copied into the site, with no LaTeX source left in the visible text. A screenshot of the
page is kept in target/docs-shot/.
"""

from __future__ import annotations

import importlib.util
import os
import re
import time
from pathlib import Path

import pytest

import _chromium

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "target" / "docs"
SHOTS = ROOT / "target" / "docs-shot"
REQUIRED = os.environ.get("ROBODYN_REQUIRE_OPTIONAL", "") not in ("", "0")
MATH_PAGE = "guide/formulations.html"


def need(ok: bool, reason: str) -> None:
    if not ok:
        if REQUIRED:
            pytest.fail(f"{reason}, required when ROBODYN_REQUIRE_OPTIONAL is set", pytrace=False)
        pytest.skip(reason)


@pytest.fixture(scope="module")
def site() -> Path:
    need((SITE / "index.html").is_file(), f"the documentation is not built in {SITE} (see scripts/test.sh)")
    return SITE


def test_pages_load_nothing_from_the_network(site):
    """Scripts and style sheets are the site's own files: no CDN."""
    remote = re.compile(r"""<(?:script|link)\b[^>]*\b(?:src|href)=["'](?:https?:)?//""", re.I)
    offenders = {}
    for page in site.rglob("*.html"):
        found = remote.findall(page.read_text(encoding="utf-8", errors="replace"))
        if found:
            offenders[str(page.relative_to(site))] = found[:3]
    assert not offenders, f"pages that load scripts or styles from the network: {offenders}"
    assert (site / "_static" / "mathjax" / "tex-chtml.js").is_file()
    assert re.search(r'<script[^>]+src="[./]*_static/mathjax/tex-chtml\.js', (site / MATH_PAGE).read_text(encoding="utf-8"))


def test_the_theme_and_the_gallery_are_there(site):
    index = (site / "index.html").read_text(encoding="utf-8")
    assert "furo" in index  # the theme's style sheet and script
    for name in ("cart_pendulum_lqr", "identify_puma"):
        page = (site / "gallery" / f"{name}.html").read_text(encoding="utf-8")
        pictures = re.findall(r'<img[^>]+src="([^"]*sphx_glr_' + name + r'_\d+\.png)"', page)
        assert pictures, f"the gallery page of {name}.py shows no figure"
        for src in pictures:
            assert (site / "gallery" / src).resolve().is_file(), src
    gallery = (site / "gallery" / "index.html").read_text(encoding="utf-8")
    assert "cart_pendulum_lqr.html" in gallery and "identify_puma.html" in gallery
    assert not (site / "gallery" / "puma_computed_torque.html").exists()  # the Rust examples stay out


def test_equations_render_without_the_network(site):
    need(_chromium.find() is not None and importlib.util.find_spec("PIL") is not None, "needs Chromium and Pillow")
    source = (site / MATH_PAGE).read_text(encoding="utf-8")
    blocks = len(re.findall(r'class="math[" ]', source))
    assert blocks >= 2, "the page has no equations to check"
    with _chromium.Browser((1100, 900)) as browser:
        browser.goto((site / MATH_PAGE).as_uri())
        deadline = time.monotonic() + 60
        rendered = 0
        while time.monotonic() < deadline:
            rendered = browser.evaluate("document.querySelectorAll('mjx-container').length")
            pending = browser.evaluate("window.MathJax && MathJax.startup && MathJax.startup.promise ? 1 : 0")
            if rendered >= blocks and pending:
                browser.evaluate("MathJax.startup.promise.then(() => true)")
                break
            time.sleep(0.25)
        text = browser.evaluate("document.body.innerText")
        browser.evaluate("document.querySelector('mjx-container').scrollIntoView({block: 'center'})")
        browser.screenshot(SHOTS / "formulations.png")
    assert rendered >= blocks, f"{rendered} equations typeset by MathJax, expected {blocks}"
    for raw in ("\\begin", "\\sum", "\\mathrm", "\\ddot", "\\[", "\\("):
        assert raw not in text, f"LaTeX source {raw!r} is visible on the page"
