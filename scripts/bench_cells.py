"""The league's cell table (``stats.cell_table``: per cell, the median and bootstrap interval of every metric) of
a league's rows, against the same intervals computed a cell at a time (one ``scipy.stats.bootstrap`` call per
cell and metric, the code before), side by side; checks that both give the same numbers, bit for bit.

    python scripts/bench_cells.py [--rows docs/league/league.parquet] [--repeat 3] [--out docs/bench/cells.md]

Prints the table and writes it to ``--out``; the figures go into docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from neurotrack.workflows.league.metrics import METRICS, PREFIX
from neurotrack.workflows.league.stats import BOOT_SEED, KEYS, RESAMPLES, cell_table


def one_at_a_time(rows: pd.DataFrame) -> pd.DataFrame:
    """The cell table as it was computed before: a bootstrap call per cell and metric."""
    out = []
    for key, g in rows.groupby(list(KEYS), sort=True):
        rec = dict(zip(KEYS, key, strict=True))
        div = g[PREFIX + "diverged"].to_numpy(bool)
        for m in METRICS:
            v = g[PREFIX + m].to_numpy(float)
            med = lo = hi = np.nan
            if not div.any():
                med = lo = hi = float(np.median(v))
                if len(v) > 1 and not np.all(v == v[0]) and np.all(np.isfinite(v)):
                    ci = stats.bootstrap((v,), np.median, n_resamples=RESAMPLES, confidence_level=0.95,
                                         method="percentile", random_state=np.random.default_rng(BOOT_SEED))
                    lo, hi = float(ci.confidence_interval.low), float(ci.confidence_interval.high)
            rec.update({f"{m}.median": med, f"{m}.low": lo, f"{m}.high": hi})
        out.append(rec)
    return pd.DataFrame(out)


def best_of(fn, rows: pd.DataFrame, repeat: int) -> tuple[float, pd.DataFrame]:
    times, result = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn(rows)
        times.append(time.perf_counter() - t)
    return min(times), result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=Path, default=Path("docs/league/league.parquet"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("docs/bench/cells.md"))
    args = ap.parse_args()
    rows = pd.read_parquet(args.rows)
    if "gains" not in rows:
        rows = rows.assign(gains="shipped")
    t_before, before = best_of(one_at_a_time, rows, args.repeat)
    t_now, now = best_of(cell_table, rows, args.repeat)
    cols = [c for c in before.columns if c not in KEYS]
    same = all(np.array_equal(before[c].to_numpy(float), now[c].to_numpy(float), equal_nan=True) for c in cols)
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    lines = [f"Measured {time.strftime('%Y-%m-%d')} on {platform.processor() or platform.machine()}, "
             f"{os.cpu_count()} cores, load average {load} at the end: `python scripts/bench_cells.py "
             f"--rows {args.rows} --repeat {args.repeat}`", "",
             f"{len(rows)} rows, {len(now)} cells, {len(METRICS)} metrics; the fastest of {args.repeat} each", "",
             "| cell table | s | ratio |", "|---|---:|---:|",
             f"| a bootstrap call per cell and metric (the code before) | {t_before:.2f} | 1.00 |",
             f"| `stats.cell_table` (the cells of one seed count in one call) | {t_now:.2f} | "
             f"{t_now / t_before:.2f} |", "",
             f"Same numbers, bit for bit: {'yes' if same else 'NO'}."]
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    if not same:
        raise SystemExit("the two cell tables differ")


if __name__ == "__main__":
    main()
