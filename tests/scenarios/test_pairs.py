"""Laws meet plants by capability: the pair matrix, every valid pair runs, every invalid one is refused in a line."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from neurotrack.cli import app
from neurotrack.description import table_get
from neurotrack.results.runner import run_batch
from neurotrack.scenarios.loader import load_scenario
from neurotrack.scenarios.pairs import pair_table
from neurotrack.services.validate import signature

PAIRS = pair_table()
VALID = [p for p in PAIRS if p.ok and p.scenario is not None]


def test_the_matrix_spans_the_plants_and_the_laws() -> None:
    ok = [p for p in PAIRS if p.ok]
    assert len(ok) >= 20 and len({p.plant for p in ok}) >= 6
    # a law written against a capability runs beyond its paper's plant
    for law in ("mlp-computed-torque", "tlnac", "rnn-pi"):
        assert len({p.plant for p in ok if p.controller == law}) >= 3, law


# (the tests that compare the command with the table make the table afresh: other tests register kinds of
# their own in the same registry while the suite runs, and the command lists every registered kind)
def test_json_is_the_table() -> None:
    out = CliRunner().invoke(app, ["list", "--pairs", "--json"])
    assert out.exit_code == 0
    rows = json.loads(out.output)
    assert {tuple(sorted(r)) for r in rows} == {("controller", "ok", "oracle", "plant", "reason", "scenario")}
    assert [(r["plant"], r["controller"], r["ok"]) for r in rows] == [(p.plant, p.controller, p.ok)
                                                                      for p in pair_table()]


def test_the_matrix_prints_a_mark_per_pair_and_a_line_per_refusal() -> None:
    out = CliRunner().invoke(app, ["list", "--pairs"])
    assert out.exit_code == 0
    pairs = pair_table()
    refused = [p for p in pairs if not p.ok]
    assert out.output.count("✓") == len(pairs) - len(refused)
    assert "computed-torque-oracle* " in out.output and "* an oracle: handed the true plant" in out.output
    for i, p in enumerate(refused, 1):
        assert f"{i:3d}. {p.controller} on {p.plant}: {p.reason}" in out.output


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "neurotrack.cli", *args], capture_output=True, text=True,
                          timeout=300)


def test_json_alone_is_refused() -> None:
    out = cli("list", "--json")
    assert out.returncode == 2 and out.stderr.strip() == "error: --json: only with --pairs"


@pytest.mark.parametrize("pair", [p for p in PAIRS if not p.ok], ids=lambda p: f"{p.controller}@{p.plant}")
def test_an_invalid_pair_is_refused_in_one_line_naming_what_is_missing(pair) -> None:
    assert "\n" not in pair.reason and pair.reason.startswith(f"{pair.controller} needs ")


@pytest.mark.parametrize(("law", "plant"), [("rnn-pi", "diffdrive"), ("tlnac-wheels", "two-link-arm")])
def test_a_user_meets_the_refusal_as_one_line_and_exit_2(law: str, plant: str) -> None:
    pair = next(p for p in PAIRS if (p.controller, p.plant) == (law, plant))
    out = cli("run", pair.scenario, "--set", f"controller.kind={law}", "--set", "sim.t_final=1")
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.strip().splitlines() == [f"error: controller.kind: {pair.reason}"]


def test_the_refusal_names_the_capability() -> None:
    reason = {(p.controller, p.plant): p.reason for p in PAIRS}
    assert reason["rnn-pi", "diffdrive"] == ("rnn-pi needs a fully actuated mechanical plant; diffdrive is "
                                             "nonholonomic with 2 inputs for 3 coordinates")
    assert "needs a mechanical plant" in reason["tlnac", "dnn-plant"]


# Valid pairs whose law, with its paper's defaults, does not survive the plant: results, kept in sight
# (strict: the mark fails the day the pair runs). None since the plants have their default torque limits
# (±98 / ±49 N m on the pendulum, ±265 / ±113 N m on the arm): the three that diverged on the unlimited plants
# are held by the saturation. TLNAC's Γ_W = Γ_V = 1500 (the Mecanum robot's) diverged on the pendulum at 3.6 s
# and now tracks it to 0.05 mrad steady RMS; the DNN indirect law, whose u = (W_g S')⁻¹(…) from w_g(0) = 0.01
# asked thousands of N m at once, diverged on the arm at 0.01 s and on the pendulum at 3.6 s, and now tracks
# them to 23 and 25 mrad (q1, 20 s; the elbow at its limit 1.4 and 2.8 % of the run).
DIVERGES_WITH_PAPER_DEFAULTS: set[tuple[str, str]] = set()


def marked(pair):
    if (pair.controller, pair.plant) in DIVERGES_WITH_PAPER_DEFAULTS:
        return pytest.param(pair, marks=pytest.mark.xfail(strict=True, reason="diverges with its paper's gains"))
    return pair


OFFSETS = (0.0, 0.05, -0.05)   # the pair's own start, and every starting coordinate moved each way


def batch_of(pair) -> list:
    """The pair's scenario and its start moved by each of ``OFFSETS`` in every coordinate of the keys its
    plant declares as the initial state (``uncertain_keys["initial"]``): one shape, so one vmapped batch."""
    base = load_scenario(pair.scenario, [("controller.kind", pair.controller), ("sim.t_final", 20.0),
                                         ("sim.record_dt", 0.1)])
    keys = type(base.loop.plant).uncertain_keys.get("initial", ())
    if not keys:
        return [base]
    out = []
    for d in OFFSETS:
        moved = [(f"plant.{k}", (np.asarray(table_get(base.table, f"plant.{k}"), float) + d).tolist()) for k in keys]
        out.append(load_scenario(pair.scenario, [("controller.kind", pair.controller), ("sim.t_final", 20.0),
                                                 ("sim.record_dt", 0.1), *moved]))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("pair", [marked(p) for p in VALID], ids=lambda p: f"{p.controller}@{p.plant}")
def test_every_valid_pair_runs_20_s_finite_and_bounded(pair) -> None:
    scenarios = batch_of(pair)
    results = run_batch(scenarios)
    assert len(results) == len(scenarios)
    for start, result in zip(OFFSETS, results, strict=False):
        metrics = result.metrics()
        assert not metrics.get("diverged", False), start
        for name, m in {**metrics["tracking"], **metrics["effort"]}.items():
            assert np.isfinite(m["max_abs"]), (start, name)
        for name, m in metrics["tracking"].items():
            assert m["max_abs"] < 100.0, (start, name, m["max_abs"])   # an error of 100 m or rad is no tracking


def test_a_pair_batch_moves_the_start_and_keeps_one_shape() -> None:
    pair = next(p for p in VALID if (p.controller, p.plant) == ("computed-torque", "two-link-arm"))
    scenarios = batch_of(pair)
    starts = [np.asarray(table_get(sc.table, "plant.q0"), float) for sc in scenarios]
    np.testing.assert_allclose(starts[1] - starts[0], 0.05)
    np.testing.assert_allclose(starts[2] - starts[0], -0.05)
    assert len({signature(sc) for sc in scenarios}) == 1   # one structure: one compiled program for the batch
