"""One self-contained HTML page: sections, tables (sortable), notes, preformatted text, plots, an image.

Everything is inline (plotly.js once in the head, the style sheet, the sort script, images as ``data:``
URLs), so the file opens offline and can be mailed as one attachment.
"""

from __future__ import annotations

import base64
import datetime
import html
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from neurotrack.workflows.report.assets import CSS, SORT_JS


def esc(text: Any) -> str:
    return html.escape(str(text), quote=True)


def fmt(x: Any) -> str:
    """A table cell's text: 4 significant digits, blank for NaN/None, yes/no for flags."""
    if x is None:
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if math.isnan(x):
            return ""
        return f"{x:.4g}"
    return str(x)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def table(header: Sequence[str], rows: Iterable[Sequence[Any]], sortable: bool = False, tall: bool = False,
          flags: Sequence[bool] | None = None, table_id: str | None = None) -> str:
    """An HTML table; numbers right-aligned, their full value kept in ``data-v`` for sorting; ``flags`` marks rows
    (a diverged run) in red."""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = []
    for i, row in enumerate(rows):
        cells = []
        for x in row:
            if _is_number(x):
                v = "" if isinstance(x, float) and math.isnan(x) else repr(float(x))
                cells.append(f'<td class="num" data-v="{v}">{esc(fmt(x))}</td>')
            else:
                cells.append(f"<td>{esc(fmt(x))}</td>")
        cls = ' class="flag"' if flags is not None and flags[i] else ""
        body.append(f"<tr{cls}>{''.join(cells)}</tr>")
    attrs = (' class="sortable"' if sortable else "") + (f' id="{esc(table_id)}"' if table_id else "")
    wrap = "scroll tall" if tall else "scroll"
    return (f'<div class="{wrap}"><table{attrs}><thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(body)}</tbody></table></div>")


def notes(items: Mapping[str, Any]) -> str:
    """A scenario's ``[notes]``: what was chosen and why, one entry per topic."""
    rows = "".join(f"<dt>{esc(k)}</dt><dd>{esc(v)}</dd>" for k, v in items.items())
    return f'<dl class="notes">{rows}</dl>'


def pre(text: str, summary: str | None = None, open_: bool = False) -> str:
    block = f"<pre>{esc(text)}</pre>"
    if summary is None:
        return block
    return f"<details{' open' if open_ else ''}><summary>{esc(summary)}</summary>{block}</details>"


def columns(*parts: str) -> str:
    """Blocks side by side where the page is wide enough (one under the other where not)."""
    return '<div class="overview">' + "".join(f"<div>{p}</div>" for p in parts if p) + "</div>"


def inline(text: str) -> str:
    """Text with `backticked` parts set as code (commands a reader may copy)."""
    parts = str(text).split("`")
    return "".join(f"<code>{esc(p)}</code>" if i % 2 else esc(p) for i, p in enumerate(parts))


def hint(text: str) -> str:
    return f'<p class="hint">{inline(text)}</p>'


def image(data: bytes, caption: str, alt: str, mime: str = "image/gif", cls: str = "anim") -> str:
    """An image inside the page (a ``data:`` URL) with its caption."""
    b64 = base64.b64encode(data).decode("ascii")
    return (f'<figure class="{cls}"><img alt="{esc(alt)}" src="data:{mime};base64,{b64}">'
            f"<figcaption>{inline(caption)}</figcaption></figure>")


def gif(data: bytes, caption: str, alt: str) -> str:
    return image(data, caption, alt)


@dataclass
class Page:
    """Sections in order, each an id, a title and its HTML; ``render`` makes the document."""

    title: str
    kind: str
    description: str = ""
    banner: str = ""
    sections: list[tuple[str, str, str]] = field(default_factory=list)

    def add(self, sid: str, title: str, *parts: str) -> None:
        if any(parts):
            self.sections.append((sid, title, "".join(parts)))

    def render(self, plotly_js: str, source: str, version: str) -> str:
        nav = "\n".join(f'<a href="#{esc(sid)}">{esc(title)}</a>' for sid, title, _ in self.sections)
        body = "".join(f'<section id="{esc(sid)}"><h2>{esc(title)}</h2>{content}</section>'
                       for sid, title, content in self.sections)
        desc = f"<p>{esc(self.description)}</p>" if self.description else ""
        banner = f'<p class="banner">{esc(self.banner)}</p>' if self.banner else ""
        when = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
        return (
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{esc(self.title)} · neurotrack {esc(self.kind)} report</title>"
            f"<style>{CSS}</style><script>{plotly_js}</script><script>{SORT_JS}</script></head><body>"
            f"<header><div class=\"kind\">neurotrack · {esc(self.kind)}</div><h1>{esc(self.title)}</h1>{desc}{banner}"
            f"</header><nav>{nav}</nav><main>{body}</main>"
            f"<footer>Written by neurotrack {esc(version)} from {esc(source)} on {esc(when)}. One file, no network: "
            "every script, style and image is inside it. Plots: drag to zoom, double-click to reset, click a legend "
            "entry to hide or show it.</footer></body></html>\n")
