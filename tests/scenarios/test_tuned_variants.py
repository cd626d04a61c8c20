"""The ``-tuned`` variants were tuned with a price on effort (issue 25, point 8): each base scenario's ``[tune]``
table prices its effort (``effort``, ``effort_weight``), each variant carries that table and its ``[notes] tuned``
names the price it was tuned with (``scripts/tune_all.py --write-variants`` writes them), docs/tuning.md's table
shows the error, peak input and RMS effort its notes give, and the variants whose price is on the peak stay near
the shipped gains' peak (the unpriced tuning's pendulum asked for 346 N m in its first second against the shipped
39 N m)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from neurotrack.results.runner import run_batch
from neurotrack.scenarios import list_scenarios, load_scenario
from neurotrack.scenarios.loader import find_scenario

TUNED = sorted(name for name, _ in list_scenarios() if name.endswith("-tuned"))
DEFAULTS = ("wmr-mlp-computed-torque", "wmr-torque-rbf", "mecanum-tlnac", "mecanum-tlnac-wheels", "wmr-dnn-indirect",
            "pendulum-rnn-pi")


def test_the_six_default_scenarios_have_a_tuned_variant():
    want = sorted(f"{n}-tuned" for n in DEFAULTS)
    assert want == TUNED


@pytest.mark.parametrize("name", TUNED)
def test_each_variant_names_the_effort_price_of_its_base(name):
    table = find_scenario(name.removesuffix("-tuned"))["tune"]
    assert table["effort"] in ("rms", "peak") and table["effort_weight"] > 0
    doc = find_scenario(name)
    assert doc["tune"] == table  # the variant is its base's file with other gains
    note = doc["notes"]["tuned"]
    assert f"with a price on effort: effort_weight = {table['effort_weight']:g} on the " in note, note
    assert f"(effort = {table['effort']}; issue 25)" in note, note


def _peak(result) -> float:
    return max(v["max_abs"] for v in result.metrics()["effort"].values())


@pytest.mark.slow
def test_the_peak_priced_variants_keep_near_the_shipped_peak():
    """The whole run of each variant whose price is on the peak and of its base (the RBF's shipped peak comes after
    the first seconds: a shorter run misjudges it). Measured by scripts/tune_all.py, tuned ÷ shipped peak: 1.23
    (wmr-mlp-computed-torque, 1.22 against 0.99 N m), 0.99 (wmr-torque-rbf), 1.01 (wmr-dnn-indirect: its 1.2 kN m
    is the start's W_g(0), not the gains'), 0.92 (pendulum-rnn-pi, 35 against 39 N m); tuned without the price they
    were 6.4, 0.98, 1.45 and 9.0."""
    names = [n for n in TUNED if find_scenario(n)["tune"]["effort"] == "peak"]
    assert len(names) == 4
    pairs = [run_batch([load_scenario(n), load_scenario(n.removesuffix("-tuned"))]) for n in names]
    tuned, shipped = (np.array([_peak(p[i]) for p in pairs]) for i in (0, 1))
    ratio = dict(zip(names, np.round(tuned / shipped, 3), strict=True))
    assert np.all(tuned <= 1.3 * shipped), ratio
    assert ratio["pendulum-rnn-pi-tuned"] < 1.0, ratio  # the unpriced tuning's 9× is what issue 25 reported


def _tune_all_table() -> dict[str, dict[str, str]]:
    """docs/tuning.md's table between the tune-all markers (scripts/tune_all.py writes it): {scenario: {column:
    cell}}."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "tuning.md").read_text()
    body = text.split("<!-- tune-all:begin -->", 1)[1].split("<!-- tune-all:end -->", 1)[0]
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in body.splitlines()
            if line.startswith("| ")]
    head = rows[0]
    return {r[0]: dict(zip(head, r, strict=True)) for r in rows[1:]}


@pytest.mark.parametrize("name", DEFAULTS)
def test_the_tuning_table_shows_error_peak_and_rms_effort_as_the_variant_notes_do(name):
    """Both come from one run of scripts/tune_all.py: a rerun that rewrites the one and not the other fails here."""
    row = _tune_all_table()[name]
    note = find_scenario(f"{name}-tuned")["notes"]["tuned"]
    for column, said in (("error", "error"), ("peak input", "largest input"),
                         ("RMS effort", "RMS effort (sqrt Σ input RMS²)")):
        shipped, _, rest = row[column].partition(" / ")
        tuned, _, unit = rest.partition(" ")
        assert unit in ("m", "rad", "N m", "V"), row[column]  # absolute values, with units
        assert f"{said} {tuned} against {shipped} {unit}" in note, (column, row[column], note)
