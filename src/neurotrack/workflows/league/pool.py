"""Jobs in worker processes: XLA compiles a program on one thread, so two processes compile two at once."""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import Any


def default_workers() -> int:
    """One process a core (XLA compiles a program on one thread), at most 4."""
    return max(1, min(4, os.cpu_count() or 1))


def _init_worker() -> None:
    from neurotrack.infra.host import configure, import_jax

    import_jax()
    configure(store_programs=True)


def map_jobs(fn: Any, jobs: list[Any], workers: int) -> Iterator[Any]:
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
