"""Build a directory's page by its kind and write it whole (a temporary sibling renamed into place)."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from neurotrack.infra.errors import ConfigError
from neurotrack.workflows.animate.source import detect_kind
from neurotrack.workflows.report import pages
from neurotrack.workflows.report.html import Page

BUILDERS: dict[str, Callable[[Path, bool], Page]] = {
    "run": pages.run_page, "compare": pages.set_page, "sweep": pages.sweep_page,
    "identify": pages.identify_page, "replay": pages.replay_page,
}


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("neurotrack")
    except PackageNotFoundError:
        return "(not installed)"


def report(directory: str | Path, animation: bool = True, source: str | None = None) -> str:
    """The HTML of ``directory``'s report (``source``: the directory's name as the page gives it)."""
    import plotly.offline

    d = Path(directory)
    kind = detect_kind(d)
    builders = {**BUILDERS, **_optional_builders()}
    if kind not in builders:
        raise ConfigError(f"{directory}: a {kind} directory, for which there is no report yet")
    page = builders[kind](d, animation)
    return page.render(plotly.offline.get_plotlyjs(), source or str(d), _version())


def _optional_builders() -> dict[str, Callable[[Path, bool], Page]]:
    from neurotrack.workflows.report import league_page, study_pages

    return {"tune": study_pages.tune_page, "ablate": study_pages.ablate_page, "league": league_page.league_page}


def write_report(directory: str | Path, out: str | Path | None = None, animation: bool = True,
                 source: str | None = None) -> Path:
    """Write ``directory``'s report to ``out`` (default ``DIR/report.html``); returns the path written.
    ``source`` names the directory in the page (a command writing into a temporary directory gives its --out)."""
    d = Path(directory)
    target = Path(out) if out is not None else d / "report.html"
    if target.is_dir():
        raise ConfigError(f"--out {out}: is a directory; give the report's file name, e.g. {target / 'report.html'}")
    text = report(d, animation, source)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.parent / f".{target.name}.tmp-{os.getpid()}"
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
    return target
