"""A run's loop spliced from a candidate and a robust sample equals the loop the loader builds from both, for
every bundled scenario's [tune] table (nothing is compiled here)."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from neurotrack.workflows.tune import TuneSetup, TuneSpec
from neurotrack.workflows.tune.candidates import leaf_path, with_leaf

TUNED = ["wmr-mlp-computed-torque", "wmr-torque-rbf", "mecanum-tlnac", "mecanum-tlnac-wheels", "wmr-dnn-indirect",
         "pendulum-rnn-pi"]


def candidate(setup: TuneSetup, rng: np.random.Generator) -> dict:
    values = {}
    for p in setup.params:
        lo, hi = p.args
        values[p.column] = float(np.exp(rng.uniform(np.log(lo), np.log(hi)))) if p.log else float(rng.uniform(lo, hi))
    return values


@pytest.mark.parametrize("name", TUNED)
def test_spliced_runs_equal_loaded_runs(name):
    setup = TuneSetup.create(TuneSpec.create(name, ["sim.t_final=1.0"], robust_samples=3))
    b = setup.builder
    values = candidate(setup, np.random.default_rng(7))
    cand = b.candidate(values)
    runs = b.runs(cand, [0, 2])
    for i, run in zip([0, 2], runs, strict=True):
        loaded = b.plan.build([*b.pairs(values), *b.plan.pairs(i)])
        got, want = jax.tree_util.tree_flatten(run.loop), jax.tree_util.tree_flatten(loaded.loop)
        assert got[1] == want[1]
        for a, w in zip(got[0], want[0], strict=True):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(w))
        assert run.table == loaded.table  # the resolved tables too (what a result's scenario.toml shows)


@pytest.mark.parametrize("name", TUNED)
def test_a_candidate_changes_exactly_its_parameters_leaves(name):
    """What the gradient method relies on: each tuned key is one leaf, and no other leaf depends on it."""
    setup = TuneSetup.create(TuneSpec.create(name, ["sim.t_final=1.0"], robust_samples=2))
    b = setup.builder
    cand = b.candidate(candidate(setup, np.random.default_rng(3)))
    marked = b.base.loop
    marker = object()
    for p in setup.params:
        marked = with_leaf(marked, leaf_path(marked, p.key), marker)
    expected = [j for j, leaf in enumerate(jax.tree_util.tree_leaves(marked)) if leaf is marker]
    assert b.changed_leaves(cand) == expected and len(expected) == len(setup.params)
