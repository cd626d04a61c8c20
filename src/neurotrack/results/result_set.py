"""An ordered set of labelled runs: one row schema, one table, overlaid figures, one directory layout.

Every collection of runs (``compare``'s variants, a sweep's samples) flattens a run into a row with
``result_row``; the row schema, in column order:

    label                  str, the run's label, for people (a sweep writes ``sample``, its index, instead)
    <values>               the run's own values, e.g. a sweep's drawn ``plant.mass``, ``plant.pose0[1]``
    SIGNAL.METRIC          every tracking metric (rms, max_abs, iae, final_abs, rms_steady, max_abs_steady,
                           settling_time) of every tracked error (``x.rms_steady``, ``theta.max_abs``), then
                           every effort metric (rms, max_abs, at_limit_fraction, tv_per_s) of every input
                           (``tau_r.rms``); floats, as in ``Result.metrics()`` (``metrics``' module docstring),
                           a settling time that never came (null there) NaN
    position.rms_steady    sqrt(x.rms_steady² + y.rms_steady²), when x and y are tracked
    run.diverged           bool
    run.t_diverged         float: when the run diverged; NaN when it did not

Timings are left out on purpose: a row depends only on the run, so rows compare exactly.

``ResultSet.save(DIR)`` writes the table (``results.csv``; ``compare`` names it ``comparison.csv``), each
run's own ``Result.save`` in ``DIR/<slug of its label>/`` (``slugs``: in row order) and the overlaid figures.
"""

from __future__ import annotations

import math
import re
import unicodedata
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from neurotrack.metrics import EFFORT_KEYS, TRACKING_KEYS, position_rms_steady
from neurotrack.results.result import Result
from neurotrack.results.styles import common_step, dashed, log_floor, mark_times, position_error, style
from neurotrack.signals import UNITS as UNITS  # the units of the signals that are no plant's own
from neurotrack.signals import axis_unit

LABEL = "label"
POSITION = "position.rms_steady"
DIVERGED = "run.diverged"
T_DIVERGED = "run.t_diverged"

_GREEK = re.compile(r"^GREEK (?:SMALL|CAPITAL) LETTER ([A-Z]+)$")
SLUG_MAX = 60


def result_row(label: str, result: Result, values: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The row of one run, in the schema of this module's docstring."""
    values = dict(values or {})
    if LABEL in values:
        raise ValueError(f"run '{label}': a value may not be named '{LABEL}'")
    m = result.metrics()
    row: dict[str, Any] = {LABEL: str(label), **values}
    for name, stats in m["tracking"].items():
        row.update({f"{name}.{k}": _number(stats[k]) for k in TRACKING_KEYS})
    for name, stats in m["effort"].items():
        row.update({f"{name}.{k}": _number(stats[k]) for k in EFFORT_KEYS})
    if {"x", "y"} <= m["tracking"].keys():
        row[POSITION] = position_rms_steady(m)
    row[DIVERGED] = bool(m["diverged"])
    row[T_DIVERGED] = math.nan if m["t_diverged"] is None else float(m["t_diverged"])
    return row


def _number(value: float | None) -> float:
    """A metric as a column value: None (a settling time that never came) as NaN."""
    return math.nan if value is None else float(value)


def _ascii(ch: str) -> str:
    """One character as ASCII: accents dropped (V̂ -> V), Greek letters spelled out (α -> alpha), else ''."""
    out = ""
    for c in unicodedata.normalize("NFKD", ch):  # the combining accents of a decomposed letter name no letter
        greek = _GREEK.match(unicodedata.name(c, ""))
        out += c if c.isascii() else greek.group(1).lower() if greek else ""
    return out


def slug(label: str) -> str:
    """A directory name for a label: lowercase ASCII letters and digits, other runs of characters as one '-'.

    ``"paper α1 = 4, α2 = 3"`` -> ``"paper-alpha1-4-alpha2-3"``; never empty (``"run"`` when nothing is left),
    at most ``SLUG_MAX`` characters.
    """
    text = "".join(_ascii(ch) for ch in str(label)).lower()
    text = re.sub(r"[^a-z0-9]+", "-", text).strip("-")
    return text[:SLUG_MAX].rstrip("-") or "run"


def unique_slugs(labels: Iterable[str]) -> list[str]:
    """``slug`` of every label, made unique in order: a repeat gets ``-2``, ``-3``, ... (never a taken name)."""
    taken: set[str] = set()
    out = []
    for label in labels:
        base = name = slug(label)
        n = 1
        while name in taken:
            n += 1
            name = f"{base}-{n}"
        taken.add(name)
        out.append(name)
    return out


def unit_label(name: str, plant: Any = None) -> str:
    """``"x (m)"``, ``"e_theta (rad)"`` of ``plant``'s signals (a Plant or its Signals; ``UNITS`` only without
    one); the bare name when its unit is not known."""
    unit = axis_unit(name, plant)
    return f"{name} ({unit})" if unit else name


class ResultSet:
    """Runs in order, each a unique non-empty label, a ``Result`` and optional values (a sweep's drawn values)."""

    csv_name = "results.csv"   # the table ``save`` writes
    plot_prefix = "set_"       # the overlaid figures: set_path.png, set_errors.png, set_inputs.png

    def __init__(self, runs: Iterable[tuple[str, Result]] = (),
                 values: Sequence[Mapping[str, Any] | None] | None = None, title: str | None = None) -> None:
        runs = list(runs)
        values = [None] * len(runs) if values is None else list(values)
        if len(values) != len(runs):
            raise ValueError(f"{len(runs)} runs but {len(values)} values")
        self._labels: list[str] = []
        self._results: list[Result] = []
        self._values: list[dict[str, Any]] = []
        self._title = title
        for (label, result), v in zip(runs, values, strict=True):
            self.add(label, result, v)

    def add(self, label: str, result: Result, values: Mapping[str, Any] | None = None) -> None:
        """Append a run; its label must be a non-empty string not already in the set."""
        if not isinstance(label, str) or not label.strip():
            raise ValueError(f"a run's label must be a non-empty string, got {label!r}")
        if label in self._labels:
            raise ValueError(f"label {label!r} is in the set already")
        self._labels.append(label)
        self._results.append(result)
        self._values.append(dict(values or {}))

    @property
    def labels(self) -> list[str]:
        return list(self._labels)

    @property
    def results(self) -> list[Result]:
        return list(self._results)

    @property
    def values(self) -> list[dict[str, Any]]:
        return [dict(v) for v in self._values]

    @property
    def slugs(self) -> list[str]:
        """The runs' directory names under ``save``'s directory, in order."""
        return unique_slugs(self._labels)

    @property
    def title(self) -> str:
        """The given title, else the runs' scenario when they share one."""
        if self._title:
            return self._title
        names = {r.scenario for r in self._results}
        return names.pop() if len(names) == 1 else "runs"

    def __len__(self) -> int:
        return len(self._results)

    def __iter__(self) -> Iterator[tuple[str, Result]]:
        return iter(zip(self._labels, self._results, strict=True))

    def __getitem__(self, key: str | int) -> Result:
        if isinstance(key, str):
            if key not in self._labels:
                raise KeyError(f"no run labelled {key!r} (have: {', '.join(map(repr, self._labels))})")
            return self._results[self._labels.index(key)]
        return self._results[key]

    def rows(self) -> list[dict[str, Any]]:
        """One row per run, in the schema of this module's docstring."""
        return [result_row(lb, r, v) for lb, r, v in zip(self._labels, self._results, self._values, strict=True)]

    def to_pandas(self) -> Any:
        """The rows as a DataFrame, one row per run."""
        import pandas as pd

        return pd.DataFrame(self.rows())

    def save(self, out_dir: str | Path, plots: bool = True, csv_name: str | None = None) -> list[Path]:
        """The table (``csv_name``, default ``csv_name`` of the class), each run's ``Result.save`` in
        ``out_dir/<slug>/`` and (``plots``) the overlaid figures; returns the paths written."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        table = out / (csv_name or self.csv_name)
        self.to_pandas().to_csv(table, index=False)
        written = [table]
        for name, r in zip(self.slugs, self._results, strict=True):
            written += r.save(out / name, plots=plots)
        if plots:
            written += self.plot(out)
        return written

    def plot(self, out_dir: str | Path | None = None) -> list[Any]:
        """Every run overlaid on shared axes: x–y path with the reference (when x, y, x_r, y_r exist),
        tracking errors, inputs. Saved as PNG into ``out_dir`` (paths returned), else the figures returned."""
        from neurotrack.results.plotting import (  # the headless backend, selected there
            plant_from_toml,
            plt,
            save_figure,
        )

        out = Path(out_dir) if out_dir is not None else None
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
        made: list[Any] = []
        if not self._results:
            return made

        def done(fig: Any, name: str) -> None:
            save_figure(fig, out, f"{self.plot_prefix}{name}", made)

        first = self._results[0]
        plant = plant_from_toml(first.scenario_toml)
        signals = first.columns or (plant.signals() if plant is not None else None)   # the declared units
        if {"x", "y", "x_r", "y_r"} <= first.signals.keys():
            done(self._path_figure(plt, first, signals), "path")
        for kind, names in (("errors", [first.error_column(n) for n in first.tracked]), ("inputs", list(first.inputs))):
            if names:
                done(self._signals_figure(plt, kind, names, signals), kind)
        return made

    def _path_figure(self, plt: Any, first: Result, signals: Any) -> Any:
        """The runs' paths over the reference (equal axes), each marked at the same instants, and under them each
        run's distance to the reference on a log axis, where runs that differ by millimetres come apart. The runs
        are drawn widest and lightest first (``styles``): one lying on another leaves it showing at its edges."""
        fig, (ax, low) = plt.subplots(2, 1, figsize=(6.5, 7.6), gridspec_kw={"height_ratios": (2.6, 1.0)})
        ax.plot(first["x_r"], first["y_r"], "-", color="0.1", lw=0.9, label="reference")
        step, errors = common_step([r.t for r in self._results]), []
        for i, (label, r) in enumerate(self):
            st = dashed(style(i, len(self)))
            _, idx, _ = mark_times(r.t, step)
            ax.plot(r["x"], r["y"], label=label, markevery=idx.tolist(), **st.mpl(marks=True))
            e = position_error(r.signals)
            if e is not None:
                errors.append(e)
                low.plot(r.t, e, markevery=idx.tolist(), **st.mpl(marks=True))
        ax.set(xlabel=unit_label("x", signals), ylabel=unit_label("y", signals),
               title=f"{self.title}: paths (marked every {step:g} s from the start)")
        ax.axis("equal")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        span = log_floor(errors)
        if span is not None:
            low.set_yscale("log")
            low.set_ylim(span[0] / 1.2, span[1] * 1.2)
        low.set(xlabel=unit_label("t"), ylabel="‖(x, y) − (x_r, y_r)‖ (m)")
        low.set_title("distance to the reference (log scale)", fontsize=9, loc="left")
        low.grid(True, alpha=0.3)
        low.grid(True, which="minor", alpha=0.1)
        return fig

    def _signals_figure(self, plt: Any, kind: str, names: list[str], signals: Any) -> Any:
        """One axis per signal, every run that has it on each, in its style (``styles``)."""
        fig, axes = plt.subplots(len(names), 1, figsize=(7.5, 1.9 * len(names) + 0.6), sharex=True, squeeze=False)
        for ax, n in zip(axes[:, 0], names, strict=True):
            for i, (label, r) in enumerate(self):
                if n in r.signals:
                    ax.plot(r.t, r[n], label=label, **(style(i, len(self)).mpl() if len(self) > 1 else {"lw": 1.0}))
            ax.set_ylabel(unit_label(n, signals))
            ax.grid(True, alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        axes[0, 0].set_title(f"{self.title}: {kind}" + (" (reference − actual)" if kind == "errors" else ""))
        axes[-1, 0].set_xlabel(unit_label("t"))
        return fig
