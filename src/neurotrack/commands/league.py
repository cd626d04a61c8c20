"""``neurotrack league [--plants …] [--controllers …] [--conditions …] [--references …] [--condition NAME:…]
[--reference NAME:…] [--seeds N] [--quick] [--tune] [--budget N] [--gains both|shipped|tuned] [--tuned FILE]
[--workers N | --scheduler ADDR] --out DIR``: every valid pair × conditions × references × seeds, at shipped
and tuned gains.

Writes league.parquet, league.md, one heatmap per plant and league.json into DIR; a rerun with the same DIR
resumes (nothing lost, nothing redone). ``--quick``: the conditions nominal, payload and wrong-model on each
plant's own reference, 2 seeds unless ``--seeds`` says otherwise. ``--tune``: every pair is first tuned with the
same ``--budget`` of trials on the training set (its own reference, nominal and wrong-model; ``OUT/tuned.toml``),
and judged at those gains beside its shipped ones; without it the tuned gains come from ``--tuned FILE`` or the
file that ships with neurotrack.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def _names(text: str | None) -> tuple[str, ...] | None:
    return tuple(p.strip() for p in text.split(",") if p.strip()) if text else None


def league_cmd(
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="directory of the league (resumed if there)")],
    plants: Annotated[str | None, typer.Option("--plants", help="comma-separated plant kinds (default: all)")]
    = None,
    controllers: Annotated[str | None, typer.Option("--controllers", help="comma-separated laws (default: all)")]
    = None,
    conditions: Annotated[str | None, typer.Option("--conditions", help="comma-separated condition names "
                                                   "(default: every shipped one)")] = None,
    references: Annotated[str | None, typer.Option("--references", help="comma-separated reference names "
                                                   "(default: every shipped one)")] = None,
    condition: Annotated[list[str] | None, typer.Option("--condition", metavar="NAME:KEY=VALUE,...|FILE.toml",
                                                        help="add a condition (repeatable)")] = None,
    reference: Annotated[list[str] | None, typer.Option("--reference", metavar="NAME:KEY=VALUE,...|FILE.toml",
                                                        help="add a reference (repeatable)")] = None,
    seeds: Annotated[int | None, typer.Option("--seeds", help="seeds a cell (default 3; --quick 2)")] = None,
    seed: Annotated[int, typer.Option("--seed", help="the league's seed: cell draws come from rng([seed, cell, s])")]
    = 0,
    quick: Annotated[bool, typer.Option("--quick", help="nominal, payload, wrong-model on the plants' own "
                                        "references")] = False,
    tune: Annotated[bool, typer.Option("--tune", help="tune every pair alike first (training: its own reference, "
                                       "nominal and wrong-model); writes OUT/tuned.toml")] = False,
    budget: Annotated[int | None, typer.Option("--budget", help="trials a pair with --tune, the same for every "
                                               "pair (default 32)")] = None,
    gains: Annotated[str, typer.Option("--gains", help="both | shipped | tuned: the gains the pairs run at")]
    = "both",
    tuned: Annotated[Path | None, typer.Option("--tuned", metavar="FILE", help="tuned gains to use (a tuned.toml "
                                               "of an earlier --tune; default: the shipped one)")] = None,
    workers: Annotated[int | None, typer.Option("--workers", help="processes that compile and run groups at once "
                                                "(default: one a core, at most 4)")] = None,
    scheduler: Annotated[str | None, typer.Option("--scheduler", metavar="ADDR", help="run the studies and groups "
                                                  "on the Dask cluster at ADDR (tcp://HOST:PORT)")] = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="skip the heatmaps")] = False,
) -> None:
    """Which controller wins on which robot under which uncertainty: every valid pair, with intervals."""
    from neurotrack.workflows.league import LeagueSpec, run_league
    from neurotrack.workflows.league.spec import DEFAULT_BUDGET

    spec = LeagueSpec(plants=_names(plants), controllers=_names(controllers), conditions=_names(conditions),
                      references=_names(references), user_conditions=tuple(condition or ()),
                      user_references=tuple(reference or ()), seeds=seeds if seeds is not None else 2 if quick else 3,
                      seed=seed, quick=quick, tune=tune,
                      budget=DEFAULT_BUDGET if budget is None else budget, gains=gains,
                      tuned_file=str(tuned) if tuned else None)
    outcome = run_league(spec, out, plots=not no_plots, workers=workers, scheduler=scheduler)
    t = outcome.summary["times_s"]
    typer.echo(f"{outcome.summary['cells']} runs in {outcome.summary['groups']} groups "
               f"({outcome.summary['groups_resumed']} resumed), {t['total']:.0f} s ({t['compile']:.0f} s compiling)")
    tuned_note = ", tuned.toml" if tune else ""
    typer.echo(f"wrote {out}/league.md, league.parquet, league.json{tuned_note}")


def register(app: typer.Typer) -> None:
    app.command("league")(league_cmd)
