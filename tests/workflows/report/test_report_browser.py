"""Reports in a real browser: Debian's Chromium, headless, driven by Playwright (.ci/run installs it).

Each report loads from a file:// URL with no console error and no failed request, every plot container holds
a drawn plot, a legend click hides its traces, a header click sorts a table, and a screenshot is not blank.
"""

from __future__ import annotations

import io
import shutil

import numpy as np
import pytest
from PIL import Image

CHROMIUM = shutil.which("chromium")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium on PATH (.ci/run installs Debian's)")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]
ALL_DRAWN = ("() => { const divs = [...document.querySelectorAll('.plotly-graph-div')];"
             " return divs.length > 0 && divs.every(d => d.querySelector('svg.main-svg')); }")


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


class Opened:
    """A report loaded in a fresh page, with what went wrong on the way."""

    def __init__(self, browser, path) -> None:
        self.problems: list[str] = []
        self.page = browser.new_page(viewport={"width": 1280, "height": 900})
        self.page.on("console", lambda m: self.problems.append(f"console: {m.text}") if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.problems.append(f"page error: {e}"))
        self.page.on("requestfailed", lambda r: self.problems.append(f"request failed: {r.url}"))
        self.page.goto(path.resolve().as_uri(), wait_until="load")
        self.page.wait_for_function(ALL_DRAWN, timeout=60_000)

    def plots(self) -> list[dict]:
        """Each plot container: its id, how many traces it draws, whether its SVG has content."""
        return self.page.eval_on_selector_all(".plotly-graph-div", """divs => divs.map(d => ({
            id: d.id, traces: d.querySelectorAll('.scatterlayer .trace, .barlayer .trace').length,
            svg: d.querySelector('svg.main-svg') ? d.querySelector('svg.main-svg').childElementCount : 0}))""")


@pytest.fixture(params=["run_dir", "compare_dir", "sweep_dir", "replay_dir"])
def opened(request, browser):
    page = Opened(browser, request.getfixturevalue(request.param) / "report.html")
    yield page
    page.page.close()


def test_a_report_loads_offline_draws_every_plot_and_is_not_blank(opened):
    plots = opened.plots()
    assert plots and all(p["traces"] > 0 and p["svg"] > 0 for p in plots), plots
    gif = opened.page.eval_on_selector("figure.anim img", "img => [img.complete, img.naturalWidth]")
    assert gif == [True, 480]
    img = np.asarray(Image.open(io.BytesIO(opened.page.screenshot(full_page=False))).convert("RGB"), float)
    assert img.shape[:2] == (900, 1280)
    assert img.std() > 15 and len(np.unique(img.reshape(-1, 3) // 16, axis=0)) > 20
    assert opened.problems == []


def test_a_legend_click_hides_its_traces(browser, compare_dir):
    opened = Opened(browser, compare_dir / "report.html")
    try:
        page, div = opened.page, "#set-errors"
        hidden = f"() => document.querySelector('{div}').data.filter(t => t.visible === 'legendonly').length"
        drawn = f"() => document.querySelectorAll('{div} .scatterlayer .trace path.js-line').length"
        before = page.evaluate(drawn)
        page.locator(f"{div} .legend .traces").filter(has_text="frozen").locator(".legendtoggle").click()
        page.wait_for_function(f"() => ({hidden})() > 0")
        assert page.evaluate(hidden) == 3   # its trace on each of the three error axes: one legend group
        assert page.evaluate(drawn) < before
        assert opened.problems == []
    finally:
        opened.page.close()


def test_a_header_click_sorts_the_result_table(browser, sweep_dir):
    opened = Opened(browser, sweep_dir / "report.html")
    try:
        page = opened.page
        table = page.locator("#table table.sortable").first   # the headline table (every column: collapsed below)
        col = table.locator("thead th").all_text_contents().index("plant.mass")
        values = f"t => [...t.tBodies[0].rows].map(r => +r.cells[{col}].dataset.v)"
        table.locator("thead th").nth(col).click()
        up = table.evaluate(values)
        assert len(up) == 4 and up == sorted(up)
        table.locator("thead th").nth(col).click()
        assert table.evaluate(values) == sorted(up, reverse=True)
    finally:
        opened.page.close()
