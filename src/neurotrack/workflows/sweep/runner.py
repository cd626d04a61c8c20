"""Run a sweep: chunks of samples, each one vmapped ``run_batch``, written as they finish; resumable.

Every chunk is one batch of ``chunk_size`` runs (at most ``--chunk``, balanced; the last chunk padded
with copies of its last sample, whose results are dropped), so a whole sweep compiles one program per
process. A chunk is computed by
``compute_chunk(manifest, index)`` – in this process, or on a Dask worker (``--scheduler``); either
way this process writes the chunk's Parquet file as soon as its rows arrive. A rerun with the same
``--out`` and the same spec skips every chunk already on disk; a different spec is refused.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from neurotrack.errors import ConfigError
from neurotrack.results import Result
from neurotrack.workflows.sweep.chunks import chunk_results, chunk_rows, replay_result
from neurotrack.workflows.sweep.manifest import SweepManifest
from neurotrack.workflows.sweep.sampling import SweepPlan
from neurotrack.workflows.sweep.store import SweepStore
from neurotrack.workflows.sweep.summary import plot_histograms, summarize
from neurotrack.workflows.sweep.validate import validate_plan


@dataclass
class SweepOutcome:
    out: Path
    rows: pd.DataFrame
    summary: dict[str, Any]
    files: list[Path] = field(default_factory=list)


def run_sweep(manifest: SweepManifest, out: str | Path, scheduler: str | None = None, plots: bool = True,
              console: Console | None = None) -> SweepOutcome:
    """Validate, resume or start the sweep in ``out``, compute the missing chunks, summarize."""
    t0 = time.perf_counter()
    plan = SweepPlan(manifest)
    validate_plan(plan)
    store = SweepStore(out)
    with store.lock():
        _adopt_manifest(store, manifest)
        done = store.done_chunks(manifest)
        missing = [c for c in range(manifest.n_chunks) if c not in done]
        kept: dict[int, Result] = {}
        if scheduler is None:
            stream: Iterable[tuple[int, list[dict]]] = _local_chunks(plan, missing, kept)
        else:
            from neurotrack.workflows.sweep.distributed import chunks_on_cluster

            stream = chunks_on_cluster(scheduler, manifest.to_dict(), missing)
        with contextlib.closing(iter(stream)) as it:
            _drain(it, store, manifest, done, console or Console(stderr=True))
        rows = store.read_rows(manifest)
        files = store.write_runs(rows)
        summary = summarize(rows, manifest.scenario)
        if plots:
            files += _figures(plan, rows, summary, store.out, kept)
        summary["run"] = {"chunks": manifest.n_chunks, "chunk_size": manifest.chunk_size,
                          "chunks_computed": len(missing), "chunks_resumed": len(done), "scheduler": scheduler,
                          "wall_time_s": time.perf_counter() - t0}
        (store.out / "summary.json").write_text(json.dumps(summary, indent=2))
        files.append(store.out / "summary.json")
    return SweepOutcome(out=store.out, rows=rows, summary=summary, files=files)


def _local_chunks(plan: SweepPlan, missing: list[int], kept: dict[int, Result]
                  ) -> Iterator[tuple[int, list[dict]]]:
    """Chunks computed in this process; each chunk's own worst run is kept, so the worst-case figures need
    no replay (the sweep's worst is the worst of the chunks' worsts, by the same rule)."""
    for c in missing:
        pairs = chunk_results(plan, c)
        rows = chunk_rows(plan, pairs)
        worst = summarize(pd.DataFrame(rows), plan.manifest.scenario)["worst"]
        if worst is not None:  # copied out: a view would keep the whole chunk's records alive
            r = dict(pairs)[worst["sample"]]
            kept[worst["sample"]] = dataclasses.replace(r, signals={k: v.copy() for k, v in r.signals.items()})
        yield c, rows


def _adopt_manifest(store: SweepStore, manifest: SweepManifest) -> None:
    old = store.read_manifest()
    if old is None:
        store.write_manifest(manifest)
        return
    diff = old.differences(manifest)
    if diff:
        raise ConfigError(f"{store.out}: holds a different sweep ({'; '.join(diff)}); use another --out or "
                          "delete that directory")


def _drain(stream: Iterator[tuple[int, list[dict]]], store: SweepStore, manifest: SweepManifest, done: set[int],
           console: Console) -> None:
    """Write each chunk as it arrives; the progress bar counts samples and chunks."""
    columns = (TextColumn("sweep {task.description}"), BarColumn(), MofNCompleteColumn(),
               TextColumn("samples · chunks {task.fields[chunks]}"), TimeElapsedColumn(), TimeRemainingColumn())
    n_done = len(done)
    done_samples = sum(len(manifest.chunk_range(c)) for c in done)
    with Progress(*columns, console=console, transient=False) as progress:
        task = progress.add_task(manifest.scenario, total=manifest.samples, completed=done_samples,
                                 chunks=f"{n_done}/{manifest.n_chunks}")
        for c, rows in stream:
            store.write_chunk(c, rows)
            n_done += 1
            progress.update(task, advance=len(rows), chunks=f"{n_done}/{manifest.n_chunks}")


def _figures(plan: SweepPlan, rows: pd.DataFrame, summary: dict[str, Any], out: Path,
             kept: dict[int, Result]) -> list[Path]:
    files = [plot_histograms(rows, summary, out)]
    worst = summary["worst"]
    if worst is not None:
        s = worst["sample"]
        result = kept[s] if s in kept else replay_result(plan, s)
        files += result.save(out / "worst", plots=False)
        label = f"{result.scenario} · sample {s}"  # titles the figures
        files += dataclasses.replace(result, scenario=label).plot(out / "worst")
    return files
