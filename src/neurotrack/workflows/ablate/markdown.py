"""An ablation study as Markdown: the headline error per ablation and level with what it cost (the largest input
|u| and the RMS effort), and the network contribution."""

from __future__ import annotations

import math
from typing import Any


def _fmt(x: float) -> str:
    if isinstance(x, float) and math.isinf(x):
        return "diverged" if x > 0 else "-inf"
    if isinstance(x, float) and math.isnan(x):
        return "–"
    return f"{x:.3g}"


def effort_cell(c: dict[str, Any]) -> str:
    """'; peak P, RMS R' after a cell's error (its summary's ``peak`` and ``effort``); '' when every run diverged."""
    if not math.isfinite(c.get("peak", math.nan)):
        return ""
    return f"; peak {_fmt(c['peak'])}, RMS {_fmt(c['effort'])}"


def row_role(study: Any, row: str) -> str:
    """' (classical)' or ' (oracle: reads the truth)' after a baseline's row name; '' for an ablation."""
    if row in study.plan.oracles:
        return " (oracle: reads the truth)"
    return " (classical)" if row in study.plan.baselines else ""


def markdown_tables(study: Any) -> str:
    """Two tables: mean headline error (with min–max over samples when there are several) per ablation ×
    level, ablations aliased to an earlier one marked, then the error ratio to ``full`` of every ablation."""
    levels = [lv.name for lv in study.plan.levels]
    summary = {(s["ablation"], s["level"]): s for s in study.summary()}
    several = study.plan.samples > 1
    head = "| ablation | " + " | ".join(levels) + " |\n| --- |" + " ---: |" * len(levels) + "\n"
    err, ratio = head, head
    for abl in study.plan.ablations:
        name = abl + (f" (= {study.plan.aliases[abl]})" if abl in study.plan.aliases else "") + row_role(study, abl)
        cells = [summary[(abl, lv)] for lv in levels]
        err += f"| {name} | " + " | ".join(
            _fmt(c["mean"]) + (f" [{_fmt(c['min'])}, {_fmt(c['max'])}]" if several and math.isfinite(c["mean"])
                               else "") + (f" ({c['diverged']}/{c['n']} diverged)" if 0 < c["diverged"] < c["n"]
                                           else "")
            + effort_cell(c) for c in cells) + " |\n"
        if abl != "full":
            ratio += f"| {name} | " + " | ".join(_fmt(c["ratio"]) for c in cells) + " |\n"
    best = study.best_classical()
    if best:
        ratio += "| **full ÷ best classical** | " + " | ".join(
            f"{_fmt(best[lv]['ratio'])} ({best[lv]['law']})" for lv in levels) + " |\n"
    n = f"{study.plan.samples} samples per cell ({', '.join(study.plan.varies)})" if study.plan.samples else \
        "one run per cell"
    return (f"`{study.metric}` (mean over the samples; [min, max]), {n}; then the largest input |u| (peak) and the "
            f"RMS effort sqrt(Σ INPUT.rms²) (RMS), in {study.effort_unit}, means over the runs that did not diverge:"
            f"\n\n{err}\n"
            f"Error ratio to `full` (network contribution = the `learning-off` row):\n\n{ratio}")
