"""Terminal tables of metrics (rich)."""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.table import Table

console = Console()
err_console = Console(stderr=True)  # warnings such as a divergence: stderr, apart from the tables


def _fmt(x: Any) -> str:
    return "nan" if x != x else f"{x:.4g}"


def metrics_table(metrics: dict[str, Any], title: str | None = None) -> Table:
    """One row per tracked signal and per input."""
    table = Table(title=title or metrics["scenario"])
    for col in ("signal", "rms", "max |e|", "iae", "final |e|", "rms steady", "max steady"):
        table.add_column(col, justify="right" if col != "signal" else "left")
    for name, m in metrics["tracking"].items():
        table.add_row(name, *(_fmt(m[k]) for k in ("rms", "max_abs", "iae", "final_abs", "rms_steady",
                                                    "max_abs_steady")))
    for name, m in metrics["effort"].items():
        table.add_row(f"[dim]u:{name}[/dim]", _fmt(m["rms"]), _fmt(m["max_abs"]), "", "", "", "")
    return table


def print_run(metrics: dict[str, Any]) -> None:
    console.print(metrics_table(metrics))
    w0, w1 = metrics["steady_window"]
    console.print(f"steady window [{w0:.4g}, {w1:.4g}] s · compile {metrics['compile_time_s']:.2f} s · "
                  f"run {metrics['wall_time_s']:.3f} s")
    if metrics["diverged"]:
        err_console.print(f"[bold red]diverged at t ≈ {metrics['t_diverged']:.4g} s[/bold red]")
