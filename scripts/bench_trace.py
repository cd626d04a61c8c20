#!/usr/bin/env python3
"""Where a cold league program's time goes before it runs: JAX's trace, the lowering to StableHLO and XLA's
compile, timed apart for each segment program of some pairs' shipped-gain groups (one process, the program store
and JAX's persistent cache off, so every program is traced and compiled here).

    python scripts/bench_trace.py [--pairs PAIR ...] [--out docs/bench/league_trace.md]

A pair is a league group's name (``two-link-arm--slotine-li``; ``neurotrack league`` writes them in
``OUT/groups/``). Prints the table and writes it to ``--out``; the figures go into docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

from bench_table import emit

PAIRS = ("two-link-arm--slotine-li", "mecanum--tlnac", "diffdrive-wheels--pid", "double-pendulum--rnn-pi")


def measure(pairs: tuple[str, ...]) -> list[tuple[str, str, float, float, float, int]]:
    """(pair, mode, trace s, lower s, compile s, StableHLO lines) of each pair's segment programs."""
    import jax

    from neurotrack.results.runner import run_batch
    from neurotrack.workflows.league import LeagueSpec
    from neurotrack.workflows.league.entrants import robots
    from neurotrack.workflows.league.plan import plan
    from neurotrack.workflows.league.programs import run_batches

    jax.config.update("jax_enable_compilation_cache", False)
    sim = importlib.import_module("neurotrack.sim.simulate")
    real, rows, current = sim.compiled, [], [""]

    def timed(fn: Any, *args: Any, precision: str = "float64", wrap: Any = jax.jit) -> tuple[Any, float]:
        key = (fn, wrap, precision, sim._signature(args))
        if fn is not sim._batched_segment or key in sim._COMPILED:
            return real(fn, *args, precision=precision, wrap=wrap)
        with jax.enable_x64(precision == "float64"):
            t0 = time.perf_counter()
            traced = jax.jit(fn).trace(*args)
            t1 = time.perf_counter()
            lowered = traced.lower()
            t2 = time.perf_counter()
            exe = lowered.compile()
            t3 = time.perf_counter()
        rows.append((current[0], args[0].sim.mode, t1 - t0, t2 - t1, t3 - t2, lowered.as_text().count("\n")))
        sim._COMPILED[key] = exe
        return exe, t3 - t0

    by_group_name = {robot.replace(":", "-"): robot for robot in robots()}  # as ``plan.Group.name`` spells it
    chosen = tuple(sorted({by_group_name.get(p.split("--")[0], "") for p in pairs} - {""}))
    groups, *_ = plan(LeagueSpec(seeds=3, gains="shipped", plants=chosen), 1) if chosen else ([],)
    unknown = sorted(set(pairs) - {g.name for g in groups})
    if unknown:
        raise ValueError(f"--pairs: no league group {', '.join(unknown)} (a group's name is ROBOT--CONTROLLER, "
                         f"robots: {', '.join(sorted(by_group_name))})")
    sim.compiled = timed
    try:
        for g in groups:
            if g.name in pairs:
                current[0] = g.name
                run_batches(g.scenarios(), run_batch)
    finally:
        sim.compiled = real
    return rows


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", nargs="+", default=list(PAIRS))
    ap.add_argument("--out", type=Path, default=Path("docs/bench/league_trace.md"))
    args = ap.parse_args()
    os.environ["NEUROTRACK_NO_STORE"] = "1"
    import neurotrack

    neurotrack.configure()
    try:
        rows = measure(tuple(args.pairs))
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    lines = ["# A league program's trace, lowering and compile, apart", "",
             f"{platform.node()}, {os.cpu_count()} CPU cores, {time.strftime('%Y-%m-%d %H:%M')}; "
             f"`python scripts/bench_trace.py --pairs {' '.join(args.pairs)}` (one process, every cache off)", "",
             "| pair | program | trace s | lower s | XLA compile s | StableHLO lines |",
             "|---|---|---:|---:|---:|---:|"]
    lines += [f"| `{p}` | {mode} | {t:.2f} | {lo:.2f} | {c:.2f} | {n} |" for p, mode, t, lo, c, n in rows]
    total = [sum(r[i] for r in rows) for i in (2, 3, 4)]
    lines += [f"| all | {len(rows)} programs | {total[0]:.1f} | {total[1]:.1f} | {total[2]:.1f} | |"]
    emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
