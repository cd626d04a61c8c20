"""The same sweep on a Dask cluster: ``neurotrack sweep ... --scheduler tcp://HOST:PORT``.

Why Dask distributed: it is an existing, maintained distributed engine that is plain Python (no
JVM, no cluster manager), it is in this project's environment already (``dask[distributed]`` is in
the ``dev`` and ``distributed`` extras), and its ``dask scheduler`` / ``dask worker`` processes (or a
``LocalCluster``) make a real multi-process cluster on 127.0.0.1, so the tests exercise the real
network path rather than a mock. Ray would add a large runtime for no gain here, and
``concurrent.futures`` stops at one machine.

How: each missing chunk is one task, ``compute_chunk(manifest, index)`` – a top-level function of
plain data, so it pickles by reference and the worker imports neurotrack itself (each run traces in
its own precision there as here). Each worker compiles the chunk program once and reuses it for every chunk it gets.
The client receives rows with ``as_completed`` and writes each chunk's file at once, so the chunks
finished before an interruption survive it, exactly as in-process. A worker whose neurotrack resolves
the scenario differently (another version) is caught by the manifest's scenario hash. Rows equal the
in-process ones bit for bit when workers run on the same kind of CPU as the client's XLA build.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any
from uuid import uuid4

from neurotrack.errors import ConfigError, NeurotrackError
from neurotrack.workflows.sweep.chunks import compute_chunk

CONNECT_TIMEOUT_S = 20
WORKER_TIMEOUT_S = 60


def worker_report() -> dict[str, Any]:
    """What a worker runs: its neurotrack version (each run chooses its own precision, so that is all)."""
    import neurotrack

    return {"neurotrack": neurotrack.__version__}


def chunks_on_cluster(address: str, manifest: dict[str, Any], missing: list[int]) -> Iterator[tuple[int, list]]:
    """(chunk index, rows) in completion order, computed by the workers of the scheduler at ``address``."""
    if not missing:
        return
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ConfigError("--scheduler needs Dask: pip install 'neurotrack[distributed]'") from None

    try:
        client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(f"--scheduler {address}: cannot connect ({type(exc).__name__}: {exc})") from None
    futures: dict[Any, int] = {}
    try:
        _check_workers(client, address)
        tag = uuid4().hex[:8]
        futures = {client.submit(compute_chunk, manifest, c, key=f"neurotrack-sweep-{tag}-chunk-{c:05d}",
                                 pure=False): c for c in missing}
        for fut in as_completed(futures):
            c = futures[fut]
            try:
                rows = fut.result()
            except NeurotrackError:
                raise
            except Exception as exc:
                raise NeurotrackError(f"chunk {c} failed on the cluster: {type(exc).__name__}: {exc}") from None
            yield c, rows
    finally:
        for fut in futures:
            fut.cancel()
        client.close(timeout=10)


def _check_workers(client: Any, address: str) -> None:
    try:
        client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
    except TimeoutError:
        raise NeurotrackError(f"--scheduler {address}: no worker joined within {WORKER_TIMEOUT_S} s") from None
    try:
        reports = client.run(worker_report)
    except Exception as exc:
        raise NeurotrackError(f"--scheduler {address}: a worker cannot run neurotrack ({type(exc).__name__}: "
                              f"{exc}); install it on every worker") from None
    import neurotrack

    for worker, rep in reports.items():
        if rep["neurotrack"] != neurotrack.__version__:
            raise NeurotrackError(f"--scheduler {address}: worker {worker} has neurotrack {rep['neurotrack']}, "
                                  f"this client {neurotrack.__version__}")
