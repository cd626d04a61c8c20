"""The results of an ablation study: one row per (ablation, level, sample), a summary per (ablation, level),
and the network contribution per level.

``ablation.csv`` is a ``ResultSet`` table (schema: ``neurotrack.results.result_set``) whose value columns are
``ablation``, ``level``, ``sample`` (−1 without ``--robust``), the sample's drawn values (named as their
``--vary`` columns), and two judgements of the recorded Lyapunov candidate (``metrics.lyapunov_metrics``):
``lyapunov.max_rise`` and ``lyapunov.rise_fraction``. An alias (an ablation that resolves to the same
scenario as an earlier one) has rows of its own, repeating that one's results.

``summary.csv``: per (ablation, level) the headline metric's ``mean``, ``min``, ``max`` over the samples,
``n``, ``diverged`` (how many diverged), and ``ratio`` = mean / mean of ``full`` at that level. A diverged
run counts as +inf in the mean (its error over the truncated run would flatter it). Beside the error, what it
cost: ``peak`` = the largest input |u| of a run (max over the inputs of ``INPUT.max_abs``) and ``effort`` = the
RMS effort sqrt(Σ INPUT.rms²), each the mean over the cell's runs that did not diverge (NaN when all did), in
the inputs' unit (``effort_unit``).

The **network contribution** at a level is mean(learning-off) / mean(full): how many times larger the error is
with the weights frozen at their initial values. With baselines (``plan.baselines``) the **best classical** law at
a level is the non-oracle baseline of least mean error, and ``full ÷ best classical`` = mean(full) / its mean:
below 1 the paper's law beats every classical law the plant admits, above 1 one of them tracks better.
``ablation.json`` holds both with the summary, the aliases and the headline metric's name (strict JSON: a
non-finite number, a diverged mean or a missing ratio, is null).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.metrics import EFFORT_KEYS, TRACKING_KEYS, lyapunov_metrics
from neurotrack.results.result import Result
from neurotrack.results.result_set import DIVERGED, POSITION, ResultSet
from neurotrack.signals import common
from neurotrack.workflows.ablate.plan import AblationPlan

LEARNING_OFF = "learning-off"
SUMMARY_KEYS = ("ablation", "level", "n", "mean", "min", "max", "diverged", "ratio", "peak", "effort")


def metric_columns(loop: Any) -> list[str]:
    """The metric columns a run of ``loop`` has in the result-set schema (before anything runs)."""
    cols = [f"{n}.{k}" for n in loop.plant.tracked_names for k in TRACKING_KEYS]
    cols += [f"{n}.{k}" for n in loop.plant.input_names for k in EFFORT_KEYS]
    return cols + ([POSITION] if {"x", "y"} <= set(loop.plant.tracked_names) else [])


def choose_metric(plan: AblationPlan, metric: str | None) -> str:
    """The error a study is judged by: ``metric`` if given (a column of the table), else the planar position's
    steady RMS where x and y are tracked, else the scenario's ``[tune]`` objective, else the first tracked
    error's steady RMS."""
    sc = plan.cells[0].scenario
    cols = metric_columns(sc.loop)
    if metric is not None:
        if metric not in cols:
            known = [c for c in cols if c.endswith(".rms_steady")]
            raise ConfigError(f"--metric '{metric}': not a metric of this scenario (e.g. {', '.join(known[:6])})")
        return metric
    if POSITION in cols:
        return POSITION
    objective = sc.tune.get("objective")
    return objective if isinstance(objective, str) and objective in cols else \
        f"{sc.loop.plant.tracked_names[0]}.rms_steady"


class Ablation(ResultSet):
    """Every cell's Result, labelled ``ABLATION @ LEVEL [#i]``, with the study's summary."""

    csv_name = "ablation.csv"
    plot_prefix = "ablation_"

    def __init__(self, plan: AblationPlan, results: list[Result], metric: str | None = None,
                 programs: int = 0) -> None:
        self.plan = plan
        self.programs = programs
        by_cell = {(c.ablation, c.level, c.sample): (c, r) for c, r in zip(plan.cells, results, strict=True)}
        runs, values = [], []
        for level in plan.levels:
            for abl in plan.ablations:
                for (a, lv, i), (cell, res) in by_cell.items():
                    if lv == level.name and a == plan.aliases.get(abl, abl):
                        label = f"{abl} @ {lv}" + (f" #{i}" if i >= 0 else "")
                        lyap = lyapunov_metrics(res["lyapunov"])
                        runs.append((label, res))
                        values.append({"ablation": abl, "level": lv, "sample": i, **cell.values,
                                       "lyapunov.max_rise": lyap["max_rise"],
                                       "lyapunov.rise_fraction": lyap["rise_fraction"]})
        super().__init__(runs, values, title=f"{plan.scenario}: ablations")
        self.metric = choose_metric(plan, metric)

    # -- the summary -----------------------------------------------------------------------------------
    def summary(self) -> list[dict[str, Any]]:
        """One entry per (ablation, level), in the plan's order: see the module docstring."""
        rows = self.rows()
        inputs = self.plan.cells[0].scenario.loop.plant.input_names
        out = []
        for level in self.plan.levels:
            full = None
            for abl in self.plan.ablations:
                cell = [r for r in rows if r["ablation"] == abl and r["level"] == level.name]
                vals = np.array([math.inf if r[DIVERGED] else float(r[self.metric]) for r in cell])
                entry = {"ablation": abl, "level": level.name, "n": len(cell), "mean": float(np.mean(vals)),
                         "min": float(np.min(vals)), "max": float(np.max(vals)),
                         "diverged": int(sum(bool(r[DIVERGED]) for r in cell))}
                full = entry["mean"] if abl == "full" else full
                entry["ratio"] = _ratio(entry["mean"], full)
                kept = [r for r in cell if not r[DIVERGED]]
                entry["peak"] = _mean([max(float(r[f"{u}.max_abs"]) for u in inputs) for r in kept])
                entry["effort"] = _mean([math.sqrt(sum(float(r[f"{u}.rms"]) ** 2 for u in inputs)) for r in kept])
                out.append(entry)
        return out

    @property
    def effort_unit(self) -> str:
        """The unit of ``peak`` and ``effort``: the plant's inputs' (``N m``, ``V``; ``mixed`` where they differ)."""
        plant = self.plan.cells[0].scenario.loop.plant
        return common(plant.signals().unit(u) for u in plant.input_names)

    def contribution(self) -> dict[str, float]:
        """mean(learning-off) / mean(full) per level (NaN where the controller declares no learning-off)."""
        ratios = {s["level"]: s["ratio"] for s in self.summary() if s["ablation"] == LEARNING_OFF}
        return {lv.name: ratios.get(lv.name, math.nan) for lv in self.plan.levels}

    def best_classical(self) -> dict[str, dict[str, Any]]:
        """Per level: the non-oracle baseline of least mean error (``law``, its ``mean``) and ``ratio`` =
        mean(full) / that mean; empty without baselines."""
        candidates = [b for b in self.plan.baselines if b not in self.plan.oracles]
        if not candidates:
            return {}
        out = {}
        for level in self.plan.levels:
            means = {s["ablation"]: s["mean"] for s in self.summary() if s["level"] == level.name}
            law = min(candidates, key=lambda k: means[k])
            out[level.name] = {"law": law, "mean": means[law], "ratio": _ratio(means["full"], means[law])}
        return out

    def to_json(self) -> dict[str, Any]:
        return {"scenario": self.plan.scenario, "metric": self.metric,
                "levels": [lv.name for lv in self.plan.levels], "ablations": self.plan.ablations,
                "aliases": self.plan.aliases, "samples": self.plan.samples, "varies": list(self.plan.varies),
                "baselines": list(self.plan.baselines), "oracles": list(self.plan.oracles),
                "contribution": self.contribution(), "best_classical": self.best_classical(),
                "summary": self.summary(), "effort_unit": self.effort_unit, "programs": self.programs}

    # -- files -----------------------------------------------------------------------------------------
    def save(self, out_dir: str | Path, plots: bool = True, csv_name: str | None = None) -> list[Path]:
        """ablation.csv, summary.csv, ablation.json and (``plots``) the bar chart ablation.png; no per-run
        directories (a study has many runs: ``neurotrack run`` with the row's overrides gives any one)."""
        import pandas as pd

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        written = [out / (csv_name or self.csv_name), out / "summary.csv", out / "ablation.json"]
        self.to_pandas().to_csv(written[0], index=False)
        pd.DataFrame(self.summary(), columns=list(SUMMARY_KEYS)).to_csv(written[1], index=False)
        written[2].write_text(json.dumps(_strict(self.to_json()), indent=2, allow_nan=False))
        if plots:
            written += self.plot(out)
        return written

    def plot(self, out_dir: str | Path | None = None) -> list[Any]:
        """Bars of the headline error per ablation, grouped by level (log scale; whiskers: min–max over the
        samples; a diverged cell drawn as a hatched bar at the top of the axis)."""
        from neurotrack.workflows.ablate.chart import bar_chart

        return bar_chart(self, out_dir)


def _strict(x: Any) -> Any:
    """JSON without NaN/Infinity: a non-finite number becomes null (``diverged`` counts say why)."""
    if isinstance(x, dict):
        return {k: _strict(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_strict(v) for v in x]
    return None if isinstance(x, float) and not math.isfinite(x) else x


def _ratio(a: float, b: float | None) -> float:
    """a / b, NaN where the full law's error is missing, infinite or 0 with a = 0 too."""
    if b is None or not math.isfinite(b):
        return math.nan
    if b == 0:
        return math.inf if a > 0 else math.nan
    return a / b


def _mean(values: list[float]) -> float:
    """The mean, NaN for none (every run of the cell diverged)."""
    return float(np.mean(values)) if values else math.nan
