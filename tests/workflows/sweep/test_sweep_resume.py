"""A sweep killed (SIGKILL) mid-run resumes: every row once, equal to an uninterrupted sweep, no rewrite."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

import neurotrack

# dt = 2e-5 makes a chunk take ~0.5 s, a window wide enough to kill the sweep between two chunk files
SPEC = ["sweep", "wmr-mlp-computed-torque", "--samples", "6", "--chunk", "2", "--seed", "11",
        "--vary", "plant.mass=uniform(8,12)", "--vary", "plant.pose0[1]=uniform(-2,-1)",
        "--set", "sim.t_final=2.0", "--set", "sim.dt=2e-5", "--no-plots"]


def env(cache: Path) -> dict[str, str]:
    """The test's neurotrack on the path; one JAX compilation cache shared by the CLI processes."""
    src = str(Path(neurotrack.__file__).resolve().parents[1])
    return {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]),
            "JAX_COMPILATION_CACHE_DIR": str(cache), "MPLBACKEND": "Agg"}


def cli(args: list[str], cache: Path, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "neurotrack.cli", *args], env=env(cache), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.getbasetemp() / "sweep-jax-cache"


@pytest.fixture(scope="module")
def whole(tmp_path_factory, cache) -> Path:
    """The same sweep, uninterrupted."""
    out = tmp_path_factory.mktemp("whole")
    proc = cli([*SPEC, "--out", str(out)], cache)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    return out


def test_resume_after_kill_loses_nothing_and_rewrites_nothing(tmp_path, cache, whole):
    out = tmp_path / "killed"
    first = tmp_path / "killed" / "chunks" / "chunk-00000.parquet"
    proc = cli([*SPEC, "--out", str(out)], cache)
    try:
        deadline = time.monotonic() + 240
        while not first.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (out / "chunks").glob("*.parquet")}
    assert "chunk-00000.parquet" in before and len(before) < 3, before  # killed mid-sweep
    assert not (out / "runs.parquet").exists()

    again = cli([*SPEC, "--out", str(out)], cache)
    stdout, err = again.communicate(timeout=300)
    assert again.returncode == 0, err
    assert f"{3 - len(before)} chunks computed, {len(before)} resumed" in stdout
    rows = pd.read_parquet(out / "runs.parquet")
    assert rows["sample"].tolist() == list(range(6))
    pd.testing.assert_frame_equal(rows, pd.read_parquet(whole / "runs.parquet"), check_exact=True)
    after = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (out / "chunks").glob("*.parquet")}
    assert {k: after[k] for k in before} == before and len(after) == 3
    assert not list((out / "chunks").glob("*.tmp"))


def test_replay_command_matches_the_row(tmp_path, cache, whole):
    out = whole
    rep = cli(["sweep-replay", str(out), "3", "--out", str(tmp_path / "r3"), "--no-plots"], cache)
    stdout, err = rep.communicate(timeout=300)
    assert rep.returncode == 0, err
    assert "matches row 3 of the sweep exactly" in stdout
    assert "--set 'plant.mass=" in stdout and (tmp_path / "r3" / "metrics.json").exists()
    bad = cli(["sweep-replay", str(out), "6"], cache)
    _, err = bad.communicate(timeout=120)
    assert bad.returncode == 2 and "sample 6: out of range" in err and len(err.strip().splitlines()) == 1
