"""The drift of the error and the growth of the weight norms (``league.drift``, ``league.weight_growth``), and the
``long`` condition they are read on: 600 s on the pair's own reference, out of the default set."""

from __future__ import annotations

import math

import numpy as np
import pytest

from neurotrack.workflows.league import LeagueSpec
from neurotrack.workflows.league.catalog import LONG, shipped
from neurotrack.workflows.league.metrics import drift_columns
from neurotrack.workflows.league.plan import plan
from neurotrack.workflows.league.spec import resolve


class _Run:
    def __init__(self, signals, diverged=False):
        self.signals = signals
        self.diverged = diverged


T = np.linspace(0.0, 600.0, 6001)


def test_a_steady_error_does_not_drift_and_a_growing_one_does():
    steady = drift_columns(_Run({"t": T, "e_q1": np.sin(T), "e_q2": np.cos(T)}), ("q1", "q2"), ())
    assert steady["league.drift"] == pytest.approx(1.0, rel=0.02)
    assert math.isnan(steady["league.weight_growth"])   # a law that records no weight norm
    growing = drift_columns(_Run({"t": T, "e_q1": (1 + T / 60) * np.sin(T), "e_q2": 0 * T}), ("q1", "q2"), ())
    assert growing["league.drift"] > 3.0
    assert math.isnan(drift_columns(_Run({"t": T, "e_q1": T}, diverged=True), ("q1",), ())["league.drift"])


def test_the_weight_growth_reads_the_norms_of_the_learned_quantities():
    sig = {"t": T, "e_x": 0 * T + 1, "norm_W": 1 + T / 100, "norm_Wg": 0 * T + 2, "norm_r": 100 + T}
    out = drift_columns(_Run(sig), ("x",), ("W", "wg"))
    assert out["league.weight_growth"] == pytest.approx(np.mean(sig["norm_W"][T >= 540]) /
                                                        np.mean(sig["norm_W"][(T >= 60) & (T < 120)]))
    assert drift_columns(_Run(sig), ("x",), ("wg",))["league.weight_growth"] == pytest.approx(1.0)  # case-blind
    assert math.isnan(drift_columns(_Run(sig), ("x",), ())["league.weight_growth"])  # norm_r is no weight


def test_long_runs_600_s_on_the_pairs_own_reference_and_is_not_in_the_default_league():
    cat = shipped()
    long = cat.conditions[LONG]
    assert not long.default and long.references == ("paper",) and dict(long.sets)["sim.t_final"] == 600.0
    assert LONG not in [c.name for c in resolve(LeagueSpec())[1]]
    groups = plan(LeagueSpec(plants=("two-link-arm",), controllers=("pid",), conditions=("nominal", LONG),
                             references=("paper", "circle"), seeds=1, gains="shipped"))[0]
    cells = {(labels["reference"], labels["condition"]) for labels, _ in groups[0].cells}
    assert cells == {("paper", "nominal"), ("circle", "nominal"), ("paper", LONG)}
    scs = dict(zip([(lb["reference"], lb["condition"]) for lb, _ in groups[0].cells], groups[0].scenarios(),
                   strict=True))
    assert scs["paper", LONG].loop.sim.t_final == 600.0 and scs["paper", "nominal"].loop.sim.t_final < 600.0
