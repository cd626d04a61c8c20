"""The page of a ``neurotrack league`` directory: per plant and reference the controllers × conditions table of
``league.md`` (recomputed from ``league.parquet``), its heatmap, what did not apply, and every run's row."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from neurotrack.workflows.league.outputs import fmt_interval, heatmap_name
from neurotrack.workflows.league.stats import cell_table, headline, winners
from neurotrack.workflows.report.html import Page, hint, image, table
from neurotrack.workflows.report.pages import frame_table


def league_page(d: Path, animation: bool = True) -> Page:
    info: dict[str, Any] = json.loads((d / "league.json").read_text()) if (d / "league.json").is_file() else {}
    page = Page(d.name, "league", "Which controller wins on which robot under which uncertainty: the median over "
                "seeds of the steady tracking RMS with its bootstrap 95 % interval; the winner (bold in league.md, "
                "★ here) only where its interval clears the runner-up's. The oracle reads the truth: never ranked.")
    if info.get("conditions"):
        page.add("conditions", "Conditions", table(("condition", "what it changes"), info["conditions"].items()))
    rows = pd.read_parquet(d / "league.parquet")
    cells = headline(cell_table(rows))  # each pair once: at its tuned gains where the league ran them
    win = winners(cells)
    for plant in dict.fromkeys(cells["robot"]):
        parts = []
        pc = cells[cells["robot"] == plant]
        conds = list(dict.fromkeys(pc["condition"]))
        for ref in dict.fromkeys(pc["reference"]):
            rc = pc[pc["reference"] == ref]
            body = []
            for law in dict.fromkeys(rc["controller"]):
                lc = rc[rc["controller"] == law].set_index("condition")
                marks = [("★ " if win.get((plant, ref, c)) == law else "") + fmt_interval(lc.loc[c])
                         if c in lc.index else "n/a" for c in conds]
                body.append((law, lc["family"].iloc[0], lc["gains_from"].iloc[0], *marks))
            parts += [hint(f"reference: {ref}"), table(("controller", "family", "gains", *conds), body)]
        png = d / heatmap_name(plant)
        if png.is_file():
            parts.append(image(png.read_bytes(), f"{plant}: log10(error / best deployable)", f"heatmap of {plant}",
                               mime="image/png", cls="still"))
        page.add(f"robot-{plant.replace(':', '-')}", plant, *parts)
    if info.get("not_applicable"):
        page.add("na", "Not applicable", table(("pair on reference", "why"), sorted(info["not_applicable"].items())))
    page.add("runs", "All runs", hint("One row per pair × reference × condition × seed. Click a header to sort."),
             frame_table(rows.drop(columns=[c for c in rows.columns if rows[c].isna().all()])))
    return page
