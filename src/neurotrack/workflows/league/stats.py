"""Per cell (pair × reference × condition): the median over seeds with a bootstrap 95 % interval; the winner.

The interval is ``scipy.stats.bootstrap`` of the median (percentile method, 2000 resamples, a fixed seed: the
same rows give the same interval); with one seed, or seeds that all agree, it is the point itself. A cell in
which any seed diverged has no median: it is "diverged k/n" and never wins. In a column (robot, reference,
condition), the winner is the deployable pair (the oracle reads the truth: it is listed, never ranked) with the
lowest median steady error, declared only where its interval's upper end lies below the runner-up's lower end;
otherwise the column has no winner (a tie within the intervals).

A league may run a pair at two sets of gains (the ``gains`` column: ``shipped``, and ``tuned`` where the pair has
tuned gains: ``tuning``). The cell table keeps both; the tables that rank (``headline``) take each pair at its
tuned gains where it has them and at its shipped gains otherwise, so no pair is ranked twice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from neurotrack.workflows.league.metrics import HEADLINE, METRICS, PREFIX

KEYS = ("robot", "reference", "condition", "controller", "gains")
SHIPPED, TUNED = "shipped", "tuned"
RESAMPLES = 2000
BOOT_SEED = 0


@dataclass(frozen=True)
class Interval:
    median: float
    low: float
    high: float
    n: int
    diverged: int

    @property
    def ok(self) -> bool:
        return self.diverged == 0 and self.n > 0 and math.isfinite(self.median)


def interval(values: np.ndarray, diverged: np.ndarray) -> Interval:
    """Median and bootstrap 95 % interval of the seeds' values (none when a seed diverged)."""
    n, nd = len(values), int(diverged.sum())
    if nd or n == 0:
        return Interval(math.nan, math.nan, math.nan, n, nd)
    v = values.astype(float)
    med = float(np.median(v))
    if n == 1 or np.all(v == v[0]) or not np.all(np.isfinite(v)):
        return Interval(med, med, med, n, 0)
    res = stats.bootstrap((v,), np.median, n_resamples=RESAMPLES, confidence_level=0.95, method="percentile",
                          random_state=np.random.default_rng(BOOT_SEED))
    return Interval(med, float(res.confidence_interval.low), float(res.confidence_interval.high), n, 0)


def cell_table(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per (robot, reference, condition, controller, gains): family, where the gains came from, and for
    every league metric its median, low and high (``<metric>.median``, ``.low``, ``.high``), ``n`` seeds and
    ``diverged`` of them. Rows of a league that ran shipped gains alone may have no ``gains`` column."""
    if "gains" not in rows:
        rows = rows.assign(gains=SHIPPED)
    out = []
    for key, g in rows.groupby(list(KEYS), sort=True):
        rec: dict[str, Any] = dict(zip(KEYS, key, strict=True))
        for k in ("plant", "family", "gains_from"):
            rec[k] = g[k].iloc[0]
        div = g[PREFIX + "diverged"].to_numpy(bool)
        for m in METRICS:  # a column a league of an earlier version did not write: NaN
            values = g[PREFIX + m].to_numpy(float) if PREFIX + m in g else np.full(len(g), np.nan)
            iv = interval(values, div)
            rec.update({f"{m}.median": iv.median, f"{m}.low": iv.low, f"{m}.high": iv.high})
        rec["n"], rec["diverged"] = len(g), int(div.sum())
        out.append(rec)
    return pd.DataFrame(out)


def headline(cells: pd.DataFrame) -> pd.DataFrame:
    """Each pair once: at its tuned gains where the league ran them, else at its shipped gains."""
    tuned = set(map(tuple, cells.loc[cells["gains"] == TUNED, ["robot", "controller"]].to_numpy()))
    keep = [(g == TUNED) == ((r, c) in tuned) for r, c, g in cells[["robot", "controller", "gains"]].to_numpy()]
    return cells[keep].reset_index(drop=True)


def winners(cells: pd.DataFrame, metric: str = HEADLINE.removeprefix(PREFIX)) -> dict[tuple[str, str, str], str]:
    """(robot, reference, condition) -> the winning controller, where one clears the runner-up."""
    out = {}
    for key, g in cells.groupby(["robot", "reference", "condition"], sort=True):
        ranked = g[(g["family"] != "oracle") & (g["diverged"] == 0) & g[f"{metric}.median"].notna()]
        ranked = ranked.sort_values(f"{metric}.median", kind="stable")
        clear = len(ranked) >= 2 and ranked[f"{metric}.high"].iloc[0] < ranked[f"{metric}.low"].iloc[1]
        if len(ranked) == 1 or clear:
            out[key] = str(ranked["controller"].iloc[0])
    return out


def best_of(cells: pd.DataFrame, family: str, metric: str = HEADLINE.removeprefix(PREFIX)
            ) -> dict[tuple[str, str, str], tuple[str, float]]:
    """(robot, reference, condition) -> (controller, median) of the family's best non-diverged pair."""
    out = {}
    g = cells[(cells["family"] == family) & (cells["diverged"] == 0) & cells[f"{metric}.median"].notna()]
    for key, h in g.groupby(["robot", "reference", "condition"], sort=True):
        best = h.sort_values(f"{metric}.median", kind="stable").iloc[0]
        out[key] = (str(best["controller"]), float(best[f"{metric}.median"]))
    return out


def against_best_classical(cells: pd.DataFrame, metric: str = HEADLINE.removeprefix(PREFIX)) -> pd.DataFrame:
    """Every neural pair's cell against the best deployable classical pair of its column: ``ratio`` = its median
    ÷ the classical one's (below 1: the network's law tracks better) and ``verdict`` "better", "worse" (the
    intervals do not overlap) or "tie"; "diverged" when the neural pair diverged, and no row where no classical
    pair stayed stable."""
    out = []
    ok = cells[(cells["family"] == "classical") & (cells["diverged"] == 0) & cells[f"{metric}.median"].notna()]
    best = {k: g.sort_values(f"{metric}.median", kind="stable").iloc[0]
            for k, g in ok.groupby(["robot", "reference", "condition"], sort=True)}
    for _, rec in cells[cells["family"] == "neural"].iterrows():
        b = best.get((rec["robot"], rec["reference"], rec["condition"]))
        if b is None:
            continue
        m, lo, hi = (rec[f"{metric}.{k}"] for k in ("median", "low", "high"))
        if rec["diverged"]:
            ratio, verdict = math.inf, "diverged"
        else:
            ratio = m / b[f"{metric}.median"] if b[f"{metric}.median"] > 0 else math.nan
            verdict = ("better" if hi < b[f"{metric}.low"] else "worse" if lo > b[f"{metric}.high"] else "tie")
        out.append({"robot": rec["robot"], "controller": rec["controller"], "reference": rec["reference"],
                    "condition": rec["condition"], "classical": b["controller"], "ratio": ratio, "verdict": verdict})
    return pd.DataFrame(out, columns=["robot", "controller", "reference", "condition", "classical", "ratio",
                                      "verdict"])
