"""A small league end to end: its files, every number of league.md from league.parquet, resumption, the CLI."""

from __future__ import annotations

import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from neurotrack.workflows.league import LeagueSpec, run_league
from neurotrack.workflows.league.outputs import fmt_interval, markdown
from neurotrack.workflows.league.programs import run_batches
from neurotrack.workflows.league.stats import Interval, cell_table, interval, winners

SPEC = LeagueSpec(plants=("two-link-arm",), controllers=("pid", "computed-torque", "computed-torque-oracle"),
                  conditions=("nominal", "wrong-model"), references=("paper",),
                  user_conditions=("heavy:truth.mass.scale=2",),
                  user_references=("still:reference.kind=joint-sinusoid,reference.amplitude=[0.0,0.0],"
                                   "reference.offset=[0.3,0.2],initial=[0.0,0.0],t_final=5.0",), seeds=2,
                  gains="shipped")  # the tuned gains: test_tuning.py


pytestmark = pytest.mark.slow  # a dozen compiled programs


@pytest.fixture(scope="module")
def league(tmp_path_factory):
    out = tmp_path_factory.mktemp("league")
    return out, run_league(SPEC, out, plots=True, workers=1)


def test_a_league_writes_its_files_with_one_row_per_cell_and_seed(league):
    out, outcome = league
    for name in ("league.parquet", "league.md", "league.json", "heatmap-two-link-arm.png"):
        assert (out / name).exists(), name
    rows = pd.read_parquet(out / "league.parquet")
    # 3 laws × 2 references × 3 conditions (the user's one included) × 2 seeds
    assert len(rows) == 36
    assert set(rows["condition"]) == {"nominal", "wrong-model", "heavy"}
    assert set(rows["reference"]) == {"paper", "still"}
    assert set(rows["family"]) == {"classical", "oracle"}
    assert not rows["league.diverged"].any()
    assert np.isfinite(rows["league.drift"]).all()           # every run's error over its last tenth ÷ second tenth
    assert rows["league.weight_growth"].isna().all()         # the classical laws learn no weights
    assert set(rows["gains"]) == {"shipped"}


def test_every_number_in_league_md_is_recomputed_from_league_parquet(league):
    out, outcome = league
    rows = pd.read_parquet(out / "league.parquet")
    cells = cell_table(rows)
    text = (out / "league.md").read_text()
    assert text == markdown(cells, outcome.summary)  # the whole page, from the rows alone
    for _, rec in cells.iterrows():
        assert fmt_interval(rec) in text
        seeds = rows[(rows["controller"] == rec["controller"]) & (rows["condition"] == rec["condition"])
                     & (rows["reference"] == rec["reference"])]
        assert rec["error_rms_steady.median"] == pytest.approx(np.median(seeds["league.error_rms_steady"]))


def test_the_user_condition_moved_the_truth(league):
    out, _ = league
    rows = pd.read_parquet(out / "league.parquet")
    pid = rows[(rows["controller"] == "pid") & (rows["reference"] == "paper")]
    heavy = pid[pid["condition"] == "heavy"]["league.effort_rms"].median()
    nominal = pid[pid["condition"] == "nominal"]["league.effort_rms"].median()
    assert heavy > 1.3 * nominal  # twice the masses take more torque


def test_a_rerun_resumes_everything_and_lost_groups_alone_are_recomputed(league, tmp_path):
    out, first = league
    again = run_league(SPEC, out, plots=False, workers=1)
    assert again.summary["groups_computed"] == 0
    pd.testing.assert_frame_equal(again.rows, first.rows)
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    for lost in sorted((copy / "groups").glob("*.parquet"))[:2]:
        lost.unlink()
    (copy / "groups" / "junk.parquet.tmp").write_text("a writer killed mid-file")
    redo = run_league(SPEC, copy, plots=False, workers=2)  # two processes: the same rows
    assert redo.summary["groups_computed"] == 2
    pd.testing.assert_frame_equal(redo.rows, first.rows)


def test_a_group_whose_cells_changed_is_recomputed(league, tmp_path):
    out, _ = league
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    heavier = LeagueSpec(**{**SPEC.__dict__, "user_conditions": ("heavy:truth.mass.scale=2.5",)})
    more = run_league(heavier, copy, plots=False, workers=1)
    assert more.summary["groups_computed"] == more.summary["groups"]  # every group has a changed cell
    old, new = (pd.read_parquet(d / "league.parquet") for d in (out, copy))
    same = old["condition"] != "heavy"
    pd.testing.assert_frame_equal(new[same].reset_index(drop=True), old[same].reset_index(drop=True))
    assert not np.allclose(new[~same]["league.effort_rms"], old[~same]["league.effort_rms"])


def test_a_winner_only_where_its_interval_clears_the_runner_up():
    iv = interval(np.array([1.0, 1.1, 0.9, 1.05]), np.zeros(4, bool))
    assert iv.low <= iv.median <= iv.high and iv.low < iv.high
    assert not interval(np.array([1.0, 2.0]), np.array([False, True])).ok

    def cells(a, b, oracle=(0.1, 0.1, 0.1)):
        recs = [("a", "classical", *a), ("b", "neural", *b), ("o", "oracle", *oracle)]
        return pd.DataFrame([{"robot": "p", "reference": "r", "condition": "c", "controller": n, "family": f,
                              "error_rms_steady.median": m, "error_rms_steady.low": lo,
                              "error_rms_steady.high": hi, "diverged": 0, "n": 3} for n, f, m, lo, hi in recs])

    assert winners(cells((1.0, 0.9, 1.1), (2.0, 1.8, 2.2))) == {("p", "r", "c"): "a"}  # clear; the oracle is not ranked
    assert winners(cells((1.0, 0.9, 1.5), (1.2, 1.1, 1.3))) == {}                       # overlapping: no winner
    assert Interval(1.0, 1.0, 1.0, 3, 0).ok


@pytest.mark.parametrize(("args", "needle"), [
    (["--conditions", "nosuch"], "--conditions: unknown nosuch"),
    (["--condition", "x:truth.weight.scale=2"], "unknown role 'truth.weight'"),
    (["--plants", "nosuch"], "--plants: unknown plant or robot nosuch"),
    (["--seeds", "0"], "--seeds: must be at least 1"),
    (["--budget", "0", "--tune"], "--budget: must be at least 1"),
    (["--gains", "best"], "--gains 'best': expected one of both, shipped, tuned"),
    (["--tuned", "/nonexistent/tuned.toml"], "--tuned /nonexistent/tuned.toml: no such file"),
    (["--tune", "--tuned", "/nonexistent/tuned.toml"], "--tuned: not with --tune"),
    (["--tune", "--gains", "shipped"], "--tune: not with --gains shipped"),
    (["--plants", "two-link-arm", "--reference", "y:reference.kind=nothing"], "reference 'y': fits none"),
])
def test_bad_input_is_one_line_and_exit_2_and_writes_nothing(args, needle, tmp_path):
    out = tmp_path / "lg"
    proc = subprocess.run([sys.executable, "-m", "neurotrack.cli", "league", "--quick", "--out", str(out), *args],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert not out.exists()


def test_the_report_renders_a_league_directory(league, tmp_path):
    pytest.importorskip("plotly")
    from neurotrack.workflows.report import write_report

    out, _ = league
    page = write_report(out, tmp_path / "report.html").read_text()
    cells = cell_table(pd.read_parquet(out / "league.parquet"))
    assert "two-link-arm" in page and "data:image/png;base64," in page  # its heatmap, inside the page
    for _, rec in cells.iterrows():
        assert fmt_interval(rec) in page


def test_a_job_is_a_plant_class_and_a_law_as_it_runs_in_the_order_of_its_first_group():
    """A pair's groups at each gains, computed torque with its oracle (one step: ``runs_as``), a law on the two
    robots of one plant class: each one job; another law or another plant class, another."""
    from types import SimpleNamespace

    from neurotrack.workflows.league.run import program_jobs

    def group(name, plant, law):
        return SimpleNamespace(name=name, entrant=SimpleNamespace(plant=plant, controller=law))

    groups = [group("arm-ct", "two-link-arm", "computed-torque"), group("arm-pid", "two-link-arm", "pid"),
              group("arm-oracle--tuned", "two-link-arm", "computed-torque-oracle"),
              group("wmr-a-pid", "diffdrive", "pid"), group("arm-ct--tuned", "two-link-arm", "computed-torque"),
              group("wmr-b-pid--tuned", "diffdrive", "pid"), group("arm-dob", "two-link-arm", "computed-torque-dob")]
    assert [[g.name for g in job] for job in program_jobs(groups)] == [
        ["arm-ct", "arm-oracle--tuned", "arm-ct--tuned"], ["arm-pid"], ["wmr-a-pid", "wmr-b-pid--tuned"], ["arm-dob"]]


def test_a_pairs_shipped_and_tuned_groups_run_in_the_same_batches_and_keep_their_own_rows(monkeypatch):
    """Together, the two groups are one batch of twice the runs; each group's rows are the ones it gets alone (to
    rounding: another block width), the tuned ones at the tuned gains."""
    from neurotrack.workflows.league import run as league_run
    from neurotrack.workflows.league.plan import plan, with_tuned
    from neurotrack.workflows.league.tuned import shipped_tuned

    spec = LeagueSpec(plants=("two-link-arm",), controllers=("pid",), conditions=("nominal", "wrong-model"),
                      references=("paper",), seeds=2)
    shipped, tuned = with_tuned(plan(spec)[0], shipped_tuned()[1], "both")[0]
    sizes: list[int] = []

    def counted(scenarios, **kw):
        sizes.append(len(scenarios))
        return league_run.run_batch(scenarios, **kw)

    monkeypatch.setattr(league_run, "run_batches", lambda scs, run: run_batches(scs, counted))
    together, *_ = league_run.run_job([shipped, tuned])
    assert sizes == [8]
    alone = [league_run.run_job([g])[0][0] for g in (shipped, tuned)]
    assert sizes == [8, 4, 4]
    for both, one, g in zip(together, alone, (shipped, tuned), strict=True):
        a, b = pd.DataFrame(both), pd.DataFrame(one)
        assert set(a["gains"]) == {g.entrant.gains} and list(a["seed"]) == list(b["seed"])
        numeric = [c for c in a.columns if a[c].dtype.kind == "f"]
        np.testing.assert_allclose(a[numeric].to_numpy(float), b[numeric].to_numpy(float), rtol=1e-9, atol=1e-12)
    errors = [pd.DataFrame(rows)["league.error_rms_steady"].to_numpy() for rows in together]
    assert not np.allclose(*errors)  # the tuned runs ran their own gains


def test_computed_torque_and_its_oracle_run_in_one_batch_and_keep_their_own_rows(monkeypatch):
    from neurotrack.workflows.league import run as league_run
    from neurotrack.workflows.league.plan import plan

    spec = LeagueSpec(plants=("two-link-arm",), controllers=("computed-torque", "computed-torque-oracle"),
                      conditions=("nominal", "wrong-model"), references=("paper",), seeds=2, gains="shipped")
    law, oracle = plan(spec)[0]
    sizes: list[int] = []

    def counted(scenarios, **kw):
        sizes.append(len(scenarios))
        return league_run.run_batch(scenarios, **kw)

    monkeypatch.setattr(league_run, "run_batches", lambda scs, run: run_batches(scs, counted))
    (rows_law, rows_oracle), *_ = league_run.run_job([law, oracle])
    assert sizes == [8]
    alone = pd.DataFrame(league_run.run_job([oracle])[0][0])
    both = pd.DataFrame(rows_oracle)
    numeric = [c for c in both.columns if both[c].dtype.kind == "f"]
    np.testing.assert_allclose(both[numeric].to_numpy(float), alone[numeric].to_numpy(float), rtol=1e-9, atol=1e-12)
    wrong = both["condition"] == "wrong-model"  # the oracle is handed the truth, the law its wrong model (the
    # disturbance stays unknown to both: the oracle's error is not zero)
    assert (both[wrong]["league.error_rms_steady"].to_numpy()
            < pd.DataFrame(rows_law)[wrong]["league.error_rms_steady"].to_numpy()).all()
