"""A run's figures drawn in a process of their own, started with the command line, off the run's path.

A warm ``neurotrack run NAME --out DIR`` spends ≈ 1.2 s importing JAX and neurotrack and running; drawn in the
same process its figures cost about as much again (importing matplotlib ≈ 0.4 s, then ≈ 0.15 s a figure, all of
it matplotlib's Python: ticks, text, layout). So ``neurotrack.cli.entry`` calls ``prestart`` first, when its
arguments are those of a run that saves figures and a core is idle: a process starts (``python``
on this process's ``sys.path``, at a lower priority, ``NICE``), imports matplotlib and draws a small figure
(fonts, the mathtext parser) on an idle core while this one imports JAX and runs, then says it is ready.
``plotting.start_figures`` then ``submit``s the figures' data (``figures.FigureData``: arrays and labels, nothing
of JAX) and the run's files are written meanwhile; the process forks once, the two draw their shares
(``figures.weight``) at once, and it answers when every file is written and closed. ``collect`` returns those
paths, or None when there was no such process or it failed in any way, and the caller then draws them itself (an
error is raised where it happens, with its traceback). A process not yet ready when the run is done had no idle
core (a loaded machine): it is ended and the figures are drawn in the command's process, which is then quicker.

It ignores Ctrl-C (its parent's to handle) and ends at the end of its input: a parent that ends, or is killed,
without handing it a job ends it too. A parent that gives up (an error, Ctrl-C) ends it and its fork with
``discard`` before the output directory is removed, so nothing is written there afterwards; its fork ends with it
however it ends (``_end_with``).
It starts only where a core is idle when the command starts (``idle_core``): on a loaded machine the figures
are drawn in the command's process, which is then quicker than two processes taking turns on the same cores.
``NEUROTRACK_FIGURE_WORKER=0`` turns it off (the figures are drawn in the command's process), ``=1`` starts it
whatever the load.
"""
from __future__ import annotations

import atexit
import contextlib
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import threading
import time
import traceback
import warnings
from pathlib import Path
from typing import IO, Any

ENV = "NEUROTRACK_FIGURE_WORKER"  # "0": never; "1": for every run that saves figures; unset: when a core is idle
READY = b"R"      # what the figure process writes once warmed up
NICE = 10         # below the command's priority: where no core is idle it takes little from the run
_HEADER = struct.Struct("<Q")

_worker: subprocess.Popen | None = None
last_times: dict[str, Any] = {}  # the figure process's own phases, of its last answer (for the benchmark)


def wants_figures(argv: list[str]) -> bool:
    """Whether the command line ``argv`` (without the program) is a run that saves figures: ``run`` with
    ``--out`` and neither ``--no-plots`` nor ``--help``."""
    return (bool(argv) and argv[0] == "run" and any(a == "--out" or a.startswith("--out=") for a in argv[1:])
            and not any(a in ("--no-plots", "--help") for a in argv[1:]))


def prestart(argv: list[str]) -> bool:
    """Start the figure process when ``argv`` saves figures, this process may run on two cores or more, and
    one of them is idle now (``idle_core``; ``NEUROTRACK_FIGURE_WORKER=1``: whether or not, ``=0``: never); whether
    one was started."""
    global _worker
    choice = os.environ.get(ENV, "")
    if (_worker is not None or choice == "0" or not wants_figures(argv) or _cores() < 2 or os.name != "posix"
            or (choice != "1" and not idle_core())):
        return False  # (without a core of its own a second process only takes turns with this one)
    env = {**os.environ, "MPLBACKEND": os.environ.get("MPLBACKEND", "Agg")}
    # one thread: it forks, and draws nothing multithreaded
    env.update({k: "1" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")})
    code = (f"import os, sys; os.nice({NICE}); sys.path[:] = {sys.path!r}; "
            "from neurotrack.results.figure_worker import main; main()")
    try:
        _worker = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                   stderr=subprocess.DEVNULL, env=env, close_fds=True)
    except OSError:
        return False
    atexit.register(discard)
    return True


def idle_core(samples: int = 3, gap_s: float = 0.001) -> bool:
    """Whether a core is idle now, besides this process's: fewer tasks are running than there are cores
    (Linux's count of runnable tasks, ``/proc/loadavg``, this process among them) in any of ``samples`` looks
    ``gap_s`` apart: one look can catch another task's moment on a core (a process ending, the kernel's own),
    and a machine that is busy stays so over the 2 ms. Elsewhere the load average of the last minute."""
    for i in range(samples):
        running = _running()
        if running is None:
            return os.getloadavg()[0] < _cores() - 1
        if running < _cores():
            return True
        if i + 1 < samples:
            time.sleep(gap_s)
    return False


def _running() -> int | None:
    """Runnable tasks now (``/proc/loadavg``'s fourth field, before its slash), or None where there is none."""
    try:
        with open("/proc/loadavg") as f:
            return int(f.read().split()[3].split("/")[0])
    except (OSError, ValueError, IndexError):
        return None


def discard() -> None:
    """End the figure process (and its fork), if one is running; it draws nothing more."""
    global _worker
    proc, _worker = _worker, None
    if proc is None:
        return
    if proc.poll() is None:
        proc.terminate()  # it ends its fork, then itself
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    for stream in (proc.stdin, proc.stdout):  # after: a job still being written fails, and lets go of the pipe
        with contextlib.suppress(OSError, ValueError):
            stream.close()


def submit(data: Any, out: Path) -> bool:
    """Hand the figures of ``data`` to the figure process, to be saved into ``out`` (``collect`` waits for them);
    whether there is such a process to draw them. It draws once: a second call returns False."""
    proc = _worker
    if proc is None or getattr(proc, "submitted", False):
        return False
    if not ready():  # it had no idle core to warm up on: drawing here is quicker than waiting for it
        discard()
        return False
    try:
        blob = pickle.dumps((data, str(out)), protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PickleError, TypeError, AttributeError):
        discard()
        return False
    # written by a thread: the pipe holds 64 KiB, and a process still warming up reads it only then, while
    # this one has its files to write meanwhile
    writer = threading.Thread(target=_write_job, args=(proc, blob), name="figure-job", daemon=True)
    writer.start()
    proc.submitted = True  # type: ignore[attr-defined]
    return True


def ready(timeout: float = 0.0) -> bool:
    """Whether the figure process has warmed up (it wrote ``READY``), waiting for it at most ``timeout`` s."""
    proc = _worker
    if proc is None:
        return False
    if getattr(proc, "warm", False):
        return True
    try:
        if not select.select([proc.stdout], [], [], timeout)[0] or proc.stdout.read(len(READY)) != READY:
            return False
    except (OSError, ValueError):
        return False
    proc.warm = True  # type: ignore[attr-defined]
    return True


def _write_job(proc: subprocess.Popen, blob: bytes) -> None:
    with contextlib.suppress(OSError, ValueError):  # it ended (its answer says so) or was discarded
        proc.stdin.write(_HEADER.pack(len(blob)) + blob)
        proc.stdin.close()


def collect() -> list[Path] | None:
    """The paths of the figures ``submit`` handed over, in ``figures.FIGURES``' order, once every one is written
    and closed; None (nothing to rely on: draw them here) when none were handed over or the process failed."""
    proc = _worker
    if proc is None or not getattr(proc, "submitted", False):
        return None
    try:
        reply = _receive(proc.stdout)
        proc.wait()
    except (OSError, EOFError, ValueError, pickle.PickleError):
        reply = None
    finally:
        discard()  # on the way out too: Ctrl-C while it draws ends it before the output directory is removed
    if isinstance(reply, dict):
        last_times.clear()
        last_times.update(reply.get("times", {}))
    if not isinstance(reply, dict) or reply.get("error") is not None:
        return None
    paths = [Path(p) for p in reply["paths"]]
    if not all(p.is_file() for p in paths):
        return None
    for category, message in reply.get("warnings", ()):  # what matplotlib said there is said here
        warnings.warn(message, _category(category), stacklevel=2)
    return paths


def render(data: Any, out: Path) -> list[Path] | None:
    """``submit`` and ``collect``: the paths, or None when there is no figure process or it failed."""
    return collect() if submit(data, out) else None


def _category(name: str) -> type[Warning]:
    import builtins

    cls = getattr(builtins, name, None)
    return cls if isinstance(cls, type) and issubclass(cls, Warning) else UserWarning


def _send(stream: IO[bytes], obj: Any) -> None:
    blob = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_HEADER.pack(len(blob)) + blob)
    stream.flush()


def _receive(stream: IO[bytes]) -> Any:
    """One object of ``_send``; None at the end of the stream."""
    head = _read_exactly(stream, _HEADER.size)
    if head is None:
        return None
    blob = _read_exactly(stream, _HEADER.unpack(head)[0])
    if blob is None:
        raise EOFError("the figure process ended mid-message")
    return pickle.loads(blob)


def _read_exactly(stream: IO[bytes], n: int) -> bytes | None:
    chunks, left = [], n
    while left:
        chunk = stream.read(left)
        if not chunk:
            return None
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


# ---- the figure process ----

def _warm_up() -> None:
    """What the first figure of a process pays once: matplotlib's import, the fonts, the mathtext parser (a
    log axis's tick labels), a PNG written."""
    import io

    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(2, 2))
    axes[0].semilogy([0.0, 1.0], [1e-3, 1.0], label="a")
    axes[0].legend(fontsize=8)
    axes[0].set_title("warm (s)")
    axes[1].plot([0.0, 1.0], [0.0, 1.0])
    fig.tight_layout()
    fig.savefig(io.BytesIO(), dpi=20)
    plt.close(fig)


def _draw(data: Any, out: Path, names: list[str]) -> dict[str, Any]:
    """Draw ``names``: {"paths", "warnings", "error"} (a traceback, or None)."""
    from neurotrack.results.figures import draw_all

    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        try:
            paths = [str(p) for p in draw_all(data, out, names)]
            error = None
        except BaseException:  # noqa: BLE001  (said to the parent, which draws them itself)
            paths, error = [], traceback.format_exc()
    return {"paths": paths, "error": error, "draw_s": [time.perf_counter() - start],
            "warnings": [(type(w.message).__name__, str(w.message)) for w in caught]}


def split(names: list[str], weights: list[int]) -> tuple[list[str], list[str]]:
    """``names`` in two shares whose heavier one is as light as can be (every way of sharing them tried: a run has
    six figures at most), each in its order in ``names``; the first share is the heavier."""
    total = sum(weights)

    def heavier(mask: int) -> tuple[int, int, int]:  # the heavier share of the names in ``mask`` and the others
        load = sum(w for i, w in enumerate(weights) if mask >> i & 1)
        return max(load, total - load), -load, mask

    best = min(range(2 ** len(names)), key=heavier)
    mine = [n for i, n in enumerate(names) if best >> i & 1]
    return mine, [n for i, n in enumerate(names) if not best >> i & 1]


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _render_job(data: Any, out: Path) -> dict[str, Any]:
    """All figures of ``data``: in two processes (this one and a fork) where there are two cores."""
    from neurotrack.results.figures import figure_names, weight

    names = figure_names(data)
    if len(names) < 2 or _cores() < 2 or not hasattr(os, "fork"):
        return _draw(data, out, names)
    mine, theirs = split(names, [weight(data, n) for n in names])
    read, write = os.pipe()
    global _fork
    # the parent's end (SIGTERM, _terminated) waits until the fork is known, or the fork would outlive it
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    parent = os.getpid()
    try:
        pid = os.fork()
    except OSError:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        raise
    if pid == 0:  # the fork: its share, its answer, and out without any of the parent's exit handlers
        _end_with(parent)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        os.close(read)
        try:
            with os.fdopen(write, "wb") as w:
                _send(w, _draw(data, out, theirs))
        finally:
            os._exit(0)
    _fork = pid
    signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a SIGTERM that came meanwhile ends the fork, then this
    os.close(write)
    try:
        ours = _draw(data, out, mine)
        with os.fdopen(read, "rb") as r:
            their = _receive(r)
    finally:
        os.waitpid(pid, 0)
        _fork = None
    if not isinstance(their, dict):
        their = {"paths": [], "error": "the figure process's fork ended without an answer", "warnings": []}
    done = {Path(p).stem: p for p in [*ours["paths"], *their["paths"]]}
    return {"paths": [done[n] for n in names if n in done], "error": ours["error"] or their["error"],
            "draw_s": ours["draw_s"] + their.get("draw_s", []), "warnings": ours["warnings"] + their["warnings"]}


_fork: int | None = None
_PR_SET_PDEATHSIG = 1  # prctl(2)


def _end_with(parent: int) -> None:
    """The fork ends when the figure process ends, even killed (SIGKILL: no handler of its runs): Linux sends the
    fork SIGKILL then (``prctl(PR_SET_PDEATHSIG)``); one already gone by now ends it here."""
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL))
    if os.getppid() != parent:
        os._exit(0)


def _terminated(signum: int, frame: object) -> None:
    """The parent gave up: the fork ends with this process, before either writes anything more."""
    if _fork is not None:
        try:
            os.kill(_fork, signal.SIGKILL)
            os.waitpid(_fork, 0)
        except OSError:
            pass
    os._exit(1)


def main() -> None:
    """The figure process: warm up, take one job from stdin, draw it, answer on stdout, end."""
    started = time.perf_counter()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, _terminated)
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr  # what anything prints stays out of the answer
    with contextlib.suppress(Exception):  # the job then fails the same way, and says so
        _warm_up()
    ready = time.perf_counter()
    stdout.write(READY)
    stdout.flush()
    job = _receive(stdin)
    if job is None:  # the parent ended without a job
        os._exit(0)
    got = time.perf_counter()
    data, out = job
    try:
        reply = _render_job(data, Path(out))
    except BaseException:  # noqa: BLE001
        reply = {"paths": [], "error": traceback.format_exc(), "warnings": []}
    # its own phases, for the benchmark (scripts/startup.py --figures), from the start of main()
    reply["times"] = {"warm_up_s": ready - started, "waited_s": got - ready, "draw_s": reply.get("draw_s", []),
                      "total_s": time.perf_counter() - started}
    _send(stdout, reply)
    os._exit(0)
