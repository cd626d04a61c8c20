"""The page of each kind of output directory: run, comparison (any saved result set), sweep, identify, replay."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from neurotrack.description import flatten_table
from neurotrack.metrics import EFFORT_KEYS, TRACKING_KEYS, saturation_warning
from neurotrack.results.result_set import DIVERGED, LABEL, T_DIVERGED
from neurotrack.workflows.animate.source import RunOnDisk, read_run, runs_of, set_table
from neurotrack.workflows.replay_log import COLUMNS
from neurotrack.workflows.report.html import Page, columns, hint, notes, pre, table
from neurotrack.workflows.report.identify_figures import identify_figures
from neurotrack.workflows.report.plots import metric_label, plant_signals, run_columns
from neurotrack.workflows.report.replay_figures import load_replay_log, replay_figures
from neurotrack.workflows.report.sections import (
    add_run_plots,
    animation_html,
    figures_html,
    metrics_tables,
    scenario_parts,
    settings_table,
)
from neurotrack.workflows.report.sweep_figures import histogram_figure, sensitivity_figure, value_columns

MAX_ROWS = 2000   # rows of a result-set table shown in a page (the CSV beside it has them all)
SKIP_KEYS = ("name", "description", "notes", "variants", "tune")


def _read_json(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text()) if path.is_file() else {}


def _diverged_banner(runs: list[RunOnDisk]) -> str:
    bad = [r for r in runs if r.metrics.get("diverged")]
    return "; ".join(f"{r.label}: diverged at t ≈ {r.metrics.get('t_diverged') or r.t[-1]:.4g} s (its signals end "
                     "there)" for r in bad)


def _warnings_banner(runs: list[RunOnDisk]) -> str:
    """The divergences, then each run whose inputs sit at their actuator limit for more than
    ``metrics.AT_LIMIT_WARN_FRACTION`` of it (``saturation_warning``, named by its label among several)."""
    lines = [_diverged_banner(runs)]
    for r in runs:
        warning = saturation_warning(r.metrics)
        if warning is not None:
            lines.append(warning if len(runs) == 1 else f"{r.label}: {warning.removeprefix('warning: ')}")
    return "; ".join(line for line in lines if line)


_METRIC_KEYS = frozenset(TRACKING_KEYS) | frozenset(EFFORT_KEYS)
FULL_ROWS = 500   # a set's table with every column, under the headline one, up to this many rows


def _is_metric(column: str) -> bool:
    return "." in column and (column.rsplit(".", 1)[1] in _METRIC_KEYS or column.startswith("run."))


def headline_columns(df: pd.DataFrame) -> list[str]:
    """Labels and drawn values, every steady RMS, each input's RMS (an input has effort metrics only, no iae),
    divergence (when a run diverged)."""
    cols = [c for c in df.columns if not _is_metric(c)]
    cols += [c for c in df.columns if c.endswith(".rms_steady")]
    cols += [c for c in df.columns if c.endswith(".rms") and f"{c[:-4]}.iae" not in df]
    if DIVERGED in df and df[DIVERGED].astype(bool).any():
        cols += [c for c in (DIVERGED, T_DIVERGED) if c in df]
    return list(dict.fromkeys(cols))


def _table_of(df: pd.DataFrame, kind: Any, headers: dict[str, str] | None = None) -> str:
    shown = df.head(MAX_ROWS)
    flags = shown[DIVERGED].astype(bool).tolist() if DIVERGED in shown else None
    header = [(headers or {}).get(c) or (metric_label(c, kind) if _is_metric(c) else c) for c in shown.columns]
    rows = [[_cell(v) for v in row] for row in shown.itertuples(index=False)]
    return table(header, rows, sortable=True, tall=len(shown) > 14, flags=flags)


def frame_table(df: pd.DataFrame, kind: Any = None, headers: dict[str, str] | None = None) -> str:
    """A result-set table (one row per run, units in the headers, diverged runs in red, sortable): the headline
    columns, and every column under it (collapsed)."""
    main = headline_columns(df)
    out = _table_of(df[main], kind, headers)
    if len(df) > MAX_ROWS:
        out += hint(f"The first {MAX_ROWS} of {len(df)} rows; the CSV beside this report has them all.")
    if len(main) < len(df.columns):
        if len(df) <= FULL_ROWS:
            out += f"<details><summary>Every column</summary>{_table_of(df, kind, headers)}</details>"
        else:
            out += hint("The other columns (max |e|, IAE, final |e| of each signal, …) are in the CSV.")
    return out


def _cell(v: Any) -> Any:
    if hasattr(v, "item"):
        v = v.item()
    return v


def run_page(d: Path, animation: bool = True) -> Page:
    run = read_run(d)
    title = run.metrics.get("scenario") or run.doc.get("name") or d.name
    page = Page(title, "run", run.doc.get("description", ""), _warnings_banner([run]))
    page.add("overview", "Settings, metrics and animation",
             columns("<h3>Run settings</h3>" + settings_table(run) + metrics_tables(run),
                     animation_html([run], title) if animation else ""))
    add_run_plots(page, [run], "run")
    page.add("scenario", "Scenario", scenario_parts(run))
    return page


def _flat(doc: dict[str, Any]) -> dict[str, Any]:
    """The resolved document as dotted keys (``description.flatten_table``), its bookkeeping keys left out."""
    return flatten_table({k: v for k, v in doc.items() if k not in SKIP_KEYS})


def differences(runs: list[RunOnDisk]) -> str:
    """The resolved settings in which the runs differ: one row per key, one column per run."""
    flats = [_flat(r.doc) for r in runs]
    keys = sorted({k for f in flats for k in f})
    rows = [[k, *(str(f.get(k, "—")) for f in flats)] for k in keys if len({repr(f.get(k)) for f in flats}) > 1]
    if not rows:
        return hint("The runs' resolved scenarios are identical.")
    return table(["setting", *(r.label for r in runs)], rows)


def set_page(d: Path, animation: bool = True) -> Page:
    runs = runs_of(d)
    df = pd.read_csv(set_table(d), dtype={LABEL: str}, keep_default_na=False, na_values=[""])
    first = runs[0] if runs else None
    title = (first.metrics.get("scenario") if first else None) or d.name
    page = Page(title, "comparison", first.doc.get("description", "") if first else "", _warnings_banner(runs))
    kind = run_columns(first)   # the units the first run declared (an old run: its plant's)
    page.add("table", "Result set", hint("One row per variant (errors: RMS over the steady window unless the column "
                                         "says otherwise). Click a column header to sort."),
             frame_table(df, kind))
    if len(runs) > 1:
        page.add("differences", "What differs", differences(runs))
    if first is not None:
        page.add("overview", "Settings and animation",
                 columns("<h3>Run settings (of the first variant)</h3>" + settings_table(first),
                         animation_html(runs, title, "Every variant in one frame. ") if animation else ""))
        add_run_plots(page, runs, "set")
        parts = [scenario_parts(first, f"Resolved scenario of '{first.label}' (scenario.toml)")]
        parts += [pre(r.scenario_toml, f"Resolved scenario of '{r.label}'") for r in runs[1:] if r.scenario_toml]
        page.add("scenario", "Scenario", *parts)
    return page


def sweep_page(d: Path, animation: bool = True) -> Page:
    manifest = _read_json(d / "sweep.json")
    summary = _read_json(d / "summary.json")
    rows = pd.read_csv(d / "runs.csv") if (d / "runs.csv").is_file() else pd.read_parquet(d / "runs.parquet")
    name = summary.get("scenario") or manifest.get("scenario") or d.name
    doc = manifest.get("scenario_doc", {})
    kind = plant_signals(doc)
    n, nd = summary.get("samples", len(rows)), summary.get("n_diverged", 0)
    page = Page(name, "sweep", str(doc.get("description", "")),
                f"{nd} of {n} runs diverged" if nd else "")
    settings = [("samples", str(n)), ("seed", str(manifest.get("seed", ""))),
                ("varied", "; ".join(manifest.get("varies", [])) or "nothing"),
                ("fixed overrides (--set)", "; ".join(manifest.get("overrides", [])) or "none"),
                ("diverged", f"{nd} ({summary.get('fraction_diverged', 0.0):.1%})")]
    if summary.get("run"):
        settings.append(("wall time", f"{summary['run'].get('wall_time_s', 0.0):.1f} s"))
    page.add("settings", "Sweep settings", table(("setting", "value"), settings))
    stats = summary.get("metrics", {})
    if stats:
        keys = ("mean", "std", "p5", "p50", "p95", "worst", "cvar95", "worst_sample")
        body = [[metric_label(c, kind), *(s.get(k) for k in keys)] for c, s in stats.items()]
        page.add("summary", "Summary",
                 hint("Over the runs that did not diverge; CVaR95 is the mean of the worst 5 % of them."),
                 table(("metric", "mean", "std", "p5", "p50", "p95", "worst", "CVaR95", "worst sample"), body))
    figs = [f for f in (histogram_figure(rows, summary, kind), sensitivity_figure(rows, summary, manifest, kind))
            if f is not None]
    if figs:
        page.add("distributions", "Distributions", figures_html(figs, "sweep"))
    worst = summary.get("worst")
    worst_runs = runs_of(d)
    if worst is not None:
        parts = [hint(f"Sample {worst['sample']} ({worst.get('why', '')}); replay it exactly with "
                      f"`neurotrack sweep-replay {d} {worst['sample']}`.")]
        values = value_columns(manifest, rows)
        if values and "sample" in rows:
            drawn = rows.loc[rows["sample"] == worst["sample"], values]
            if len(drawn):
                parts.append(table(("drawn value", "sample's value"),
                                   [(c, _cell(drawn.iloc[0][c])) for c in values]))
        if worst_runs:
            anim = animation_html(worst_runs, f"{name}, sample {worst['sample']}") if animation else ""
            parts = [columns("".join(parts) + metrics_tables(worst_runs[0]), anim)]
        else:
            parts.append(hint(f"Its time series is not kept (the sweep ran with --no-plots): "
                              f"`neurotrack sweep-replay {d} {worst['sample']} --out {d / 'worst'}` writes it, and "
                              "the next `neurotrack report` shows it."))
        page.add("worst", f"Worst run: sample {worst['sample']}", *parts)
        if worst_runs:
            add_run_plots(page, worst_runs, "worst", "Worst run: plots")
    page.add("table", "All runs", hint("One row per sample: its drawn values and metrics. Click a header to sort."),
             frame_table(rows, kind))
    if doc:
        import tomli_w

        scen = [pre(tomli_w.dumps({k: v for k, v in doc.items() if k != "notes"}),
                    "The sweep's base scenario as given (sweep.json), before --set and the drawn values")]
        if doc.get("notes"):
            scen.insert(0, "<h3>Notes: what was chosen and why</h3>" + notes(doc["notes"]))
        if worst_runs and worst_runs[0].scenario_toml:
            scen.append(pre(worst_runs[0].scenario_toml, "Resolved scenario of the worst run"))
        page.add("scenario", "Scenario", *scen)
    return page


def identify_page(d: Path, animation: bool = True) -> Page:
    report = _read_json(d / "identify.json")
    run = read_run(d, "identification")
    title = str(report.get("scenario") or run.doc.get("name") or d.name)
    page = Page(title, "identification", str(report.get("subsystem", "")), _diverged_banner([run]))
    states = report.get("states", [])
    ident, held = report.get("identification", {}), report.get("held_out", {})
    if states:
        rows = [[s, ident.get("rms_first_third", {}).get(s), ident.get("rms_last_third", {}).get(s),
                 held.get("rms_state", {}).get(s), held.get("rms_error_trained", {}).get(s),
                 held.get("rms_error_untrained", {}).get(s), held.get("rms_error_free_run", {}).get(s)]
                for s in states]
        fell = ident.get("norm_last_third", 0) < ident.get("norm_first_third", 0)
        exc = report.get("excitation", {})
        page.add("identification", "Identification",
                 hint(f"Form: {report.get('form', '')}; excitation: {exc.get('kind', '?')}, seed {exc.get('seed', '?')}"
                      f" (held out: seed {exc.get('held_out_seed', '?')}). "
                      f"‖e_id‖ RMS, first third → last third: {ident.get('norm_first_third', float('nan')):.4g} → "
                      f"{ident.get('norm_last_third', float('nan')):.4g} ("
                      f"{'falls' if fell else 'does NOT fall'})."),
                 table(("state", "e_id RMS first ⅓", "e_id RMS last ⅓", "held-out RMS of x", "held-out error, "
                        "trained", "untrained", "trained, run free"), rows))
    # open loop: the scenario's reference is not tracked, so its ghost, errors and references are left out
    declared = run.metrics.get("signals")
    drop = {k for k, d in declared.items() if d.get("role") in ("reference", "error")} if declared else \
        {k for k in run.signals if k.endswith("_r") or k.startswith("e_")}   # fallback: an old run directory
    bare = RunOnDisk(run.label, run.path, {k: v for k, v in run.signals.items() if k not in drop},
                     {k: v for k, v in run.metrics.items() if k != "tracking"}, run.scenario_toml)
    page.add("overview", "Settings and animation",
             columns("<h3>Run settings</h3>" + settings_table(run),
                     animation_html([bare], title, "Open loop under the excitation (no reference). ")
                     if animation else ""))
    figs = identify_figures(run, report)
    if figs:
        page.add("identify-plots", "Identification plots", figures_html(figs, "id"))
    add_run_plots(page, [bare], "run", "Run plots")
    page.add("scenario", "Scenario", scenario_parts(run))
    return page


def replay_page(d: Path, animation: bool = True) -> Page:
    replay = _read_json(d / "replay.json")
    runs = runs_of(d)
    sim = runs[0] if runs else None
    title = str(replay.get("scenario") or d.name)
    page = Page(title, "log replay", sim.doc.get("description", "") if sim else "",
                "; ".join(line for line in ("the simulation diverged" if replay.get("diverged") else "",
                                            saturation_warning(sim.metrics) if sim else None) if line))
    if (d / "replay_table.csv").is_file():
        page.add("table", "Per wheel",
                 hint(f"Log: {replay.get('log', '')} (its G column: {replay.get('log_gain_G', '')}); steady from "
                      f"t = {replay.get('steady_from_s', float('nan')):.4g} s. ω in rad/s, PWM in counts."),
                 frame_table(pd.read_csv(d / "replay_table.csv"), headers=dict(COLUMNS)))
    pose = replay.get("pose_rms", {})
    if pose:
        rows = [[src, n, v.get("rms"), v.get("rms_steady")] for src, d_ in pose.items() for n, v in d_.items()]
        page.add("pose", "Pose error", hint("x, y in m, θ in rad; the log's pose from its wheel speeds "
                                                "through the forward kinematics."),
                 table(("source", "signal", "RMS", "RMS steady"), rows))
    if replay.get("log_power_check"):
        page.add("power", "Power check", table(("quantity", "value"),
                                                          list(replay["log_power_check"].items())))
    if sim is not None:
        log, why = load_replay_log(replay)
        if log is not None:
            page.add("replay-plots", "Against the log", figures_html(replay_figures(sim, log), "replay"))
        else:
            page.add("replay-plots", "Against the log", hint(f"No overlay: {why}"))
        page.add("overview", "Simulated run",
                 columns("<h3>Run settings</h3>" + settings_table(sim) + metrics_tables(sim),
                         animation_html([sim], title, "The simulated run. ") if animation else ""))
        add_run_plots(page, [sim], "sim", "Simulated run: plots")
        page.add("scenario", "Scenario", scenario_parts(sim))
    return page
