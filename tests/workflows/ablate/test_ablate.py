"""``neurotrack ablate``: levels, the plan (aliases, samples), one batch for traced ablations, the files, the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from neurotrack.cli import app
from neurotrack.infra.errors import ConfigError
from neurotrack.results.result_set import POSITION
from neurotrack.scenarios import load_scenario
from neurotrack.services.manifest import SweepManifest
from neurotrack.services.sampling import SweepPlan
from neurotrack.sim.structure import program_signature
from neurotrack.workflows.ablate import ablate, make_plan, markdown_tables, parse_level, parse_levels

SHORT = ["sim.t_final=1.0"]


# ------------------------------------------------------------------------------------------- levels
def test_levels_parse_and_refuse_with_one_line():
    assert [lv.name for lv in parse_levels(None)] == ["nominal", "unmodelled-x2", "model-30%", "model+30%"]
    assert parse_level("unmodelled-x0").factor == 0.0 and parse_level("model+30%").factor == pytest.approx(1.3)
    for bad, match in (("heavier", "unknown level"), ("model-100%", "cannot be"), ("nominal,nominal", "twice")):
        with pytest.raises(ConfigError, match=match):
            parse_levels(bad)


def test_unmodelled_dynamics_scale_the_truth_only():
    sc = load_scenario("wmr-mlp-computed-torque")
    pairs = dict(parse_level("unmodelled-x2").pairs(sc))
    assert pairs == {"plant.friction_viscous": [2.0, 1.0], "plant.friction_coulomb": [1.0, 0.4],
                     "plant.disturbance_amp": [0.4, 0.2]}


def test_a_wrong_model_moves_the_belief_where_the_law_reads_masses_else_the_truth():
    rbf = dict(parse_level("model-30%").pairs(load_scenario("wmr-torque-rbf")))
    assert rbf["controller.model.mass_platform"] == pytest.approx(21.0)
    assert all(k.startswith("controller.model.") for k in rbf)
    mlp = dict(parse_level("model-30%").pairs(load_scenario("wmr-mlp-computed-torque")))
    assert mlp == {"plant.mass": pytest.approx(10.0 / 0.7), "plant.inertia": pytest.approx(5.0 / 0.7)}


# --------------------------------------------------------------------------------------------- plan
def test_the_plan_names_aliases_and_keeps_the_declared_order():
    plan = make_plan("wmr-torque-rbf", parse_levels("nominal,model+30%"), SHORT)
    assert list(plan.ablations) == ["full", "learning-off", "network-removed", "robust-off", "adaptation-off",
                                    "baseline", "tau-nn-off"]
    assert plan.aliases == {"network-removed": "learning-off"}            # Ŵ(0) = 0: the same scenario
    assert len(plan.cells) == 2 * 6
    # every ablation of the RBF changes traced numbers only: one compiled program for the whole study
    assert len({program_signature(c.scenario.loop) for c in plan.cells}) == 1
    tlnac = make_plan("mecanum-tlnac", parse_levels("nominal"), SHORT)
    assert len({program_signature(c.scenario.loop) for c in tlnac.cells}) == 2   # network.enabled is static


def test_robust_samples_are_the_sweeps_draws_in_every_cell():
    plan = make_plan("wmr-mlp-computed-torque", parse_levels("nominal,unmodelled-x2"), SHORT, samples=3, seed=5,
                     only=["learning-off"])
    assert plan.varies == ("plant.mass=uniform(8,12)", "plant.inertia=uniform(4,6)")   # the [tune] robust list
    sweep = SweepPlan(SweepManifest.create("wmr-mlp-computed-torque", SHORT, list(plan.varies), 5, 3, 3))
    for cell in plan.cells:
        assert cell.values == sweep.values(cell.sample)
        assert cell.scenario.table["plant"]["mass"] == pytest.approx(cell.values["plant.mass"])
    assert {c.ablation for c in plan.cells} == {"full", "learning-off"}
    with pytest.raises(ConfigError, match="--only"):
        make_plan("wmr-mlp-computed-torque", parse_levels("nominal"), only=["adaptation-off"])
    with pytest.raises(ConfigError, match="needs --robust"):
        make_plan("wmr-mlp-computed-torque", parse_levels("nominal"), varies=["plant.mass=uniform(8,12)"])


def test_a_controller_without_ablations_is_refused():
    with pytest.raises(ConfigError, match="declares no ablations"):
        make_plan("wmr-dnn-indirect", parse_levels("nominal"), ["controller.kind=dnn-identifier"])


# ---------------------------------------------------------------------------------------------- run
@pytest.fixture(scope="module")
def study():
    return ablate("wmr-mlp-computed-torque", parse_levels("nominal,unmodelled-x2"), SHORT)


def test_the_study_runs_as_one_batch_with_a_row_per_ablation_and_level(study):
    assert study.programs == 1 and study.metric == POSITION
    df = study.to_pandas()
    assert list(df.columns[:6]) == ["label", "ablation", "level", "sample", "lyapunov.max_rise",
                                    "lyapunov.rise_fraction"]
    assert len(df) == 5 * 2 and set(df["level"]) == {"nominal", "unmodelled-x2"}
    # robust-off is the scenario (K_z = 0 already): an alias, whose rows repeat full's results
    assert study.plan.aliases == {"robust-off": "full"}
    full, alias = (df[(df.ablation == a) & (df.level == "nominal")].iloc[0] for a in ("full", "robust-off"))
    assert full[POSITION] == alias[POSITION]
    learning_off = df[(df.ablation == "learning-off") & (df.level == "nominal")].iloc[0]
    assert study.contribution()["nominal"] == pytest.approx(learning_off[POSITION] / full[POSITION], rel=1e-12)
    # the unmodelled level changed the truth: the errors differ from nominal's
    assert df[(df.ablation == "full") & (df.level == "unmodelled-x2")].iloc[0][POSITION] != full[POSITION]


def test_the_study_writes_its_table_summary_json_and_chart(study, tmp_path):
    written = study.save(tmp_path)
    assert {p.name for p in written} == {"ablation.csv", "summary.csv", "ablation.json", "ablation.png"}
    rows = pd.read_csv(tmp_path / "ablation.csv")
    assert len(rows) == 10 and not rows["run.diverged"].any()
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert list(summary.columns) == ["ablation", "level", "n", "mean", "min", "max", "diverged", "ratio", "peak",
                                     "effort"]
    assert np.allclose(summary[summary.ablation == "full"]["ratio"], 1.0)
    # beside the error, what it cost: the largest input and the RMS effort, from the rows' INPUT.max_abs, INPUT.rms
    cell = rows[(rows.ablation == "full") & (rows.level == "nominal")]
    full = summary[(summary.ablation == "full") & (summary.level == "nominal")].iloc[0]
    assert full["peak"] == pytest.approx(cell[["tau_r.max_abs", "tau_l.max_abs"]].max(axis=1).mean(), rel=1e-12)
    assert full["effort"] == pytest.approx(np.hypot(cell["tau_r.rms"], cell["tau_l.rms"]).mean(), rel=1e-12)
    doc = json.loads((tmp_path / "ablation.json").read_text())
    assert doc["metric"] == POSITION and doc["aliases"] == {"robust-off": "full"}
    assert doc["contribution"]["nominal"] == pytest.approx(study.contribution()["nominal"])
    md = markdown_tables(study)
    assert "| robust-off (= full) |" in md and "nominal" in md
    assert f"; peak {full['peak']:.3g}, RMS {full['effort']:.3g}" in md and "in N m" in md
    assert doc["effort_unit"] == "N m"


def test_the_command_prints_the_contribution_and_refuses_bad_input(tmp_path):
    runner = CliRunner()
    out = tmp_path / "abl"
    res = runner.invoke(app, ["ablate", "wmr-mlp-computed-torque", "--set", "sim.t_final=1.0",
                              "--levels", "nominal,unmodelled-x2", "--out", str(out), "--no-plots"])
    assert res.exit_code == 0, res.output
    assert "network contribution" in res.output and (out / "ablation.csv").exists()
    assert not (out / "ablation.png").exists()
    # the errors main() turns into one line and exit 2, before anything runs
    bad = runner.invoke(app, ["ablate", "wmr-mlp-computed-torque", "--levels", "heavier"])
    assert isinstance(bad.exception, ConfigError) and "unknown level" in str(bad.exception)
    bad = runner.invoke(app, ["ablate", "wmr-mlp-computed-torque", "--set", "sim.t_final=1.0", "--levels", "nominal",
                              "--metric", "nope"])
    assert isinstance(bad.exception, ConfigError) and "--metric 'nope'" in str(bad.exception)


def test_a_diverged_cell_counts_as_infinite_and_is_null_in_the_json():
    from neurotrack.workflows.ablate.table import _ratio, _strict

    assert _ratio(math.inf, 2.0) == math.inf and math.isnan(_ratio(1.0, math.inf)) and math.isnan(_ratio(1.0, None))
    assert _strict({"mean": math.inf, "ratio": [math.nan, 2.0], "n": 3}) == {"mean": None, "ratio": [None, 2.0], "n": 3}


# ------------------------------------------------------------------------------------------- baselines
def test_baselines_are_the_classical_laws_the_plant_admits_each_at_its_own_level():
    plan = make_plan("arm-mlp-lewis", parse_levels("nominal,model-30%"), SHORT, baselines=True)
    assert {"computed-torque", "computed-torque-oracle"} <= set(plan.baselines)
    assert plan.oracles == ("computed-torque-oracle",) and "mlp-computed-torque" not in plan.baselines
    cells = {(c.ablation, c.level): c.scenario for c in plan.cells}
    # the wrong model moves the baseline's own belief, the oracle's truth (its model is the truth)
    ct, oracle = cells["computed-torque", "model-30%"].loop, cells["computed-torque-oracle", "model-30%"].loop
    assert float(ct.controller.model.m2) == pytest.approx(2.3 * 0.7) and float(ct.plant.m2) == 2.3
    assert float(oracle.plant.m2) == pytest.approx(2.3 / 0.7) == float(oracle.controller.model.m2)
    assert not make_plan("arm-mlp-lewis", parse_levels("nominal"), SHORT).baselines  # off unless asked


def test_the_best_classical_is_never_the_oracle_and_the_tables_say_so():
    study = ablate("arm-mlp-lewis", parse_levels("nominal"), ["sim.t_final=2.0"], only=["learning-off"],
                   baselines=True)
    best = study.best_classical()["nominal"]
    means = {s["ablation"]: s["mean"] for s in study.summary()}
    classical = [b for b in study.plan.baselines if b not in study.plan.oracles]
    assert best["law"] in classical and best["mean"] == min(means[b] for b in classical)
    assert best["ratio"] == pytest.approx(means["full"] / best["mean"])
    text = markdown_tables(study)
    assert "computed-torque-oracle (oracle: reads the truth)" in text and "computed-torque (classical)" in text
    assert f"| **full ÷ best classical** | {best['ratio']:.3g} ({best['law']}) |" in text
    assert json.loads(json.dumps(study.to_json()))["best_classical"]["nominal"]["law"] == best["law"]
