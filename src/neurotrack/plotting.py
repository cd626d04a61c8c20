"""Paper-style figures of a Result, chosen by the signals it has (headless Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def save_figure(fig: Any, out: Path | None, name: str, made: list) -> None:
    """Lay out ``fig``; save it as ``out/name.png`` (the path appended to ``made``), or keep the figure."""
    fig.tight_layout()
    if out is None:
        made.append(fig)
        return
    path = out / f"{name}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    made.append(path)


def _lines(ax: Any, t: Any, signals: dict, names: list[str], ylabel: str) -> None:
    for n in names:
        ax.plot(t, signals[n], label=n)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if names:
        ax.legend(fontsize=8)


def plot_result(res: Any, out_dir: str | Path | None = None) -> list[Any]:
    """x–y path, tracking errors, inputs, weight norms, Lyapunov trace, phase portraits."""
    s, t = res.signals, res.t
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    made: list[Any] = []
    if {"x", "y", "x_r", "y_r"} <= s.keys():
        fig, ax = plt.subplots(figsize=(5.5, 5))
        ax.plot(s["x_r"], s["y_r"], "k-", lw=1.2, label="reference")
        ax.plot(s["x"], s["y"], "--", lw=1.2, label="robot")
        ax.plot(s["x"][0], s["y"][0], "o", ms=4, label="start")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.axis("equal")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(res.scenario)
        save_figure(fig, out, "path", made)
    errs = [f"e_{n}" for n in res.tracked]
    if errs:
        fig, axes = plt.subplots(len(errs), 1, figsize=(7, 1.8 * len(errs) + 0.6), sharex=True, squeeze=False)
        for ax, n in zip(axes[:, 0], errs, strict=True):
            _lines(ax, t, s, [n], n)
        axes[0, 0].set_title(f"{res.scenario}: tracking errors (reference − actual)")
        save_figure(fig, out, "errors", made)
    if res.inputs:
        fig, ax = plt.subplots(figsize=(7, 3.2))
        _lines(ax, t, s, list(res.inputs), "input")
        ax.set_title("control inputs")
        save_figure(fig, out, "inputs", made)
    norms = sorted(k for k in s if k.startswith("norm_"))
    if norms:
        fig, ax = plt.subplots(figsize=(7, 3.2))
        _lines(ax, t, s, norms, "‖weights‖")
        ax.set_title("weight norms")
        save_figure(fig, out, "weights", made)
    if "lyapunov" in s and abs(s["lyapunov"]).max() > 0:
        fig, ax = plt.subplots(figsize=(7, 3.2))
        ax.semilogy(t, abs(s["lyapunov"]) + 1e-300)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("V")
        ax.grid(True, alpha=0.3)
        ax.set_title("Lyapunov candidate")
        save_figure(fig, out, "lyapunov", made)
    pairs = [(q, f"d{q}") for q in ("q1", "q2") if {q, f"d{q}", f"{q}_r", f"d{q}_r"} <= s.keys()]
    if pairs:
        fig, axes = plt.subplots(1, len(pairs), figsize=(5 * len(pairs), 4.5), squeeze=False)
        for ax, (q, dq) in zip(axes[0], pairs, strict=True):
            ax.plot(s[f"{q}_r"], s[f"{dq}_r"], "k-", lw=0.8, label="reference")
            ax.plot(s[q], s[dq], "--", lw=0.8, label="plant")
            ax.set_xlabel(q)
            ax.set_ylabel(dq)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
        save_figure(fig, out, "phase", made)
    return made
