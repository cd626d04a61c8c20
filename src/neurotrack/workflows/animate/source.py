"""What an output directory holds, found from its files, and the runs in it as read back from disk.

Each run is a directory with ``timeseries.csv``, ``metrics.json`` and ``scenario.toml``.

    kind      recognised by                              its runs
    run       metrics.json + timeseries.csv              the directory itself
    compare   comparison.csv (results.csv: a ResultSet)  DIR/<slug of each label>/, in the table's order
    sweep     sweep.json, or summary.json + runs.parquet the worst sample, DIR/worst/ (when figures were made)
    identify  identify.json                              the learning run, the directory itself
    replay    replay.json                                the simulated run, DIR/sim/
    tune      best.toml or trials.parquet                none kept
    ablate    ablation.csv                               none kept
    league    league.json + league.parquet               none kept
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.results.result_set import LABEL, unique_slugs

SET_TABLES = ("comparison.csv", "results.csv")


def detect_kind(directory: str | Path) -> str:
    """The kind of neurotrack output ``directory`` is (see the table above), or a one-line ConfigError."""
    d = Path(directory)
    if not d.is_dir():
        hint = ""
        if not d.exists() and "/" not in str(directory) and not d.suffix:  # a scenario's name, maybe
            hint = (f" (a run's output directory is wanted: neurotrack run {directory} --out DIR writes one, "
                    "then give DIR)")
        raise ConfigError(f"{directory}: not a directory{hint}")
    has = {p.name for p in d.iterdir()}
    for kind, markers in (("league", {"league.json", "league.parquet"}), ("replay", {"replay.json"}),
                          ("identify", {"identify.json"}),
                          ("sweep", {"sweep.json"}), ("tune", {"best.toml"}), ("tune", {"trials.parquet"}),
                          ("ablate", {"ablation.csv"}), ("compare", {"comparison.csv"}), ("compare", {"results.csv"}),
                          ("sweep", {"summary.json", "runs.parquet"}), ("run", {"metrics.json", "timeseries.csv"})):
        if markers <= has:
            return kind
    raise ConfigError(f"{directory}: not a neurotrack output directory (no metrics.json with timeseries.csv, "
                      "comparison.csv, sweep.json, identify.json, replay.json, best.toml, ablation.csv or league.json)")


def read_signals(path: Path) -> dict[str, np.ndarray]:
    """The columns of a ``timeseries.csv`` by name (``t`` first)."""
    import pandas as pd

    try:
        df = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{path}: cannot read ({exc})") from None
    if "t" not in df.columns or not len(df):
        raise ConfigError(f"{path}: no time column 't' or no rows")
    return {c: df[c].to_numpy(dtype=float) for c in df.columns}


@dataclass
class RunOnDisk:
    """One run's directory read back: its label, signals, metrics and resolved scenario."""

    label: str
    path: Path
    signals: dict[str, np.ndarray]
    metrics: dict[str, Any] = field(default_factory=dict)
    scenario_toml: str = ""

    @cached_property
    def doc(self) -> dict[str, Any]:
        """The resolved scenario as a table ({} when the run has no ``scenario.toml``)."""
        return tomllib.loads(self.scenario_toml) if self.scenario_toml else {}

    @property
    def plant_kind(self) -> str:
        return str(self.doc.get("plant", {}).get("kind", ""))

    @cached_property
    def loop(self) -> Any:
        """The run's closed loop, rebuilt from its ``scenario.toml`` (what its plant looks like, its limits)."""
        from neurotrack.scenarios.loader import build_scenario

        if not self.scenario_toml:
            raise ConfigError(f"{self.path}: no scenario.toml, so the robot's geometry is unknown")
        return build_scenario(self.doc, source=str(self.path / "scenario.toml")).loop

    @property
    def t(self) -> np.ndarray:
        return self.signals["t"]


def read_run(path: str | Path, label: str | None = None) -> RunOnDisk:
    """A run's directory (``metrics.json``, ``timeseries.csv``, optionally ``scenario.toml``)."""
    p = Path(path)
    if not (p / "timeseries.csv").is_file():
        raise ConfigError(f"{p}: no timeseries.csv (not a run's directory)")
    metrics = json.loads((p / "metrics.json").read_text()) if (p / "metrics.json").is_file() else {}
    toml = (p / "scenario.toml").read_text() if (p / "scenario.toml").is_file() else ""
    return RunOnDisk(label or metrics.get("scenario", p.name), p, read_signals(p / "timeseries.csv"), metrics, toml)


def set_table(directory: Path) -> Path:
    """The table of a saved result set (``comparison.csv`` or ``results.csv``)."""
    return next(directory / n for n in SET_TABLES if (directory / n).is_file())


def set_labels(directory: Path) -> list[str]:
    import pandas as pd

    table = pd.read_csv(set_table(directory), dtype={LABEL: str}, keep_default_na=False)
    return list(table[LABEL])


def runs_of(directory: str | Path) -> list[RunOnDisk]:
    """The runs whose time series ``directory`` keeps, in order (see the table above)."""
    d = Path(directory)
    kind = detect_kind(d)
    if kind in ("run", "identify"):
        return [read_run(d)]
    if kind == "compare":
        labels = set_labels(d)
        return [read_run(d / s, lb) for lb, s in zip(labels, unique_slugs(labels), strict=True)
                if (d / s / "timeseries.csv").is_file()]
    if kind == "sweep":
        if not (d / "worst" / "timeseries.csv").is_file():
            return []
        summary = json.loads((d / "summary.json").read_text()) if (d / "summary.json").is_file() else {}
        worst = (summary.get("worst") or {}).get("sample")
        return [read_run(d / "worst", f"worst: sample {worst}" if worst is not None else "worst sample")]
    if kind == "replay":
        return [read_run(d / "sim", "simulation")] if (d / "sim" / "timeseries.csv").is_file() else []
    return []
