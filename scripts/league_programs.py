#!/usr/bin/env python3
"""How many programs a league compiles, counted without compiling any: its groups' batches (cells of one
structure, ``neurotrack.workflows.league.run.run_job``) by the loop's program signature and the batch's block
layout, as the engine compiles them (the settings as the run reads them, ``SimSettings.as_run``) and as the
descriptions spell them (every option, the steady window and a continuous run's unused sample_time included).
A tuned group runs the programs of its shipped-gain twin, so only the shipped-gain groups are counted. A third row
counts them as if the run's length were data (every ``t_final`` alike): what that alone would save; the fourth as
the league runs them (``neurotrack.workflows.league.programs``: the paper's and the shipped references one, the
length data, one block a program, and a job's pairs that differ only in data one: ``run.program_jobs``).

    python scripts/league_programs.py [--quick] [--out docs/bench/league_programs.md]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections import Counter
from pathlib import Path

from bench_table import emit


def count(quick: bool) -> tuple[int, dict[str, set], Counter]:
    from neurotrack.sim.simulate import batch_layout
    from neurotrack.sim.structure import program_signature
    from neurotrack.workflows.league import LeagueSpec
    from neurotrack.workflows.league.plan import plan
    from neurotrack.workflows.league.programs import batches, one_reference, segment_program
    from neurotrack.workflows.league.run import program_jobs

    groups, *_ = plan(LeagueSpec(quick=quick, seeds=2 if quick else 3), 2)
    programs: dict[str, set] = {"as written": set(), "as the run reads them": set(),
                                "as the run reads them, the length as data": set(), "as the league runs them": set()}
    kinds: Counter = Counter()
    for job in program_jobs(groups):
        placed = one_reference([sc for g in job for sc in g.scenarios()])
        programs["as the league runs them"] |= {(segment_program(placed[idx[0]]), block)
                                                for idx, block in batches(placed)}
    for g in groups:
        by_sig: dict[str, list] = {}
        for sc in g.scenarios():
            by_sig.setdefault(repr(program_signature(sc.loop)), []).append(sc)
        for sig, scs in by_sig.items():
            layout = batch_layout(len(scs), 1)
            programs["as written"].add((sig, layout))
            loop = scs[0].loop.as_run()
            run = (repr(program_signature(loop)), layout)
            one_length = dataclasses.replace(loop, sim=dataclasses.replace(loop.sim, t_final=1.0))
            programs["as the run reads them, the length as data"].add((repr(program_signature(one_length)), layout))
            if run not in programs["as the run reads them"]:
                kinds[(scs[0].loop.sim.mode, type(scs[0].loop.reference).__name__)] += 1
            programs["as the run reads them"].add(run)
    return len(groups), programs, kinds


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("docs/bench/league_programs.md"))
    args = ap.parse_args()
    from neurotrack.infra.host import configure

    configure()
    n_groups, programs, kinds = count(args.quick)
    what = "neurotrack league" + (" --quick" if args.quick else "")
    lines = [f"# The programs `{what}` compiles ({n_groups} shipped-gain groups; {time.strftime('%Y-%m-%d')})", "",
             "| settings keyed | programs |", "|---|---:|"]
    lines += [f"| {k} | {len(v)} |" for k, v in programs.items()]
    lines += ["", "| mode | reference | programs |", "|---|---|---:|"]
    lines += [f"| {mode} | {ref} | {n} |" for (mode, ref), n in sorted(kinds.items())]
    emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
