"""Labelled variants of one scenario, run side by side: one metrics table, one CSV, overlaid figures.

A variant is a label and a list of dotted overrides (``with-nn``, ``without-nn:controller.network.
enabled=false``). Variants whose closed loops have one pytree structure (same tree and leaf shapes:
only traced parameters such as float gains differ) run as ONE vmapped batch; otherwise one by one,
each compiled for its own structure. ``comparison.csv`` has one row per variant: the column
``variant``, then ``SIGNAL.METRIC`` (``x.rms_steady``, ``position.rms_steady``, ``tau_r.rms``, …) and
``run.diverged``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import numpy as np

from neurotrack.errors import ConfigError
from neurotrack.metrics import TRACKING_KEYS, position_rms_steady
from neurotrack.results import Result
from neurotrack.runner import run_batch, run_scenario
from neurotrack.scenarios.loader import Scenario, load_scenario, parse_override
from neurotrack.textsplit import split_top_level

_LABEL = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")  # also a directory name under --out


@dataclass(frozen=True)
class Variant:
    """A label and the dotted overrides (``KEY=VALUE``) that make this variant of the scenario."""

    label: str
    overrides: tuple[str, ...] = ()


def _check_label(label: str, where: str) -> str:
    if not _LABEL.match(label):
        raise ConfigError(f"{where}: variant label {label!r} must be letters, digits and _ . + - "
                          f"(it names a directory)")
    return label


def split_assignments(text: str) -> list[str]:
    """Split ``a=1,b=[1, 2],c="x,y"`` at the commas outside brackets and quotes."""
    return [p for p in split_top_level(text) if p]


def parse_variant(spec: str) -> Variant:
    """``LABEL:KEY=VALUE[,KEY=VALUE...]`` (``LABEL:`` alone is the scenario as it is)."""
    where = f"--variant '{spec}'"
    if ":" not in spec:
        raise ConfigError(f"{where}: expected LABEL:KEY=VALUE[,KEY=VALUE], e.g. "
                          f"slow:controller.gains.k1=1.0")
    label, _, rest = spec.partition(":")
    label = _check_label(label.strip(), where)
    try:
        overrides = tuple(split_assignments(rest))
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    for o in overrides:
        try:
            parse_override(o)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    return Variant(label, overrides)


def scenario_variants(sc: Scenario) -> list[Variant]:
    """The ``[[variants]]`` of a scenario file (each a ``label`` and a ``set`` list of KEY=VALUE)."""
    out = []
    for i, v in enumerate(sc.variants):
        where = f"{sc.name}: variants[{i}]"
        unknown = set(v) - {"label", "set"}
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} (known: label, set)")
        label, sets = v.get("label"), v.get("set", [])
        if not isinstance(label, str):
            raise ConfigError(f"{where}.label: expected a string, got {label!r}")
        if not isinstance(sets, list) or not all(isinstance(s, str) for s in sets):
            raise ConfigError(f"{where}.set: expected a list of \"KEY=VALUE\" strings, got {sets!r}")
        out.append(Variant(_check_label(label, where), tuple(sets)))
    return out


def same_structure(scenarios: Sequence[Scenario]) -> bool:
    """True when every closed loop has one treedef and the same leaf shapes and dtypes (vmappable)."""

    def signature(sc: Scenario) -> Any:
        leaves, treedef = jax.tree_util.tree_flatten(sc.loop)
        return treedef, tuple((np.shape(x), np.asarray(x).dtype) for x in leaves)

    first = signature(scenarios[0])
    return all(signature(sc) == first for sc in scenarios[1:])


@dataclass
class Comparison:
    """The results of a set of variants, in the order given."""

    scenario: str
    variants: list[Variant]
    results: list[Result]
    batched: bool

    @property
    def labels(self) -> list[str]:
        return [v.label for v in self.variants]

    @property
    def diverged(self) -> list[str]:
        return [v.label for v, r in zip(self.variants, self.results, strict=True) if r.diverged]

    def rows(self) -> list[dict[str, Any]]:
        """One metrics row per variant: ``variant`` then ``SIGNAL.METRIC`` columns."""
        return [{"variant": v.label, **metric_row(r)} for v, r in zip(self.variants, self.results, strict=True)]

    def result(self, label: str) -> Result:
        return self.results[self.labels.index(label)]


def metric_row(result: Result) -> dict[str, Any]:
    """Flat ``SIGNAL.METRIC`` metrics of one run (tracked errors, planar position, inputs)."""
    m = result.metrics()
    row: dict[str, Any] = {}
    for name, tm in m["tracking"].items():
        row.update({f"{name}.{k}": tm[k] for k in TRACKING_KEYS})
    if {"x", "y"} <= m["tracking"].keys():
        row["position.rms_steady"] = position_rms_steady(m)
    for name, em in m["effort"].items():
        row.update({f"{name}.{k}": v for k, v in em.items()})
    row["run.diverged"] = bool(m["diverged"])
    return row


def build_variants(name: str, variants: Sequence[Variant] | None = None,
                   overrides: Sequence[str] = ()) -> tuple[list[Variant], list[Scenario]]:
    """Resolve every variant to a Scenario: the common overrides first, then the variant's own (which win)."""
    base = load_scenario(name, list(overrides))
    chosen = list(variants) if variants else scenario_variants(base)
    if not chosen:
        raise ConfigError(f"scenario '{name}' has no [[variants]]: pass --variant LABEL:KEY=VALUE")
    labels = [v.label for v in chosen]
    dupes = sorted({x for x in labels if labels.count(x) > 1})
    if dupes:
        raise ConfigError(f"variant label(s) given twice: {', '.join(dupes)}")
    scenarios = []
    for v in chosen:
        try:
            scenarios.append(load_scenario(name, [*overrides, *v.overrides]))
        except ConfigError as exc:
            raise ConfigError(f"variant '{v.label}': {exc}") from None
    return chosen, scenarios


def compare(name: str, variants: Sequence[Variant] | None = None, overrides: Sequence[str] = (),
            batch: bool = True) -> Comparison:
    """Run the variants of scenario ``name``; one vmapped batch when their structures agree and ``batch``."""
    chosen, scenarios = build_variants(name, variants, overrides)
    batched = batch and len(scenarios) > 1 and same_structure(scenarios)
    results = run_batch(scenarios) if batched else [run_scenario(sc) for sc in scenarios]
    return Comparison(scenario=scenarios[0].name, variants=chosen, results=results, batched=batched)


def write_comparison(comp: Comparison, out_dir: str | Path, plots: bool = True) -> list[Path]:
    """comparison.csv, overlaid figures (compare_*.png) and each variant's own results in DIR/<label>/."""
    import pandas as pd

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "comparison.csv"]
    pd.DataFrame(comp.rows()).to_csv(out / "comparison.csv", index=False)
    for v, r in zip(comp.variants, comp.results, strict=True):
        written += r.save(out / v.label, plots=plots)
    if plots:
        written += plot_comparison(comp, out)
    return written


def plot_comparison(comp: Comparison, out_dir: str | Path) -> list[Path]:
    """Overlaid x–y paths, tracking errors and inputs of every variant (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    made: list[Path] = []

    def save(fig: Any, name: str) -> None:
        fig.tight_layout()
        fig.savefig(out / f"{name}.png", dpi=110)
        plt.close(fig)
        made.append(out / f"{name}.png")

    pairs = list(zip(comp.labels, comp.results, strict=True))
    first = comp.results[0]
    if {"x", "y", "x_r", "y_r"} <= first.signals.keys():
        fig, ax = plt.subplots(figsize=(6, 5))
        ax.plot(first["x_r"], first["y_r"], "k-", lw=1.4, label="reference")
        for label, r in pairs:
            ax.plot(r["x"], r["y"], "--", lw=1.1, label=label)
        ax.set(xlabel="x (m)", ylabel="y (m)", title=f"{comp.scenario}: paths")
        ax.axis("equal")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        save(fig, "compare_path")
    for kind, names in (("errors", [f"e_{n}" for n in first.tracked]), ("inputs", list(first.inputs))):
        if not names:
            continue
        fig, axes = plt.subplots(len(names), 1, figsize=(7.5, 1.9 * len(names) + 0.6), sharex=True,
                                 squeeze=False)
        for ax, n in zip(axes[:, 0], names, strict=True):
            for label, r in pairs:
                ax.plot(r.t, r[n], lw=1.0, label=label)
            ax.set_ylabel(n)
            ax.grid(True, alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        axes[0, 0].set_title(f"{comp.scenario}: {kind}" + (" (reference − actual)" if kind == "errors" else ""))
        axes[-1, 0].set_xlabel("t (s)")
        save(fig, f"compare_{kind}")
    return made


def summary_columns(comp: Comparison) -> list[str]:
    """The columns of the printed table: steady RMS of each tracked error, position, input RMS."""
    row = comp.rows()[0]
    first = comp.results[0]
    cols = [f"{n}.rms_steady" for n in first.tracked]
    cols += ["position.rms_steady"] if "position.rms_steady" in row else []
    cols += [f"{n}.rms" for n in first.inputs]
    return [*cols, "run.diverged"]
