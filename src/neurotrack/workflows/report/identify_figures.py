"""An identification's figures: the identification error e_id = x̂ − x of each state, and the network's state x̂
against the plant's x (``workflows.identify``: open loop, under excitation)."""

from __future__ import annotations

from typing import Any

from neurotrack.results.plotting import axis_label
from neurotrack.workflows.animate.source import RunOnDisk
from neurotrack.workflows.report.plots import REFERENCE, color, line, run_columns, stacked
from neurotrack.workflows.report.run_figures import Figure


def identify_figures(run: RunOnDisk, report: dict[str, Any]) -> list[Figure]:
    s, kind = run.signals, run_columns(run)   # the declared units (an old run: its plant's)
    states = [n for n in report.get("states", []) if f"eid_{n}" in s]
    if not states:
        return []
    err = stacked(len(states), [axis_label(f"eid_{n}", kind) for n in states], axis_label("t"),
                  "Identification error e_id = x̂ − x while learning")
    for row, n in enumerate(states, start=1):
        err.add_trace(line(run.t, s[f"eid_{n}"], "e_id", color(0), legend=row == 1), row=row, col=1)
    figs: list[Figure] = [("identify-errors", "Identification error", err)]
    est = [n for n in states if f"xnn_{n}" in s]
    if est:
        fig = stacked(len(est), [axis_label(n, kind) for n in est], axis_label("t"),
                      "The network's state x̂ against the plant's x")
        for row, n in enumerate(est, start=1):
            fig.add_trace(line(run.t, s[f"xnn_{n}"] - s[f"eid_{n}"], "plant x", REFERENCE, legend=row == 1),
                          row=row, col=1)
            fig.add_trace(line(run.t, s[f"xnn_{n}"], "network x̂", color(0), legend=row == 1, dash="dash"), row=row,
                          col=1)
        figs.append(("identify-states", "States and estimates", fig))
    return figs
