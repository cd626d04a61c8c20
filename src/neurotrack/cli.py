"""The ``neurotrack`` command line. Exit codes: 0 ok, 2 bad input, 3 the simulation diverged."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from neurotrack.errors import NeurotrackError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Neuro-adaptive trajectory-tracking control: run, compare and stress published "
                       "controllers.")

SetOpt = Annotated[list[str] | None, typer.Option("--set", help="dotted override KEY=VALUE (repeatable)")]


@app.command("list")
def list_cmd() -> None:
    """The bundled scenarios with a one-line description."""
    from neurotrack.scenarios import list_scenarios

    for name, desc in list_scenarios():
        typer.echo(f"{name:40s} {desc}")


@app.command()
def show(name: str, set_: SetOpt = None) -> None:
    """The resolved scenario (every default filled in) as TOML."""
    from neurotrack.scenarios import load_scenario

    typer.echo(load_scenario(name, set_ or []).to_toml())


@app.command()
def run(name: str, set_: SetOpt = None,
        out: Annotated[Path | None, typer.Option(help="directory for metrics, time series, figures")] = None,
        no_plots: Annotated[bool, typer.Option("--no-plots", help="skip the PNG figures")] = False) -> None:
    """Run a scenario, print its metrics, write results into --out."""
    from neurotrack.commands._console import print_run
    from neurotrack.runner import run_scenario

    result = run_scenario(name, set_ or [])
    metrics = result.metrics()
    print_run(metrics)
    if out is not None:
        result.save(out, plots=not no_plots)
        typer.echo(f"wrote {out}/")
    if result.diverged:
        raise typer.Exit(3)


def _register_commands() -> None:
    from neurotrack.commands import register_all

    register_all(app)


_register_commands()


def main() -> None:
    """Entry point: user errors become one line on stderr and their exit code, never a traceback.

    The command line owns its process, so it applies the host settings before JAX starts and computes in
    float64 outside the compiled runs too (log replays, peers in the benchmark)."""
    import jax

    from neurotrack.host import configure

    configure()
    jax.config.update("jax_enable_x64", True)
    try:
        app()
    except NeurotrackError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)


if __name__ == "__main__":
    main()
