"""Screenshot a neurotrack report in the system's Chromium (headless, through Playwright), e.g. for docs/img.

    python scripts/report_screenshot.py runs/demo/report.html docs/img/report-run.png
    python scripts/report_screenshot.py runs/cmp/report.html /tmp/cmp.png --full-page --width 1280

Waits until every plot is drawn, then captures the viewport (``--height`` pixels tall) or the whole page.
Prints the browser's console errors and failed requests, if any (a report must have none).
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run"]


def screenshot(report: Path, out: Path, width: int = 1280, height: int = 900, full_page: bool = False,
               scroll_to: str | None = None) -> list[str]:
    """Save a PNG of ``report``; returns the problems the page showed (console errors, failed requests)."""
    from playwright.sync_api import sync_playwright

    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        raise SystemExit("no chromium on PATH (apt-get install chromium)")
    problems: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": width, "height": height}, device_scale_factor=1)
        page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
        page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
        page.goto(report.resolve().as_uri(), wait_until="load")
        page.wait_for_function("() => [...document.querySelectorAll('.plotly-graph-div')]"
                               ".every(d => d.querySelector('svg.main-svg'))", timeout=60_000)
        if scroll_to:  # its top at the top of the window (below the sticky navigation bar)
            page.evaluate("sel => document.querySelector(sel).scrollIntoView({block: 'start'})", scroll_to)
        out.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(out), full_page=full_page)
        browser.close()
    return problems


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=900)
    ap.add_argument("--full-page", action="store_true")
    ap.add_argument("--scroll-to", help="CSS selector to scroll into view first, e.g. '#run-plots'")
    args = ap.parse_args()
    problems = screenshot(args.report, args.out, args.width, args.height, args.full_page, args.scroll_to)
    for line in problems:
        print(line, file=sys.stderr)
    print(f"wrote {args.out}")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
