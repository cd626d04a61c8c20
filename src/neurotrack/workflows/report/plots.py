"""Plotly plumbing shared by every figure: one quiet template, stacked axes, thinned traces, an HTML div.

Traces are thinned to at most ``MAX_POINTS`` points by keeping each bucket's minimum and maximum (an envelope:
a chattering input keeps its extremes), and sent as float32: the numbers ride as base64 in the page.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import plotly.graph_objects as go
import plotly.io as pio
from plotly.subplots import make_subplots

from neurotrack.results.plotting import plant_from_doc, plant_from_toml, signal_unit
from neurotrack.results.styles import COLORS, PLAIN, Style, style
from neurotrack.signals import Columns

MAX_POINTS = 2400
ROW_PX = 165      # height of one stacked axis
REFERENCE = "#111111"
LIMIT = "#888888"
CONFIG = {"displaylogo": False, "responsive": True,
          "toImageButtonOptions": {"format": "png", "scale": 2}}

_axis = {"gridcolor": "#e6e9ec", "zerolinecolor": "#c3c9cf", "linecolor": "#9aa3ab", "showline": True,
         "ticks": "outside", "tickcolor": "#9aa3ab", "automargin": True}
TEMPLATE = go.layout.Template(layout={
    "font": {"family": "system-ui, -apple-system, Segoe UI, Roboto, DejaVu Sans, sans-serif", "size": 12,
             "color": "#1d2329"},
    "paper_bgcolor": "white", "plot_bgcolor": "white", "colorway": list(COLORS),
    "xaxis": _axis, "yaxis": _axis, "hoverlabel": {"namelength": -1},
    "legend": {"orientation": "h", "yanchor": "bottom", "y": 1.0, "x": 0.0, "xanchor": "left"},
    "margin": {"l": 70, "r": 20, "t": 56, "b": 48},
})


def color(i: int) -> str:
    return COLORS[i % len(COLORS)]


def plant_signals(scenario: str | dict | None) -> Any:
    """The Signals table of the plant of a scenario (its TOML text or parsed table; None without one)."""
    plant = plant_from_doc(scenario) if isinstance(scenario, dict) else plant_from_toml(scenario)
    return plant.signals() if plant is not None else None


def run_columns(run: Any) -> Any:
    """The columns a run declared (``metrics.json``'s ``"signals"``: role and unit of each), what every axis and
    table of the run reads. FALLBACK for a run directory written before runs declared their columns: the
    Signals table of its scenario's plant, the units then parsed from the names (``unit_from_name``)."""
    table = run.metrics.get("signals") if run is not None else None
    if table:
        return Columns.from_json(table)
    return plant_signals(run.scenario_toml) if run is not None else None   # fallback: an old run directory


def error_columns(run: Any) -> dict[str, str]:
    """{tracked signal: its error column} of a run, in the plant's order, as it declared them. FALLBACK for an
    old run directory (no ``"signals"`` in its metrics.json): the ``e_<name>`` of each tracking metric, or of
    each recorded ``e_*``."""
    table = run.metrics.get("signals")
    if table:
        return Columns.from_json(table).errors()
    names = list(run.metrics.get("tracking", {})) or [k[2:] for k in run.signals if k.startswith("e_")]
    return {n: f"e_{n}" for n in names}   # fallback: an old run directory


def reference_columns(run: Any) -> dict[str, str]:
    """{signal: its reference column} of a run as it declared them (FALLBACK for an old run directory: every
    recorded ``<name>_r``)."""
    table = run.metrics.get("signals")
    if table:
        return {s.of: s.name for s in Columns.from_json(table).with_role("reference") if s.of}
    return {k[:-2]: k for k in run.signals if k.endswith("_r")}   # fallback: an old run directory


def metric_label(column: str, signals: Any = None) -> str:
    """A result-set column with the unit of its signal: ``"x.rms_steady (m)"``, ``"tau_r.rms (N m)"``, a
    settling time's ``(s)``, a total variation's ``(N m/s)``, a share of time bare (``signals``: the plant's
    Signals table, or the plant)."""
    base, _, metric = column.partition(".")
    unit = "m" if base == "position" else signal_unit(base, signals)
    if metric == "settling_time":
        unit = "s"
    elif metric == "at_limit_fraction":
        unit = None
    elif metric == "tv_per_s":
        unit = f"{unit}/s" if unit else None
    return f"{column} ({unit})" if unit else column


def thin(x: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) with at most about ``max_points`` points: each bucket's first, minimum and maximum kept."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    n = len(x)
    if n <= max_points:
        return x.astype(np.float32), y.astype(np.float32)
    buckets = max(1, max_points // 3)
    edges = np.linspace(0, n, buckets + 1).astype(int)
    keep = [np.array([0, n - 1])]
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        seg = y[a:b]
        if len(seg):
            finite = np.where(np.isfinite(seg), seg, 0.0)
            keep.append(np.array([a, a + int(np.argmin(finite)), a + int(np.argmax(finite))]))
    idx = np.unique(np.concatenate(keep))
    return x[idx].astype(np.float32), y[idx].astype(np.float32)


def stacked(rows: int, ytitles: list[str], xtitle: str, title: str, shared_x: bool = True) -> go.Figure:
    """``rows`` axes one above the other (sharing the x axis: zoom one, zoom all)."""
    fig = make_subplots(rows=rows, cols=1, shared_xaxes=shared_x, vertical_spacing=min(0.06, 0.3 / max(rows, 1)))
    for i, yt in enumerate(ytitles, start=1):
        fig.update_yaxes(title_text=yt, row=i, col=1)
    fig.update_xaxes(title_text=xtitle, row=rows, col=1)
    fig.update_layout(template=TEMPLATE, title={"text": title, "x": 0.0, "xanchor": "left", "y": 0.995,
                                                "yanchor": "top", "font": {"size": 14}},
                      height=ROW_PX * rows + 110, hovermode="x unified")
    return fig


def line(x: np.ndarray, y: np.ndarray, name: str, color: str, group: str | None = None, legend: bool = True,
         dash: str = "solid", width: float = 1.5, opacity: float = 1.0) -> go.Scatter:
    """A thinned line trace; traces of one ``group`` toggle together from the legend."""
    tx, ty = thin(x, y)
    return go.Scatter(x=tx, y=ty, mode="lines", name=name, legendgroup=group or name, showlegend=legend,
                      line={"color": color, "dash": dash, "width": width}, opacity=opacity, hovertemplate="%{y:.4g}")


def run_style(runs: Sequence[Any], i: int) -> Style:
    """Run ``i``'s style among ``runs`` drawn together (``neurotrack.results.styles``: widest and lightest first,
    each later one thinner with its own dash); a run alone is ``PLAIN``."""
    return style(i, len(runs)) if len(runs) > 1 else PLAIN


def styled(x: np.ndarray, y: np.ndarray, name: str, s: Style, group: str | None = None,
           legend: bool = True) -> go.Scatter:
    """``line`` in a run's style."""
    return line(x, y, name, s.color, group, legend, s.dash, s.width, s.opacity)


def marks(x: np.ndarray, y: np.ndarray, t: np.ndarray, name: str, s: Style, group: str,
          hover: str = "") -> go.Scatter:
    """A run's marks at the instants ``t`` (its symbol; no legend entry of their own)."""
    return go.Scatter(x=x, y=y, mode="markers", name=name, legendgroup=group, showlegend=False, opacity=s.opacity,
                      marker=s.plotly_marker(), customdata=t,
                      hovertemplate=f"{name}<br>t = %{{customdata:.4g}} s{hover}<extra></extra>")


def legend_entry(name: str, s: Style, group: str, with_marks: bool = True) -> go.Scatter:
    """A legend entry showing a run's line and its mark (the traces it stands for have none of their own)."""
    return go.Scatter(x=[None], y=[None], mode="lines+markers" if with_marks else "lines", name=name,
                      legendgroup=group, showlegend=True, opacity=s.opacity, line=s.plotly_line(),
                      marker=s.plotly_marker(), hoverinfo="skip")


def to_div(fig: go.Figure, div_id: str) -> str:
    """The figure as a ``<div>`` and the script that draws it (plotly.js itself is in the page's head)."""
    body = pio.to_html(fig, include_plotlyjs=False, full_html=False, div_id=div_id, config=CONFIG,
                       default_width="100%", default_height=f"{int(fig.layout.height or 420)}px", validate=False)
    return f'<div class="plot">{body}</div>'
