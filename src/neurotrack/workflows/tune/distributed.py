"""A study's runs on a Dask cluster: ``neurotrack tune ... --scheduler tcp://HOST:PORT``.

The sweep's Dask path (``workflows.sweep.distributed``: connecting within a bound, waiting for a first
worker, checking the workers' neurotrack version, a watchdog that ends the wait when no worker is left,
a quiet close) carries a study's calls: each call of a stage (``evaluate.compute_call(spec, items, call)``,
plain data) is one task, and this process asks Optuna, gathers the rows in order and tells Optuna, so the
study's storage is touched by this process alone (the same storage as without ``--scheduler``). A cluster
that is lost mid-batch ends the study with one line; the trials of that batch stay RUNNING in the storage
and a rerun evaluates them again (``study``).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any
from uuid import uuid4

from neurotrack.workflows.sweep.distributed import connected, gather_bounded
from neurotrack.workflows.tune.evaluate import Item, compute_call

ClusterCall = Callable[[dict[str, Any], list[list[Item]], int], list[list[dict[str, Any]]]]


@contextlib.contextmanager
def cluster_runner(address: str) -> Iterator[ClusterCall]:
    """A function running chunks of items on the cluster at ``address`` (reached and checked on entry)."""
    with connected(address) as (client, worker_s):
        tag = uuid4().hex[:8]
        counter = iter(range(1 << 62))

        def run(spec: dict[str, Any], chunks: list[list[Item]], call: int) -> list[list[dict[str, Any]]]:
            futures = [client.submit(compute_call, spec, chunk, call, key=f"neurotrack-tune-{tag}-{next(counter):06d}",
                                     pure=False) for chunk in chunks]
            return gather_bounded(client, address, futures, worker_s)

        yield run
