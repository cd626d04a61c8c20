"""``neurotrack tune NAME`` alone works for every bundled scenario with a [tune] table (short runs, two trials)."""

from __future__ import annotations

import sys

import pandas as pd
import pytest

from neurotrack.cli import main

TUNED = ["wmr-mlp-computed-torque", "wmr-torque-rbf", "mecanum-tlnac", "mecanum-tlnac-wheels", "wmr-dnn-indirect",
         "pendulum-rnn-pi"]


@pytest.mark.slow
@pytest.mark.parametrize("name", TUNED)
def test_tune_with_the_scenarios_own_table(name, tmp_path, monkeypatch, capsys):
    out = tmp_path / name
    monkeypatch.setattr(sys, "argv", ["neurotrack", "tune", name, "--set", "sim.t_final=1.0", "--trials", "2",
                                      "--robust-samples", "2", "--no-plots", "--out", str(out)])
    with pytest.raises(SystemExit) as exit_:
        main()
    assert exit_.value.code == 0, capsys.readouterr().err
    trials = pd.read_parquet(out / "trials.parquet")
    assert len(trials) == 2 and trials.loc[0, "source"] == "shipped"
    assert (out / "best.toml").exists() and len(pd.read_csv(out / "holdout.csv")) in (2, 3)
