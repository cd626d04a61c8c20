"""Tuned alike: every pair gets the same budget of Optuna trials on the same training set and objective.

*Training set*: the pair's own (paper's) reference under the conditions ``nominal`` and ``wrong-model``, each
with ``seeds`` seeds drawn from ``rng([TRAINING_SEED, cell, s])``: a stream no league seed below 2**31 − 1 draws
from, so the league judges the tuned gains on fresh draws (the training *conditions* among them) and on every
other reference and condition, none of which the study saw.

*Objective* (lower is better), per run and then the mean over the training runs:

    J = league.error_rms_steady · (1 + EFFORT_PRICE · Σ_u share of the run with |u| ≥ L_u)

the steady tracking RMS (position in m on the wheeled robots, joint angles in rad on the arms: ``league.metrics``)
with a price on effort at or above each input's limit L_u: the plant's own where it declares one (its inputs are
clipped there, so the share is the time saturated), else (none, or an infinite one) ``SOFT_LIMIT`` × the input's
nominal peak on the reference (``peaks``: what the truth-reading law needs to follow it). A run that diverges
makes J = +inf.

*Search*: Optuna's TPE (``constant_liar``: a batch of ``BATCH`` candidates asked at once spreads out, and runs as
one vmapped batch), seeded by the league's seed, over the space of ``league.space`` (every gain ×10**z, z in
[−1, 1]); trial 0 is the shipped gains (z = 0), so the tuned gains are never worse than the shipped ones on the
training set. ``budget`` trials in all, the same for every pair.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from neurotrack.results.result_set import result_row
from neurotrack.results.runner import run_by_structure
from neurotrack.workflows.league.catalog import PAPER, Catalog
from neurotrack.workflows.league.cells import Peaks, cell_overrides, cell_rng, cell_scenario, placed
from neurotrack.workflows.league.entrants import Entrant
from neurotrack.workflows.league.metrics import HEADLINE, league_columns
from neurotrack.workflows.league.peaks import nominal_peaks
from neurotrack.workflows.league.space import DECADES, Gain, overrides, search_space

TRAINING_CONDITIONS = ("nominal", "wrong-model")
TRAINING_SEED = 2**31 - 1
EFFORT_PRICE = 4.0
SOFT_LIMIT = 2.0
BATCH = 8
VERSION = "league-tuning/1"  # bump when a study is run differently
OBJECTIVE = (f"mean over the training runs of league.error_rms_steady × (1 + {EFFORT_PRICE:g} × Σ inputs' share at or "
             f"above their limit; {SOFT_LIMIT:g}× the nominal peak where the plant declares none)")


@dataclass(frozen=True)
class TuneJob:
    """One pair's study, as plain data (a worker process runs it)."""

    entrant: Entrant
    catalog: Catalog
    budget: int
    seeds: int
    seed: int

    @property
    def key(self) -> str:
        """What the study's result depends on: the pair's document, the training set, budget, seeds and seed."""
        cat = self.catalog  # of each training condition what the runs read: its changes and sets, not its prose
        training = [[[asdict(ch) for ch in c.changes], list(c.sets)]
                    for c in [*(cat.conditions[n] for n in TRAINING_CONDITIONS), cat.seeded]]
        blob = [VERSION, doc_key(self.entrant.doc), training, self.budget, self.seeds, self.seed]
        return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()


@dataclass
class Tuned:
    """A pair's tuned gains and what the study saw."""

    pair: str
    gains: dict[str, Any]             # dotted key -> tuned value (the shipped shape)
    doc_key: str                      # the shipped document it was tuned from
    training_shipped: float           # J of the shipped gains (trial 0)
    training_tuned: float             # J of the best trial
    trials: int
    diverged_trials: int
    budget: int
    seeds: int
    key: str = ""
    time_s: float = 0.0
    space: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def doc_key(doc: dict[str, Any]) -> str:
    """The SHA-256 of a pair's shipped document (tuned gains apply only to the document they were tuned on)."""
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def training_cells(job: TuneJob) -> tuple[dict[str, Any], list[list[tuple[str, Any]]], Any, Peaks]:
    """The pair's document on its own reference, the training cells' overrides, its base scenario and peaks."""
    e, cat = job.entrant, job.catalog
    got = placed(e, cat.references[PAPER])
    assert not isinstance(got, str)  # the paper's reference is the pair's own scenario: it always fits
    doc, base = got
    peaks = nominal_peaks(e, [doc])[0]
    cells = []
    for name in TRAINING_CONDITIONS:
        for s in range(job.seeds):
            rng = cell_rng(TRAINING_SEED, e, PAPER, name, s)
            cells.append(cell_overrides(e, base, cat.conditions[name], cat.seeded, peaks, rng)[0])
    return doc, cells, base, peaks


def limits(base: Any, peaks: Peaks) -> np.ndarray:
    """L_u per input: the plant's own limit, else ``SOFT_LIMIT`` × the nominal peak (this module's docstring)."""
    plant = base.loop.plant
    own = {u: max(abs(lo), abs(hi)) for u, (lo, hi) in plant.input_limits().items()}
    return np.array([own[u] if math.isfinite(own.get(u, math.inf)) else SOFT_LIMIT * p
                     for u, p in zip(plant.input_names, peaks.input, strict=True)])


def score(result: Any, coordinates: tuple[str, ...], limit: np.ndarray) -> float:
    """One training run's J (+inf when it diverged or is not finite)."""
    row = result_row("", result)
    error = league_columns(row, coordinates, tuple(result.inputs))[HEADLINE]
    if row["run.diverged"] or not math.isfinite(error):
        return math.inf
    over = sum(float(np.mean(np.abs(result.signals[u]) >= 0.999 * lim)) if lim > 0 else 0.0
               for u, lim in zip(result.inputs, limit, strict=True))
    value = error * (1.0 + EFFORT_PRICE * over)
    return value if math.isfinite(value) else math.inf


def evaluate(doc: dict[str, Any], cells: list[list[tuple[str, Any]]], space: list[Gain],
             candidates: list[dict[str, float]], coordinates: tuple[str, ...], limit: np.ndarray,
             where: str) -> list[float]:
    """The objective of each candidate (log10-factors by key) over the training cells, all runs as batches by
    compiled structure (one, as a rule: gains are traced values)."""
    scs = [cell_scenario(doc, [*pairs, *overrides(space, z)], where) for z in candidates for pairs in cells]
    scores = np.array([score(r, coordinates, limit) for r in run_by_structure(scs)])
    per = scores.reshape(len(candidates), len(cells))
    return [float(np.mean(p)) if np.all(np.isfinite(p)) else math.inf for p in per]


def tune_pair(job: TuneJob) -> Tuned:
    """The pair's study (this module's docstring): its best gains and the training objective before and after."""
    import optuna
    from optuna.distributions import FloatDistribution

    t0 = time.perf_counter()
    e = job.entrant
    doc, cells, base, peaks = training_cells(job)
    space = search_space(base)
    coordinates = tuple(base.loop.plant.coordinate_names)
    limit = limits(base, peaks)
    where = f"{e.name} (tuning)"
    shipped_j = evaluate(doc, cells, space, [{}], coordinates, limit, where)[0]
    if not space:
        return Tuned(e.name, {}, doc_key(e.doc), shipped_j, shipped_j, 1, int(math.isinf(shipped_j)), job.budget,
                     job.seeds, job.key, time.perf_counter() - t0, [])
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=job.seed, constant_liar=True)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    dist = {g.key: FloatDistribution(-DECADES, DECADES) for g in space}
    study.add_trial(optuna.trial.create_trial(params={g.key: 0.0 for g in space}, distributions=dist,
                                              value=shipped_j))
    diverged = int(math.isinf(shipped_j))
    while len(study.trials) < job.budget:
        trials = [study.ask(dist) for _ in range(min(BATCH, job.budget - len(study.trials)))]
        values = evaluate(doc, cells, space, [t.params for t in trials], coordinates, limit, where)
        for t, v in zip(trials, values, strict=True):
            study.tell(t, v)
            diverged += int(math.isinf(v))
    best = study.best_trial
    gains = dict(overrides(space, best.params)) if math.isfinite(best.value) else {}
    return Tuned(e.name, gains, doc_key(e.doc), shipped_j, float(best.value), len(study.trials), diverged,
                 job.budget, job.seeds, job.key, time.perf_counter() - t0, [g.key for g in space])
