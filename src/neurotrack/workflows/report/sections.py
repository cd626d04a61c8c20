"""Pieces every kind of report is made of: run settings, metrics tables, the scenario, plots, the animation."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from neurotrack.metrics import AT_LIMIT_WARN_FRACTION, saturated_inputs
from neurotrack.results.plotting import input_limits, plant_from_toml, signal_unit
from neurotrack.workflows.animate.source import RunOnDisk
from neurotrack.workflows.report.html import Page, gif, hint, notes, pre, table
from neurotrack.workflows.report.plots import run_columns, to_div
from neurotrack.workflows.report.run_figures import Figure, run_figures

TRACKING_COLUMNS = (("rms", "RMS"), ("max_abs", "max |e|"), ("iae", "IAE"), ("final_abs", "final |e|"),
                    ("rms_steady", "RMS steady"), ("max_abs_steady", "max |e| steady"),
                    ("settling_time", "settled at (s)"))
SIM_KEYS = (("t_final", "duration", "s"), ("dt", "RK4 step dt", "s"), ("mode", "control law runs", ""),
            ("record_dt", "recorded every", "s"),
            ("precision", "arithmetic", ""), ("noise_std", "measurement noise (std)", ""),
            ("jitter", "input latency jitter (fraction of a period)", ""),
            ("latency", "input latency (fraction of a period)", ""),
            ("lyapunov_rate", "V̇ recorded exactly (sim.lyapunov_rate)", ""))


def _unit(name: str, kind: Any) -> str:
    return signal_unit(name, kind) or ""


def _value(stats: Mapping[str, Any], key: str) -> float | str | None:
    """A metric for a table: None for a key an older metrics.json lacks (a blank cell), "never" for a settling
    time that never came."""
    if key not in stats:
        return None
    if stats[key] is None:
        return "never"
    return float(stats[key])


def _percent(share: Any) -> str | None:
    return None if share is None else f"{100.0 * float(share):.3g} %"


def settings_table(run: RunOnDisk) -> str:
    """The run settings: the models by kind, the [sim] table, the steady window, timings, divergence."""
    doc, m = run.doc, run.metrics
    rows: list[tuple[str, Any]] = [(f"{sec}", doc.get(sec, {}).get("kind", "")) for sec in
                                   ("plant", "controller", "reference") if doc.get(sec)]
    sim = doc.get("sim", {})
    for key, label, unit in SIM_KEYS:
        if key not in sim or (key in ("noise_std", "jitter", "latency") and not sim[key]):
            continue
        value = sim[key]
        if key == "mode":
            value = (f"sampled every {sim.get('sample_time', 0.0):g} s, zero-order hold" if value == "sampled"
                     else "continuously (inside every RK4 stage)")
        rows.append((label, f"{value:g} {unit}".strip() if isinstance(value, float) else value))
    if m.get("steady_window"):
        a, b = m["steady_window"]
        rows.append(("steady window (metrics)", f"[{a:.4g}, {b:.4g}] s"))
    if "compile_time_s" in m:
        rows.append(("compile · run time", f"{m['compile_time_s']:.2f} s · {m.get('wall_time_s', 0.0):.3f} s"))
    if m.get("diverged"):
        rows.append(("diverged", f"at t ≈ {m.get('t_diverged') or 0.0:.4g} s"))
    return table(("setting", "value"), rows)


def metrics_tables(run: RunOnDisk) -> str:
    """Tracking metrics per tracked signal, effort per input (with its limit), each with its unit."""
    m, kind = run.metrics, run_columns(run)   # the declared units (an old run: its plant's)
    out = []
    if m.get("tracking"):
        rows = [(n, _unit(n, kind), *(_value(v, k) for k, _ in TRACKING_COLUMNS)) for n, v in m["tracking"].items()]
        out.append("<h3>Tracking errors (reference − actual)</h3>")
        out.append(table(("signal", "unit", *(h for _, h in TRACKING_COLUMNS)), rows))
    if m.get("effort"):
        plant = plant_from_toml(run.scenario_toml)
        limits = input_limits(plant) if plant is not None else {}
        rows = [(n, _unit(n, kind), float(v["rms"]), float(v["max_abs"]),
                 f"[{limits[n][0]:g}, {limits[n][1]:g}]" if n in limits else "none",
                 _percent(v.get("at_limit_fraction")), _value(v, "tv_per_s"))
                for n, v in m["effort"].items()]
        saturated = saturated_inputs(m)
        out.append("<h3>Control effort</h3>")
        out.append(table(("input", "unit", "RMS", "max |u|", "actuator limits", "at a limit", "TV per s"), rows,
                         flags=[n in saturated for n in m["effort"]]))
    if out:
        out.append(hint("RMS and IAE over the whole run; “steady” over the steady window (the last "
                        "sim.steady_fraction of the run); “settled at”: when |e| last entered the band "
                        "max(5 % of |e(0)|, 0.001) to stay; “at a limit”: the share of the run's time at an "
                        f"actuator limit (red above {100 * AT_LIMIT_WARN_FRACTION:g} %); “TV per s”: Σ|Δu| per second, "
                        "chattering (neurotrack.metrics)."))
    return "".join(out)


def scenario_parts(run: RunOnDisk, heading: str = "Resolved scenario (scenario.toml, every default filled in)"
                   ) -> str:
    """The scenario's ``[notes]`` (what was chosen and why) and its resolved TOML, collapsed."""
    parts = []
    if run.doc.get("notes"):
        parts.append("<h3>Notes: what was chosen and why</h3>" + notes(run.doc["notes"]))
    if run.scenario_toml:
        parts.append(pre(run.scenario_toml, heading))
    return "".join(parts)


def figures_html(figs: Sequence[Figure], prefix: str) -> str:
    return "".join(to_div(fig, f"{prefix}-{fid}") for fid, _, fig in figs)


def add_run_plots(page: Page, runs: Sequence[RunOnDisk], prefix: str, title: str = "Plots") -> None:
    figs = run_figures(runs)
    if figs:
        page.add(f"{prefix}-plots", title, hint("Drag to zoom (double-click resets); click a legend entry to hide "
                                                "or show its traces."), figures_html(figs, prefix))


def animation_html(runs: Sequence[RunOnDisk], title: str, what: str = "") -> str:
    """The runs' animation as an embedded GIF; a line saying why not when they cannot be drawn."""
    from neurotrack.infra.errors import ConfigError
    from neurotrack.workflows.animate import report_gif

    try:
        data = report_gif(list(runs), title)
    except ConfigError as exc:
        return hint(f"No animation: {exc}")
    t, s = runs[0].t, runs[0].signals
    ghost = ", and the reference's ghost (dashed) moving with it" if ("x_r" in s or "q1_r" in s) else ""
    many = len(runs) > 1
    styles = (" (each run in its own line style, the first widest and lightest: a robot exactly on top of another "
              "leaves it showing at its rim and its trail's edges; nothing is offset)") if many else ""
    caption = (f"{what}Drawn to scale: the robot{'s' if many else ''}, {'their' if many else 'its'}"
               f" trail{'s' if many else ''}{styles}{ghost}; {float(t[-1] - t[0]):g} s of simulated time. "
               "neurotrack animate DIR writes it as MP4 and GIF at full size.")
    return gif(data, caption, f"animation of {title}")


def mapping_rows(d: Mapping[str, Any]) -> list[tuple[str, Any]]:
    return [(k, v) for k, v in d.items()]
