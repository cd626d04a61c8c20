"""Tuned alike: the generated search space, the objective's price on effort, a pair's study, and a league that
tunes, runs both gains, sets them side by side and resumes its studies (its bad input: test_run.py)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest

from neurotrack.workflows.league import LeagueSpec, run_league
from neurotrack.workflows.league.catalog import shipped
from neurotrack.workflows.league.cells import cell_overrides, cell_rng, placed
from neurotrack.workflows.league.entrants import entrants
from neurotrack.workflows.league.outputs import fmt_interval, markdown, tuned_against_shipped
from neurotrack.workflows.league.plan import plan, with_tuned
from neurotrack.workflows.league.space import overrides, search_space
from neurotrack.workflows.league.stats import cell_table, headline
from neurotrack.workflows.league.tuned import from_toml, shipped_tuned, to_toml
from neurotrack.workflows.league.tuning import (
    TRAINING_CONDITIONS,
    Tuned,
    TuneJob,
    doc_key,
    score,
    training_cells,
    tune_pair,
)


def _base(plant: str, law: str):
    e = entrants([plant], [law])[0]
    return e, placed(e, shipped().references["paper"])[1]


def test_the_space_is_every_positive_gain_the_law_reads_a_decade_either_side():
    _, arm = _base("two-link-arm", "pid")
    keys = [g.key for g in search_space(arm)]
    assert "controller.gains.Lambda" in keys and "controller.gains.Kp" in keys
    assert not {"controller.gains.K1", "controller.gains.K2", "controller.gains.K3"} & set(keys)  # Kanayama's: unused
    _, wmr = _base("diffdrive:wmr-mlp-computed-torque", "pid")
    wkeys = [g.key for g in search_space(wmr)]
    assert "controller.gains.K1" in wkeys and "controller.gains.Lambda" not in wkeys
    gains = arm.table["controller"]["gains"]
    assert all(np.all(np.asarray(gains[k.rpartition(".")[2]]) >= 0) for k in keys)
    assert not any(np.all(np.asarray(v) == 0) and f"controller.gains.{n}" in keys for n, v in gains.items())
    space = search_space(arm)
    at = dict(overrides(space, {}))
    for g in space:   # z = 0 is the shipped gains; z = ±1 a decade either side
        np.testing.assert_allclose(at[g.key], gains[g.key.rpartition(".")[2]])
        np.testing.assert_allclose(g.value(1.0), np.asarray(g.shipped) * 10)
        np.testing.assert_allclose(g.value(-1.0), np.asarray(g.shipped) / 10)


class _Run:
    def __init__(self, u, diverged=False, error=0.01):
        t = np.linspace(0.0, 10.0, 101)
        self.signals = {"t": t, "u1": np.asarray(u, float), "e_q1": np.full_like(t, error)}
        self.inputs = ("u1",)
        self.diverged = diverged

    def metrics(self):
        from neurotrack.metrics import effort_metrics, tracking_metrics

        return {"tracking": {"q1": tracking_metrics(self.signals["t"], self.signals["e_q1"], 5.0)},
                "effort": {"u1": effort_metrics(self.signals["t"], self.signals["u1"], None)},
                "diverged": self.diverged, "t_diverged": None}


def test_the_objective_prices_effort_at_the_limit_and_a_diverged_run_is_infinite():
    limit = np.array([1.0])
    calm = score(_Run(np.full(101, 0.5)), ("q1",), limit)
    pinned = score(_Run(np.full(101, 1.0)), ("q1",), limit)   # at its limit the whole run
    half = score(_Run(np.r_[np.full(50, 0.5), np.full(51, 1.0)]), ("q1",), limit)
    assert calm == pytest.approx(0.01)
    assert pinned == pytest.approx(0.01 * 5.0) and calm < half < pinned
    assert score(_Run(np.full(101, 0.5), diverged=True), ("q1",), limit) == math.inf


@pytest.fixture(scope="module")
def study():
    e = entrants(["two-link-arm"], ["pid"])[0]
    return e, tune_pair(TuneJob(e, shipped(), budget=5, seeds=1, seed=0))


def test_a_study_starts_at_the_shipped_gains_and_ends_no_worse_on_its_training_set(study):
    e, t = study
    assert t.trials == 5 and t.budget == 5 and t.doc_key == doc_key(e.doc)
    assert math.isfinite(t.training_shipped) and t.training_tuned <= t.training_shipped
    _, base = _base("two-link-arm", "pid")
    space = {g.key: g for g in search_space(base)}
    assert set(t.gains) == set(space) == set(t.space)
    for k, v in t.gains.items():   # within a decade of the shipped value
        ratio = np.asarray(v, float) / np.asarray(space[k].shipped, float)
        assert np.all((ratio >= 0.1 - 1e-12) & (ratio <= 10 + 1e-9)), k
    # the same job gives the same study (seeded), and its key changes with what it depends on
    job = TuneJob(e, shipped(), budget=5, seeds=1, seed=0)
    assert job.key == t.key and TuneJob(e, shipped(), budget=6, seeds=1, seed=0).key != t.key
    cat = shipped()
    reworded = dataclasses.replace(cat, conditions={**cat.conditions, "nominal": dataclasses.replace(
        cat.conditions["nominal"], about="reworded", references=("paper",))})
    assert TuneJob(e, reworded, budget=5, seeds=1, seed=0).key == t.key   # prose and scope: not what it trains on
    heavier = dataclasses.replace(cat, conditions={**cat.conditions, "nominal": dataclasses.replace(
        cat.conditions["nominal"], sets=(("sim.noise_std", 0.01),))})
    assert TuneJob(e, heavier, budget=5, seeds=1, seed=0).key != t.key     # what the training runs read: it is
    # the training draws are a stream of their own: not the league's cells of the same seeds
    cat = shipped()
    _, train, base, peaks = training_cells(job)
    league = [cell_overrides(e, base, cat.conditions[c], cat.seeded, peaks, cell_rng(0, e, "paper", c, 0))[0]
              for c in TRAINING_CONDITIONS]
    assert train[0] != league[0] and train[job.seeds] != league[1]


def test_a_tuned_gains_file_round_trips(study):
    _, t = study
    meta = {"command": "neurotrack league --tune --budget 5 --out DIR", "commit": "abc"}
    back_meta, back = from_toml(to_toml({t.pair: t}, meta), "test")
    assert back_meta == meta and back[t.pair].to_dict() == t.to_dict()


def test_stale_or_missing_tuned_gains_leave_the_shipped_ones_alone(study):
    e, t = study
    spec = LeagueSpec(plants=("two-link-arm",), controllers=("pid",), conditions=("nominal",), references=("paper",),
                      seeds=1)
    groups = plan(spec)[0]
    both, why = with_tuned(groups, {t.pair: t}, "both")
    assert [g.entrant.gains for g in both] == ["shipped", "tuned"] and why == {}
    assert both[1].key != both[0].key and both[1].name.endswith("--tuned")
    tuned_doc = both[1].docs["paper"]["controller"]["gains"]
    assert all(tuned_doc[k.rpartition(".")[2]] == v for k, v in t.gains.items())
    stale = Tuned(**{**t.to_dict(), "doc_key": "0" * 64})
    kept, why = with_tuned(groups, {t.pair: stale}, "both")
    assert [g.entrant.gains for g in kept] == ["shipped"] and "stale" in why[t.pair]
    assert [g.entrant.gains for g in with_tuned(groups, {}, "tuned")[0]] == ["shipped"]


@pytest.fixture(scope="module")
def league(tmp_path_factory):
    out = tmp_path_factory.mktemp("tuned-league")
    spec = LeagueSpec(plants=("two-link-arm",), controllers=("pid", "computed-torque"),
                      conditions=("nominal", "wrong-model", "payload"), references=("paper",), seeds=2, tune=True,
                      budget=3)
    return out, spec, run_league(spec, out, plots=False, workers=1)


@pytest.mark.slow
def test_a_tuning_league_runs_both_gains_and_sets_them_side_by_side(league):
    out, _, outcome = league
    rows = pd.read_parquet(out / "league.parquet")
    assert set(rows["gains"]) == {"shipped", "tuned"}
    assert len(rows) == 2 * 2 * 3 * 2   # laws × gains × conditions × seeds
    _, tuned = from_toml((out / "tuned.toml").read_text(), "tuned.toml")
    assert set(tuned) == {"pid@two-link-arm", "computed-torque@two-link-arm"}
    summary = json.loads((out / "league.json").read_text())
    assert summary["tuning_meta"]["command"].startswith("neurotrack league") and summary["tuning_meta"]["commit"]
    cells = cell_table(rows)
    page = (out / "league.md").read_text()
    assert markdown(cells, summary) == page
    assert "\n".join(tuned_against_shipped(cells, summary)) in page
    for _, rec in headline(cells).iterrows():   # the ranked tables show each pair at its tuned gains
        assert rec["gains"] == "tuned" and fmt_interval(rec) in page
    # the tuned rows ran the tuned gains: the same cells, other numbers
    t = rows[rows["gains"] == "tuned"].sort_values(["controller", "condition", "seed"])
    s = rows[rows["gains"] == "shipped"].sort_values(["controller", "condition", "seed"])
    assert not np.allclose(t["league.error_rms_steady"].to_numpy(), s["league.error_rms_steady"].to_numpy())


@pytest.mark.slow
def test_a_rerun_resumes_the_studies_and_the_groups(league, monkeypatch):
    out, spec, first = league

    def no_study(job):
        raise AssertionError(f"{job.entrant.name} was tuned again")

    monkeypatch.setattr("neurotrack.workflows.league.run.tune_pair", no_study)
    again = run_league(spec, out, plots=False, workers=1)
    assert again.summary["groups_computed"] == 0
    assert again.summary["tuning"] == first.summary["tuning"]


def test_the_shipped_tuned_gains_cover_every_pair_and_are_current():
    """The tuned gains that ship were tuned on the pairs as they are now (else: rerun the command in its meta)."""
    meta, tuned = shipped_tuned()
    assert meta["command"].startswith("neurotrack league") and "--tune" in meta["command"] and meta["commit"]
    from neurotrack.registry import kinds, lookup

    # the bundled laws (a test may have registered a law of its own in this process)
    bundled = [k for k in kinds("controller") if lookup("controller", k).__module__.startswith("neurotrack.")]
    current = {e.name: doc_key(e.doc) for e in entrants(controllers=bundled)}
    assert set(tuned) == set(current), "a pair without tuned gains: rerun " + meta["command"]
    stale = sorted(k for k, t in tuned.items() if t.doc_key != current[k])
    assert not stale, f"tuned on another document of the pair: {stale}; rerun {meta['command']}"
    for name, t in tuned.items():
        assert t.trials == t.budget == meta["budget"], name   # the same budget for every pair
        assert not t.gains or t.training_tuned <= t.training_shipped, name
