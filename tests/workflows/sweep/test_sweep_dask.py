"""The same sweep on a real Dask cluster (scheduler and two workers as processes on 127.0.0.1) equals the
in-process one, row for row, bit for bit."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from dask_processes import cluster as dask_cluster
from dask_processes import env

pytest.importorskip("distributed")

SPEC = ["sweep", "wmr-mlp-computed-torque", "--samples", "6", "--chunk", "2", "--seed", "5",
        "--vary", "plant.mass=uniform(8,12)", "--vary", "controller.gains.K4=loguniform(2,8)",
        "--set", "sim.t_final=2.0", "--no-plots"]


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.getbasetemp() / "sweep-jax-cache"


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, cache):
    """``dask scheduler`` + ``dask worker`` (2 processes, 1 thread each) on 127.0.0.1; yields the address."""
    with dask_cluster(tmp_path_factory.mktemp("cluster"), cache) as address:
        yield address


def run_cli(args: list[str], cache: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "neurotrack.cli", *args], env=env(cache), capture_output=True,
                          text=True, timeout=400)


def test_dask_sweep_equals_in_process_sweep(cluster, cache, tmp_path):
    local = run_cli([*SPEC, "--out", str(tmp_path / "local")], cache)
    assert local.returncode == 0, local.stderr
    remote = run_cli([*SPEC, "--out", str(tmp_path / "dask"), "--scheduler", cluster], cache)
    assert remote.returncode == 0, remote.stderr
    assert f"Dask {cluster}" in remote.stdout and "3 chunks computed" in remote.stdout
    a = pd.read_parquet(tmp_path / "local" / "runs.parquet")
    b = pd.read_parquet(tmp_path / "dask" / "runs.parquet")
    assert b["sample"].tolist() == list(range(6))
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert len(list((tmp_path / "dask" / "chunks").glob("chunk-*.parquet"))) == 3
    # a rerun against the cluster resumes: nothing left to compute
    again = run_cli([*SPEC, "--out", str(tmp_path / "dask"), "--scheduler", cluster], cache)
    assert again.returncode == 0 and "0 chunks computed, 3 resumed" in again.stdout
