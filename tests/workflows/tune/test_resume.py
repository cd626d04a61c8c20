"""A study killed (SIGKILL) mid-run resumes: every trial stored before the kill kept as it was, the count exact,
no trial told twice, nothing left RUNNING."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

import neurotrack

# dt = 5e-5 makes a batch (2 candidates × 2 samples) take a few tenths of a second: room to kill between batches
SPEC = ["tune", "wmr-mlp-computed-torque", "--set", "sim.t_final=1.0", "--set", "sim.dt=5e-5", "--seed", "4",
        "--param", "controller.gains.K4=loguniform(0.5,50)", "--robust", "plant.mass=uniform(8,12)",
        "--robust-samples", "2", "--trials", "10", "--batch", "2", "--no-plots"]


def cli(args: list[str]) -> subprocess.Popen:
    src = str(Path(neurotrack.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]), "MPLBACKEND": "Agg"}
    return subprocess.Popen([sys.executable, "-m", "neurotrack.cli", *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def states(db: Path) -> list[tuple[int, str, float | None]]:
    with sqlite3.connect(db) as con:
        try:
            rows = con.execute("SELECT t.number, t.state, v.value FROM trials t LEFT JOIN trial_values v "
                               "ON v.trial_id = t.trial_id ORDER BY t.number").fetchall()
        except sqlite3.OperationalError:  # the tables are not made yet
            return []
    return rows


def test_resume_after_kill_keeps_every_trial_and_counts_exactly(tmp_path):
    out = tmp_path / "study"
    db = out / "tune.db"
    proc = cli([*SPEC, "--out", str(out)])
    try:
        deadline = time.monotonic() + 240
        while proc.poll() is None and time.monotonic() < deadline:
            if db.exists() and len(states(db)) >= 2:
                break
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    before = states(db)
    assert 2 <= len(before) < 10, before  # killed mid-study
    assert all(s == "COMPLETE" for _, s, _ in before) and [n for n, _, _ in before] == list(range(len(before)))
    assert not (out / "trials.parquet").exists()

    again = cli([*SPEC, "--out", str(out)])
    stdout, err = again.communicate(timeout=300)
    assert again.returncode == 0, err
    after = states(db)
    assert [n for n, _, _ in after] == list(range(10)) and all(s == "COMPLETE" for _, s, _ in after)
    assert after[: len(before)] == before  # the trials stored before the kill, untouched
    trials = pd.read_parquet(out / "trials.parquet")
    assert trials["trial"].tolist() == list(range(10))
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 20 and not runs.duplicated(["trial", "sample"]).any()
    assert "10 trials (10 complete" in stdout
