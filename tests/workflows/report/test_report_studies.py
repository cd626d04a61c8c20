"""Reports of studies that keep no time series: a tune (its files as ``workflows.tune`` writes them) and an
ablation (a real, tiny one: slow)."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

from neurotrack.workflows.animate.source import detect_kind
from neurotrack.workflows.report import write_report
from neurotrack.workflows.report.html import fmt

VALUES = [2.66, 2.65, np.inf, 2.38, 1.99, 2.92]


def _tune_dir(d):
    d.mkdir()
    n = len(VALUES)
    trials = pd.DataFrame({"trial": range(n), "state": ["COMPLETE"] * n, "value": VALUES,
                           "source": ["shipped"] + [""] * (n - 1), "pruned": [""] * n, "error": [""] * n,
                           "runs": [2] * n, "diverged": [0, 0, 2, 0, 0, 0],
                           "controller.gains.K4": np.linspace(1, 6, n), "x.rms": np.ones(n), "x.iae": np.ones(n),
                           "x.rms_steady": np.ones(n), "position.rms_steady": VALUES,
                           "run.diverged": [False, False, True, False, False, False], "run.t_diverged": [np.nan] * n})
    trials.to_parquet(d / "trials.parquet", index=False)
    (d / "best.toml").write_text("# trial 4\n[controller.gains]\nK4 = 5.06\n")
    pd.DataFrame({"gains": ["tuned", "shipped"], "tuning": [1.99, 2.66], "holdout": [1.90, 2.61]}).to_csv(
        d / "holdout.csv", index=False)
    (d / "tune.json").write_text(json.dumps({
        "scenario": "wmr-mlp-computed-torque", "objective": "mean of position.rms_steady", "robust_samples": 2,
        "spec": {"scenario": "wmr-mlp-computed-torque", "params": ["controller.gains.K4=loguniform(0.1,100)"],
                 "method": "optuna", "format": "neurotrack-tune/1"},
        "trials": {"target": n, "finished": n}, "best": {"trial": 4, "value": 1.99, "params": {}}}))
    return d


def test_a_tune_report_shows_the_history_the_best_values_and_every_trial(tmp_path):
    d = _tune_dir(tmp_path / "tune")
    assert detect_kind(d) == "tune"
    html = write_report(d).read_text()
    assert 'id="tune-history"' in html and '"name":"best so far"' in html and '"name":"diverged (+inf)"' in html
    assert "K4 = 5.06" in html and "--set-file" in html                # best.toml, and how to use it
    assert "trial 4: 1.99" in html and "controller.gains.K4=loguniform(0.1,100)" in html
    trials = re.search(r'id="trials".*?</section>', html, re.S).group(0)
    assert trials.count('class="flag"') == 2   # the diverged trial marked, in the headline and the full table
    assert f">{fmt(1.99)}<" in re.search(r'id="holdout".*?</section>', html, re.S).group(0)


@pytest.mark.slow
def test_an_ablation_report_shows_the_contribution_and_every_cell(tmp_path):
    from neurotrack.workflows.ablate import ablate, parse_levels

    study = ablate("wmr-mlp-computed-torque", parse_levels("nominal"), ["sim.t_final=1"])
    study.save(tmp_path / "abl", plots=False)
    d = tmp_path / "abl"
    assert detect_kind(d) == "ablate"
    html = write_report(d).read_text()
    info = json.loads((d / "ablation.json").read_text())
    assert f">{fmt(float(info['contribution']['nominal']))}<" in html
    assert 'id="abl-ablation"' in html and '"name":"learning-off"' in html
    assert all(f"<td>{a}</td>" in html for a in info["ablations"])
