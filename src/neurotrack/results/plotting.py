"""Paper-style figures of a Result, chosen by the signals it has, and the units of signals.

Every axis carries its unit: ``signal_unit`` reads the unit a run declares for each of its columns
(``Result.columns``: ``u1`` is a voltage on the Mecanum robot, unitless on the DNN plant); handed a plant (or its
Signals table) instead, it falls back on the plant's table and the name (``signals.unit_from_name``).
``input_limits`` reads a plant's actuator limits off its own ``saturate``. The figures themselves are drawn by
``neurotrack.results.figures`` from plain data (``figure_data``), in the command line's figure process when it has
one (``neurotrack.results.figure_worker``).
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from neurotrack.results import figure_worker
from neurotrack.results.figures import FigureData, draw_all
from neurotrack.results.figures import save_figure as save_figure  # the figures' layout and dpi
from neurotrack.results.figures import weight_norms as weight_norms
from neurotrack.signals import UNITS as UNITS  # the units of the signals that are no plant's own
from neurotrack.signals import axis_unit

BIG = 1e12                          # an input this large is limited by any actuator that has a limit


def __getattr__(name: str) -> Any:
    """``plt`` (``matplotlib.pyplot``, which the workflows' figures import from here) on first use: a run whose
    figures the figure process draws never imports matplotlib (≈ 0.4 s)."""
    if name == "plt":
        import matplotlib.pyplot as plt

        return plt
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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


def figure_data(res: Any, plant: Any = None) -> FigureData:
    """What ``res``'s figures need, as plain data (``figures.FigureData``): its signals with the axis label of
    each (``axis_label``, units from the run's declared columns, else ``plant``'s Signals table), its declared
    error columns and the actuator limits of ``plant``'s inputs."""
    signals = getattr(res, "columns", None) or (plant.signals() if plant is not None else None)  # declared units
    s = res.signals
    labels = {n: axis_label(n, signals) for n in ("t", *s)}
    limits = input_limits(plant) if plant is not None and any(n in s for n in res.inputs) else {}
    errors = tuple(map(res.error_column, res.tracked))
    return FigureData(res.scenario, dict(s), errors, tuple(res.inputs), labels, limits)


def start_figures(res: Any, out_dir: str | Path) -> Callable[[], list[Path]]:
    """Begin saving ``res``'s figures into ``out_dir``: handed to the command line's figure process when it
    started one (``figure_worker``), which draws them meanwhile; the function returned waits for them (or
    draws them here, without one or when it failed) and gives their paths once every file is written. Call
    ``figure_worker.discard()`` instead when giving up."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = figure_data(res, plant_from_toml(res.scenario_toml))
    if not figure_worker.submit(data, out):
        return lambda: draw_all(data, out)
    return lambda: figure_worker.collect() or draw_all(data, out)


def plot_result(res: Any, out_dir: str | Path | None = None) -> list[Any]:
    """x–y path, tracking errors, inputs (with the actuator limits), weight norms, Lyapunov trace, phase portraits:
    saved into ``out_dir`` (``start_figures``; the paths returned) or, without one, returned."""
    if out_dir is not None:
        return start_figures(res, out_dir)()
    return draw_all(figure_data(res, plant_from_toml(res.scenario_toml)), None)
