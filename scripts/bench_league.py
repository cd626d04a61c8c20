"""The league's speed: ``neurotrack league`` cold (empty caches) and warm (its programs stored), side by side.

    python scripts/bench_league.py [--quick] [--workers N] [--dask N ...] [--warm-only-dask N ...] \
        [--plants ROBOT ...] [--gains shipped|tuned|both] [--before SRC [--repeat N]] [--keep DIR] \
        [--out docs/bench/league.md]

Each run is a fresh ``--out`` (nothing resumed); cold runs with a fresh ``NEUROTRACK_CACHE_DIR`` (every program
compiled), warm with the cache the cold run filled (every program loaded from the program store). ``--dask N``
adds the same on a Dask cluster (``--scheduler``): a ``dask scheduler`` and ``N`` ``dask worker`` processes of one
thread on 127.0.0.1, started afresh for each run (no worker keeps a program in memory from the run before);
``--warm-only-dask N`` its warm run alone (on the cache of the in-process cold run, which holds the same programs).
``--before SRC`` first runs the same cold league with the package of another source tree (``git archive`` of a
commit: ``PYTHONPATH=SRC``, a fresh cache of its own), so a change's cold time is measured beside the code before
it in one session; ``--repeat N`` runs the two cold leagues N times, alternated.
``--plants`` and ``--gains`` are the league's own options; ``--keep DIR`` keeps the leagues'
directories (``DIR/before``, ``DIR/cold``, ...: their rows, to compare). Prints the table and writes it to
``--out``; the figures go into docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_table import emit


def league(out: Path, cache: Path, quick: bool, workers: int | None, scheduler: str | None = None,
           select: tuple[str, ...] = (), source: Path | None = None) -> dict:
    """One ``neurotrack league`` process, its programs in ``cache``; ``select``: the --plants / --gains options,
    ``source``: a source tree to run instead of this one (the code before)."""
    cmd = [sys.executable, "-m", "neurotrack.cli", "league", "--out", str(out), "--no-plots", *select]
    cmd += ["--quick"] if quick else []
    cmd += ["--workers", str(workers)] if workers and not scheduler else []
    cmd += ["--scheduler", scheduler] if scheduler else []
    t = time.perf_counter()
    before = {"PYTHONPATH": str(source.resolve())} if source is not None else {}
    subprocess.run(cmd, check=True, env={**os.environ, "NEUROTRACK_CACHE_DIR": str(cache), **before},
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    summary = json.loads((out / "league.json").read_text())
    return {"wall_s": wall, **summary["times_s"], "cells": summary["cells"], "groups": summary["groups"],
            "workers": summary.get("workers"), "robot_steps": summary.get("robot_steps"),
            "run_s": summary.get("run_s")}


@contextlib.contextmanager
def dask_cluster(root: Path, cache: Path, workers: int):
    """A Dask scheduler and ``workers`` one-thread worker processes on 127.0.0.1, their programs in ``cache``; the
    scheduler's address. Every process is ended on the way out."""
    env = {**os.environ, "NEUROTRACK_CACHE_DIR": str(cache), "MPLBACKEND": "Agg"}
    info = root / "scheduler.json"
    info.unlink(missing_ok=True)
    quiet = {"env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "start_new_session": True}
    dask = [sys.executable, "-m", "dask"]
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(info)], **quiet)]
    try:
        deadline = time.monotonic() + 90
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(info.read_text())["address"]
        procs.append(subprocess.Popen([*dask, "worker", "--scheduler-file", str(info), "--nworkers", str(workers),
                                       "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"], **quiet))
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(workers, timeout=120)
        yield address
    finally:
        for proc in reversed(procs):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, 15)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=20)
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, 9)


def dask_league(root: Path, name: str, cache: Path, quick: bool, workers: int, select: tuple[str, ...]) -> dict:
    with dask_cluster(root, cache, workers) as address:
        return league(root / name, cache, quick, None, address, select)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--dask", type=int, nargs="*", default=[], help="also on a Dask cluster of N workers: cold, warm")
    ap.add_argument("--warm-only-dask", type=int, nargs="*", default=[], help="also on a Dask cluster of N: warm")
    ap.add_argument("--warm-cache", type=Path, default=None, help="no cold run: the warm ones on this cache")
    ap.add_argument("--plants", nargs="*", default=[])
    ap.add_argument("--gains", choices=("shipped", "tuned", "both"), default=None)
    ap.add_argument("--before", type=Path, default=None, help="a source tree: its cold league first, side by side")
    ap.add_argument("--out", type=Path, default=Path("docs/bench/league.md"))
    ap.add_argument("--keep", type=Path, default=None, help="the leagues' directories here (their rows), not removed")
    ap.add_argument("--repeat", type=int, default=1,
                    help="with --before: the two cold runs this many times, alternated (before, this, this, ...)")
    args = ap.parse_args()
    if args.repeat < 1 or (args.repeat > 1 and args.before is None):
        ap.error(f"--repeat {args.repeat}: at least 1, and more than 1 only with --before")
    select = (*(["--plants", ",".join(args.plants)] if args.plants else []),
              *(["--gains", args.gains] if args.gains else []))
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        here = f"{args.workers or 'default'} worker processes"
        cache = args.warm_cache or root / "cache"
        sides = (["before"] if args.before is not None else []) + (["cold"] if args.warm_cache is None else [])
        for i in range(args.repeat):  # alternated: the host's drift (up to 30 % within minutes) falls on both alike
            tag = f"{i}" if i else ""
            for side in sides if i % 2 == 0 else sides[::-1]:
                if side == "before":
                    runs.append((f"cold, the code before ({args.before}), {here}",
                                 league(root / f"before{tag}", root / f"cache-before{tag}", args.quick, args.workers,
                                        None, select, args.before)))
                else:
                    runs.append((f"cold (every program compiled), {here}",
                                 league(root / f"cold{tag}", root / f"cache{tag}" if tag else cache, args.quick,
                                        args.workers, None, select)))
        runs.append((f"warm (programs from the store), {here}", league(root / "warm", cache, args.quick,
                                                                        args.workers, None, select)))
        for n in args.dask:  # a cache of its own (not ``cache``, which the warm-only runs below read)
            dask_cache = root / f"cache-dask{n}"
            for phase in ("cold", "warm"):
                runs.append((f"{phase}, Dask cluster of {n} workers",
                             dask_league(root, f"dask{n}-{phase}", dask_cache, args.quick, n, select)))
        for n in args.warm_only_dask:
            runs.append((f"warm, Dask cluster of {n} workers", dask_league(root, f"dask{n}-warm-only", cache,
                                                                            args.quick, n, select)))
    what = " ".join(["neurotrack league", *(["--quick"] if args.quick else []), *select])
    lines = [f"# {what}: cold and warm", "",
             f"{platform.node()}, {os.cpu_count()} CPU cores, {time.strftime('%Y-%m-%d')}; "
             f"`python {' '.join(sys.argv)}`", "",
             "| run | wall s | plan s (peaks included) | compile s (summed over workers) | runs | groups | workers | "
             "µs per robot-step in the batches |", "|---|---|---|---|---|---|---|---|"]
    for name, r in runs:
        per = (1e6 * r["run_s"] / r["robot_steps"]) if r.get("run_s") and r.get("robot_steps") else float("nan")
        lines.append(f"| {name} | {r['wall_s']:.0f} | {r['plan']:.0f} | {r['compile']:.0f} | {r['cells']} | "
                     f"{r['groups']} | {r['workers']} | {per:.3g} |")
    emit(lines, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
