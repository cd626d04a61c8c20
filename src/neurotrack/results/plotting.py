"""Paper-style figures of a Result, chosen by the signals it has, and the units of signals.

Every axis carries its unit: ``signal_unit`` reads the unit a run declares for each of its columns
(``Result.columns``: ``u1`` is a voltage on the Mecanum robot, unitless on the DNN plant); handed a plant (or its
Signals table) instead, it falls back on the plant's table and the name (``plants.signals.unit_from_name``).
``input_limits`` reads a plant's actuator limits off its own ``saturate``.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from neurotrack.plants.signals import UNITS as UNITS  # the units of the signals that are no plant's own
from neurotrack.plants.signals import axis_unit

BIG = 1e12                          # an input this large is limited by any actuator that has a limit


def signal_unit(name: str, plant: Any = None) -> str | None:
    """The unit of signal ``name`` of a run's declared ``Columns`` (``plant``; else a Plant or its ``signals()``,
    the name-based fallback; without one, only the signals that are no plant's own: ``UNITS``), None when it has
    none or it is not known."""
    return axis_unit(name, plant)


def axis_label(name: str, plant: Any = None) -> str:
    """``"e_x (m)"``; the bare name when no unit is known."""
    unit = signal_unit(name, plant)
    return f"{name} ({unit})" if unit else name


def input_limits(plant: Any) -> dict[str, tuple[float, float]]:
    """{input: (lower, upper)} for each input ``plant.saturate`` limits (a huge input each way, what comes out)."""
    n = len(plant.input_names)
    hi = np.asarray(plant.saturate(np.full(n, BIG)), float)
    lo = np.asarray(plant.saturate(np.full(n, -BIG)), float)
    return {name: (float(lo[i]), float(hi[i])) for i, name in enumerate(plant.input_names)
            if abs(hi[i]) < BIG / 10 or abs(lo[i]) < BIG / 10}


def plant_from_toml(scenario_toml: str | None) -> Any:
    """The plant described in a resolved scenario's TOML (None when there is none or it cannot be built)."""
    if not scenario_toml:
        return None
    try:
        return plant_from_doc(tomllib.loads(scenario_toml))
    except tomllib.TOMLDecodeError:
        return None


def plant_from_doc(doc: Any) -> Any:
    """The plant of a resolved scenario's parsed TOML (None when it has none or it cannot be built)."""
    import neurotrack.plants  # noqa: F401  (the bundled plants register themselves)
    from neurotrack.description import build
    from neurotrack.infra.errors import ConfigError
    from neurotrack.registry import lookup

    try:
        table = doc["plant"]
        return build(lookup("plant", table["kind"], "plant.kind"), table, "plant")
    except (KeyError, TypeError, ConfigError):
        return None


def weight_norms(names: Any) -> list[str]:
    """The ``norm_*`` signals of adaptive weights and estimates (error norms such as norm_e, norm_ec left out)."""
    return sorted(n for n in names if n.startswith("norm_") and not n.startswith("norm_e"))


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


def _stacked(t: Any, s: dict, names: list[str], signals: Any, title: str,
             limits: dict[str, tuple[float, float]] | None = None) -> Any:
    """One axis per signal, a shared time axis labelled once, units on every axis."""
    fig, axes = plt.subplots(len(names), 1, figsize=(7, 1.7 * len(names) + 0.7), sharex=True, squeeze=False)
    for ax, n in zip(axes[:, 0], names, strict=True):
        ax.plot(t, s[n], lw=1.1)
        for bound in (limits or {}).get(n, ()):
            ax.axhline(bound, color="0.35", ls="--", lw=0.9)
        ax.set_ylabel(axis_label(n, signals))
        ax.grid(True, alpha=0.3)
    if limits and any(n in limits for n in names):
        axes[0, 0].plot([], [], color="0.35", ls="--", lw=0.9, label="actuator limit")
        axes[0, 0].legend(fontsize=8, loc="upper right")
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel(axis_label("t"))
    return fig


def _path(res: Any, signals: Any) -> Any:
    s = res.signals
    fig, ax = plt.subplots(figsize=(5.5, 5))
    ax.plot(s["x_r"], s["y_r"], "k-", lw=1.2, label="reference")
    ax.plot(s["x"], s["y"], "--", lw=1.2, label="robot")
    ax.plot(s["x"][0], s["y"][0], "o", ms=4, label="robot at t = 0")
    ax.set_xlabel(axis_label("x", signals))
    ax.set_ylabel(axis_label("y", signals))
    ax.axis("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{res.scenario}: path")
    return fig


def _lyapunov(res: Any) -> Any:
    s, t = res.signals, res.t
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
    ax.set_title(f"{res.scenario}: Lyapunov candidate")
    if rate:
        axes[1, 0].plot(t, s["lyapunov_dot"], lw=1.0)
        axes[1, 0].axhline(0.0, color="0.35", lw=0.8)
        axes[1, 0].set_ylabel("dV/dt (1/s)")
        axes[1, 0].grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel(axis_label("t"))
    return fig


def _phase(res: Any, pairs: list[tuple[str, str]], signals: Any) -> Any:
    s = res.signals
    fig, axes = plt.subplots(1, len(pairs), figsize=(5 * len(pairs), 4.5), squeeze=False)
    for ax, (q, dq) in zip(axes[0], pairs, strict=True):
        ax.plot(s[f"{q}_r"], s[f"{dq}_r"], "k-", lw=0.8, label="reference")
        ax.plot(s[q], s[dq], "--", lw=0.8, label="plant")
        ax.set_xlabel(axis_label(q, signals))
        ax.set_ylabel(axis_label(dq, signals))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{res.scenario}: phase portraits")
    return fig


def plot_result(res: Any, out_dir: str | Path | None = None) -> list[Any]:
    """x–y path, tracking errors, inputs (with the actuator limits), weight norms, Lyapunov trace, phase portraits."""
    s, t = res.signals, res.t
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    made: list[Any] = []
    plant = plant_from_toml(res.scenario_toml)
    signals = getattr(res, "columns", None) or (plant.signals() if plant is not None else None)  # declared units
    if {"x", "y", "x_r", "y_r"} <= s.keys():
        save_figure(_path(res, signals), out, "path", made)
    errs = [e for e in map(res.error_column, res.tracked) if e in s]   # the declared error columns
    if errs:
        title = f"{res.scenario}: tracking errors (reference − actual)"
        save_figure(_stacked(t, s, errs, signals, title), out, "errors", made)
    inputs = [n for n in res.inputs if n in s]
    if inputs:
        limits = input_limits(plant) if plant is not None else {}
        save_figure(_stacked(t, s, inputs, signals, f"{res.scenario}: control inputs", limits), out, "inputs", made)
    norms = weight_norms(s)
    if norms:
        fig, ax = plt.subplots(figsize=(7, 3.2))
        for n in norms:
            ax.plot(t, s[n], label=n)
        ax.set_xlabel(axis_label("t"))
        ax.set_ylabel("Frobenius norm")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"{res.scenario}: adaptive weights and estimates")
        save_figure(fig, out, "weights", made)
    if "lyapunov" in s and np.abs(s["lyapunov"]).max() > 0:
        save_figure(_lyapunov(res), out, "lyapunov", made)
    pairs = [(q, f"d{q}") for q in ("q1", "q2") if {q, f"d{q}", f"{q}_r", f"d{q}_r"} <= s.keys()]
    if pairs:
        save_figure(_phase(res, pairs, signals), out, "phase", made)
    return made
