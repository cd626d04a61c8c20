"""A Dask sweep never waits for ever: a scheduler with no worker, or whose only worker dies mid-sweep, ends
the sweep within NEUROTRACK_DASK_TIMEOUT_S with one line and exit 2, the chunks finished before kept on disk
and resumed by a rerun. A real scheduler and worker as processes on 127.0.0.1, every wait bounded."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from dask_processes import env, scheduler, start, stop

from neurotrack.workflows.sweep import SweepManifest, run_sweep
from neurotrack.workflows.sweep.store import SweepStore, check_chunk

pytest.importorskip("distributed")

TIMEOUT_S = 4  # NEUROTRACK_DASK_TIMEOUT_S for the sweeps here
SLACK_S = 60   # closing the client, a loaded 2-core machine
NAME, SEED, SAMPLES, CHUNK = "wmr-mlp-computed-torque", 13, 6, 2
VARIES = ["plant.mass=uniform(8,12)"]
SETS = ["sim.t_final=2.0", "sim.dt=2e-5"]  # ~0.5 s a chunk: wide enough to kill the worker between two chunks
SPEC = ["sweep", NAME, "--samples", str(SAMPLES), "--chunk", str(CHUNK), "--seed", str(SEED), "--vary", VARIES[0],
        "--set", SETS[0], "--set", SETS[1], "--no-plots"]


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.getbasetemp() / "sweep-jax-cache"


@pytest.fixture(scope="module")
def no_worker_scheduler(tmp_path_factory, cache):
    """``dask scheduler`` on 127.0.0.1 with no worker; yields (address, scheduler file)."""
    with scheduler(tmp_path_factory.mktemp("scheduler"), cache) as found:
        yield found


def sweep_cli(out: Path, address: str, cache: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "neurotrack.cli", *SPEC, "--out", str(out), "--scheduler",
                             address], env=env(cache, NEUROTRACK_DASK_TIMEOUT_S=str(TIMEOUT_S)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def error_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1, stderr
    return lines[0]


def test_a_scheduler_without_workers_fails_in_bounded_time_and_leaves_nothing(no_worker_scheduler, cache, tmp_path):
    address, _ = no_worker_scheduler
    out = tmp_path / "sweep"
    t0 = time.monotonic()
    proc = sweep_cli(out, address, cache)
    try:
        _, err = proc.communicate(timeout=TIMEOUT_S + SLACK_S + 30)  # + the CLI's start
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=30)
    assert proc.returncode == 2, err
    assert error_line(err) == (f"error: --scheduler {address}: no worker joined within {TIMEOUT_S} s; 0 of 3 chunks "
                               "are done and kept — start workers and rerun to resume")
    assert err.strip().splitlines() == [error_line(err)]  # before any progress bar
    assert time.monotonic() - t0 >= TIMEOUT_S
    assert not out.exists() or not ({".lock", "sweep.json"} & {p.name for p in out.iterdir()})


def test_a_sweep_whose_workers_all_die_stops_and_keeps_its_chunks(no_worker_scheduler, cache, tmp_path):
    from distributed import Client

    address, info = no_worker_scheduler
    worker = start(["dask", "worker", "--scheduler-file", str(info), "--nworkers", "1", "--nthreads", "1",
                    "--no-nanny", "--host", "127.0.0.1", "--no-dashboard", "--death-timeout", "60"], cache,
                   tmp_path / "worker.log")
    out = tmp_path / "sweep"
    sweep = None
    try:
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(1, timeout=120)
        sweep = sweep_cli(out, address, cache)
        deadline = time.monotonic() + 240
        while not list((out / "chunks").glob("chunk-*.parquet")) and time.monotonic() < deadline:
            assert sweep.poll() is None, sweep.communicate(timeout=30)
            time.sleep(0.005)
        stop(worker, signal.SIGKILL)  # the only worker: gone mid-sweep
        killed = time.monotonic()
        _, err = sweep.communicate(timeout=TIMEOUT_S + SLACK_S)
    finally:
        stop(worker, signal.SIGKILL)
        if sweep is not None and sweep.poll() is None:
            sweep.kill()
            sweep.communicate(timeout=30)
    assert sweep.returncode == 2, err
    assert TIMEOUT_S <= time.monotonic() - killed <= TIMEOUT_S + SLACK_S
    kept = sorted(p.name for p in (out / "chunks").glob("chunk-*.parquet"))
    assert 1 <= len(kept) < 3, kept  # killed mid-sweep
    assert error_line(err) == (f"error: --scheduler {address}: no worker left for {TIMEOUT_S} s; {len(kept)} of 3 "
                               "chunks are done and kept — start workers and rerun to resume")
    manifest = SweepManifest.create(NAME, SETS, VARIES, SEED, SAMPLES, CHUNK)
    store = SweepStore(out)
    assert all(check_chunk(store.chunks / name, manifest, int(name[6:11])) is None for name in kept)
    assert (out / "sweep.json").exists() and not (out / ".lock").exists()
    # the kept chunks are resumed (here in this process), the rest computed: every sample once
    again = run_sweep(manifest, out, plots=False)
    assert again.summary["run"]["chunks_resumed"] == len(kept)
    assert again.rows["sample"].tolist() == list(range(SAMPLES))
    pd.testing.assert_frame_equal(again.rows, pd.read_parquet(out / "runs.parquet"))
