"""A run's result: named signals over time, metrics, files and figures.

Each recorded column is declared (``ClosedLoop.columns``: role, unit, ``of``) and the result carries the table
(``Result.columns``, written to ``metrics.json`` as ``"signals"``); the tracked errors are its ``"error"``
columns."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jax
import numpy as np

from neurotrack.metrics import effort_metrics, lyapunov_metrics, tracking_metrics
from neurotrack.signals import Columns, Signal
from neurotrack.sim.simulate import RawRun


@dataclass
class Result:
    """Signals by name (each an array over ``t``) and what is needed to judge them."""

    scenario: str
    signals: dict[str, np.ndarray]
    tracked: tuple[str, ...]          # the tracked signals: the ``of`` of the declared error columns
    inputs: tuple[str, ...]
    dt: float
    mode: str
    t_final: float
    steady_fraction: float
    diverged: bool = False
    t_diverged: float | None = None
    wall_time_s: float = 0.0
    compile_time_s: float = 0.0
    final_state: Any = None
    scenario_toml: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    input_limits: dict[str, tuple[float, float]] = field(default_factory=dict)  # plant.input_limits(): at_limit
    oracle: bool = False              # the controller was handed the true plant (``reads_truth``): not deployable
    columns: Columns = field(default_factory=Columns)  # name -> declared Signal (role, unit) of each column

    @property
    def t(self) -> np.ndarray:
        return self.signals["t"]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal '{name}' (have: {', '.join(sorted(self.signals))})") from None

    @classmethod
    def from_raw(cls, raw: RawRun, scenario: Any, index: int | None = None) -> Result:
        """Build from a raw run (``index`` picks one run of a batch); truncates at divergence."""
        loop = scenario.loop
        pick = (lambda a: a) if index is None else (lambda a: a[index])
        recs = {k: np.asarray(pick(v)) for k, v in raw.records.items()}
        diverged = bool(pick(raw.diverged))
        t_div = None
        if diverged:
            j = int(pick(raw.diverged_record))
            recs = {k: v[: j + 1] for k, v in recs.items()}
            t_div = float(recs["t"][-1] + loop.sim.record_dt)
        final = jax.tree_util.tree_map(lambda a: np.asarray(pick(a)), raw.final)
        n = 1 if index is None else int(np.shape(raw.diverged)[0])
        declared = loop.columns(recorded=recs)
        # in declaration order; a name no one declares (a law that declares nothing): its unit is unknown
        columns = Columns((*(s for n, s in declared.items() if n in recs),
                           *(Signal(k, "", "controller") for k in recs if k not in declared)), loop.plant)
        return cls(
            scenario=scenario.name, signals=recs,
            tracked=tuple(columns.errors()), columns=columns,
            inputs=tuple(loop.plant.input_names), dt=loop.sim.dt, mode=loop.sim.mode,
            t_final=loop.sim.t_final, steady_fraction=loop.sim.steady_fraction, diverged=diverged,
            t_diverged=t_div, wall_time_s=raw.wall_time_s / n, compile_time_s=raw.compile_time_s,
            final_state=final, scenario_toml=scenario.to_toml(), input_limits=dict(loop.plant.input_limits()),
            oracle=bool(loop.controller.reads_truth))

    def error_column(self, name: str) -> str:
        """The column of tracked signal ``name``'s error: the declared one (``e_<name>`` for a result built by
        hand without a column table)."""
        return self.columns.errors().get(name, f"e_{name}")

    @property
    def steady_window(self) -> tuple[float, float]:
        return (self.t_final * (1.0 - self.steady_fraction), self.t_final)

    def metrics(self) -> dict[str, Any]:
        """metrics.json (``neurotrack.metrics``); a diverged run settled nowhere (its records stop there)."""
        t = self.t
        t0 = self.steady_window[0]
        tracking = {n: tracking_metrics(t, self.signals[self.error_column(n)], t0) for n in self.tracked}
        if self.diverged:
            for m in tracking.values():
                m["settling_time"] = None
        return {
            "scenario": self.scenario, "oracle": self.oracle, "t_final": self.t_final, "dt": self.dt,
            "mode": self.mode,
            "diverged": self.diverged, "t_diverged": self.t_diverged,
            "steady_window": list(self.steady_window),
            "tracking": tracking,
            "effort": {n: effort_metrics(t, self.signals[n], self.input_limits.get(n)) for n in self.inputs},
            **({"lyapunov": lyapunov_metrics(self.signals["lyapunov"])} if "lyapunov" in self.signals else {}),
            "wall_time_s": self.wall_time_s, "compile_time_s": self.compile_time_s,
            **({"signals": self.columns.to_json()} if self.columns else {}),
        }

    def to_pandas(self) -> Any:
        import pandas as pd

        df = pd.DataFrame({k: v for k, v in self.signals.items()})
        return df.set_index("t")

    def save(self, out_dir: str | Path, plots: bool = True) -> list[Path]:
        """Write metrics.json, timeseries.csv, scenario.toml and (optionally) the figures."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        figures = None
        if plots:  # first: a figure process (the command line's) draws them while the files below are written
            from neurotrack.results.plotting import start_figures

            figures = start_figures(self, out)
        try:
            written = [out / "metrics.json", out / "timeseries.csv"]
            (out / "metrics.json").write_text(json.dumps(self.metrics(), indent=2))
            write_csv(self.signals, out / "timeseries.csv")
            if self.scenario_toml is not None:
                (out / "scenario.toml").write_text(self.scenario_toml)
                written.append(out / "scenario.toml")
        except BaseException:
            from neurotrack.results import figure_worker

            figure_worker.discard()  # nothing is drawn into ``out`` after this
            raise
        return written + (figures() if figures is not None else [])

    def plot(self, out_dir: str | Path | None = None) -> list[Any]:
        """The paper-style figures; saved as PNG into ``out_dir`` (paths returned) or returned."""
        from neurotrack.results.plotting import plot_result

        return plot_result(self, out_dir)


def write_csv(signals: dict[str, np.ndarray], path: Path) -> None:
    """``timeseries.csv``: one row per recorded instant, ``t`` first, the text pandas'
    ``to_pandas().to_csv(path)`` writes, byte for byte (the shortest text that reads back as the same float64,
    an empty field for NaN), in a third of its time and without importing pandas; pandas writes any signal
    that is not a 1-D float64 array."""
    names = ["t", *(n for n in signals if n != "t")]
    cols = [np.asarray(signals[n]) for n in names]
    if any(c.dtype != np.float64 or c.ndim != 1 or len(c) != len(cols[0]) for c in cols):
        import pandas as pd

        pd.DataFrame(signals).set_index("t").to_csv(path)
        return
    field = _field if any(np.isnan(c).any() for c in cols) else repr
    lines = [",".join(names)]
    lines += [",".join(map(field, row)) for row in zip(*(c.tolist() for c in cols), strict=True)]
    lines.append("")
    with open(path, "w", newline="") as f:
        f.write(os.linesep.join(lines))


def _field(x: float) -> str:
    return "" if x != x else repr(x)  # NaN is the one float unequal to itself
