"""Run a league: every valid pair × references × conditions × seeds, as batches; resumable; tables and figures.

Work is done per *group* (``plan.Group``), one pair on every reference: its cells (references × conditions ×
seeds) are built, split by compiled program (``programs``: the paper's reference and the shipped ones one
program, ``sensing``, which samples the law, another) and length, and each part run as one vmapped batch
(``results.runner.run_batch``), in worker processes (``pool``); a pair's groups at its shipped and tuned gains,
and the pairs whose programs can be one, are one job, their cells in the same batches (``run_job``). A group's
rows are written, as they arrive, to ``OUT/groups/GROUP.parquet`` (atomically, with the group's key in its
metadata: a SHA-256 of its placed scenarios' resolved tables, its documents and every cell's overrides): a killed
league loses only the groups in flight, and a rerun with the same ``--out`` skips every group whose file is there
with its key, recomputing one whose cells changed (a new default, another seed count). Then ``league.parquet``
(every row), ``league.md``, one heatmap PNG per robot and ``league.json`` (the selection, what did not apply and
why, the peaks, and the times: compile time apart from run time) are written.

*Gains.* Each pair runs at its shipped gains and, where it has them, at its tuned gains (``--gains`` picks one of
the two): with ``--tune`` the pairs are first tuned alike (``tuning``; each study written to
``OUT/tuned/PAIR.json`` as it finishes, so a killed league resumes its tuning too, and all of them to
``OUT/tuned.toml`` with the command and commit), else the gains come from ``--tuned FILE`` or the tuned-gains file
that ships with neurotrack (``tuned``).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from neurotrack.controllers.base import program_class
from neurotrack.infra.errors import ConfigError
from neurotrack.infra.outdir import check_location
from neurotrack.registry import lookup
from neurotrack.results.result_set import result_row
from neurotrack.results.runner import run_batch
from neurotrack.workflows.league.metrics import coordinates, drift_columns, league_columns
from neurotrack.workflows.league.plan import Group, plan, with_tuned
from neurotrack.workflows.league.pool import default_workers, map_jobs
from neurotrack.workflows.league.programs import run_batches
from neurotrack.workflows.league.spec import LeagueSpec, resolve
from neurotrack.workflows.league.tuned import commit, from_toml, shipped_tuned, to_toml
from neurotrack.workflows.league.tuning import OBJECTIVE, Tuned, TuneJob, tune_pair
from neurotrack.workflows.sweep.store import SweepStore, atomic_write

GROUP_KEY = b"neurotrack.league.group"


@dataclass
class LeagueOutcome:
    out: Path
    rows: pd.DataFrame
    summary: dict[str, Any]
    files: list[Path] = field(default_factory=list)


def run_job(groups: list[Group]) -> tuple[list[list[dict[str, Any]]], float, float, float]:
    """The rows of each of a job's groups (``program_jobs``: a pair's shipped and tuned gains, and the pairs whose
    programs can be one: the gains, a robot's parameters and its paper's path are numbers or a pick), their cells
    run together (batches by compiled program and length, ``programs``: more runs a batch, so wider blocks and
    fewer calls), the compile time and run time it took and the robot-steps it ran. A group's rows depend at
    rounding level on the runs beside it in a block (another width vectorizes differently)."""
    scenarios = [sc for g in groups for sc in g.scenarios()]
    cells = [(g, labels) for g in groups for labels, _ in g.cells]  # a scenario's group and row labels
    rows: list[dict[str, Any] | None] = [None] * len(cells)
    compile_s = run_s = steps = 0.0
    # one device: the league's processes fill the cores, and a single-device program is one the program store
    # loads without tracing (a warm group is then mostly its run: docs/benchmarks.md, the league)
    for idx, results in run_batches(scenarios, run_batch):
        compile_s += max((r.compile_time_s for r in results), default=0.0)
        run_s += sum(r.wall_time_s for r in results)
        steps += sum(scenarios[i].loop.sim.t_final / scenarios[i].loop.sim.dt for i in idx)
        for i, r in zip(idx, results, strict=True):
            (g, labels), sc = cells[i], scenarios[i]
            row = result_row(labels["pair"], r, labels)
            del row["label"]
            row["gains"] = g.entrant.gains
            names = tuple(sc.loop.plant.coordinate_names)
            row.update(league_columns(row, names, tuple(r.inputs)))
            row.update(drift_columns(r, coordinates(row, names), tuple(sc.loop.controller.learned)))
            row["notes"] = "; ".join(g.notes.get(labels["condition"], []))
            rows[i] = row
    out, start = [], 0
    for g in groups:
        out.append([r for r in rows[start:start + len(g.cells)] if r is not None])
        start += len(g.cells)
    return out, compile_s, run_s, steps


def program_jobs(todo: list[Group]) -> list[list[Group]]:
    """The groups to run as jobs, in the order of each job's first group: one a plant class and law as the engine
    runs it (``controllers.base.program_class``), so that one process compiles once what they share: a pair's
    groups at each gains, computed torque and its oracle, a law on the two robots of one plant class (two groups in
    two workers side by side compiled each at once, each for itself)."""
    jobs: dict[tuple[str, str], list[Group]] = {}
    for g in todo:
        law = program_class(lookup("controller", g.entrant.controller))
        jobs.setdefault((g.entrant.plant, f"{law.__module__}.{law.__qualname__}"), []).append(g)
    return list(jobs.values())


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
               workers: int | None = None, scheduler: str | None = None) -> LeagueOutcome:
    """Plan (every refusal before anything is written), run the studies and groups not on disk (in ``workers``
    processes, or on the Dask cluster at ``scheduler``; each written as it finishes), write the outputs."""
    from neurotrack.workflows.league.outputs import write_outputs

    t0 = time.perf_counter()
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise ConfigError(f"--workers: must be at least 1, got {workers}")
    out = check_location(out)  # a file, or a place nothing can be written: refused before the plan
    console = console or Console(stderr=True)
    groups, skipped, peaks, conds = plan(spec, workers)
    t_plan = time.perf_counter() - t0
    store = SweepStore(out)
    compile_s = run_s = steps = 0.0
    with store.lock():
        tuned, meta, tune_s = tuned_gains(spec, groups, out, workers, console, scheduler)
        groups, untuned = with_tuned(groups, tuned, spec.gains)
        frames = {g.name: _done(group_path(out, g), g.key) for g in groups}
        todo = program_jobs([g for g in groups if frames[g.name] is None])
        computed = sum(len(job) for job in todo)
        columns = (TextColumn("league"), BarColumn(), MofNCompleteColumn(), TextColumn("groups"),
                   TimeElapsedColumn())
        with Progress(*columns, console=console, transient=False) as progress:
            task = progress.add_task("", total=len(groups), completed=len(groups) - computed)
            for job, (per_group, c, r, n) in zip(todo, map_jobs(run_job, todo, workers, scheduler), strict=True):
                compile_s, run_s, steps = compile_s + c, run_s + r, steps + n
                for g, rows in zip(job, per_group, strict=True):
                    _write_group(group_path(out, g), g, rows)
                    frames[g.name] = pd.DataFrame(rows)
                    progress.advance(task)
        for g in groups:  # a group written before rows had a gains column
            frames[g.name] = frames[g.name].assign(gains=g.entrant.gains)
        rows = pd.concat([frames[g.name] for g in groups], ignore_index=True)
        summary = {"spec": asdict(spec), "commit": commit(), "groups": len(groups), "groups_computed": computed,
                   "groups_resumed": len(groups) - computed, "cells": int(len(rows)),
                   "not_applicable": skipped, "peaks": {k: asdict(v) for k, v in peaks.items()},
                   "conditions": {c.name: c.about for c in conds}, "workers": workers, "scheduler": scheduler,
                   "robot_steps": steps, "run_s": run_s,
                   "times_s": {"plan": t_plan, "tune": tune_s, "compile": compile_s,
                               "total": time.perf_counter() - t0}}
        if tuned:
            summary.update(tuning={k: v.to_dict() for k, v in tuned.items()}, tuning_meta=meta,
                           untuned=untuned)
        files = write_outputs(out, rows, summary, plots=plots)
    return LeagueOutcome(out, rows, summary, files)


def tuned_gains(spec: LeagueSpec, groups: list[Group], out: Path, workers: int, console: Console,
                scheduler: str | None = None) -> tuple[dict[str, Tuned], dict[str, Any], float]:
    """The pairs' tuned gains (pair name -> Tuned), the file's meta and the seconds spent tuning: tuned here with
    ``--tune`` (the studies not already in ``OUT/tuned/``), else read from ``--tuned FILE`` or the shipped file."""
    from neurotrack.workflows.league.outputs import command_line

    if spec.gains == "shipped":
        return {}, {}, 0.0
    if not spec.tune:
        if spec.tuned_file:
            meta, tuned = from_toml(Path(spec.tuned_file).read_text(), spec.tuned_file)
        else:
            meta, tuned = shipped_tuned()
        return tuned, meta, 0.0
    t0 = time.perf_counter()
    catalog = resolve(spec)[0]
    jobs = [TuneJob(g.entrant, catalog, spec.budget, spec.seeds, spec.seed) for g in groups]
    found = {j.entrant.name: _study_done(out, j) for j in jobs}
    todo = [j for j in jobs if found[j.entrant.name] is None]
    columns = (TextColumn("tuning"), BarColumn(), MofNCompleteColumn(), TextColumn("pairs"), TimeElapsedColumn())
    with Progress(*columns, console=console, transient=False) as progress:
        task = progress.add_task("", total=len(jobs), completed=len(jobs) - len(todo))
        for j, t in zip(todo, map_jobs(tune_pair, todo, workers, scheduler), strict=True):
            atomic_write(_study_path(out, j), lambda fh, t=t: fh.write(json.dumps(t.to_dict(), indent=2).encode()))
            found[j.entrant.name] = t
            progress.advance(task)
    tuned = {k: v for k, v in found.items() if v is not None}
    meta = {"command": command_line({**asdict(spec), "tune": True}), "commit": commit(), "objective": OBJECTIVE,
            "budget": spec.budget, "seeds": spec.seeds, "seed": spec.seed,
            "made": time.strftime("%Y-%m-%d", time.gmtime())}
    atomic_write(out / "tuned.toml", lambda fh: fh.write(to_toml(tuned, meta).encode()))
    return tuned, meta, time.perf_counter() - t0


def _study_path(out: Path, job: TuneJob) -> Path:
    return out / "tuned" / f"{job.entrant.robot.replace(':', '-')}--{job.entrant.controller}.json"


def _study_done(out: Path, job: TuneJob) -> Tuned | None:
    path = _study_path(out, job)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return Tuned(**data) if data.get("key") == job.key else None
