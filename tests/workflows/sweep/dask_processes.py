"""A real Dask scheduler (and workers) as processes on 127.0.0.1 for the sweep tests: started in sessions of
their own so that teardown signals a whole group (a nanny's worker processes too), every wait bounded."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import neurotrack


def env(cache: Path, **extra: str) -> dict[str, str]:
    src = str(Path(neurotrack.__file__).resolve().parents[1])
    return {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]),
            "JAX_COMPILATION_CACHE_DIR": str(cache), "MPLBACKEND": "Agg", **extra}


def start(args: list[str], cache: Path, log: Path, module: bool = True, **extra: str) -> subprocess.Popen:
    """``python [-m] args`` in a session of its own, output to ``log``."""
    with open(log, "w") as fh:
        return subprocess.Popen([sys.executable, *(["-m"] if module else []), *args], env=env(cache, **extra),
                                stdout=fh, stderr=subprocess.STDOUT, start_new_session=True)


def stop(proc: subprocess.Popen, sig: int = signal.SIGTERM) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=20)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)  # stragglers of the group, or a hung process
    proc.wait(timeout=20)


@contextlib.contextmanager
def scheduler(tmp: Path, cache: Path) -> Iterator[tuple[str, Path]]:
    """``dask scheduler`` on 127.0.0.1 with no worker: (address, scheduler file); stopped on exit."""
    info = tmp / "scheduler.json"
    proc = start(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file",
                  str(info), "--idle-timeout", "600s"], cache, tmp / "scheduler.log")
    try:
        deadline = time.monotonic() + 90
        while not info.exists() and time.monotonic() < deadline:
            assert proc.poll() is None, (tmp / "scheduler.log").read_text()
            time.sleep(0.1)
        time.sleep(0.2)  # the file is written whole, but give it a moment
        yield json.loads(info.read_text())["address"], info
    finally:
        stop(proc)


@contextlib.contextmanager
def cluster(tmp: Path, cache: Path, workers: int = 2) -> Iterator[str]:
    """A scheduler and ``workers`` worker processes (1 thread each) on 127.0.0.1, all joined; yields the address."""
    from distributed import Client

    with scheduler(tmp, cache) as (address, info):
        worker = start(["dask", "worker", "--scheduler-file", str(info), "--nworkers", str(workers), "--nthreads", "1",
                        "--host", "127.0.0.1", "--no-dashboard", "--death-timeout", "60"], cache, tmp / "worker.log")
        try:
            with Client(address, timeout="30s") as client:
                client.wait_for_workers(workers, timeout=120)
            yield address
        finally:
            stop(worker)
