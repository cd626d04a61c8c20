"""A run's paper-style figures drawn from plain data, without JAX: ``FigureData`` holds the signals, their axis
labels and the actuator limits (``plotting.plot_result`` fills it from the plant), ``figure_names`` says which
figures a run has, ``draw`` draws one and ``draw_all`` saves them.

Nothing here imports JAX or the plants, so the figures can be drawn in a process of their own
(``neurotrack.results.figure_worker``) that imports matplotlib while the command line imports JAX and runs.

Where a figure's time goes (``docs/benchmarks.md``, "A warm run with its figures"): matplotlib's Python for the
ticks, their labels and the layout, not the lines (Agg already simplifies a path to what its pixels show, so
nothing here thins the data). ``tight_layout`` is one pass of all of it and the save another, so the figures of
one column (all but the phase portraits) are laid out in a fixed frame instead (``FRAME_IN``: margins wide enough
for the tick labels and axis labels of any run), drawn once, and cropped to what was drawn with the pad of
matplotlib's own ``bbox_inches="tight"``. A figure whose drawing reaches the edge of that frame (a label wider
than its margin) is laid out by ``tight_layout`` and drawn again, so nothing is ever cut off.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

DPI = 110
FIGURES = ("path", "errors", "inputs", "weights", "lyapunov", "phase")   # in the order they are drawn
FRAMED = frozenset(FIGURES) - {"phase"}  # one column of axes: a fixed frame fits them (side by side it may not)
FRAME_IN = {"left": 1.2, "right": 0.3, "top": 0.5, "bottom": 0.6, "gap": 0.35}  # inches; gap: between axes
PAD_IN = 0.1   # around what was drawn: savefig's pad_inches for bbox_inches="tight"
EDGE_PX = 2    # drawing this close to the frame's edge may have been cut off: laid out by tight_layout instead


@dataclass(frozen=True)
class FigureData:
    """What a run's figures show: ``signals`` by name (``t`` among them), the declared error columns of the
    tracked signals (``errors``) and the inputs, the axis label of each signal (``labels``; a name without one is
    its own label) and the actuator limits of the inputs that have them."""

    scenario: str
    signals: dict[str, np.ndarray]
    errors: tuple[str, ...]
    inputs: tuple[str, ...]
    labels: dict[str, str] = field(default_factory=dict)
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        return self.signals["t"]

    def label(self, name: str) -> str:
        return self.labels.get(name, name)


def weight_norms(names: Any) -> list[str]:
    """The ``norm_*`` signals of adaptive weights and estimates (error norms such as norm_e, norm_ec left out)."""
    return sorted(n for n in names if n.startswith("norm_") and not n.startswith("norm_e"))


def _errors(d: FigureData) -> list[str]:
    return [e for e in d.errors if e in d.signals]


def _inputs(d: FigureData) -> list[str]:
    return [n for n in d.inputs if n in d.signals]


def _pairs(d: FigureData) -> list[tuple[str, str]]:
    return [(q, f"d{q}") for q in ("q1", "q2") if {q, f"d{q}", f"{q}_r", f"d{q}_r"} <= d.signals.keys()]


def figure_names(d: FigureData) -> list[str]:
    """The figures this run has, in ``FIGURES``' order."""
    s = d.signals
    has = {"path": {"x", "y", "x_r", "y_r"} <= s.keys(), "errors": bool(_errors(d)), "inputs": bool(_inputs(d)),
           "weights": bool(weight_norms(s)), "lyapunov": "lyapunov" in s and np.abs(s["lyapunov"]).max() > 0,
           "phase": bool(_pairs(d))}
    return [n for n in FIGURES if has[n]]


def weight(d: FigureData, name: str) -> int:
    """About how long figure ``name`` takes to draw, in about hundredths of a second (fitted to measured drawing
    times, docs/benchmarks.md: each figure's own canvas and layout, then matplotlib's ticks and labels of each
    axis; a log axis has its minor ticks and mathtext labels, and the phase portraits are laid out by
    ``tight_layout``, a second pass of all of it): for the figure process's two shares (``figure_worker.split``)."""
    axes = {"path": 1, "errors": len(_errors(d)), "inputs": len(_inputs(d)), "weights": 1,
            "lyapunov": 2 if "lyapunov_dot" in d.signals else 1, "phase": len(_pairs(d))}[name]
    cost = 6 + 4 * axes + (4 if name == "lyapunov" else 0)
    return 2 * cost if name == "phase" else cost


def save_figure(fig: Any, out: Path | None, name: str, made: list, framed: bool = False) -> None:
    """Lay out ``fig``; save it as ``out/name.png`` (the path appended to ``made``), or keep the figure.
    ``framed``: a figure of one column of axes, saved by ``save_framed`` (once drawn, cropped)."""
    import matplotlib.pyplot as plt

    if out is None:
        fig.tight_layout()
        made.append(fig)
        return
    path = out / f"{name}.png"
    if not (framed and save_framed(fig, path)):
        fig.tight_layout()
        fig.savefig(path, dpi=DPI)
    plt.close(fig)
    made.append(path)


def save_framed(fig: Any, path: Path) -> bool:
    """Lay ``fig`` (one column of axes) out in the fixed frame ``FRAME_IN``, draw it once and save the PNG
    cropped to what was drawn, ``PAD_IN`` around it; False (nothing written) where the drawing reaches the
    frame's edge (``EDGE_PX``) or the figure is not drawn by Agg."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import to_rgba

    if not isinstance(fig.canvas, FigureCanvasAgg):
        return False
    _frame(fig)
    fig.set_dpi(DPI)
    renderer = fig.canvas.get_renderer()  # the one draw() reuses (same size and dpi)
    if hasattr(renderer, "mathtext_parser"):
        renderer.mathtext_parser = _mathtext_parser()
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())
    ink = (img != np.round(np.asarray(to_rgba(fig.get_facecolor())) * 255)).any(axis=2)
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    h, w = ink.shape
    if (not rows.size or rows[0] < EDGE_PX or cols[0] < EDGE_PX or rows[-1] >= h - EDGE_PX
            or cols[-1] >= w - EDGE_PX):
        return False
    import matplotlib.image

    pad = round(PAD_IN * DPI)
    crop = img[max(rows[0] - pad, 0):rows[-1] + pad + 1, max(cols[0] - pad, 0):cols[-1] + pad + 1]
    matplotlib.image.imsave(path, crop, dpi=DPI, format="png")  # savefig's PNG writer: its software tag, the dpi
    return True


@functools.cache
def _mathtext_parser() -> Any:
    """One mathtext parser for every figure's renderer. Agg gives each renderer (each figure) its own, whose
    cache of parsed text starts empty, so a log axis's tick labels (``$\\mathdefault{10^{-3}}$``) were parsed again
    in every figure; the parse of a text at a dpi and font is the same whichever figure asks."""
    from matplotlib.mathtext import MathTextParser

    return MathTextParser("path")  # what RendererAgg makes its own


def _frame(fig: Any) -> None:
    """The fixed margins of ``FRAME_IN`` (inches), and its gap between the axes of one column."""
    w, h = fig.get_size_inches()
    m, n = FRAME_IN, len(fig.axes)
    height = (h - m["top"] - m["bottom"] - m["gap"] * (n - 1)) / n  # of each axis
    fig.subplots_adjust(left=m["left"] / w, right=1 - m["right"] / w, top=1 - m["top"] / h,
                        bottom=m["bottom"] / h, hspace=m["gap"] / height)


def draw(d: FigureData, name: str) -> Any:
    """Figure ``name`` (one of ``figure_names(d)``), laid out by the caller (``save_figure``)."""
    if name == "path":
        return _path(d)
    if name == "errors":
        return _stacked(d, _errors(d), f"{d.scenario}: tracking errors (reference − actual)")
    if name == "inputs":
        return _stacked(d, _inputs(d), f"{d.scenario}: control inputs", d.limits)
    if name == "weights":
        return _weights(d)
    if name == "lyapunov":
        return _lyapunov(d)
    if name == "phase":
        return _phase(d, _pairs(d))
    raise ValueError(f"no figure {name!r} (one of {', '.join(FIGURES)})")


def draw_all(d: FigureData, out: Path | None, names: Iterable[str] | None = None) -> list[Any]:
    """Figures ``names`` (default: all this run has), saved into ``out`` (paths returned) or returned."""
    made: list[Any] = []
    for name in figure_names(d) if names is None else names:
        save_figure(draw(d, name), out, name, made, framed=name in FRAMED)
    return made


def _stacked(d: FigureData, names: list[str], title: str, limits: dict[str, tuple[float, float]] | None = None
             ) -> Any:
    """One axis per signal, a shared time axis labelled once, units on every axis."""
    import matplotlib.pyplot as plt

    t, s = d.t, d.signals
    fig, axes = plt.subplots(len(names), 1, figsize=(7, 1.7 * len(names) + 0.7), sharex=True, squeeze=False)
    for ax, n in zip(axes[:, 0], names, strict=True):
        ax.plot(t, s[n], lw=1.1)
        for bound in (limits or {}).get(n, ()):
            ax.axhline(bound, color="0.35", ls="--", lw=0.9)
        ax.set_ylabel(d.label(n))
        ax.grid(True, alpha=0.3)
    if limits and any(n in limits for n in names):
        axes[0, 0].plot([], [], color="0.35", ls="--", lw=0.9, label="actuator limit")
        axes[0, 0].legend(fontsize=8, loc="upper right")
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel(d.label("t"))
    return fig


def _path(d: FigureData) -> Any:
    import matplotlib.pyplot as plt

    s = d.signals
    fig, ax = plt.subplots(figsize=(5.5, 5))
    ax.plot(s["x_r"], s["y_r"], "k-", lw=1.2, label="reference")
    ax.plot(s["x"], s["y"], "--", lw=1.2, label="robot")
    ax.plot(s["x"][0], s["y"][0], "o", ms=4, label="robot at t = 0")
    ax.set_xlabel(d.label("x"))
    ax.set_ylabel(d.label("y"))
    ax.axis("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{d.scenario}: path")
    return fig


def _weights(d: FigureData) -> Any:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.2))
    for n in weight_norms(d.signals):
        ax.plot(d.t, d.signals[n], label=n)
    ax.set_xlabel(d.label("t"))
    ax.set_ylabel("Frobenius norm")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{d.scenario}: adaptive weights and estimates")
    return fig


def _lyapunov(d: FigureData) -> Any:
    import matplotlib.pyplot as plt

    s, t = d.signals, d.t
    rate = "lyapunov_dot" in s
    fig, axes = plt.subplots(2 if rate else 1, 1, figsize=(7, 5.2 if rate else 3.2), sharex=True, squeeze=False)
    ax = axes[0, 0]
    V = np.asarray(s["lyapunov"], float)
    if np.all(V > 0):
        ax.semilogy(t, V)
    else:
        ax.plot(t, V)
    ax.set_ylabel("V")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{d.scenario}: Lyapunov candidate")
    if rate:
        axes[1, 0].plot(t, s["lyapunov_dot"], lw=1.0)
        axes[1, 0].axhline(0.0, color="0.35", lw=0.8)
        axes[1, 0].set_ylabel("dV/dt (1/s)")
        axes[1, 0].grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel(d.label("t"))
    return fig


def _phase(d: FigureData, pairs: list[tuple[str, str]]) -> Any:
    import matplotlib.pyplot as plt

    s = d.signals
    fig, axes = plt.subplots(1, len(pairs), figsize=(5 * len(pairs), 4.5), squeeze=False)
    for ax, (q, dq) in zip(axes[0], pairs, strict=True):
        ax.plot(s[f"{q}_r"], s[f"{dq}_r"], "k-", lw=0.8, label="reference")
        ax.plot(s[q], s[dq], "--", lw=0.8, label="plant")
        ax.set_xlabel(d.label(q))
        ax.set_ylabel(d.label(dq))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{d.scenario}: phase portraits")
    return fig
