"""``neurotrack bench``: the benchmark table (see ``neurotrack.workflows.bench.run``)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def register(app: typer.Typer) -> None:
    app.command()(bench)


def bench(
    scenario: Annotated[list[str] | None,
                        typer.Option("--scenario", help="scenario(s); default: wmr-mlp-computed-torque")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", metavar="KEY=VALUE",
                                                   help="override applied to every scenario")] = None,
    peers: Annotated[str | None, typer.Option(help="comma list of python,scipy,control, or none (default: all "
                                              "three, python-control where the 'peers' extra is installed)")]
    = None,
    batch: Annotated[str, typer.Option(help="batch sizes N, comma list, or none")] = "1,10,100,1000,10000",
    batch_t: Annotated[float, typer.Option(help="simulated seconds of each batched run")] = 2.0,
    out: Annotated[Path, typer.Option(metavar="DIR",
                                      help="directory for bench.json and CSV tables")] = Path("runs/bench"),
) -> None:
    """neurotrack vs NumPy/scipy/python-control on the same loops; batches; controller-call latency."""
    from rich.console import Console
    from rich.table import Table

    from neurotrack.infra.errors import ConfigError
    from neurotrack.infra.extras import require_extra
    from neurotrack.infra.outdir import check_location
    from neurotrack.workflows.bench import run as bench_run

    names = scenario or ["wmr-mlp-computed-torque"]
    which = tuple(p for p in (peers or "python,scipy,control").split(",") if p and p != "none")
    bad = set(which) - {"python", "scipy", "control"}
    if bad:
        raise ConfigError(f"--peers: unknown peer(s) {', '.join(sorted(bad))} (known: python, scipy, control)")
    if peers is not None and "control" in which:  # asked for by name: needed (by default, a row says it is not)
        require_extra("peers", "neurotrack bench --peers control", ["control"])
    try:
        sizes = tuple(int(n) for n in batch.split(",") if n and n != "none")
    except ValueError:
        raise ConfigError(f"--batch: expected a comma list of integers, got {batch!r}") from None
    if any(n < 1 for n in sizes):
        raise ConfigError(f"--batch: batch sizes must be >= 1, got {batch!r}")
    if sizes and not batch_t > 0:
        raise ConfigError(f"--batch-t: must be > 0 s, got {batch_t:g}")
    out = check_location(out)  # before the first scenario's minutes, not after them
    console = Console(width=max(Console().width, 150))
    rows, batches, latency = [], [], []
    for name in names:
        console.print(f"[bold]{name}[/bold]: single runs")
        rows += bench_run.bench_scenario(name, set_ or [], which)
        if sizes:
            console.print(f"[bold]{name}[/bold]: batches {sizes}")
            batches += bench_run.bench_batches(name, sizes, batch_t, overrides=set_ or [])
        latency.append(bench_run.controller_latency(name))
        doc = bench_run.write(out, rows, batches, latency)   # after each scenario: nothing done is lost
    t = Table(title="single run (same machine, same run)")
    for col in ("scenario", "engine", "compile s", "run s", "µs/step", "× neurotrack", "agrees (final, rms)"):
        t.add_column(col)
    for r in doc["single"]:
        ratio = r["ratio_to_neurotrack"]
        agree = "" if r["agree"] is None else (f"{'yes' if r['agree'] else 'NO'} "
                                               f"({r['final_err']:.1e}, {r['rms_err']:.1e})")
        t.add_row(r["scenario"], r["engine"], f"{r['compile_s']:.2f}", f"{r['run_s']:.3f}", f"{r['per_step_us']:.2f}",
                  "" if ratio is None else f"{ratio:.1f}", agree or r["note"])
    console.print(t)
    if batches:
        tb = Table(title=f"batches of N perturbed robots ({batch_t:g} s each)")
        for col in ("scenario", "N", "compile s", "wall s", "runs/s", "µs per robot-step", "precision"):
            tb.add_column(col)
        for b in batches:
            tb.add_row(b["scenario"], str(b["N"]), f"{b['compile_s']:.1f}", f"{b['wall_s']:.3f}",
                       f"{b['runs_per_s']:.1f}", f"{b['robot_step_us']:.3f}",
                       b["precision"])
        console.print(tb)
    for lat in latency:
        console.print(f"controller call from Python ({lat['scenario']}): median {lat['median_us']:.1f} µs, "
                      f"p99 {lat['p99_us']:.1f} µs, p99.9 {lat['p999_us']:.1f} µs")
    console.print(f"wrote {out}/bench.json, bench_single.csv, bench_batch.csv")
