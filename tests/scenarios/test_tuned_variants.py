"""The ``-tuned`` variants were tuned with a price on effort (issue 25, point 8): each base scenario's ``[tune]``
table prices its effort (``effort``, ``effort_weight``), each variant carries that table and its ``[notes] tuned``
names the price it was tuned with (``scripts/tune_all.py --write-variants`` writes them), and the variants whose
price is on the peak do not buy their tracking with a larger peak than the shipped gains' (the unpriced tuning's
pendulum asked for 346 N m in its first second against the shipped 39 N m)."""

from __future__ import annotations

import numpy as np
import pytest

from neurotrack.results.runner import run_batch
from neurotrack.scenarios import list_scenarios, load_scenario
from neurotrack.scenarios.loader import find_scenario

TUNED = sorted(name for name, _ in list_scenarios() if name.endswith("-tuned"))


def test_the_six_default_scenarios_have_a_tuned_variant():
    assert TUNED == sorted(f"{n}-tuned" for n in ("wmr-mlp-computed-torque", "wmr-torque-rbf", "mecanum-tlnac",
                                                  "mecanum-tlnac-wheels", "wmr-dnn-indirect", "pendulum-rnn-pi"))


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


def test_the_peak_priced_variants_keep_the_shipped_peak():
    """The first 2 s (where every peak lies: the start's transient) of each variant whose price is on the peak and
    of its base: the tuned peak is within 5 % of the shipped one (the pendulum's and the MLP's are lower)."""
    names = [n for n in TUNED if find_scenario(n)["tune"]["effort"] == "peak"]
    assert len(names) == 4
    runs = run_batch([load_scenario(n, ["sim.t_final=2.0"]) for n in names]
                     + [load_scenario(n.removesuffix("-tuned"), ["sim.t_final=2.0"]) for n in names])
    tuned, shipped = np.array([_peak(r) for r in runs[:len(names)]]), np.array([_peak(r) for r in runs[len(names):]])
    assert np.all(tuned <= 1.05 * shipped), dict(zip(names, tuned / shipped, strict=True))
