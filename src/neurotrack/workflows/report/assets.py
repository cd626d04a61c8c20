"""The report's own style sheet and script, inlined into every page (a report opens offline, from a file)."""

from __future__ import annotations

CSS = """
:root { --ink: #1d2329; --muted: #5b6670; --line: #d9dee3; --band: #f4f6f8; --accent: #1f77b4; --bad: #b3261e; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--ink); background: #fff;
       font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; }
header { padding: 22px 32px 14px; border-bottom: 1px solid var(--line); background: var(--band); }
header h1 { margin: 0 0 4px; font-size: 24px; }
header .kind { color: var(--muted); font-size: 13px; text-transform: uppercase; letter-spacing: .06em; }
header p { margin: 6px 0 0; max-width: 70em; }
nav { padding: 8px 32px; border-bottom: 1px solid var(--line); font-size: 14px; position: sticky; top: 0;
      background: rgba(255,255,255,.96); z-index: 5; }
nav a { color: var(--accent); text-decoration: none; margin-right: 16px; white-space: nowrap; }
main { padding: 8px 32px 48px; max-width: 1240px; }
section { margin-top: 26px; scroll-margin-top: 48px; }  /* below the sticky nav */
h2 { font-size: 19px; margin: 0 0 8px; padding-bottom: 4px; border-bottom: 1px solid var(--line); }
h3 { font-size: 15px; margin: 16px 0 6px; }
p.hint { color: var(--muted); margin: 4px 0 10px; font-size: 13.5px; }
.banner { margin: 14px 0 0; padding: 8px 12px; border-left: 4px solid var(--bad); background: #fdecea; }
table { border-collapse: collapse; font-size: 13.5px; margin: 6px 0 12px; }
th, td { padding: 4px 10px; border-bottom: 1px solid var(--line); text-align: left; vertical-align: top; }
th { background: var(--band); font-weight: 600; white-space: nowrap; }
td:first-child { white-space: nowrap; }
code { font: 12.5px ui-monospace, "DejaVu Sans Mono", monospace; background: var(--band); padding: 0 3px; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.flag td { color: var(--bad); }
.scroll { overflow-x: auto; max-width: 100%; }
.scroll.tall { max-height: 460px; overflow-y: auto; }
.scroll.tall th { position: sticky; top: 0; }
table.sortable th { cursor: pointer; user-select: none; }
table.sortable th::after { content: " \\2195"; color: #9aa5ae; font-weight: 400; }
table.sortable th[aria-sort=ascending]::after { content: " \\25B2"; color: var(--accent); }
table.sortable th[aria-sort=descending]::after { content: " \\25BC"; color: var(--accent); }
dl.notes { display: grid; grid-template-columns: max-content 1fr; gap: 4px 16px; margin: 6px 0 12px; }
dl.notes dt { font-weight: 600; } dl.notes dd { margin: 0; max-width: 62em; }
pre { background: var(--band); border: 1px solid var(--line); padding: 10px 12px; font-size: 12.5px;
      overflow: auto; max-height: 520px; }
details summary { cursor: pointer; color: var(--accent); margin: 6px 0; }
.overview { display: flex; flex-wrap: wrap; gap: 8px 32px; align-items: flex-start; }
.overview > div { flex: 0 1 auto; min-width: 300px; max-width: 660px; }
.plot { width: 100%; min-height: 260px; margin: 4px 0 14px; }
figure.anim { margin: 6px 0 14px; max-width: 482px; }
figure.anim img { max-width: 100%; border: 1px solid var(--line); }
figure.still { margin: 6px 0 14px; } figure.still img { max-width: 100%; }
figure.anim figcaption, figure.still figcaption { color: var(--muted); font-size: 13px; }
footer { color: var(--muted); font-size: 12.5px; padding: 16px 32px; border-top: 1px solid var(--line); }
"""

# Click a header to sort by that column (numbers as numbers, blanks last); click again to reverse.
SORT_JS = """
document.addEventListener("DOMContentLoaded", function () {
  document.querySelectorAll("table.sortable").forEach(function (table) {
    table.querySelectorAll("thead th").forEach(function (th, col) {
      th.addEventListener("click", function () {
        var dir = th.getAttribute("aria-sort") === "ascending" ? -1 : 1;
        table.querySelectorAll("thead th").forEach(function (h) { h.removeAttribute("aria-sort"); });
        th.setAttribute("aria-sort", dir === 1 ? "ascending" : "descending");
        var body = table.tBodies[0];
        var key = function (row) {
          var cell = row.cells[col], raw = cell.hasAttribute("data-v") ? cell.getAttribute("data-v") : cell.textContent;
          var n = parseFloat(raw);
          return raw.trim() === "" ? null : (isNaN(n) ? raw : n);
        };
        var rows = Array.prototype.slice.call(body.rows);
        rows.sort(function (a, b) {
          var x = key(a), y = key(b);
          if (x === null || y === null) { return (x === null) - (y === null); }
          if (typeof x === "number" && typeof y === "number") { return dir * (x - y); }
          return dir * String(x).localeCompare(String(y));
        });
        rows.forEach(function (r) { body.appendChild(r); });
      });
    });
  });
});
"""
