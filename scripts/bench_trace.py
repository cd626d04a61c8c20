#!/usr/bin/env python3
"""Where a cold league program's time goes before it runs: JAX's trace, the lowering to StableHLO and XLA's
compile, timed apart for each segment program of some pairs' shipped-gain groups (one process, the program store
and JAX's persistent cache off, so every program is traced and compiled here).

    python scripts/bench_trace.py [--pairs PAIR ... | --pairs all] [--no-run] [--out docs/bench/league_trace.md]

A pair is a league group's name (``two-link-arm--slotine-li``; ``neurotrack league`` writes them in
``OUT/groups/``); ``all``: every group of the default league at the shipped gains. ``--no-run``: each batch stops where
the engine has compiled its program, so no batch runs (the whole league's programs in minutes). ``--quick``: the
quick league's jobs, each pair's shipped and tuned gains in one batch and the pairs whose programs are one together,
as ``neurotrack league --quick`` runs them.
Prints the table, with a row a robot, and writes it to ``--out``; the figures go into docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

from bench_table import emit


class _Compiled(Exception):  # noqa: N818 - not an error: a batch stopped where its program is compiled
    """Raised by ``--no-run``'s compile once a batch's segment program is there, before the batch would run."""


PAIRS = ("two-link-arm--slotine-li", "mecanum--tlnac", "diffdrive-wheels--pid", "double-pendulum--rnn-pi")


def measure(pairs: tuple[str, ...], run: bool = True, quick: bool = False
            ) -> list[tuple[str, str, float, float, float, int]]:
    """(pair, mode, trace s, lower s, compile s, StableHLO lines) of each pair's segment programs; ``run``: the
    batches run too (as the league runs them), else each batch stops where the engine has its program compiled;
    ``quick``: the groups of ``neurotrack league --quick``, a pair's two gains in one batch as it runs them."""
    import jax

    from neurotrack.results.runner import run_batch
    from neurotrack.workflows.league import LeagueSpec
    from neurotrack.workflows.league.entrants import robots
    from neurotrack.workflows.league.plan import plan, with_tuned
    from neurotrack.workflows.league.programs import batches, one_reference, run_batches
    from neurotrack.workflows.league.run import program_jobs
    from neurotrack.workflows.league.tuned import shipped_tuned

    jax.config.update("jax_enable_compilation_cache", False)
    sim = importlib.import_module("neurotrack.sim.simulate")
    real, rows, current = sim.compiled, [], [""]

    def timed(fn: Any, *args: Any, precision: str = "float64", wrap: Any = jax.jit) -> tuple[Any, float]:
        key = (fn, wrap, precision, sim._signature(args))
        if fn is not sim._batched_segment:
            return real(fn, *args, precision=precision, wrap=wrap)
        if key in sim._COMPILED:
            if not run:
                raise _Compiled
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
        if not run:
            raise _Compiled  # the engine's own batch, up to its program: nothing of it runs
        return exe, t3 - t0

    def compile_group(scenarios: list) -> None:
        """The group's batches as the league makes them, each stopped once its segment program is compiled."""
        placed = one_reference(scenarios)
        for idx, block in batches(placed):
            with contextlib.suppress(_Compiled):
                sim.simulate_batch([placed[i].loop for i in idx], devices=1, block=block, length_as_data=True)

    by_group_name = {robot.replace(":", "-"): robot for robot in robots()}  # as ``plan.Group.name`` spells it
    every = pairs == ("all",)
    chosen = None if every else tuple(sorted({by_group_name.get(p.split("--")[0], "") for p in pairs} - {""}))
    groups, *_ = plan(LeagueSpec(seeds=2 if quick else 3, gains="shipped", plants=chosen,
                                                  quick=quick), 1) if every or chosen else ([],)
    pairs = tuple(g.name for g in groups) if every else pairs
    unknown = sorted(set(pairs) - {g.name for g in groups})
    if unknown:
        raise ValueError(f"--pairs: no league group {', '.join(unknown)} (a group's name is ROBOT--CONTROLLER, "
                         f"robots: {', '.join(sorted(by_group_name))})")
    # --quick runs both gains (its target's league): a pair's tuned group shares its shipped one's batches
    jobs = program_jobs(with_tuned(groups, shipped_tuned()[1], "both")[0] if quick else groups)
    sim.compiled = timed
    try:
        for job in jobs:  # as the league's jobs (``run.program_jobs``): the pairs whose programs are one, together
            chosen = [g for g in job if g.name.removesuffix("--tuned") in pairs]
            if chosen:
                current[0] = chosen[0].name
                scenarios = [sc for g in (job if quick else chosen) for sc in g.scenarios()]
                if run:
                    run_batches(scenarios, run_batch)
                else:
                    compile_group(scenarios)
    finally:
        sim.compiled = real
    return rows


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", nargs="+", default=list(PAIRS))
    ap.add_argument("--no-run", action="store_true", help="compile each program for its first block, run nothing")
    ap.add_argument("--quick", action="store_true", help="the groups of neurotrack league --quick")
    ap.add_argument("--out", type=Path, default=Path("docs/bench/league_trace.md"))
    args = ap.parse_args()
    os.environ["NEUROTRACK_NO_STORE"] = "1"
    import neurotrack

    neurotrack.configure()
    try:
        rows = measure(tuple(args.pairs), run=not args.no_run, quick=args.quick)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    lines = ["# A league program's trace, lowering and compile, apart", "",
             f"{platform.node()}, {os.cpu_count()} CPU cores, {time.strftime('%Y-%m-%d %H:%M')}; "
             f"`python scripts/bench_trace.py --pairs {' '.join(args.pairs)}{' --no-run' if args.no_run else ''}"
             f"{' --quick' if args.quick else ''}` "
             "(one process, every cache off)", "",
             "| pair | program | trace s | lower s | XLA compile s | StableHLO lines |",
             "|---|---|---:|---:|---:|---:|"]
    lines += [f"| `{p}` | {mode} | {t:.2f} | {lo:.2f} | {c:.2f} | {n} |" for p, mode, t, lo, c, n in rows]
    robots_: dict[str, list] = {}
    for r in rows:
        robots_.setdefault(r[0].split("--")[0], []).append(r)
    if len(robots_) > 1:
        for robot, rs in robots_.items():
            t, lo, c = (sum(r[i] for r in rs) for i in (2, 3, 4))
            lines += [f"| `{robot}` | {len(rs)} programs, {(t + lo + c) / len(rs):.2f} s each | {t:.1f} | {lo:.1f} | "
                      f"{c:.1f} | |"]
    total = [sum(r[i] for r in rows) for i in (2, 3, 4)]
    lines += [f"| all | {len(rows)} programs | {total[0]:.1f} | {total[1]:.1f} | {total[2]:.1f} | |"]
    emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
