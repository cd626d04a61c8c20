"""The ``neurotrack`` command line. Exit codes: 0 ok, 2 bad input, 3 the simulation diverged."""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from neurotrack.infra import interrupts  # here, not in the handler: a Ctrl-C may land while it is being imported
from neurotrack.infra.errors import NeurotrackError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, rich_markup_mode=None,
                  help="Neuro-adaptive trajectory-tracking control: run, compare and stress published "
                       "controllers.")

NameArg = Annotated[str, typer.Argument(metavar="NAME", help="bundled scenario name or TOML file")]
SetOpt = Annotated[list[str] | None, typer.Option("--set", metavar="KEY=VALUE",
                                                  help="dotted override KEY=VALUE (repeatable)")]
SetFileOpt = Annotated[Path | None, typer.Option("--set-file", metavar="FILE",
                                                 help="TOML file of overrides (e.g. a tune's best.toml), "
                                                      "applied before --set")]


def overrides(set_: list[str] | None, set_file: Path | None) -> list:
    """--set-file's pairs, then --set's: a --set on the command line wins."""
    from neurotrack.scenarios.loader import read_set_file

    return [*(read_set_file(set_file) if set_file is not None else []), *(set_ or [])]


@app.command("list")
def list_cmd(pairs: Annotated[bool, typer.Option("--pairs", help="the plant × controller matrix: ✓, or the "
                                                                 "missing capability")] = False,
             as_json: Annotated[bool, typer.Option("--json", help="with --pairs: a JSON list of {plant, controller, "
                                                                  "ok, reason, scenario, oracle}")] = False
             ) -> None:
    """The bundled scenarios with a one-line description, or (--pairs) which law drives which plant."""
    from neurotrack.infra.errors import ConfigError

    if as_json and not pairs:
        raise ConfigError("--json: only with --pairs")
    if pairs:
        from neurotrack.commands._pairs import print_pairs

        print_pairs(as_json)
        return
    from neurotrack.scenarios import list_scenarios

    for name, desc in list_scenarios():
        typer.echo(f"{name:40s} {desc}")


@app.command()
def show(name: NameArg, set_: SetOpt = None, set_file: SetFileOpt = None) -> None:
    """The resolved scenario (every default filled in) as TOML."""
    from neurotrack.scenarios import load_scenario

    typer.echo(load_scenario(name, overrides(set_, set_file)).to_toml())


@app.command()
def run(name: NameArg, set_: SetOpt = None, set_file: SetFileOpt = None,
        out: Annotated[Path | None, typer.Option(metavar="DIR",
                                                 help="directory for metrics, time series, figures")] = None,
        no_plots: Annotated[bool, typer.Option("--no-plots", help="skip the PNG figures")] = False,
        report: Annotated[bool, typer.Option("--report", help="also write DIR/report.html: plots, tables, "
                                             "animation, in one file that opens offline")] = False) -> None:
    """Run a scenario, print its metrics, write results into --out."""
    from neurotrack.commands._console import print_run
    from neurotrack.infra.errors import ConfigError
    from neurotrack.infra.outdir import output_dir
    from neurotrack.results.runner import run_scenario

    if report:
        from neurotrack.commands.report import require_report_extras

        if out is None:
            raise ConfigError("--report: needs --out DIR (the report is DIR/report.html)")
        require_report_extras("neurotrack run --report")
    with output_dir(out) as tmp:  # --out checked and locked before the run, written whole or not at all
        result = run_scenario(name, overrides(set_, set_file))
        print_run(result.metrics())
        if tmp is not None:
            result.save(tmp, plots=not no_plots)
    if out is not None:
        typer.echo(f"wrote {out}/")
    if report:  # after the results are in place: a report that fails takes nothing with it
        from neurotrack.workflows.report import write_report

        typer.echo(f"wrote {write_report(out)}")
    if result.diverged:
        raise typer.Exit(3)


def _register_commands() -> None:
    from neurotrack.commands import register_all

    register_all(app)


_register_commands()


def main() -> None:
    """Entry point: user errors become one line on stderr and their exit code, never a traceback; Ctrl-C is
    one line, exit 130, and no output directory half-written.

    The command line owns its process, so it applies the host settings before JAX starts, computes in
    float64 outside the compiled runs too (log replays, peers in the benchmark) and draws its figures with
    matplotlib's headless Agg backend unless ``MPLBACKEND`` names another (set before matplotlib is imported)."""
    _catch_interrupts()  # first: a Ctrl-C from here on is one line and exit 130
    code: int | str | None = 0
    os.environ.setdefault("MPLBACKEND", "Agg")
    try:
        from neurotrack.infra.host import configure, import_jax

        import_jax()
        import jax

        configure()
        jax.config.update("jax_enable_x64", True)
        interrupts.raise_if_pending()  # a Ctrl-C that landed in the imports above: no command starts
        app()
    except SystemExit as exc:  # how click ends every command
        code = exc.code
    except NeurotrackError as exc:
        typer.echo(f"error: {exc}", err=True)
        code = exc.exit_code
    except KeyboardInterrupt:
        code = 130
    except Exception:
        if not interrupts.pending():
            raise
        code = 130  # the Ctrl-C raised in an extension's call back into Python, which made it its own error
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the work is done or undone: a late Ctrl-C changes nothing
    sys.exit(130 if interrupts.pending() else code)


def entry() -> None:
    """The ``neurotrack`` console script: ``main()`` with the program store on (a warm run loads its compiled
    programs without tracing them, ahead on a thread, see ``neurotrack.sim.program_store``), ending the
    process once its output is flushed, its threads joined and its exit handlers run, without the
    interpreter's teardown (freeing JAX's backend and every module, a noticeable part of a warm run, for
    nothing: the process is ending). A run that saves figures starts the process that will draw them first
    (``neurotrack.results.figure_worker``)."""
    import atexit
    import contextlib
    import logging
    import os
    import threading

    from neurotrack.infra.host import configure, import_jax, stores_programs

    _catch_interrupts()  # first: a Ctrl-C while JAX is imported is one line and exit 130 too
    from neurotrack.results.figure_worker import prestart

    prestart(sys.argv[1:])  # a run that saves figures: matplotlib starts in its own process while JAX does here
    try:
        import_jax()  # before configure(), which imports JAX
        configure(store_programs=True)
        if stores_programs():  # XLA loads the last such run's programs while this one imports and builds
            from neurotrack.sim.stored_programs import load_ahead

            load_ahead("\0".join([os.getcwd(), *sys.argv[1:]]))
        interrupts.raise_if_pending()  # a Ctrl-C that landed in JAX's import was put off, not lost: here it ends
        main()
        code: int | str | None = 0
    except SystemExit as exc:
        code = exc.code
    except KeyboardInterrupt:  # raised before main() took over
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        code = 130
    if isinstance(code, str):  # sys.exit's convention: a message, exit 1
        print(code, file=sys.stderr)
        code = 1
    threading._shutdown()  # what the interpreter's exit does first: join non-daemon threads, executors
    atexit._run_exitfuncs()
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):  # a closed pipe (`| head`): nothing more can be said
            stream.flush()
    os._exit(code or 0)


def _catch_interrupts() -> None:
    """Ctrl-C from here on: ``_interrupted``, also where Python drops what is raised (see ``_dropped``)."""
    global _unraisable_before
    signal.signal(signal.SIGINT, _interrupted)
    if sys.unraisablehook is not _dropped:
        _unraisable_before, sys.unraisablehook = sys.unraisablehook, _dropped


_unraisable_before = sys.__unraisablehook__


def _dropped(unraisable: Any) -> None:
    """Python prints and drops an exception raised where it cannot propagate (a weakref callback, a
    ``__del__``): the Ctrl-C raised there is raised again, without a word, once that has returned."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt) and interrupts.pending():
        signal.signal(signal.SIGINT, _interrupted)  # it had been set to ignore a second Ctrl-C while unwinding
        interrupts.redeliver()
        return
    _unraisable_before(unraisable)


def _interrupted(signum: int, frame: object) -> None:
    """Say so once, then unwind: output directories remove what they had not finished (exit 130)."""
    if not interrupts.pending():
        interrupts.mark()
        typer.echo("interrupted", err=True)
    if interrupts.unsafe_to_raise(frame):  # an import, a gc callback, an eval: again once it has returned
        interrupts.redeliver()
        return
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C while unwinding changes nothing
    raise KeyboardInterrupt


if __name__ == "__main__":
    entry()
