"""Interactive figures of one run or of several overlaid (a comparison's variants), each trace in its run's style.

A run's traces share a legend group named by its label, so one click on the legend hides or shows that run
on every axis of a figure. Units are the ones each run declared (``plots.run_columns``: metrics.json's "signals",
read by ``neurotrack.results.plotting.signal_unit``); the actuator limits from the
plant's own ``saturate`` (``neurotrack.results.plotting.input_limits``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from neurotrack.results.plotting import axis_label, input_limits, plant_from_toml, weight_norms
from neurotrack.results.styles import common_step, dashed, log_floor, mark_times, position_error
from neurotrack.workflows.animate.source import RunOnDisk
from neurotrack.workflows.report.plots import (
    LIMIT,
    REFERENCE,
    TEMPLATE,
    error_columns,
    legend_entry,
    line,
    marks,
    reference_columns,
    run_columns,
    run_style,
    stacked,
    styled,
)

Figure = tuple[str, str, go.Figure]   # (id, heading, figure)


def tracked(run: RunOnDisk) -> list[str]:
    """The tracked signals (their declared error columns recorded), in the plant's order."""
    return [n for n, e in error_columns(run).items() if e in run.signals]


def inputs(run: RunOnDisk) -> list[str]:
    return [n for n in run.metrics.get("effort", {}) if n in run.signals]


def _name(runs: Sequence[RunOnDisk], i: int, what: str) -> str:
    return what if len(runs) == 1 else runs[i].label


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.allclose(a, b, rtol=1e-9, atol=1e-12, equal_nan=True)


def _steady(fig: go.Figure, run: RunOnDisk, rows: int) -> None:
    w = run.metrics.get("steady_window")
    if not w:
        return
    for r in range(1, rows + 1):
        fig.add_vrect(x0=w[0], x1=w[1], fillcolor="#8fa3b5", opacity=0.10, line_width=0, row=r, col=1)
    fig.add_annotation(x=w[0], y=1.0, xref="x", yref="y domain", text="steady window", showarrow=False,
                       xanchor="left", yanchor="top", font={"size": 10, "color": "#5b6670"}, row=1, col=1)


def path_figure(runs: Sequence[RunOnDisk]) -> Figure | None:
    """The x–y path of every run over the reference, one metre as long on both axes, each run marked at the same
    instants; under it (with a reference) each run's distance to the reference over time on a log axis, where
    runs that differ by millimetres come apart. Overlaid runs are drawn in ``run_style``: one lying on another
    leaves the one below showing at its edges."""
    first = runs[0]
    if not {"x", "y"} <= first.signals.keys():
        return None
    kind = run_columns(first)
    ref = {"x_r", "y_r"} <= first.signals.keys()
    errors = [position_error(r.signals) for r in runs]
    lower = ref and any(e is not None for e in errors)
    rows = 2 if lower else 1
    fig = make_subplots(rows=rows, cols=1, row_heights=[0.7, 0.3] if lower else None, vertical_spacing=0.11)
    if ref:
        fig.add_trace(line(first.signals["x_r"], first.signals["y_r"], "reference", REFERENCE, width=1.3), row=1, col=1)
    step = common_step([r.t for r in runs])
    for i, r in enumerate(runs):
        s, st, name = r.signals, dashed(run_style(runs, i)), _name(runs, i, "robot")
        at, idx, _ = mark_times(r.t, step)
        fig.add_trace(legend_entry(name, st, r.label), row=1, col=1)
        fig.add_trace(styled(s["x"], s["y"], name, st, group=r.label, legend=False), row=1, col=1)
        fig.add_trace(marks(s["x"][idx], s["y"][idx], at, name, st, r.label,
                            "<br>x = %{x:.4g} m<br>y = %{y:.4g} m"), row=1, col=1)
        if lower and errors[i] is not None:
            e = errors[i]
            fig.add_trace(styled(r.t, e, name, st, group=r.label, legend=False), row=2, col=1)
            fig.add_trace(marks(at, e[idx], at, name, st, r.label, "<br>‖p − p_r‖ = %{y:.4g} m"), row=2, col=1)
    what = ": robot against the reference" if ref else ""
    fig.update_layout(template=TEMPLATE, height=800 if lower else 560, hovermode="closest",
                      title={"text": f"Path{what} (marked every {step:g} s from the start)", "x": 0.0,
                             "font": {"size": 14}})
    fig.update_xaxes(title_text=axis_label("x", kind), row=1, col=1)
    fig.update_yaxes(title_text=axis_label("y", kind), scaleanchor="x", scaleratio=1.0, row=1, col=1)
    if lower:
        fig.update_xaxes(title_text=axis_label("t"), row=2, col=1)
        fig.update_yaxes(title_text="‖(x, y) − (x_r, y_r)‖ (m)", row=2, col=1)
        span = log_floor([e for e in errors if e is not None])
        if span is not None:
            ticks = log_ticks(*span)
            fig.update_yaxes(type="log", range=[np.log10(span[0]) - 0.05, np.log10(span[1]) + 0.05], tickvals=ticks,
                             ticktext=[f"{v:.3g}" for v in ticks], row=2, col=1)
        fig.add_annotation(x=0.0, y=1.0, xref="x2 domain", yref="y2 domain", xanchor="left", yanchor="bottom",
                           text="distance to the reference over time (log scale)", showarrow=False,
                           font={"size": 11, "color": "#5b6670"})
        w = first.metrics.get("steady_window")
        if w:
            fig.add_vrect(x0=w[0], x1=w[1], fillcolor="#8fa3b5", opacity=0.10, line_width=0, row=2, col=1)
    return "path", "Path", fig


def _stack(runs: Sequence[RunOnDisk], names: list[str], title: str, what: str) -> go.Figure:
    kind = run_columns(runs[0])
    fig = stacked(len(names), [axis_label(n, kind) for n in names], axis_label("t"), title)
    for row, n in enumerate(names, start=1):
        for i, r in enumerate(runs):
            if n in r.signals:
                fig.add_trace(styled(r.t, r.signals[n], _name(runs, i, what if what else n), run_style(runs, i),
                                     group=r.label, legend=row == 1 and len(runs) > 1), row=row, col=1)
    return fig


def errors_figure(runs: Sequence[RunOnDisk]) -> Figure | None:
    errors = error_columns(runs[0])
    names = [errors[n] for n in tracked(runs[0])]
    if not names:
        return None
    fig = _stack(runs, names, "Tracking errors, reference − actual (shaded: the steady window the metrics use)",
                 "error")
    _steady(fig, runs[0], len(names))
    return "errors", "Tracking errors", fig


def references_figure(runs: Sequence[RunOnDisk]) -> Figure | None:
    """Each tracked signal with a recorded reference (its declared reference column), against it."""
    first = runs[0]
    refs = reference_columns(first)
    names = [n for n in tracked(first) if n in first.signals and refs.get(n) in first.signals]
    if not names:
        return None
    kind = run_columns(first)
    fig = stacked(len(names), [axis_label(n, kind) for n in names], axis_label("t"),
                  "Tracked signals against their references")
    for row, n in enumerate(names, start=1):
        rc = refs[n]
        with_ref = [r for r in runs if rc in r.signals]
        shared = all(_same(r.signals[rc], first.signals[rc]) for r in with_ref)
        if shared:
            fig.add_trace(line(first.t, first.signals[rc], "reference", REFERENCE, legend=row == 1,
                               width=1.2), row=row, col=1)
        for i, r in enumerate(runs):
            if not shared and rc in r.signals:
                fig.add_trace(line(r.t, r.signals[rc], f"{r.label} (reference)", run_style(runs, i).color,
                                   group=r.label, legend=False, dash="dot", width=1.1), row=row, col=1)
            fig.add_trace(styled(r.t, r.signals[n], _name(runs, i, "actual"), dashed(run_style(runs, i)),
                                 group=r.label, legend=row == 1), row=row, col=1)
    return "references", "Signals and references", fig


def inputs_figure(runs: Sequence[RunOnDisk]) -> Figure | None:
    """Every input, with the actuator's limits where the plant has them (``plant.saturate``)."""
    names = inputs(runs[0])
    if not names:
        return None
    plant = plant_from_toml(runs[0].scenario_toml)
    limits = input_limits(plant) if plant is not None else {}
    fig = _stack(runs, names, "Control inputs" + (" and the actuator limits (dashed)" if limits else
                                                   " (the plant limits none of them)"), "")
    t = runs[0].t
    shown = False
    for row, n in enumerate(names, start=1):
        for bound in limits.get(n, ()):
            fig.add_trace(go.Scatter(x=[t[0], t[-1]], y=[bound, bound], mode="lines", name="actuator limit",
                                     legendgroup="limit", showlegend=not shown, hovertemplate="limit %{y:.4g}",
                                     line={"color": LIMIT, "dash": "dash", "width": 1.2}), row=row, col=1)
            shown = True
    return "inputs", "Inputs", fig


def weights_figure(runs: Sequence[RunOnDisk]) -> Figure | None:
    names = weight_norms(runs[0].signals)
    if not names:
        return None
    fig = stacked(len(names), [f"‖{n[5:]}‖" for n in names], axis_label("t"),
                  "Norms of the adaptive weights and estimates (Frobenius)")
    for row, n in enumerate(names, start=1):
        for i, r in enumerate(runs):
            if n in r.signals:
                fig.add_trace(styled(r.t, r.signals[n], _name(runs, i, n), run_style(runs, i), group=r.label,
                                     legend=row == 1 and len(runs) > 1), row=row, col=1)
    return "weights", "Weight norms", fig


def lyapunov_rate(run: RunOnDisk) -> tuple[np.ndarray, bool]:
    """V̇ along the run: recorded (``sim.lyapunov_rate``: exact, by jvp), else the slope of the recorded V."""
    if "lyapunov_dot" in run.signals:
        return run.signals["lyapunov_dot"], True
    if len(run.t) < 2:  # a run that diverged at once: one instant, no slope
        return np.full(len(run.t), np.nan), False
    return np.gradient(run.signals["lyapunov"], run.t), False


def log_ticks(lo: float, hi: float) -> list[float]:
    """1-2-5 ticks covering [lo, hi] (a log axis's own labels are hard to read over less than a decade)."""
    out = []
    steps = (1, 2, 5) if hi / lo < 1e4 else (1,)
    for k in range(int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi))) + 1):
        out += [m * 10.0**k for m in steps if lo / 1.2 <= m * 10.0**k <= hi * 1.2]
    return out or [lo, hi]


def lyapunov_figure(runs: Sequence[RunOnDisk]) -> Figure | None:
    """The controller's Lyapunov candidate V and its rate V̇ (which the theory says is ≤ 0 outside a bound)."""
    with_v = [r for r in runs if "lyapunov" in r.signals and np.nanmax(np.abs(r.signals["lyapunov"])) > 0]
    if not with_v:
        return None
    exact = all("lyapunov_dot" in r.signals for r in with_v)
    fig = stacked(2, ["V", "dV/dt"], axis_label("t"), "Lyapunov candidate V and its rate" + (
        " (recorded exactly, by jvp)" if exact else
        " (dV/dt: the slope of the recorded V; sim.lyapunov_rate = true records it exactly)"))
    many = len(runs) > 1
    for i, r in enumerate(runs):
        if r not in with_v:
            continue
        st = run_style(runs, i)
        fig.add_trace(styled(r.t, r.signals["lyapunov"], _name(runs, i, "V"), st, group=r.label, legend=many),
                      row=1, col=1)
        vdot, _ = lyapunov_rate(r)
        fig.add_trace(styled(r.t, vdot, _name(runs, i, "dV/dt"), st, group=r.label, legend=False), row=2, col=1)
    values = np.concatenate([r.signals["lyapunov"] for r in with_v])
    if np.all(values > 0):
        ticks = log_ticks(float(values.min()), float(values.max()))
        fig.update_yaxes(type="log", tickvals=ticks, ticktext=[f"{v:.3g}" for v in ticks], row=1, col=1)
    fig.add_hline(y=0.0, line={"color": "#9aa3ab", "width": 1}, row=2, col=1)
    return "lyapunov", "Lyapunov candidate", fig


def run_figures(runs: Sequence[RunOnDisk]) -> list[Figure]:
    """Every figure the runs' signals allow, in reading order."""
    makers = (path_figure, errors_figure, references_figure, inputs_figure, weights_figure, lyapunov_figure)
    return [f for f in (m(runs) for m in makers) if f is not None]
