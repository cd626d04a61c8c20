"""The cells' intervals computed many at a time are each cell's own ``scipy.stats.bootstrap`` interval."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from neurotrack.workflows.league.metrics import METRICS, PREFIX
from neurotrack.workflows.league.stats import BOOT_ROWS, BOOT_SEED, RESAMPLES, _median, cell_table, intervals


def _one(v: np.ndarray) -> tuple[float, float, float]:
    """The interval of one cell, by the definition: scipy's bootstrap of np.median on its seeds alone."""
    med = float(np.median(v))
    if len(v) == 1 or np.all(v == v[0]) or not np.all(np.isfinite(v)):
        return med, med, med
    ci = stats.bootstrap((v,), np.median, n_resamples=RESAMPLES, confidence_level=0.95, method="percentile",
                         random_state=np.random.default_rng(BOOT_SEED)).confidence_interval
    return med, float(ci.low), float(ci.high)


def test_many_cells_at_once_are_each_cells_own_interval_bit_for_bit():
    rng = np.random.default_rng(3)
    # 20 seeds (a median whose resampled percentiles depend on the draw: with 3 they are the extremes whatever it
    # is) in more cells than one bootstrap call takes, the rest in a call of its own; 1–5 seeds in fewer
    counts = [20] * (BOOT_ROWS + 40) + [int(n) for n in rng.integers(1, 6, size=60)]
    samples = [rng.lognormal(size=n) for n in rng.permutation(counts)]
    samples[5] = np.full(3, 0.25)                           # seeds that agree: the point
    samples[6] = np.array([1.0, np.nan, 2.0])               # a NaN seed: NaN, no interval
    samples[7] = np.array([1.0, np.inf, 2.0])
    diverged = [i == 8 for i in range(len(samples))]
    med, low, high = intervals(samples, diverged)
    for i, v in enumerate(samples):
        want = (np.nan,) * 3 if diverged[i] else _one(v)
        np.testing.assert_array_equal([med[i], low[i], high[i]], want, err_msg=f"cell {i}: {v}")
    assert np.isnan(med[8]) and np.isnan(med[6]) and med[7] == 2.0 and low[5] == high[5] == 0.25


def test_the_sorted_median_is_numpys():
    x = np.random.default_rng(0).normal(size=(50, 200, 4))
    for n in (1, 2, 3, 4):
        np.testing.assert_array_equal(_median(x[..., :n]), np.median(x[..., :n], axis=-1))


def test_the_cell_table_is_per_cell_intervals_of_the_rows_in_their_order():
    rng = np.random.default_rng(1)
    rows = pd.DataFrame({"robot": "r", "reference": "paper", "condition": rng.choice(["a", "b"], 40),
                         "controller": rng.choice(["x", "y", "z"], 40), "gains": "shipped", "plant": "p",
                         "family": "classical", "gains_from": "scenario",
                         PREFIX + "diverged": rng.random(40) < 0.1})
    for m in METRICS:
        rows[PREFIX + m] = rng.lognormal(size=40)
    shuffled = rows.sample(frac=1.0, random_state=2)
    cells = cell_table(shuffled)
    for _, rec in cells.iterrows():
        g = shuffled[(shuffled["condition"] == rec["condition"]) & (shuffled["controller"] == rec["controller"])]
        assert rec["n"] == len(g) and rec["diverged"] == g[PREFIX + "diverged"].sum()
        for m in METRICS:
            want = (np.nan,) * 3 if g[PREFIX + "diverged"].any() else _one(g[PREFIX + m].to_numpy(float))
            np.testing.assert_array_equal([rec[f"{m}.median"], rec[f"{m}.low"], rec[f"{m}.high"]], want)
