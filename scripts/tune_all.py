#!/usr/bin/env python3
"""Tune every bundled scenario once with its ``[tune]`` table and write docs/tuning.md's held-out table.

    python scripts/tune_all.py [--trials 80] [--batch 8] [--samples 16] [--out runs/tune-all] [--only NAME ...]
                               [--fresh] [--report-only [--refresh-full]] [--write-variants] [--doc docs/tuning.md]

Each scenario runs ``neurotrack tune NAME`` (its ``[tune]`` table: space, objective, robust specs, risk) with
``--robust-samples``, ``--trials``, ``--batch`` and a shorter horizon (``HORIZON``: 2 cores are shared), in
``OUT/NAME`` — a rerun resumes those studies; after a scenario or its ``[tune]`` table changed, its stored
study no longer matches and is refused: rerun it with ``--only NAME --fresh``. Then the tuned and the shipped
gains each run once more, nominal, at the scenario's own full length (``full_*``: the held-out check runs at
the tuning horizon). The table between the ``tune-all`` markers of ``--doc`` is rewritten from the studies'
``tune.json`` and ``holdout.csv`` (``--report-only``: from what ``OUT`` holds, nothing run). ``--write-variants`` writes
``src/neurotrack/scenarios/NAME-tuned.toml`` (the scenario file with the tuned gains, renamed, and a
``[notes] tuned`` entry saying where they came from and what they cost) for every scenario whose tuned gains are
*clearly better*: at least 20 % lower on the held-out set, not worse at full length (the objective, and the error
alone: a price on effort must not buy a variant that tracks worse than its base), with at most 1.5× the shipped
gains' effort there (sqrt Σ INPUT.rms²), and no held-out run diverged.

The objective is each ``[tune]`` table's: the error plus ``effort_weight`` times its ``effort`` (``rms`` or
``peak``, ``workflows/tune/objective.py``); the table shows, beside every error at full length, the largest input
|u| and the RMS effort, shipped and tuned, in the plant's units.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import pandas as pd

SCENARIOS = ["wmr-mlp-computed-torque", "wmr-torque-rbf", "mecanum-tlnac", "mecanum-tlnac-wheels",
             "wmr-dnn-indirect", "pendulum-rnn-pi"]
# tuning horizon (s) per scenario: long enough for its steady window to mean what the full run's does
HORIZON = {"wmr-mlp-computed-torque": 20.0, "wmr-torque-rbf": 50.0, "mecanum-tlnac": 30.0,
           "mecanum-tlnac-wheels": 20.0, "wmr-dnn-indirect": 10.0, "pendulum-rnn-pi": 30.0}
CLEARLY = 0.8       # tuned held-out objective ≤ 80 % of the shipped one
EFFORT = 1.5        # ... with at most 1.5 times the shipped gains' effort at full length
BEGIN, END = "<!-- tune-all:begin -->", "<!-- tune-all:end -->"
ROOT = Path(__file__).resolve().parents[1]


def tune_one(name: str, args: argparse.Namespace) -> Path:
    import shutil

    from neurotrack.workflows.tune import TuneSpec, tune

    spec = TuneSpec.create(name, [f"sim.t_final={HORIZON[name]:g}"], robust_samples=args.samples, seed=args.seed)
    out = args.out / name
    if args.fresh:
        shutil.rmtree(out, ignore_errors=True)
    tune(spec, out, trials=args.trials, batch=args.batch)
    return out


def full_length(name: str, out: Path) -> dict[str, float]:
    """Tuned and shipped gains once, nominal, at the scenario's own t_final: the objective's score of each (the
    error with its price on effort), the error alone, their RMS effort sqrt(Σ INPUT.rms²) and their largest input
    |u|, and the units of the error and the inputs."""
    import numpy as np

    import neurotrack as nt
    from neurotrack.results.result_set import POSITION, result_row
    from neurotrack.scenarios.loader import read_set_file
    from neurotrack.signals import common
    from neurotrack.workflows.tune.objective import Objective

    spec = json.loads((out / "tune.json").read_text())["spec"]
    base = nt.load_scenario(name)
    plant = base.loop.plant
    tracked, inputs = tuple(plant.tracked_names), tuple(plant.input_names)
    objective = Objective.create(spec["objective"], spec["risk"], spec["effort_weight"], tracked, inputs,
                                 spec.get("effort", "rms"))
    error = Objective.create(spec["objective"], spec["risk"], 0.0, tracked, inputs)  # the metric alone
    tuned = nt.load_scenario(name, read_set_file(out / "best.toml"))
    signals = plant.signals()
    out_doc = {"error_unit": signals.unit("x" if objective.metric == POSITION else objective.signal),
               "effort_unit": common(signals.unit(u) for u in inputs)}
    for label, res in zip(("shipped", "tuned"), nt.run_batch([base, tuned]), strict=True):
        effort = res.metrics()["effort"]
        row = result_row(label, res)
        out_doc[f"full_{label}"] = objective.score(row)
        out_doc[f"error_{label}"] = error.score(row)
        out_doc[f"effort_{label}"] = float(np.sqrt(sum(v["rms"] ** 2 for v in effort.values())))
        out_doc[f"peak_{label}"] = float(max(v["max_abs"] for v in effort.values()))
    return out_doc


def summary(name: str, out: Path) -> dict:
    info = json.loads((out / "tune.json").read_text())
    held = pd.read_csv(out / "holdout.csv").set_index("gains")
    extra = json.loads((out / "full_length.json").read_text()) if (out / "full_length.json").exists() else {}
    row = {"scenario": name, "objective": info["objective"], "horizon": HORIZON[name],
           "samples": info["robust_samples"], "trials": info["trials"]["finished"], "pruned": info["trials"]["pruned"],
           "diverged": info["trials"]["diverged"], "wall_s": info["run"]["wall_time_s"],
           "shipped_tuning": held.loc["shipped", "tuning"], "shipped_holdout": held.loc["shipped", "holdout"],
           "tuned_tuning": held.loc["tuned", "tuning"] if "tuned" in held.index else math.nan,
           "tuned_holdout": held.loc["tuned", "holdout"] if "tuned" in held.index else math.nan,
           "tuned_diverged": int(held.loc["tuned", "holdout_diverged"]) if "tuned" in held.index else 0,
           "paper_holdout": held.loc["paper", "holdout"] if "paper" in held.index else math.nan,
           "best": info["best"], "effort": info["spec"].get("effort", "rms"),
           "effort_weight": info["spec"]["effort_weight"], **extra}
    row["change"] = row["tuned_holdout"] / row["shipped_holdout"] - 1.0
    row["effort_ratio"] = extra["effort_tuned"] / extra["effort_shipped"] if extra else math.nan
    row["peak_ratio"] = extra["peak_tuned"] / extra["peak_shipped"] if extra else math.nan
    full_ok = not extra or (row["full_tuned"] <= row["full_shipped"] and row["effort_ratio"] <= EFFORT
                            and row.get("error_tuned", -math.inf) <= row.get("error_shipped", math.inf))
    row["clearly_better"] = bool(row["tuned_holdout"] <= CLEARLY * row["shipped_holdout"] and row["tuned_diverged"] == 0
                                 and full_ok)
    return row


def _g(x: float) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3g}"


def _pair(r: dict, key: str, unit: str) -> str:
    """``shipped / tuned UNIT`` of one full-length figure (``error``, ``peak``, ``effort``)."""
    if math.isinf(r.get("full_tuned", 0.0)):
        return f"{_g(r.get(f'{key}_shipped', math.nan))} / – (tuned diverged)"
    if f"{key}_shipped" not in r:
        return "–"
    return f"{_g(r[f'{key}_shipped'])} / {_g(r[f'{key}_tuned'])} {r.get(unit, '')}".rstrip()


def markdown(rows: list[dict], args: argparse.Namespace) -> str:
    lines = [f"Tuned with `python scripts/tune_all.py --trials {args.trials} --batch {args.batch} --samples "
             f"{args.samples} --seed {args.seed}` (TPE, pruning on; the held-out set: seed {args.seed + 1}). The "
             "objective is the error plus its price on effort (`effort_weight` · `effort` of the `[tune]` table); the "
             "last four figures are the nominal robot over the scenario's whole run, shipped / tuned: the objective, "
             "the error alone, the largest input |u| and the RMS effort sqrt(Σ INPUT.rms²).", "",
             "| scenario | objective | horizon (s) | trials (pruned) | shipped: tuning / held-out | tuned: tuning / "
             "held-out | change (held-out) | paper (held-out) | full length: objective | error | peak input | RMS "
             "effort | tuned gains |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for r in rows:
        gains = ", ".join(f"{k.rpartition('.')[2]} = {v:.3g}" for k, v in (r["best"] or {}).get("params", {}).items())
        mark = " **(clearly better)**" if r["clearly_better"] else ""
        lines.append(f"| {r['scenario']} | {r['objective']} | {r['horizon']:g} | {r['trials']} ({r['pruned']}) | "
                     f"{_g(r['shipped_tuning'])} / {_g(r['shipped_holdout'])} | {_g(r['tuned_tuning'])} / "
                     f"{_g(r['tuned_holdout'])} | {100 * r['change']:+.0f} %{mark} | {_g(r['paper_holdout'])} | "
                     f"{_pair(r, 'full', '')} | {_pair(r, 'error', 'error_unit')} | "
                     f"{_pair(r, 'peak', 'effort_unit')} | {_pair(r, 'effort', 'effort_unit')} | {gains} |")
    return "\n".join(lines) + "\n"


def write_doc(doc: Path, table: str) -> None:
    text = doc.read_text()
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{doc}: has no {BEGIN} ... {END} markers")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    doc.write_text(f"{head}{BEGIN}\n{table}{END}{tail}")


def write_variant(row: dict, args: argparse.Namespace) -> Path:
    """``NAME-tuned.toml``: the scenario's file as written, its gains replaced in place (comments and layout
    kept), renamed, with a ``[notes] tuned`` entry."""
    name = row["scenario"]
    text = (ROOT / "src/neurotrack/scenarios" / f"{name}.toml").read_text()
    for key, value in row["best"]["params"].items():
        text = _replace_value(text, key, value)
    text = re.sub(r'^name = ".*"$', f'name = "{name}-tuned"', text, count=1, flags=re.M)
    text = text.replace('description = """', 'description = """Gains tuned by neurotrack tune (docs/tuning.md) on ', 1)
    eu, uu = row["error_unit"], row["effort_unit"]
    priced = "peak |input|" if row["effort"] == "peak" else "RMS effort"
    note = (f'tuned = "The gains {", ".join(k.rpartition(".")[2] for k in row["best"]["params"])} were tuned by '
            f"scripts/tune_all.py (neurotrack tune {name} with its [tune] table: {row['objective']} over "
            f"{row['samples']} robust samples, {row['horizon']:g} s runs, {row['trials']} TPE trials, seed "
            f"{args.seed}) with a price on effort: effort_weight = {row['effort_weight']:g} on the {priced} "
            f"(effort = {row['effort']}; issue 25). On a held-out robust set (seed {args.seed + 1}) the objective "
            f"is {row['tuned_holdout']:.3g} against the shipped gains' {row['shipped_holdout']:.3g}; on the nominal "
            f"robot over the whole run "
            f"{row['full_tuned']:.3g} against {row['full_shipped']:.3g}: error {row['error_tuned']:.3g} against "
            f"{row['error_shipped']:.3g} {eu}, largest input {row['peak_tuned']:.3g} against {row['peak_shipped']:.3g}"
            f" {uu}, RMS effort (sqrt Σ input RMS²) {row['effort_tuned']:.3g} against {row['effort_shipped']:.3g} {uu}."
            f" Everything else is {name}.\"")
    text = text.replace("[notes]\n", f"[notes]\n{note}\n", 1)
    path = ROOT / "src/neurotrack/scenarios" / f"{name}-tuned.toml"
    path.write_text(text)
    return path


def _replace_value(text: str, key: str, value: float) -> str:
    *table, leaf = key.split(".")
    header = re.search(rf"^\[{re.escape('.'.join(table))}\]\s*$", text, flags=re.M)
    if header is None:
        raise SystemExit(f"cannot find [{'.'.join(table)}] to set {key}")
    start = header.end()
    nxt = re.search(r"^\[", text[start:], flags=re.M)
    end = start + nxt.start() if nxt else len(text)
    body, n = re.subn(rf"^{re.escape(leaf)}\s*=\s*[^\n#]*", f"{leaf} = {float(value)!r}", text[start:end], count=1,
                      flags=re.M)
    if n != 1:
        raise SystemExit(f"cannot find {leaf} in [{'.'.join(table)}] to set {key}")
    return text[:start] + body + text[end:]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=80)
    p.add_argument("--batch", type=int, default=8)
    p.add_argument("--samples", type=int, default=16)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("runs/tune-all"))
    p.add_argument("--only", nargs="*", default=None)
    p.add_argument("--doc", type=Path, default=ROOT / "docs" / "tuning.md")
    p.add_argument("--report-only", action="store_true")
    p.add_argument("--write-variants", action="store_true")
    p.add_argument("--refresh-full", action="store_true", help="with --report-only: rerun the full-length check")
    p.add_argument("--fresh", action="store_true", help="start the tuned scenarios' studies again (after a scenario "
                                                         "or its [tune] table changed: the stored study is refused)")
    args = p.parse_args()

    import jax

    from neurotrack.infra.host import configure

    configure()
    jax.config.update("jax_enable_x64", True)
    rows = []
    for name in SCENARIOS:
        out = args.out / name
        if not args.report_only and (args.only is None or name in args.only):
            tune_one(name, args)
            (out / "full_length.json").write_text(json.dumps(full_length(name, out)))
        elif args.refresh_full and (out / "best.toml").exists():
            (out / "full_length.json").write_text(json.dumps(full_length(name, out)))
        if (out / "tune.json").exists():
            rows.append(summary(name, out))
            print(f"{name}: shipped {rows[-1]['shipped_holdout']:.4g} → tuned {rows[-1]['tuned_holdout']:.4g} "
                  f"(held-out), {rows[-1]['trials']} trials in {rows[-1]['wall_s']:.0f} s", file=sys.stderr)
    table = markdown(rows, args)
    sys.stdout.write(table)
    (args.out / "tune_all.md").write_text(table)
    write_doc(args.doc, table)
    if args.write_variants:
        for r in rows:
            if r["clearly_better"]:
                print(f"wrote {write_variant(r, args)}", file=sys.stderr)


if __name__ == "__main__":
    main()
