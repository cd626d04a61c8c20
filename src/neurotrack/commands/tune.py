"""``neurotrack tune``: tune a scenario's gains by an Optuna study or by gradient descent through the runs.

    neurotrack tune NAME [--param KEY=SPACE ...] [--objective SIGNAL.METRIC] [--effort-weight W] [--effort rms|peak]
                    [--robust KEY=DIST ...] [--robust-samples N] [--risk mean|max|cvar90]
                    [--method optuna|grad] [--trials N] [--batch B] [--sampler tpe|cmaes|random]
                    [--no-prune] [--prune-factor 2]
                    [--storage URL] [--study NAME] [--seed S] [--holdout-seed S2] [--scheduler ADDRESS]
                    [--lr 0.1] [--clip 1] [--grad-window SECONDS] [--grad-mode auto|forward|reverse]
                    [--set K=V ...] [--set-file FILE] [--out DIR] [--no-plots]

Without ``--param`` the scenario's ``[tune]`` table gives the space, objective and robust set. The same
``--out`` (or ``--storage``/``--study``) resumes an interrupted study. Exit codes: 0 done; 2 bad input;
3 when no trial finished with a finite objective (every candidate diverged); 130 interrupted (rerun to
resume).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

PARAM_HELP = ("KEY=SPACE, SPACE one of uniform(a,b), loguniform(a,b), int(a,b), choice(v1,v2,...); KEY\\[i] "
              "tunes one array component (repeatable; default: the scenario's [tune] param)")
ROBUST_HELP = ("KEY=DIST as sweep --vary takes it: the perturbed plants every candidate runs on (repeatable; "
               "default: the scenario's [tune] robust)")


def register(app: typer.Typer) -> None:
    app.command("tune")(tune_cmd)


def tune_cmd(
    name: Annotated[str, typer.Argument(metavar="NAME", help="bundled scenario name or TOML file")],
    param: Annotated[list[str] | None, typer.Option("--param", help=PARAM_HELP)] = None,
    objective: Annotated[str | None, typer.Option("--objective", help="SIGNAL.METRIC of metrics.json, e.g. "
                                                  "position.rms_steady (default: [tune] objective)")] = None,
    effort_weight: Annotated[float | None, typer.Option("--effort-weight",
                                                        help="adds W·effort to each run's score")] = None,
    effort: Annotated[str | None, typer.Option("--effort", help="the effort --effort-weight prices: rms "
                                               "(sqrt Σ INPUT.rms²) | peak (max INPUT.max_abs); default: [tune] "
                                               "effort, else rms")] = None,
    robust: Annotated[list[str] | None, typer.Option("--robust", help=ROBUST_HELP)] = None,
    robust_samples: Annotated[int | None, typer.Option("--robust-samples",
                                                       help="perturbed plants per candidate")] = None,
    risk: Annotated[str | None, typer.Option("--risk", help="mean | max | cvarNN over the robust samples")] = None,
    method: Annotated[str, typer.Option("--method", help="optuna (search) | grad (gradient descent)")] = "optuna",
    trials: Annotated[int | None, typer.Option("--trials", help="trials in the study (grad: iterations); "
                                               "default 200 (grad: 50)")] = None,
    batch: Annotated[int | None, typer.Option("--batch", help="candidates asked and run together (default: "
                                              "as many as fill one vmapped call)")] = None,
    sampler: Annotated[str, typer.Option("--sampler", help="tpe | cmaes | random")] = "tpe",
    prune: Annotated[bool, typer.Option("--prune/--no-prune", help="prune diverged and hopeless candidates "
                                        "after a first rung of the robust samples")] = True,
    prune_factor: Annotated[float, typer.Option("--prune-factor", help="prune a candidate more than this times "
                                                "the best on the first rung")] = 2.0,
    storage: Annotated[str | None, typer.Option("--storage", help="Optuna storage URL (default "
                                                "sqlite:///OUT/tune.db)")] = None,
    study: Annotated[str | None, typer.Option("--study", help="study name (default: the scenario's)")] = None,
    seed: Annotated[int, typer.Option("--seed", help="sampler and robust-set seed")] = 0,
    holdout_seed: Annotated[int | None, typer.Option("--holdout-seed", help="seed of the held-out robust set "
                                                     "(default: --seed + 1)")] = None,
    scheduler: Annotated[str | None, typer.Option("--scheduler", help="Dask scheduler address: the batches run on "
                                                  "its workers")] = None,
    lr: Annotated[float, typer.Option("--lr", help="grad: Adam step on ln J (≈ relative change of a gain)")] = 0.1,
    clip: Annotated[float, typer.Option("--clip", help="grad: global-norm clip of ∇ ln J")] = 1.0,
    grad_window: Annotated[float | None, typer.Option("--grad-window", help="grad: cut the state's gradient every "
                                                      "SECONDS (chaotic dynamics)")] = None,
    grad_mode: Annotated[str, typer.Option("--grad-mode", help="grad: auto | forward | reverse")] = "auto",
    set_: Annotated[list[str] | None, typer.Option("--set", metavar="KEY=VALUE",
                                                   help="dotted override for every run (repeatable)")] = None,
    set_file: Annotated[Path | None, typer.Option("--set-file", metavar="FILE",
                                                  help="TOML file of overrides, applied before --set")] = None,
    out: Annotated[Path | None, typer.Option("--out", metavar="DIR", help="study directory (default "
                                             "runs/tune-NAME-ID; the same directory resumes)")] = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="skip history.png and importance.png")] = False,
) -> None:
    """Tune gains: an Optuna study (batches of candidates as one vmapped program) or gradients through the runs."""
    from neurotrack.commands._console import console
    from neurotrack.infra.extras import require_extra

    # before any work: Optuna keeps every study (the gradient tuner's iterations too), optax steps the gradient,
    # cmaes is Optuna's CMA-ES
    require_extra("tune", "neurotrack tune", ["optuna", *(["optax"] if method == "grad" else []),
                                              *(["cmaes"] if method == "optuna" and sampler == "cmaes" else [])])
    if scheduler is not None:
        require_extra("distributed", "neurotrack tune --scheduler")
    from neurotrack.workflows.tune import TuneSpec, default_out, tune

    spec = TuneSpec.create(name, _overrides(set_, set_file), params=param, robust=robust,
                           robust_samples=robust_samples, objective=objective, risk=risk, effort_weight=effort_weight,
                           seed=seed, method=method, sampler=sampler, prune=prune, prune_factor=prune_factor,
                           holdout_seed=holdout_seed, grad_window=grad_window, lr=lr, clip=clip, grad_mode=grad_mode,
                           effort=effort)
    out = out or default_out(spec)
    with _Progress(console, spec, trials) as on_told:
        outcome = tune(spec, out, trials=trials, batch=batch, storage=storage, study_name=study, scheduler=scheduler,
                       plots=not no_plots, on_told=on_told)
    _report(console, outcome)


def _overrides(set_: list[str] | None, set_file: Path | None) -> list[str]:
    from neurotrack.scenarios.loader import read_set_file
    from neurotrack.services.spec import render_value

    pairs = read_set_file(set_file) if set_file is not None else []
    return [*(f"{k}={render_value(v)}" for k, v in pairs), *(set_ or [])]


class _Progress:
    """A progress bar over told trials (stderr); ``on_told`` updates it."""

    def __init__(self, console: Any, spec: Any, trials: int | None) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        from neurotrack.workflows.tune.run import DEFAULT_TRIALS

        self.total = trials or DEFAULT_TRIALS[spec.method]
        self.progress = Progress(TextColumn(f"tune {spec.name}"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn("{task.fields[info]}"), TimeElapsedColumn(), console=Console(stderr=True))
        self.task = None

    def __enter__(self) -> Any:
        return self.update

    def update(self, stats: Any) -> None:
        if self.task is None:  # started by the first trial: a bad input fails with its one line alone
            self.progress.start()
            self.task = self.progress.add_task("tune", total=self.total, info="")
        finite = [v for v in stats.history if v == v and v != float("inf")]
        best = f"best {min(finite):.4g}" if finite else "no finite value yet"
        if hasattr(stats, "told"):
            n, extra = stats.resumed + stats.told, f" · pruned {stats.pruned}"
        else:
            n, extra = stats.resumed_from + stats.iterations, f" · rejected {stats.rejected}"
        self.progress.update(self.task, completed=n, info=f"{best}{extra} · diverged {stats.diverged}")

    def __exit__(self, *exc: Any) -> None:
        if self.task is not None:
            self.progress.stop()


def _fmt(x: Any) -> str:
    if isinstance(x, float):
        return "nan" if x != x else f"{x:.4g}"
    return str(x)


def _report(console: Any, outcome: Any) -> None:
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    s = outcome.summary
    t = s["trials"]
    run = s["run"]
    console.print(f"{s['scenario']}: {s['objective']} over {s['robust_samples']} robust samples · {t['finished']} "
                  f"trials ({t['complete']} complete, {t['pruned']} pruned, {t['diverged']} diverged, {t['failed']} "
                  f"failed) in {run['wall_time_s']:.1f} s", soft_wrap=True, markup=False, highlight=False)
    held = outcome.holdout
    table = Table(title="objective of each gain set on the tuning and a held-out robust set",
                  box=box.SIMPLE_HEAD, caption=f"full names and statistics: {outcome.out}/holdout.csv")
    params = [p.column for p in outcome.setup.params]
    cols = ["gains", *params, "tuning", "holdout", "holdout_diverged"]
    for c in cols:
        short = c.rpartition(".")[2] if c in params else {"holdout_diverged": "diverged"}.get(c, c)
        table.add_column(short, justify="left" if c == "gains" else "right", no_wrap=True)
    for row in held.to_dict(orient="records"):
        table.add_row(*(escape(_fmt(row[c])) for c in cols))
    console.print(table)
    if "grad_over_forward" in run:
        console.print(f"gradient: {run['mode']} mode, {run['grad_s_median']:.3g} s per gradient, "
                      f"{run['forward_s']:.3g} s per forward batch ({run['grad_over_forward']:.2f}×)",
                      markup=False, highlight=False)
    typer.echo(f"wrote {outcome.out}/ ({', '.join(sorted(p.name for p in outcome.files))}, tune.db)")
    if outcome.best is not None:
        typer.echo(f"use: neurotrack run {s['scenario']} --set-file {outcome.out}/best.toml")
