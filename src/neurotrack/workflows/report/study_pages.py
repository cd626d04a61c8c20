"""Pages of studies over many runs that keep no time series: ``neurotrack ablate`` and ``neurotrack tune``.

ablate (``workflows.ablate.table``): ``ablation.json`` (metric, levels, ablations with their overrides,
aliases, network contribution), ``summary.csv`` (mean/min/max of the metric per ablation and level) and
``ablation.csv`` (one result-set row per run). tune (``workflows.tune.outputs``): ``tune.json``,
``trials.parquet`` (one row per trial: trial, state, value, the tuned values, the metrics), ``holdout.csv``,
``best.toml``, ``importance.png`` (embedded as it is: importances need the study's storage); any of them may
be missing, and the page shows what there is.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from neurotrack.workflows.report.html import Page, hint, image, pre, table
from neurotrack.workflows.report.pages import frame_table
from neurotrack.workflows.report.plots import TEMPLATE, color, metric_label
from neurotrack.workflows.report.sections import figures_html


def _json(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text()) if path.is_file() else {}
    except (OSError, ValueError):
        return {}


def ablation_figure(summary: pd.DataFrame, metric: str, levels: list[str], ablations: list[str]) -> go.Figure:
    """Mean error per ablation, grouped by level, min–max whiskers; log scale (the ratios are what matter)."""
    fig = go.Figure()
    for j, abl in enumerate(ablations):
        cells = [summary[(summary["ablation"] == abl) & (summary["level"] == lv)] for lv in levels]
        mean = np.array([float(c["mean"].iloc[0]) if len(c) else math.nan for c in cells])
        lo = np.array([float(c["min"].iloc[0]) if len(c) else math.nan for c in cells])
        hi = np.array([float(c["max"].iloc[0]) if len(c) else math.nan for c in cells])
        shown = np.where(np.isfinite(mean), mean, np.nan)
        fig.add_trace(go.Bar(x=levels, y=shown, name=abl, marker_color=color(j),
                             error_y={"type": "data", "symmetric": False, "array": np.nan_to_num(hi - mean),
                                      "arrayminus": np.nan_to_num(mean - lo), "visible": bool(np.any(hi > lo))},
                             hovertemplate=f"{abl}<br>%{{x}}: %{{y:.4g}}<extra></extra>"))
    values = summary[["mean", "min", "max"]].to_numpy(float)
    values = values[np.isfinite(values) & (values > 0)]
    yaxis: dict[str, Any] = {"type": "log", "title": metric_label(metric)}
    if len(values):  # whole decades, as the PNG: bars that start at the axis' foot compare honestly
        lo, hi = math.floor(math.log10(values.min())), math.ceil(math.log10(values.max()))
        yaxis["range"] = [lo, max(hi, lo + 1)]
    fig.update_layout(template=TEMPLATE, barmode="group", height=460, hovermode="closest",
                      title={"text": f"{metric} per ablation and uncertainty level (a diverged cell has no bar)",
                             "x": 0.0, "font": {"size": 14}}, yaxis=yaxis, xaxis_title="uncertainty level")
    return fig


def ablate_page(d: Path, animation: bool = True) -> Page:
    info = _json(d / "ablation.json")
    metric = str(info.get("metric", "position.rms_steady"))
    page = Page(str(info.get("scenario", d.name)), "ablation study",
                "Does the network do the work? The controller's ablations side by side across uncertainty levels.")
    levels, ablations = list(info.get("levels", [])), list(info.get("ablations", {}))
    if info.get("contribution"):
        page.add("contribution", "Network contribution",
                 hint("error(learning-off) / error(full) at each level: how many times larger the error is with "
                      "the weights frozen at their initial values."),
                 table(("level", "contribution (×)"), [(k, float(v)) for k, v in info["contribution"].items()]))
    if (d / "summary.csv").is_file():
        summary = pd.read_csv(d / "summary.csv")
        levels = levels or list(dict.fromkeys(summary["level"]))
        ablations = ablations or list(dict.fromkeys(summary["ablation"]))
        pivot = [[a, *(_mean(summary, a, lv) for lv in levels)] for a in ablations]
        page.add("summary", "Summary", hint(f"Mean {metric} over each cell's runs (a diverged run counts as +inf)."),
                 table(("ablation", *levels), pivot),
                 figures_html([("ablation", "Ablations", ablation_figure(summary, metric, levels, ablations))], "abl"))
    if info.get("ablations"):
        alias = info.get("aliases", {})
        rows = [(a, " ".join(o) or "(the scenario as it is)", alias.get(a, "")) for a, o in info["ablations"].items()]
        page.add("ablations", "The ablations", table(("ablation", "overrides", "same runs as"), rows))
    if (d / "ablation.csv").is_file():
        page.add("table", "All runs", hint("One row per run. Click a header to sort."),
                 frame_table(pd.read_csv(d / "ablation.csv", keep_default_na=False, na_values=[""])))
    return page


def _mean(summary: pd.DataFrame, ablation: str, level: str) -> Any:
    cell = summary[(summary["ablation"] == ablation) & (summary["level"] == level)]
    if not len(cell):
        return ""
    m = float(cell["mean"].iloc[0])
    return "diverged" if math.isinf(m) else m


def history_figure(trials: pd.DataFrame, objective: str = "objective") -> go.Figure | None:
    """Every trial's objective and the best so far (diverged trials on the top edge)."""
    if not {"trial", "value"} <= set(trials.columns) or not len(trials):
        return None
    n = trials["trial"].to_numpy()
    v = trials["value"].to_numpy(dtype=float)
    complete = (trials["state"] == "COMPLETE").to_numpy() if "state" in trials else np.ones(len(v), bool)
    finite = np.isfinite(v)
    top = float(np.nanmax(v[finite])) if finite.any() else 1.0
    best = np.minimum.accumulate(np.where(complete & finite, v, np.inf))
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=n[complete & finite], y=v[complete & finite], mode="markers", name="trial",
                             marker={"color": color(0), "size": 6},
                             hovertemplate="trial %{x}: %{y:.4g}<extra></extra>"))
    pruned = (~complete) & finite
    if pruned.any():
        fig.add_trace(go.Scatter(x=n[pruned], y=v[pruned], mode="markers", name="pruned",
                                 marker={"color": "#9aa3ab", "symbol": "x", "size": 6}))
    if (~finite).any():
        fig.add_trace(go.Scatter(x=n[~finite], y=np.full((~finite).sum(), top), mode="markers",
                                 name="diverged (+inf)", marker={"color": "#b3261e", "symbol": "triangle-up"}))
    shown = np.isfinite(best)
    fig.add_trace(go.Scatter(x=n[shown], y=best[shown], mode="lines", name="best so far", line_shape="hv",
                             line={"color": color(3), "width": 2}))
    positive = v[finite & (v > 0)]
    fig.update_layout(template=TEMPLATE, height=420, hovermode="closest", xaxis_title="trial",
                      yaxis={"title": objective, "type": "log" if len(positive) and
                             positive.max() / positive.min() > 20 else "linear"},
                      title={"text": "Tuning history", "x": 0.0, "font": {"size": 14}})
    return fig


def tune_page(d: Path, animation: bool = True) -> Page:
    info = _json(d / "tune.json")
    spec = info.get("spec", {}) if isinstance(info.get("spec"), dict) else {}
    name = str(info.get("scenario") or spec.get("scenario") or d.name)
    best = info.get("best") or {}
    page = Page(name, "tuning", f"Objective: {info.get('objective', spec.get('objective', '?'))} over "
                f"{info.get('robust_samples', spec.get('robust_samples', '?'))} robust samples per candidate.",
                "" if best or not info else "no trial finished with a finite objective")
    counts = info.get("trials", {})
    rows = [(k, ", ".join(map(str, v)) if isinstance(v, list) else str(v)) for k, v in spec.items() if k != "format"]
    if counts:
        rows.append(("trials", ", ".join(f"{k} {v}" for k, v in counts.items())))
    if best:
        rows.append(("best", f"trial {best.get('trial')}: {float(best.get('value', math.nan)):.4g}"))
    if rows:
        page.add("settings", "Tuning settings", table(("setting", "value"), rows))
    if (d / "best.toml").is_file():
        page.add("best", "Best values", hint(f"Run them: `neurotrack run {name} --set-file {d / 'best.toml'}`"),
                 pre((d / "best.toml").read_text()))
    if (d / "holdout.csv").is_file():
        page.add("holdout", "Held-out check", hint("Tuned, shipped and paper gains on the tuning set (tuning) and "
                                                   "on a fresh robust set (holdout_*)."),
                 frame_table(pd.read_csv(d / "holdout.csv", keep_default_na=False, na_values=[""])))
    trials = pd.read_parquet(d / "trials.parquet") if (d / "trials.parquet").is_file() else None
    parts = []
    if trials is not None and (fig := history_figure(trials, str(info.get("objective", "objective")))) is not None:
        parts.append(figures_html([("history", "History", fig)], "tune"))
    if (d / "importance.png").is_file():
        parts.append(image((d / "importance.png").read_bytes(), "Parameter importances, as the tune computed "
                           "them (importance.png).", "parameter importances", "image/png", "still"))
    page.add("plots", "History and importances", *parts)
    if trials is not None:
        page.add("trials", "All trials", hint("One row per trial: its state, objective, tuned values and the mean "
                                              "metrics over its runs. Click a header to sort."), frame_table(trials))
    return page


def _frame_rows(df: pd.DataFrame) -> tuple[list[str], list[list[Any]]]:
    return list(df.columns), [[v.item() if hasattr(v, "item") else v for v in r] for r in df.itertuples(index=False)]
