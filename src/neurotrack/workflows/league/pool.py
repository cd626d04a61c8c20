"""Jobs in worker processes: XLA compiles a program on one thread, so two processes compile two at once; or on a
Dask cluster (``--scheduler``: the sweep's connection, worker check and bounded waits, ``sweep.distributed``)."""

from __future__ import annotations

import gc
import os
from collections.abc import Iterator
from typing import Any


def default_workers() -> int:
    """One process a core (XLA compiles a program on one thread), at most 4."""
    return max(1, min(4, os.cpu_count() or 1))


def _init_worker() -> None:
    """A process's settings for the league's jobs: JAX imported as the command line does, the program store on
    (the command line's processes and the Dask workers keep and find the same programs)."""
    from neurotrack.infra.host import configure, import_jax

    import_jax()
    configure(store_programs=True)


# A league process's garbage is nearly all freed by reference counting; at Python's default thresholds the cyclic
# collector ran thousands of times while it traced its programs, for a visible share of its time (docs/benchmarks.md).
TRACING_GC_THRESHOLDS = (20000, 20, 100)


def _init_process() -> None:
    """A spawned league process: ``_init_worker``, and the collector for tracing: what the imports made is frozen
    (never scanned again) and a collection runs after 20000 allocations, not 700."""
    _init_worker()
    gc.freeze()
    gc.set_threshold(*TRACING_GC_THRESHOLDS)


def _on_worker(fn: Any, job: Any) -> Any:
    """``fn(job)`` on a Dask worker, with the settings of this module's processes (``_init_worker``): without the
    store, a worker would compile again every program the command line's processes stored."""
    _init_worker()
    return fn(job)


def map_jobs(fn: Any, jobs: list[Any], workers: int, scheduler: str | None = None) -> Iterator[Any]:
    """``fn`` over ``jobs`` in order: here, in ``workers`` spawned processes (XLA compiles on one thread: two
    processes compile two programs at once), or as one task a job on the Dask cluster at ``scheduler``."""
    if scheduler is not None:
        yield from _on_cluster(fn, jobs, scheduler)
        return
    if workers <= 1 or len(jobs) <= 1:
        yield from map(fn, jobs)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=multiprocessing.get_context("spawn"),
                             initializer=_init_process) as pool:
        yield from pool.map(fn, jobs)


def _on_cluster(fn: Any, jobs: list[Any], address: str) -> Iterator[Any]:
    if not jobs:
        return
    from uuid import uuid4

    from neurotrack.workflows.sweep.distributed import connected, results_in_order

    tag = uuid4().hex[:8]
    with connected(address) as (client, worker_s):
        futures = [client.submit(_on_worker, fn, job, key=f"neurotrack-league-{tag}-{i:05d}", pure=False)
                   for i, job in enumerate(jobs)]
        yield from results_in_order(client, address, futures, worker_s)
