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

import numpy as np
import pandas as pd
from scipy import stats

from neurotrack.workflows.league.metrics import HEADLINE, METRICS, PREFIX

KEYS = ("robot", "reference", "condition", "controller", "gains")
SHIPPED, TUNED = "shipped", "tuned"
RESAMPLES = 2000
BOOT_SEED = 0
BOOT_ROWS = 256  # cells per bootstrap call: 256 × 2000 resamples × the seeds, a few MB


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
    med, low, high = intervals([values.astype(float)], [bool(np.any(diverged))])
    return Interval(float(med[0]), float(low[0]), float(high[0]), len(values), int(np.sum(diverged)))


def intervals(samples: list[np.ndarray], diverged: list[bool]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Median, low and high of many cells' seeds at once, as ``interval`` gives each.

    The cells of one seed count are resampled in one ``scipy.stats.bootstrap`` call along their last axis: each
    call draws its resample indices once, from the same fixed seed, for every row, so a row's interval is the one
    its own call would give, bit for bit (``tests/workflows/league/test_stats.py``; the time it saves:
    docs/benchmarks.md, "The league's cell table")."""
    k = len(samples)
    med, low, high = (np.full(k, math.nan) for _ in range(3))
    by_n: dict[int, list[int]] = {}
    for i, (v, div) in enumerate(zip(samples, diverged, strict=True)):
        if not div and len(v):
            by_n.setdefault(len(v), []).append(i)
    for n, idx in by_n.items():
        data = np.stack([samples[i] for i in idx])
        med[idx] = low[idx] = high[idx] = np.median(data, axis=-1)  # a NaN seed: NaN
        spread = np.all(np.isfinite(data), axis=-1) & np.any(data != data[:, :1], axis=-1)
        boot = np.flatnonzero(spread) if n > 1 else np.array([], int)
        for j in range(0, len(boot), BOOT_ROWS):
            rows = boot[j:j + BOOT_ROWS]
            res = stats.bootstrap((data[rows],), _median, n_resamples=RESAMPLES, confidence_level=0.95,
                                  method="percentile", axis=-1, vectorized=True,
                                  random_state=np.random.default_rng(BOOT_SEED))
            cells = np.asarray(idx)[rows]
            low[cells], high[cells] = res.confidence_interval.low, res.confidence_interval.high
    return med, low, high


def _median(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """``np.median`` of finite values along ``axis``, by one sort: the middle value, or the mean of the middle two
    (as ``np.median`` takes them), without its partition and NaN check on every row of 2000 resamples."""
    x = np.sort(x, axis=axis)
    n = x.shape[axis]
    mid = np.take(x, [n // 2] if n % 2 else [n // 2 - 1, n // 2], axis=axis)
    return np.mean(mid, axis=axis)


def cell_table(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per (robot, reference, condition, controller, gains): family, where the gains came from, and for
    every league metric its median, low and high (``<metric>.median``, ``.low``, ``.high``), ``n`` seeds and
    ``diverged`` of them. Rows of a league that ran shipped gains alone may have no ``gains`` column."""
    if "gains" not in rows:
        rows = rows.assign(gains=SHIPPED)
    if rows.empty:
        return pd.DataFrame()
    codes = rows.groupby(list(KEYS), sort=True).ngroup().to_numpy()
    order = np.argsort(codes, kind="stable")  # each cell's rows together, in the order of the rows
    counts = np.bincount(codes)
    bounds = np.cumsum(counts)[:-1]  # where each cell's rows end in ``order``
    starts = np.concatenate([[0], bounds])
    out = rows.iloc[order[starts]][[*KEYS, "plant", "family", "gains_from"]].reset_index(drop=True)
    div_rows = rows[PREFIX + "diverged"].to_numpy(bool)[order]
    ndiv = np.add.reduceat(div_rows.astype(int), starts)
    cols: dict[str, np.ndarray] = {}
    for m in METRICS:  # a column a league of an earlier version did not write: NaN
        col = rows[PREFIX + m].to_numpy(float)[order] if PREFIX + m in rows else np.full(len(rows), np.nan)
        med, low, high = intervals(np.split(col, bounds), list(ndiv > 0))
        cols.update({f"{m}.median": med, f"{m}.low": low, f"{m}.high": high})
    return pd.concat([out, pd.DataFrame(cols), pd.DataFrame({"n": counts, "diverged": ndiv})], axis=1)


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
