"""The held-out check: tuned, shipped and paper gains on the tuning set and on a fresh robust set.

Each gain set runs on the study's robust set (``tuning``: the study's objective of those gains) and on the
same robust specs drawn with ``--holdout-seed`` (default: ``--seed`` + 1), a set no candidate was chosen
on. A tuned value much lower than its held-out one is overfitting to the tuning samples; the comparison
that counts is the held-out column, tuned against shipped. ``paper`` is the bundled ``NAME-paper-gains``
scenario (where one exists), run with the same overrides and robust specs.

holdout.csv, one row per gain set: ``gains`` (tuned | shipped | paper), ``scenario``, ``trial`` (the best
trial, for tuned), the values at the tuned keys, ``tuning`` and ``holdout`` (the objective on either set),
then on the held-out set ``holdout_mean``, ``holdout_cvar90``, ``holdout_max`` of the run scores,
``holdout_diverged`` (runs) and ``samples``.
"""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

from neurotrack.workflows.tune.candidates import RunBuilder
from neurotrack.workflows.tune.evaluate import Evaluator
from neurotrack.workflows.tune.objective import reduce
from neurotrack.workflows.tune.setup import TuneSetup, values_of


def holdout_table(setup: TuneSetup, evaluator: Evaluator, best: dict[str, Any] | None,
                  best_trial: int | None) -> pd.DataFrame:
    seed_h = setup.spec.holdout_seed
    sets: list[tuple[str, str, dict[str, Any], RunBuilder, RunBuilder]] = []
    held = setup.holdout_builder()
    if best is not None:
        sets.append(("tuned", setup.spec.name, best, setup.builder, held))
    sets.append(("shipped", setup.spec.name, setup.shipped_values(), setup.builder, held))
    paper = setup.paper_builder(setup.spec.seed)
    if paper is not None:
        paper_held = setup.paper_builder(seed_h)
        assert paper_held is not None
        sets.append(("paper", paper.base.name, values_of(paper.base, setup.params), paper, paper_held))
    jobs = [(builder, [(k, values, i) for i in range(builder.samples)])
            for k, (_, _, values, tuning, heldout) in enumerate(sets) for builder in (tuning, heldout)]
    results = evaluator.run_sets(jobs)  # every gain set on both robust sets: one stage per compiled structure
    rows = []
    for k, (label, scenario, values, _, _) in enumerate(sets):
        scores = {which: [setup.objective.score(r) for r in results[2 * k + j]]
                  for j, which in enumerate(("tuning", "holdout"))}
        h = scores["holdout"]
        rows.append({"gains": label, "scenario": scenario,
                     "trial": best_trial if label == "tuned" and best_trial is not None else math.nan,
                     **{p.column: values[p.column] for p in setup.params},
                     "tuning": setup.objective.reduce(scores["tuning"]), "holdout": setup.objective.reduce(h),
                     "holdout_mean": reduce(h, "mean"), "holdout_cvar90": reduce(h, "cvar90"),
                     "holdout_max": reduce(h, "max"), "holdout_diverged": sum(math.isinf(x) for x in h),
                     "samples": len(h)})
    df = pd.DataFrame(rows)
    df["trial"] = df["trial"].astype("Int64")  # an integer, empty for shipped and paper
    return df
