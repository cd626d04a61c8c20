"""The same sweep on a real Dask cluster (scheduler and two workers as processes on 127.0.0.1) equals the
in-process one, row for row, bit for bit."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

import neurotrack

pytest.importorskip("distributed")

SPEC = ["sweep", "wmr-mlp-computed-torque", "--samples", "6", "--chunk", "2", "--seed", "5",
        "--vary", "plant.mass=uniform(8,12)", "--vary", "controller.gains.K4=loguniform(2,8)",
        "--set", "sim.t_final=2.0", "--no-plots"]


def env(cache: Path) -> dict[str, str]:
    src = str(Path(neurotrack.__file__).resolve().parents[1])
    return {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]),
            "JAX_COMPILATION_CACHE_DIR": str(cache), "MPLBACKEND": "Agg"}


def start(args: list[str], cache: Path, log: Path) -> subprocess.Popen:
    # a session of its own: teardown signals the whole group (the nanny's worker processes too)
    with open(log, "w") as fh:
        return subprocess.Popen([sys.executable, "-m", *args], env=env(cache), stdout=fh, stderr=subprocess.STDOUT,
                                start_new_session=True)


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=20)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)  # stragglers of the group, or a hung process
    proc.wait(timeout=20)


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.getbasetemp() / "sweep-jax-cache"


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, cache):
    """``dask scheduler`` + ``dask worker`` (2 processes, 1 thread each) on 127.0.0.1; yields the address."""
    from distributed import Client

    tmp = tmp_path_factory.mktemp("cluster")
    info = tmp / "scheduler.json"
    procs = [start(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                    "--scheduler-file", str(info), "--idle-timeout", "600s"], cache, tmp / "scheduler.log")]
    try:
        deadline = time.monotonic() + 90
        while not info.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, (tmp / "scheduler.log").read_text()
            time.sleep(0.1)
        time.sleep(0.2)  # the file is written whole, but give it a moment
        address = json.loads(info.read_text())["address"]
        procs.append(start(["dask", "worker", "--scheduler-file", str(info), "--nworkers", "2", "--nthreads", "1",
                            "--host", "127.0.0.1", "--no-dashboard", "--death-timeout", "60"], cache,
                           tmp / "worker.log"))
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for p in reversed(procs):
            stop(p)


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
