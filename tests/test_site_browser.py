"""The book's site in a real browser: headless Chromium from the system's packages, driven by Playwright.

It reads a site that ``smclab report`` has built, so that it executes nothing
itself: set ``SMCLAB_SITE`` to the report folder (CI's report check does, right
after the report run: .ci/run). Without it the tests skip; with it, a missing Chromium fails them.
``SMCLAB_SCREENSHOTS=DIR`` also saves the contents, a chapter and a search
result as PNG files there (docs/img/ holds the README's).

The pages are opened as files (``file://``), as a reader who copied the folder
would; any request to another host fails the test.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path

import pytest

SITE = os.environ.get("SMCLAB_SITE")
CHROMIUM = os.environ.get("SMCLAB_CHROMIUM", "/usr/bin/chromium")
SHOTS = os.environ.get("SMCLAB_SCREENSHOTS")
#: Without the background-networking switches Chromium calls home, which a closed network refuses.
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]

pytestmark = pytest.mark.skipif(not SITE, reason="SMCLAB_SITE (a report folder with its site) is not set")


@pytest.fixture(scope="module")
def browser():
    # Asked to check a site (SMCLAB_SITE), a missing browser is a failure, not a skip.
    assert Path(CHROMIUM).is_file(), f"no Chromium at {CHROMIUM} (apt-get install chromium; .ci/chromium.sh)"
    assert (Path(SITE) / "index.html").is_file(), f"SMCLAB_SITE={SITE} has no index.html"
    from playwright import sync_api as playwright
    profile = tempfile.mkdtemp(prefix="smclab-chromium-")
    with playwright.sync_playwright() as p:
        context = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, headless=True, args=ARGS,
                                                       viewport={"width": 1280, "height": 860})
        outside = []
        context.route(re.compile(r"^(?!file:|data:|about:).*"), lambda route: (outside.append(route.request.url),
                                                                              route.abort()))
        yield context, outside
        context.close()
    shutil.rmtree(profile, ignore_errors=True)
    assert outside == [], f"requests to other hosts: {outside[:5]}"


@pytest.fixture
def tab(browser):
    context, _ = browser
    page = context.new_page()
    errors = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    yield page
    page.close()
    assert errors == [], errors


def _url(name: str) -> str:
    return (Path(SITE).resolve() / name).as_uri()


def _shot(page, name: str) -> None:
    if SHOTS:
        Path(SHOTS).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(SHOTS) / name))


def _typeset(page) -> None:
    """Wait until MathJax 2 has typeset the page."""
    page.wait_for_function("() => window.MathJax && MathJax.Hub && MathJax.Hub.queue.pending === 0"
                           " && MathJax.Hub.queue.running === 0", timeout=60_000)


def test_the_sidebar_leads_from_the_first_chapter_to_the_errata(tab):
    tab.goto(_url("index.html"))
    _shot(tab, "site-contents.png")
    sidebar = tab.locator("nav.bd-docs-nav a.reference.internal")
    titles = [t.strip() for t in sidebar.all_inner_texts()]
    first = next(i for i, t in enumerate(titles) if t.startswith("02 ·"))
    errata = next(i for i, t in enumerate(titles) if t.startswith("90 ·"))
    assert first < errata
    tab.locator("nav.bd-docs-nav a", has_text=titles[first]).first.click()
    seen = [tab.locator("h1").first.inner_text()]
    while not seen[-1].startswith("90 ·"):  # the "next" link at the foot of each page, in sidebar order
        tab.locator("a.right-next").click()
        seen.append(tab.locator("h1").first.inner_text())
        assert len(seen) <= len(titles), seen
    assert [s.split(" ·")[0] for s in seen] == [t.split(" ·")[0] for t in titles[first : errata + 1]]


def test_a_chapter_has_its_math_typeset_and_every_figure_loaded(tab):
    tab.goto(_url("03_sliding_mode_fundamentals.html"))
    _typeset(tab)
    _shot(tab, "site-chapter.png")
    text = tab.locator("article").inner_text()
    assert "$$" not in text and "\\(" not in text and "\\[" not in text
    assert tab.locator(".MathJax, .MathJax_Display").count() > 20
    images = tab.eval_on_selector_all("article img", "els => els.map(e => [e.src, e.complete, e.naturalWidth])")
    assert len(images) > 5
    assert [src for src, complete, width in images if not complete or width == 0] == []


def test_search_finds_the_super_twisting_chapters(tab):
    tab.goto(_url("search.html") + "?q=super-twisting")
    results = tab.locator("#search-results ul.search li a")
    results.first.wait_for(timeout=60_000)
    tab.wait_for_function("() => !document.querySelector('#search-progress')"
                          " || document.querySelector('#search-progress').innerText.trim() !== ''")
    _shot(tab, "site-search.png")
    found = [h.split("/")[-1].split("?")[0].split("#")[0] for h in results.evaluate_all("els => els.map(e => e.href)")]
    assert "03_sliding_mode_fundamentals.html" in found and "05_comparative_study.html" in found


def test_an_erratum_link_leads_to_its_entry(tab):
    tab.goto(_url("04_ismc_ball_beam.html"))
    link = tab.locator("article a.erratum-link").first
    label = link.inner_text().strip()
    link.click()
    tab.wait_for_load_state()
    assert tab.url.split("/")[-1].startswith("90_errata.html#erratum-e")
    row = tab.locator(f"tr[id='{tab.url.split('#')[1]}']")
    assert int(row.locator("td").first.inner_text().strip()[1:]) == int(label[1:])
    assert row.is_visible()
    # what is drawn at the row's top left corner is the row itself, not the theme's sticky header,
    # and the row is marked as the one the link led to (smclab/report/templates/site.css)
    on_top, marked = tab.evaluate("""id => { const row = document.getElementById(id), box = row.getBoundingClientRect();
                                             const hit = document.elementFromPoint(box.left + 4, box.top + 2);
                                             return [hit !== null && hit.closest('tr') === row,
                                                     Number(getComputedStyle(row.cells[0]).fontWeight) >= 700]; }""",
                                  tab.url.split("#")[1])
    assert on_top, "the erratum's row is under the page's header"
    assert marked, "the erratum's row is not marked as the link's target"
