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

Every wait is bounded. ``cluster_chunks`` connects (``CONNECT_TIMEOUT_S``) and waits for a first worker
(``WORKER_TIMEOUT_S``) on entry, before the sweep writes anything. While chunks are pending it asks the
scheduler every ``WATCH_EVERY_S`` how many workers it has: when none is left, or the scheduler does not
answer, for ``WORKER_TIMEOUT_S``, the sweep ends with a ``ClusterError`` (exit 2) instead of waiting for
ever, and the chunks written so far stay on disk for a rerun. ``NEUROTRACK_DASK_TIMEOUT_S`` sets both
bounds at once (tests use a few seconds).
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
from collections.abc import Iterator
from typing import Any
from uuid import uuid4

from neurotrack.infra.errors import ClusterError, ConfigError, NeurotrackError
from neurotrack.infra.extras import extra_message
from neurotrack.workflows.sweep.chunks import compute_chunk

CONNECT_TIMEOUT_S = 20
WORKER_TIMEOUT_S = 60
TIMEOUT_ENV = "NEUROTRACK_DASK_TIMEOUT_S"
WATCH_EVERY_S = 1.0     # how often the scheduler is asked for its workers while chunks are pending
POLL_S = 0.05           # how often finished chunks are looked for
START_WORKERS = "start workers and rerun to resume"


def worker_report() -> dict[str, Any]:
    """What a worker runs: its neurotrack version (each run chooses its own precision, so that is all)."""
    import neurotrack

    return {"neurotrack": neurotrack.__version__}


def timeouts() -> tuple[float, float]:
    """(connect, worker) bounds in seconds: the defaults, or both ``NEUROTRACK_DASK_TIMEOUT_S``."""
    raw = os.environ.get(TIMEOUT_ENV, "").strip()
    if not raw:
        return CONNECT_TIMEOUT_S, WORKER_TIMEOUT_S
    try:
        value = float(raw)
    except ValueError:
        value = -1.0
    if not 0 < value < float("inf"):
        raise ConfigError(f"{TIMEOUT_ENV}={raw!r}: expected a positive number of seconds")
    return value, value


@contextlib.contextmanager
def cluster_chunks(address: str, manifest: dict[str, Any], missing: list[int]
                   ) -> Iterator[Iterator[tuple[int, list]]]:
    """(chunk index, rows) in completion order, computed by the workers of the scheduler at ``address``.

    The scheduler is reached and a worker checked on entry, so a sweep that cannot start fails before it
    writes anything; the client is closed on exit."""
    if not missing:
        yield iter(())
        return
    with connected(address) as (client, worker_s), \
            contextlib.closing(_stream(client, address, manifest, missing, worker_s)) as it:
        yield it


@contextlib.contextmanager
def connected(address: str) -> Iterator[tuple[Any, float]]:
    """(a Dask client of the scheduler at ``address``, the worker bound in seconds): reached within the connect
    bound, a first worker with this neurotrack version checked, closed quietly on exit (the sweep's and the
    tuner's clusters)."""
    connect_s, worker_s = timeouts()
    client = _connect(address, connect_s)
    try:
        _check_workers(client, address, worker_s)
        yield client, worker_s
    finally:
        _close(client)


def gather_bounded(client: Any, address: str, futures: list[Any], worker_s: float) -> list[Any]:
    """Each future's result, in order, once all are done; the wait bounded by the watchdog, every future cancelled
    on the way out (a failure, an interrupt)."""
    watch = _Watchdog(client, address, worker_s)
    try:
        while not all(f.done() for f in futures):
            watch.check()
            time.sleep(POLL_S)
        return [_rows(f, k, address) for k, f in enumerate(futures)]
    finally:
        for f in futures:
            with contextlib.suppress(Exception):
                f.cancel()


def results_in_order(client: Any, address: str, futures: list[Any], worker_s: float) -> Iterator[Any]:
    """Each future's result in order, each as soon as it and those before it are done (the league writes a group
    as it arrives); the wait bounded by the watchdog, every future cancelled on the way out."""
    watch = _Watchdog(client, address, worker_s)
    try:
        for k, f in enumerate(futures):
            while not f.done():
                watch.check()
                time.sleep(POLL_S)
            yield _rows(f, k, address)
    finally:
        for f in futures:
            with contextlib.suppress(Exception):
                f.cancel()


def _close(client: Any) -> None:
    """Close the client, bounded and quiet: with the scheduler lost, Dask would log its cancelled reconnection as
    a traceback under the sweep's one-line error."""
    log = logging.getLogger("distributed.client")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        with contextlib.suppress(Exception):
            client.close(timeout=10)
    finally:
        log.setLevel(level)


def _connect(address: str, timeout_s: float) -> Any:
    try:
        from distributed import Client
    except ImportError:
        raise ConfigError(extra_message("distributed", "--scheduler")) from None
    try:
        return Client(address, timeout=f"{timeout_s}s")
    except ValueError as exc:
        raise ConfigError(f"--scheduler {address}: not a scheduler address ({exc}); expected e.g. "
                          "tcp://127.0.0.1:8786") from None
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"--scheduler {address}: cannot connect within {timeout_s:g} s "
                          f"({type(exc).__name__}: {exc})") from None


def _stream(client: Any, address: str, manifest: dict[str, Any], missing: list[int], worker_s: float
            ) -> Iterator[tuple[int, list]]:
    """Submit every missing chunk, then yield each as it finishes; a watchdog bounds the wait for the next."""
    from distributed import as_completed

    tag = uuid4().hex[:8]
    futures = {client.submit(compute_chunk, manifest, c, key=f"neurotrack-sweep-{tag}-chunk-{c:05d}",
                             pure=False): c for c in missing}
    watch = _Watchdog(client, address, worker_s)
    try:
        pending = as_completed(futures, loop=client.loop)
        while not pending.is_empty():
            if not pending.has_ready():
                watch.check()
                time.sleep(POLL_S)
                continue
            for fut in pending.next_batch(block=False):
                yield futures[fut], _rows(fut, futures[fut], address)
    finally:
        for fut in futures:
            with contextlib.suppress(Exception):
                fut.cancel()


def _rows(fut: Any, c: int, address: str) -> list:
    """A finished future's rows; its failure as one line (a cancelled future: the scheduler was lost)."""
    if fut.cancelled():
        raise ClusterError(f"--scheduler {address}: lost the scheduler while chunk {c} was pending",
                           "restart it, start workers and rerun to resume")
    try:
        return fut.result()
    except NeurotrackError:
        raise
    except Exception as exc:
        raise NeurotrackError(f"chunk {c} failed on the cluster: {type(exc).__name__}: {exc}") from None


class _Watchdog:
    """Raises once the scheduler has had no worker, or has not answered, for ``timeout_s`` seconds, counted from
    the first ask that found none (never less than that after the last worker went)."""

    def __init__(self, client: Any, address: str, timeout_s: float) -> None:
        self.client, self.address, self.timeout_s = client, address, timeout_s
        self.last_asked = time.monotonic()
        self.none_since: float | None = None

    def check(self) -> None:
        now = time.monotonic()
        if now - self.last_asked < WATCH_EVERY_S:
            return
        self.last_asked = now
        n = _n_workers(self.client, min(self.timeout_s, 10.0))
        if n:
            self.none_since = None
            return
        self.none_since = now if self.none_since is None else self.none_since
        if time.monotonic() - self.none_since < self.timeout_s:
            return
        if n is None:
            raise ClusterError(f"--scheduler {self.address}: the scheduler has not answered for {self.timeout_s:g} s",
                               "restart it with workers and rerun to resume")
        raise ClusterError(f"--scheduler {self.address}: no worker left for {self.timeout_s:g} s", START_WORKERS)


def _n_workers(client: Any, timeout_s: float) -> int | None:
    """The scheduler's worker count; None when it does not answer within ``timeout_s`` (gone or hung)."""
    try:
        return len(client.nthreads(callback_timeout=timeout_s))
    except Exception:
        return None


def _check_workers(client: Any, address: str, timeout_s: float) -> None:
    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except TimeoutError:
        raise ClusterError(f"--scheduler {address}: no worker joined within {timeout_s:g} s", START_WORKERS) from None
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
