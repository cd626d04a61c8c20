"""The league's speed: ``neurotrack league`` cold (empty caches) and warm (its programs stored), side by side.

    python scripts/bench_league.py [--quick] [--workers N] [--out docs/bench/league.md]

Each run is a fresh ``--out`` (nothing resumed); cold runs with a fresh ``NEUROTRACK_CACHE_DIR`` (every program
compiled), warm with the cache the cold run filled (every program loaded from the program store). Prints the
table and writes it to ``--out``; the figures go into docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def league(out: Path, cache: Path, quick: bool, workers: int | None) -> dict:
    cmd = [sys.executable, "-m", "neurotrack.cli", "league", "--out", str(out), "--no-plots"]
    cmd += ["--quick"] if quick else []
    cmd += ["--workers", str(workers)] if workers else []
    t = time.perf_counter()
    subprocess.run(cmd, check=True, env={**os.environ, "NEUROTRACK_CACHE_DIR": str(cache)},
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    summary = json.loads((out / "league.json").read_text())
    return {"wall_s": wall, **summary["times_s"], "cells": summary["cells"], "groups": summary["groups"],
            "workers": summary.get("workers"), "robot_steps": summary.get("robot_steps"),
            "run_s": summary.get("run_s")}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", type=Path, default=Path("docs/bench/league.md"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        cold = league(root / "cold", root / "cache", args.quick, args.workers)
        warm = league(root / "warm", root / "cache", args.quick, args.workers)
    what = "neurotrack league --quick" if args.quick else "neurotrack league"
    lines = [f"# {what}: cold and warm", "",
             f"{platform.node()}, {os.cpu_count()} CPU cores, {time.strftime('%Y-%m-%d')}; "
             f"`python scripts/bench_league.py{' --quick' if args.quick else ''}`", "",
             "| run | wall s | plan s (peaks included) | compile s (summed over workers) | runs | groups | workers | "
             "µs per robot-step in the batches |", "|---|---|---|---|---|---|---|---|"]
    for name, r in (("cold (every program compiled)", cold), ("warm (programs from the store)", warm)):
        per = (1e6 * r["run_s"] / r["robot_steps"]) if r.get("run_s") and r.get("robot_steps") else float("nan")
        lines.append(f"| {name} | {r['wall_s']:.0f} | {r['plan']:.0f} | {r['compile']:.0f} | {r['cells']} | "
                     f"{r['groups']} | {r['workers']} | {per:.3g} |")
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
