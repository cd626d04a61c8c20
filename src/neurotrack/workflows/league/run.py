"""Run a league: every valid pair × references × conditions × seeds, as batches; resumable; tables and figures.

Work is done per *group* (``plan.Group``), one pair on every reference: its cells (references × conditions ×
seeds) are built, split by compiled structure (the paper's reference is the pair's own; the shipped others share
one shape; ``sensing`` samples the law: another program) and each part run as one vmapped batch
(``results.runner.run_batch``), in worker processes (``pool``). A group's rows are written, as they arrive, to
``OUT/groups/GROUP.parquet`` (atomically, with the group's key in its metadata: a SHA-256 of its placed
scenarios' resolved tables, its documents and every cell's overrides): a killed league loses only the groups in
flight, and a rerun with the same ``--out`` skips every group whose file is there with its key, recomputing one
whose cells changed (a new default, another seed count). Then ``league.parquet`` (every row), ``league.md``,
one heatmap PNG per robot and ``league.json`` (the selection, what did not apply and why, the peaks, and the
times: compile time apart from run time) are written.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from neurotrack.infra.errors import ConfigError
from neurotrack.results.result_set import result_row
from neurotrack.results.runner import run_batch
from neurotrack.services.validate import signature
from neurotrack.workflows.league.metrics import league_columns
from neurotrack.workflows.league.plan import Group, plan
from neurotrack.workflows.league.pool import default_workers, map_jobs
from neurotrack.workflows.league.spec import LeagueSpec
from neurotrack.workflows.sweep.store import SweepStore, atomic_write

GROUP_KEY = b"neurotrack.league.group"


@dataclass
class LeagueOutcome:
    out: Path
    rows: pd.DataFrame
    summary: dict[str, Any]
    files: list[Path] = field(default_factory=list)


def run_group(g: Group) -> tuple[list[dict[str, Any]], float, float, float]:
    """The rows of a group's cells (batches by compiled structure), the compile time and run time it took and
    the robot-steps it ran."""
    scenarios = g.scenarios()
    by_sig: dict[Any, list[int]] = {}
    for i, sc in enumerate(scenarios):
        by_sig.setdefault(repr(signature(sc)), []).append(i)
    rows: list[dict[str, Any] | None] = [None] * len(g.cells)
    compile_s = run_s = steps = 0.0
    for idx in by_sig.values():
        results = run_batch([scenarios[i] for i in idx])
        compile_s += max((r.compile_time_s for r in results), default=0.0)
        run_s += sum(r.wall_time_s for r in results)
        steps += sum(scenarios[i].loop.sim.t_final / scenarios[i].loop.sim.dt for i in idx)
        for i, r in zip(idx, results, strict=True):
            labels, sc = g.cells[i][0], scenarios[i]
            row = result_row(labels["pair"], r, labels)
            del row["label"]
            row.update(league_columns(row, tuple(sc.loop.plant.coordinate_names), tuple(r.inputs)))
            row["notes"] = "; ".join(g.notes.get(labels["condition"], []))
            rows[i] = row
    return [r for r in rows if r is not None], compile_s, run_s, steps


def group_path(out: Path, g: Group) -> Path:
    return out / "groups" / f"{g.name}.parquet"


def _done(path: Path, key: str) -> pd.DataFrame | None:
    if not path.exists():
        return None
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException):
        return None
    if (table.schema.metadata or {}).get(GROUP_KEY, b"").decode() != key:
        return None
    return table.to_pandas()


def _write_group(path: Path, g: Group, rows: list[dict[str, Any]]) -> None:
    table = pa.Table.from_pandas(pd.DataFrame(rows), preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), GROUP_KEY: g.key.encode()})
    atomic_write(path, lambda fh: pq.write_table(table, fh))


def run_league(spec: LeagueSpec, out: str | Path, console: Console | None = None, plots: bool = True,
               workers: int | None = None) -> LeagueOutcome:
    """Plan (every refusal before anything is written), run the groups not on disk (in ``workers`` processes,
    each group written as it finishes), write the outputs."""
    from neurotrack.workflows.league.outputs import write_outputs

    t0 = time.perf_counter()
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise ConfigError(f"--workers: must be at least 1, got {workers}")
    console = console or Console(stderr=True)
    groups, skipped, peaks, conds = plan(spec, workers)
    t_plan = time.perf_counter() - t0
    out = Path(out)
    store = SweepStore(out)
    compile_s = run_s = steps = 0.0
    with store.lock():
        frames = {g.name: _done(group_path(out, g), g.key) for g in groups}
        todo = [g for g in groups if frames[g.name] is None]
        columns = (TextColumn("league"), BarColumn(), MofNCompleteColumn(), TextColumn("groups"),
                   TimeElapsedColumn())
        with Progress(*columns, console=console, transient=False) as progress:
            task = progress.add_task("", total=len(groups), completed=len(groups) - len(todo))
            for g, (rows, c, r, n) in zip(todo, map_jobs(run_group, todo, workers), strict=True):
                compile_s, run_s, steps = compile_s + c, run_s + r, steps + n
                _write_group(group_path(out, g), g, rows)
                frames[g.name] = pd.DataFrame(rows)
                progress.advance(task)
        rows = pd.concat([frames[g.name] for g in groups], ignore_index=True)
        summary = {"spec": asdict(spec), "groups": len(groups), "groups_computed": len(todo),
                   "groups_resumed": len(groups) - len(todo), "cells": int(len(rows)),
                   "not_applicable": skipped, "peaks": {k: asdict(v) for k, v in peaks.items()},
                   "conditions": {c.name: c.about for c in conds}, "workers": workers,
                   "robot_steps": steps, "run_s": run_s,
                   "times_s": {"plan": t_plan, "compile": compile_s, "total": time.perf_counter() - t0}}
        files = write_outputs(out, rows, summary, plots=plots)
    return LeagueOutcome(out, rows, summary, files)
