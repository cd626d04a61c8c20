"""Run a league: every valid pair × references × conditions × seeds, as batches; resumable; tables and figures.

Work is done per *group*, one pair on every reference: its cells (references × conditions × seeds) are built,
split by compiled structure (the paper's reference is the pair's own; the shipped others share one shape;
``sensing`` samples the law: another program) and each part run as one vmapped batch
(``results.runner.run_batch``). A group's rows are written, as they finish, to ``OUT/groups/GROUP.parquet``
(atomically, with a SHA-256 of every cell's resolved scenario in its metadata): a killed league loses only the
group in flight, and a rerun with the same ``--out`` skips every group whose file is there and whose cells are
unchanged, recomputing one whose cells changed (a new default, another seed count). ``OUT/league.json`` says what
ran (the command's selection and seeds), what did not apply and why, and the times: compile time apart from
run time. Then ``league.parquet`` (every row), ``league.md`` and one heatmap PNG per plant are written.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Iterator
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
from neurotrack.services.manifest import table_hash
from neurotrack.services.validate import signature
from neurotrack.workflows.league.catalog import (
    PAPER,
    Catalog,
    Condition,
    ReferenceDef,
    shipped,
    user_conditions,
    user_references,
)
from neurotrack.workflows.league.cells import Peaks, cell_overrides, cell_rng, cell_scenario, placed
from neurotrack.workflows.league.entrants import Entrant, entrants
from neurotrack.workflows.league.metrics import league_columns
from neurotrack.workflows.league.peaks import nominal_peaks
from neurotrack.workflows.sweep.store import SweepStore, atomic_write

QUICK_CONDITIONS = ("nominal", "payload", "wrong-model")
QUICK_REFERENCES = (PAPER,)
GROUP_KEY = b"neurotrack.league.group"
ROW_VERSION = "league-rows/2"  # bump when the rows of a group are computed differently


@dataclass(frozen=True)
class LeagueSpec:
    """What a league runs: the command's selection, resolved."""

    plants: tuple[str, ...] | None = None
    controllers: tuple[str, ...] | None = None
    conditions: tuple[str, ...] | None = None      # names; None: every shipped one (quick: QUICK_CONDITIONS)
    references: tuple[str, ...] | None = None
    user_conditions: tuple[str, ...] = ()          # --condition texts
    user_references: tuple[str, ...] = ()
    seeds: int = 3
    seed: int = 0
    quick: bool = False


@dataclass
class LeagueOutcome:
    out: Path
    rows: pd.DataFrame
    summary: dict[str, Any]
    files: list[Path] = field(default_factory=list)


def resolve(spec: LeagueSpec) -> tuple[Catalog, list[Condition], list[ReferenceDef]]:
    """The catalog with the user's additions and the chosen conditions and references, in order."""
    if spec.seeds < 1:
        raise ConfigError(f"--seeds: must be at least 1, got {spec.seeds}")
    cat = shipped()
    extra_c, extra_r = user_conditions(list(spec.user_conditions)), user_references(list(spec.user_references))
    conds = {**cat.conditions, **extra_c}
    refs = {**cat.references, **extra_r}
    c_names = list(spec.conditions or (QUICK_CONDITIONS if spec.quick else cat.conditions))
    r_names = list(spec.references or (QUICK_REFERENCES if spec.quick else cat.references))
    c_names += [n for n in extra_c if n not in c_names]
    r_names += [n for n in extra_r if n not in r_names]
    for option, names, known in (("--conditions", c_names, conds), ("--references", r_names, refs)):
        unknown = [n for n in names if n not in known]
        if unknown:
            raise ConfigError(f"{option}: unknown {', '.join(unknown)} (known: {', '.join(known)})")
    return Catalog(conds, refs, cat.seeded), [conds[n] for n in c_names], [refs[n] for n in r_names]


@dataclass
class Group:
    """One pair on every reference: its cells as (row labels, overrides) on the reference's placed document, and
    the key of its file (plain data: a worker process builds and runs it). A pair's cells run together, so that
    the references of one shape (every shipped one but the paper's) share one compiled program."""

    entrant: Entrant
    docs: dict[str, dict[str, Any]]           # reference -> the pair's document on it
    cells: list[tuple[dict[str, Any], list[tuple[str, Any]]]]
    notes: dict[str, list[str]]               # condition -> what of it did not apply
    key: str = ""

    @property
    def name(self) -> str:
        return f"{self.entrant.robot.replace(':', '-')}--{self.entrant.controller}"

    def scenarios(self) -> list[Any]:
        return [cell_scenario(self.docs[labels["reference"]], pairs,
                              f"{self.entrant.name} on {labels['reference']} under {labels['condition']}")
                for labels, pairs in self.cells]


def plan(spec: LeagueSpec, workers: int = 1) -> tuple[list[Group], dict[str, str], dict[str, Peaks],
                                                      list[Condition]]:
    """Every group to run, the (pair, reference) combinations that do not apply (and why), the peaks used.
    Every cell's overrides are checked here, on one seed per condition: a condition a pair refuses fails the
    league before anything runs."""
    cat, conds, refs = resolve(spec)
    players = entrants(list(spec.plants) if spec.plants else None,
                       list(spec.controllers) if spec.controllers else None)
    placed_: dict[str, list[tuple[ReferenceDef, dict, Any]]] = {}
    skipped: dict[str, str] = {}
    need: dict[str, tuple[Entrant, dict[str, dict]]] = {}   # robot -> (a law on it, {reference: its document})
    for e in players:
        for ref in refs:
            got = placed(e, ref)
            if isinstance(got, str):
                skipped[f"{e.name} on {ref.name}"] = got
                continue
            placed_.setdefault(e.name, []).append((ref, *got))
            need.setdefault(e.robot, (e, {}))[1].setdefault(ref.name, got[0])
    jobs = [(e, list(docs.values())) for e, docs in need.values()]
    peaks = {f"{robot}|{ref}": pk for (robot, (_, docs)), found in zip(need.items(), _map(_peaks_job, jobs, workers),
                                                                        strict=True)
             for ref, pk in zip(docs, found, strict=True)}
    groups = [_group(e, placed_[e.name], conds, cat.seeded, peaks, spec) for e in players if e.name in placed_]
    return groups, skipped, peaks, conds


def _peaks_job(job: tuple[Entrant, list[dict]]) -> list[Peaks]:
    return nominal_peaks(*job)


def _group(e: Entrant, on: list[tuple[ReferenceDef, dict, Any]], conds: list[Condition], seeded: Condition,
           peaks: dict[str, Peaks], spec: LeagueSpec) -> Group:
    cells, notes, hashes = [], {}, [ROW_VERSION]
    for ref, doc, base in on:
        hashes.append(table_hash(base))
        for cond in conds:
            for s in range(spec.seeds):
                rng = cell_rng(spec.seed, e, ref.name, cond.name, s)
                pairs, why = cell_overrides(e, base, cond, seeded, peaks[f"{e.robot}|{ref.name}"], rng)
                if any(k == "sim.mode" for k, _ in pairs) or dict(pairs).get("sim.noise_std"):
                    pairs.append(("sim.noise_seed", 1000 * spec.seed + s))
                if s == 0:  # refused here, before anything runs
                    cell_scenario(doc, pairs, f"{e.name} on {ref.name} under {cond.name}")
                notes[cond.name] = why
                labels = {"pair": e.name, "robot": e.robot, "plant": e.plant, "controller": e.controller,
                          "family": e.family, "gains_from": e.gains_from, "reference": ref.name,
                          "condition": cond.name, "seed": s}
                cells.append((labels, pairs))
    g = Group(e, {ref.name: doc for ref, doc, _ in on}, cells, notes)
    hashes.append(json.dumps([g.docs, cells], sort_keys=True, default=str))
    g.key = hashlib.sha256(json.dumps(hashes).encode()).hexdigest()
    return g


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


def _init_worker() -> None:
    from neurotrack.infra.host import configure, import_jax

    import_jax()
    configure(store_programs=True)


def _map(fn: Any, jobs: list[Any], workers: int) -> Iterator[Any]:
    """``fn`` over ``jobs`` in order: here, or in ``workers`` spawned processes (XLA compiles on one thread: two
    processes compile two programs at once)."""
    if workers <= 1 or len(jobs) <= 1:
        yield from map(fn, jobs)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=multiprocessing.get_context("spawn"),
                             initializer=_init_worker) as pool:
        yield from pool.map(fn, jobs)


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


def default_workers() -> int:
    """One process a core (XLA compiles a program on one thread), at most 4."""
    return max(1, min(4, os.cpu_count() or 1))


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
            for g, (rows, c, r, n) in zip(todo, _map(run_group, todo, workers), strict=True):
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
