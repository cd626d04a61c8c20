#!/usr/bin/env python3
"""Start-up of ``neurotrack run NAME --no-plots`` for every bundled scenario, cold and warm.

Each measurement is a fresh process with ``NEUROTRACK_CACHE_DIR`` pointing at a new, empty directory (and no
``XLA_FLAGS``): *cold* is the first process (everything compiled, the executables stored), *warm* the next
ones (the executables loaded from that directory: the command line's program store, and, with
``NEUROTRACK_NO_STORE=1``, JAX's cache alone). The table gives the whole process's wall time, the same less the
run itself, and the compile time the run reports ("program": the store's key and load, or JAX's tracing,
lowering and compiling or loading). ``--phases``
adds, per scenario, where one more warm process spends its time (imports, building the scenario, JAX's
tracing, lowering and backend compile or cache load, the run, the rest). ``--batch N ...`` measures the
compile time of ``N`` perturbed runs of ``--batch-scenario`` as one batch (no cache).

``--figures`` measures instead ``neurotrack run NAME --out DIR``, the run with its files and figures, as a user
runs it: each variant a fresh process, in turn (the machine's drift hits them all), ``--repeat`` times, on a
cache the variant's own untimed first process filled (the store's key covers neurotrack's code, so each source
tree has its entries): ``--no-plots``; ``--out`` (the figures drawn by the figure process,
``neurotrack.results.figure_worker``, where a core is idle); the same with ``NEUROTRACK_FIGURE_WORKER=1`` (the
figure process whatever the load) and ``=0`` (drawn in the command's process); and, with ``--before SRC``,
``--out`` with another tree's package (the code before a change). Then the cold first process of each (a new,
empty cache; ``--cold`` of them), and where one warm process with ``--out`` spends its time, with the figure
process and without (the Python equivalent of the command, instrumented).

    python scripts/startup.py [--scenarios NAME ...] [--warm 2] [--phases] [--batch 100 1000] [--out runs/startup.md]
    python scripts/startup.py --figures [--scenarios wmr-mlp-computed-torque] [--repeat 7] [--cold 2] \
        [--before /tmp/before/src] [--out docs/bench/first_run.md]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

TIMES = re.compile(r"compile ([0-9.]+) s · run ([0-9.]+) s")

PHASES = r"""
import contextlib, io, json, sys, time
t0 = time.perf_counter()
from neurotrack.infra.host import configure, import_jax, stores_programs
import_jax()  # as the command line does
import jax
import jax.monitoring
configure(store_programs=True)  # as the command line does (NEUROTRACK_NO_STORE=1 turns it off)
if stores_programs():  # and loads ahead what the last such process used
    from neurotrack.sim.stored_programs import load_ahead
    load_ahead("startup.py phases\0" + sys.argv[1])
t1 = time.perf_counter()
import neurotrack.cli  # noqa: F401  (the modules `neurotrack run` loads)
from neurotrack.commands._console import print_run
from neurotrack.results.runner import run_scenario
from neurotrack.scenarios import load_scenario
t2 = time.perf_counter()
spans = {}
jax.monitoring.register_event_duration_secs_listener(
    lambda event, secs, **kw: spans.__setitem__(event, spans.get(event, 0.0) + secs))
jax.config.update("jax_enable_x64", True)
sc = load_scenario(sys.argv[1], [])
t3 = time.perf_counter()
res = run_scenario(sc)
t4 = time.perf_counter()
with contextlib.redirect_stdout(io.StringIO()):
    print_run(res.metrics())
t5 = time.perf_counter()
ev = "/jax/core/compile/"
print(json.dumps({"jax import": t1 - t0, "neurotrack import": t2 - t1, "build": t3 - t2,
                  "trace": spans.get(ev + "jaxpr_trace_duration", 0.0),
                  "lower": spans.get(ev + "jaxpr_to_mlir_module_duration", 0.0),
                  "compile/load": spans.get(ev + "backend_compile_duration", 0.0),
                  "program": res.compile_time_s, "run": res.wall_time_s, "run_scenario": t4 - t3,
                  "metrics+print": t5 - t4, "total": t5 - t0}))
"""

BATCH = r"""
import json, sys
from neurotrack.infra.host import configure
configure()
from neurotrack.results.runner import run_batch
from neurotrack.scenarios.loader import apply_overrides, build_scenario, find_scenario
name, n, extra = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
doc = find_scenario(name)
mass = float(doc["plant"]["mass"])
scs = [build_scenario(apply_overrides(doc, [*extra, f"plant.mass={mass * (0.9 + 0.2 * i / max(n - 1, 1))}"]))
       for i in range(n)]
res = run_batch(scs)
print(json.dumps({"compile": res[0].compile_time_s, "run": res[0].wall_time_s * n}))
"""


FIGURE_PHASES = r"""
import os, sys, time
t0 = time.perf_counter()
name, out, worker = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
argv = ["run", name, "--out", out]
if worker:  # as neurotrack.cli.entry does
    from neurotrack.results.figure_worker import prestart
    prestart(argv)
from neurotrack.infra.host import configure, import_jax, stores_programs
import_jax()
import jax
configure(store_programs=True)
if stores_programs():
    from neurotrack.sim.stored_programs import load_ahead
    load_ahead("startup.py figures\0" + name)
os.environ.setdefault("MPLBACKEND", "Agg")
jax.config.update("jax_enable_x64", True)
t1 = time.perf_counter()
import contextlib, io, json
import neurotrack.cli  # noqa: F401  (the modules `neurotrack run` loads)
from neurotrack.commands._console import print_run
from neurotrack.infra.outdir import output_dir
from neurotrack.results import figure_worker, figures, plotting, result
from neurotrack.results.runner import run_scenario
from neurotrack.scenarios import load_scenario
t2 = time.perf_counter()
spans = {}

def timed(key, fn):
    def wrapped(*a, **k):
        s = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            spans[key] = spans.get(key, 0.0) + time.perf_counter() - s
    return wrapped

plotting.start_figures = timed("figure data + hand-over", plotting.start_figures)
plotting.figure_data = timed("figure data", plotting.figure_data)
result.write_csv = timed("csv", result.write_csv)
figure_worker.collect = timed("wait for the figure process", figure_worker.collect)
save = figures.save_figure

def save_timed(fig, out, fname, made, framed=False):  # in this process: each figure's layout and save
    s = time.perf_counter()
    if not framed:  # (a framed figure's fixed frame is laid out as it is saved)
        fig.tight_layout()
        fig.tight_layout = lambda: None
    spans[f"{fname}: layout"] = time.perf_counter() - s
    s = time.perf_counter()
    save(fig, out, fname, made, framed=framed)
    spans[f"{fname}: save"] = time.perf_counter() - s

figures.save_figure = save_timed
draw = figures.draw

def draw_timed(d, fname):
    if "matplotlib import" not in spans:
        s = time.perf_counter()
        import matplotlib.pyplot  # noqa: F401
        spans["matplotlib import"] = time.perf_counter() - s
    s = time.perf_counter()
    try:
        return draw(d, fname)
    finally:
        spans[f"{fname}: build"] = time.perf_counter() - s

figures.draw = draw_timed
sc = load_scenario(name, [])
t3 = time.perf_counter()
res = run_scenario(sc)
t4 = time.perf_counter()
with contextlib.redirect_stdout(io.StringIO()):
    print_run(res.metrics())
t5 = time.perf_counter()
with output_dir(out) as tmp:
    written = res.save(tmp, plots=True)
t6 = time.perf_counter()
assert all((__import__("pathlib").Path(out) / p.name).is_file() for p in written)
print(json.dumps({"imports (jax)": t1 - t0, "imports (neurotrack)": t2 - t1, "build": t3 - t2,
                  "program": res.compile_time_s, "run": res.wall_time_s, "run_scenario": t4 - t3,
                  "metrics + print": t5 - t4, "save (files + figures)": t6 - t5, **spans,
                  "worker": dict(figure_worker.last_times), "total": t6 - t0}), flush=True)
os._exit(0)
"""

VARIANTS = {"--no-plots": (["--no-plots"], {}), "--out": ([], {}),
            "--out, figure process whatever the load": ([], {"NEUROTRACK_FIGURE_WORKER": "1"}),
            "--out, figures in-process": ([], {"NEUROTRACK_FIGURE_WORKER": "0"})}


def _env(cache: Path | None, store: bool = True) -> dict[str, str]:
    """This environment less XLA_FLAGS, with the cache in ``cache`` (or none), the program store on or off, and
    .pyc files read and written as a user's Python does (pip compiles an installed package's, an editable
    install's are written on its first import): an environment that sets PYTHONDONTWRITEBYTECODE (a sandbox's)
    compiles every module of a source tree at every start."""
    drop = ("XLA_FLAGS", "NEUROTRACK_NO_CACHE", "NEUROTRACK_CACHE_DIR", "NEUROTRACK_NO_STORE",
            "PYTHONDONTWRITEBYTECODE")
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env["COLUMNS"] = "200"  # the metrics line on one line
    if cache is None:
        env["NEUROTRACK_NO_CACHE"] = "1"
    else:
        env["NEUROTRACK_CACHE_DIR"] = str(cache)
    if not store:
        env["NEUROTRACK_NO_STORE"] = "1"
    return env


def _cli() -> list[str]:
    """The ``neurotrack`` command of this interpreter (its console script, else ``python -m``)."""
    script = Path(sys.executable).with_name("neurotrack")
    return [str(script)] if script.exists() else [sys.executable, "-m", "neurotrack.cli"]


def run_once(name: str, cache: Path, store: bool = True) -> dict[str, float]:
    """One ``neurotrack run NAME --no-plots`` process: its wall time and the compile/run times it prints."""
    t0 = time.perf_counter()
    done = subprocess.run([*_cli(), "run", name, "--no-plots"], capture_output=True, text=True,
                          env=_env(cache, store))
    wall = time.perf_counter() - t0
    found = TIMES.search(done.stdout)
    if done.returncode not in (0, 3) or found is None:
        raise RuntimeError(f"{name}: exit {done.returncode}\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    return {"wall": wall, "compile": float(found[1]), "run": float(found[2])}


def phases(name: str, cache: Path, store: bool = True) -> dict[str, float]:
    """Where a warm process spends its time (the Python equivalent of ``neurotrack run NAME``)."""
    done = subprocess.run([sys.executable, "-c", PHASES, name], capture_output=True, text=True,
                          env=_env(cache, store), check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def batch_compile(name: str, n: int, t_final: float | None = None) -> dict[str, float]:
    """Compile and run time of ``n`` runs of ``name`` (plant.mass ±10 %, ``t_final`` s or the scenario's) as
    one batch, in a fresh process without the cache."""
    extra = [] if t_final is None else [f"sim.t_final={t_final}"]
    done = subprocess.run([sys.executable, "-c", BATCH, name, str(n), *extra], capture_output=True, text=True,
                          env=_env(None), check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def run_out(name: str, cache: Path, args: list[str], extra: dict[str, str], src: str | None = None
            ) -> tuple[float, float]:
    """One ``neurotrack run NAME --out DIR ARGS`` process (``src``: another tree's package): its wall time and the
    CPU time (user + system) of it and the processes it waited for (its figure process), after checking that it
    wrote every file a run writes (and, with figures, at least one PNG)."""
    out = Path(tempfile.mkdtemp(prefix="neurotrack-figures-")) / "run"
    env = {**_env(cache), **extra}
    if src is not None:
        env["PYTHONPATH"] = str(Path(src).resolve())
    try:
        r0, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "neurotrack.cli", "run", name, "--out", str(out), *args],
                              capture_output=True, text=True, env=env)
        wall, r1 = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        if done.returncode not in (0, 3):
            raise RuntimeError(f"{name}: exit {done.returncode}\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
        files = {p.name for p in out.iterdir()}
        if not {"metrics.json", "timeseries.csv"} <= files or (
                "--no-plots" not in args and not any(f.endswith(".png") for f in files)):
            raise RuntimeError(f"{name}: {out} holds only {sorted(files)}")
        return wall, cpu
    finally:
        shutil.rmtree(out.parent, ignore_errors=True)


def figure_phases(name: str, cache: Path, worker: bool) -> dict:
    """Where one warm process with ``--out`` spends its time (``FIGURE_PHASES``), ``worker``: with the figure
    process; "start + exit" is the process's wall time less what the script measured inside."""
    out = Path(tempfile.mkdtemp(prefix="neurotrack-figures-")) / "run"
    env = {**_env(cache), "NEUROTRACK_FIGURE_WORKER": "1" if worker else "0"}
    try:
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", FIGURE_PHASES, name, str(out), "1" if worker else "0"],
                              capture_output=True, text=True, env=env, check=True)
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(out.parent, ignore_errors=True)
    p = json.loads(done.stdout.strip().splitlines()[-1])
    p["start + exit"] = wall - p["total"]
    p["process"] = wall
    return p


def _stats(xs: list[float]) -> str:
    return f"{statistics.median(xs):.2f} | {min(xs):.2f}"


def measure_figures(name: str, repeat: int, cold: int, before: str | None) -> list[str]:
    """The ``--figures`` tables of one scenario, as Markdown."""
    variants = {k: (a, e, None) for k, (a, e) in VARIANTS.items()}
    if before:
        variants["--out, before"] = ([], {}, before)
    cache = Path(tempfile.mkdtemp(prefix="neurotrack-startup-"))
    lines = [f"### `neurotrack run {name} --out DIR`", ""]
    try:
        for args, extra, src in variants.values():  # untimed: fills the cache for this tree, then once more warm
            for _ in range(2):
                run_out(name, cache, args, extra, src)
        warm: dict[str, list[float]] = {k: [] for k in variants}
        cpu: dict[str, list[float]] = {k: [] for k in variants}
        for _ in range(repeat):
            for k, (args, extra, src) in variants.items():
                wall, used = run_out(name, cache, args, extra, src)
                warm[k].append(wall)
                cpu[k].append(used)
                print(f"{name} warm {k}: {wall:.2f} s, cpu {used:.2f} s", file=sys.stderr, flush=True)
        phases_on = [figure_phases(name, cache, True) for _ in range(2)][-1]
        phases_off = [figure_phases(name, cache, False) for _ in range(2)][-1]
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    colds: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(cold):
        for k, (args, extra, src) in variants.items():
            fresh = Path(tempfile.mkdtemp(prefix="neurotrack-startup-"))
            try:
                colds[k].append(run_out(name, fresh, args, extra, src)[0])
            finally:
                shutil.rmtree(fresh, ignore_errors=True)
            print(f"{name} cold {k}: {colds[k][-1]:.2f} s", file=sys.stderr, flush=True)
    base = statistics.median(warm["--no-plots"])
    lines += [f"Whole process, wall s: warm ({repeat} processes of each, in turn), cold ({cold}: a new, empty cache "
              "each); CPU s: user + system of the process and of the figure process it waited for (warm, median)",
              "", "| variant | warm median | warm min | warm median − `--no-plots`'s | warm CPU | cold median | "
              "cold min |", "|---|---:|---:|---:|---:|---:|---:|"]
    for k in variants:
        cold_cells = _stats(colds[k]) if colds[k] else "– | –"
        lines.append(f"| {k} | {_stats(warm[k])} | {statistics.median(warm[k]) - base:+.2f} | "
                     f"{statistics.median(cpu[k]):.2f} | {cold_cells} |")
    lines += ["", "One warm process with `--out`, its phases (s; with the figure process, and with the figures drawn "
              "in the command's process):", "", "| phase | figure process | in-process |", "|---|---:|---:|"]
    skip = {"worker", "total", "process"}
    keys = [k for k in phases_on if k not in skip] + [k for k in phases_off if k not in skip and k not in phases_on]
    for k in keys:
        a, b = phases_on.get(k), phases_off.get(k)
        lines.append(f"| {k} | {'' if a is None else f'{a:.3f}'} | {'' if b is None else f'{b:.3f}'} |")
    lines.append(f"| **whole process** | **{phases_on['process']:.3f}** | **{phases_off['process']:.3f}** |")
    w = phases_on.get("worker") or {}
    if not w:
        lines += ["", "That process drew its figures itself: its figure process was not ready when the run was done "
                  "(no idle core)."]
    else:
        draws = " + ".join(f"{x:.3f}" for x in w.get("draw_s", []))
        lines += ["", f"The figure process (its own clock, from its start): importing matplotlib and drawing a first "
                  f"small figure {w.get('warm_up_s', 0):.3f} s, then idle until the run's data came "
                  f"{w.get('waited_s', 0):.3f} s, drawing (its share and its fork's, at once) {draws} s."]
    return [*lines, ""]


def measure(name: str, warm: int) -> dict[str, dict[str, float]]:
    """Cold (empty cache) and best-of-``warm`` warm runs of one scenario in a fresh cache directory, with the
    program store (as the command line runs) and without it (JAX's cache alone: the first of those fills it, as
    the store compiles what it lacks without JAX's cache)."""
    cache = Path(tempfile.mkdtemp(prefix="neurotrack-startup-"))
    try:
        cold = run_once(name, cache)
        warms = [run_once(name, cache) for _ in range(warm)]
        plain = [run_once(name, cache, store=False) for _ in range(warm)]
        return {"cold": cold, "warm": min(warms, key=lambda r: r["wall"]),
                "no store": min(plain, key=lambda r: r["wall"])}
    finally:
        shutil.rmtree(cache, ignore_errors=True)


def measure_phases(name: str) -> dict[str, float]:
    """Phases of a warm process: a cold one fills a fresh cache first."""
    cache = Path(tempfile.mkdtemp(prefix="neurotrack-startup-"))
    try:
        phases(name, cache)
        return phases(name, cache)
    finally:
        shutil.rmtree(cache, ignore_errors=True)


def startup_table(rows: dict[str, dict[str, dict[str, float]]]) -> list[str]:
    """Cold and warm start-up per scenario, as Markdown."""
    lines = ["| scenario | cold wall (s) | cold compile (s) | warm wall (s) | warm program (s) | warm wall less the "
             "run (s) | run (s) | warm wall, no store (s) | its program (s) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, r in rows.items():
        c, w, p = r["cold"], r["warm"], r["no store"]
        lines.append(f"| {name} | {c['wall']:.1f} | {c['compile']:.2f} | {w['wall']:.2f} | {w['compile']:.2f} | "
                     f"{w['wall'] - w['run']:.2f} | {w['run']:.2f} | {p['wall']:.2f} | {p['compile']:.2f} |")
    return lines


def phase_table(rows: dict[str, dict[str, float]]) -> list[str]:
    """A warm process's phases per scenario, as Markdown."""
    cols = ["jax import", "neurotrack import", "build", "trace", "lower", "compile/load", "program", "run", "total"]
    lines = ["| scenario (warm, s) | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]
    for name, p in rows.items():
        lines.append(f"| {name} | " + " | ".join(f"{p[c]:.2f}" for c in cols) + " |")
    return lines


def batch_table(name: str, rows: dict[int, dict[str, float]], t_final: float | None) -> list[str]:
    """Batch compile and run times per batch size, as Markdown."""
    runs = "scenario's t_final" if t_final is None else f"{t_final:g} s runs"
    lines = [f"| {name} ({runs}), N | compile (s) | run (s) |", "|---:|---:|---:|"]
    lines += [f"| {n} | {r['compile']:.1f} | {r['run']:.1f} |" for n, r in rows.items()]
    return lines


def _cpu() -> str:
    """The CPU's model name (Linux), else the platform's."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
        return next(line.split(":", 1)[1].strip() for line in lines if line.startswith("model name"))
    except (OSError, StopIteration):
        return platform.processor() or platform.machine()


def _header(argv: list[str]) -> list[str]:
    """Date, machine and the command, for the table's reader."""
    import jax

    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    return [f"Measured {date.today().isoformat()} on {_cpu()}, {os.cpu_count()} cores, Python "
            f"{platform.python_version()}, jax {jax.__version__}, load average {load} at the start: "
            f"`python scripts/startup.py {' '.join(argv)}`; the processes read and write .pyc files.", ""]


def main(argv: list[str] | None = None) -> None:
    """Measure, print the tables and write them to ``--out``."""
    from neurotrack.scenarios import list_scenarios

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="*", default=None, help="names (default: every bundled scenario)")
    ap.add_argument("--warm", type=int, default=2, help="warm processes per scenario (the fastest is reported)")
    ap.add_argument("--phases", action="store_true", help="also where a warm process spends its time")
    ap.add_argument("--batch", type=int, nargs="*", default=[], help="batch sizes whose compile time to measure")
    ap.add_argument("--batch-scenario", default="wmr-dnn-indirect")
    ap.add_argument("--batch-t", type=float, default=None, help="sim.t_final of the batch runs (default: scenario's)")
    ap.add_argument("--skip-startup", action="store_true", help="only the --phases / --batch tables")
    ap.add_argument("--figures", action="store_true", help="instead: `run NAME --out DIR`, warm and cold, phases")
    ap.add_argument("--repeat", type=int, default=7, help="--figures: warm processes per variant")
    ap.add_argument("--cold", type=int, default=2, help="--figures: cold processes per variant")
    ap.add_argument("--before", default=None, help="--figures: src/ of another tree, timed as one more variant")
    ap.add_argument("--out", type=Path, default=Path("runs/startup.md"))
    args = ap.parse_args(argv)
    lines = _header(sys.argv[1:] if argv is None else argv)
    if args.figures:
        for name in args.scenarios or ["wmr-mlp-computed-torque"]:
            lines += measure_figures(name, args.repeat, args.cold, args.before)
        lines.append("Load average at the end: " + ", ".join(f"{x:.1f}" for x in os.getloadavg()) + ".")
        _write(args.out, lines)
        return
    names = args.scenarios or [n for n, _ in list_scenarios()]
    if not args.skip_startup:
        rows = {}
        for name in names:
            rows[name] = measure(name, args.warm)
            print(f"{name}: {json.dumps(rows[name])}", file=sys.stderr, flush=True)
        lines += [*startup_table(rows), ""]
    if args.phases:
        prow = {}
        for name in names:
            prow[name] = measure_phases(name)
            print(f"{name} phases: {json.dumps(prow[name])}", file=sys.stderr, flush=True)
        lines += [*phase_table(prow), ""]
    if args.batch:
        brow = {}
        for n in args.batch:
            brow[n] = batch_compile(args.batch_scenario, n, args.batch_t)
            print(f"batch {n}: {json.dumps(brow[n])}", file=sys.stderr, flush=True)
        lines += [*batch_table(args.batch_scenario, brow, args.batch_t), ""]
    _write(args.out, lines)


def _write(out: Path, lines: list[str]) -> None:
    text = "\n".join(lines)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
