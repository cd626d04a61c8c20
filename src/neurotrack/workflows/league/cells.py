"""One league cell: a pair on a reference under a condition with one seed, as the overrides of its scenario.

The reference is applied first (the first of its forms the pair builds with, ``placed``), then the condition:
each role change (``catalog.RoleChange``) moves every key the plant declares for that role
(``Plant.uncertain_keys``), on the truth (``plant.KEY``) or on the controller's model (``controller.model.KEY``,
only the keys the law's model has: a law that reads no model is not moved by a wrong one, and an oracle has no
model of its own), then the condition's own dotted keys. What a cell draws (a ``choice(0.7, 1.3)``, the seeded
initial offset) comes from ``numpy.random.default_rng([league seed, cell key, seed])``: it depends on the
pair, reference, condition and seed alone, never on what else runs.
"""

from __future__ import annotations

import copy
import hashlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from neurotrack.description import table_get
from neurotrack.infra.errors import ConfigError
from neurotrack.registry import lookup
from neurotrack.scenarios.loader import Scenario, apply_overrides, build_scenario
from neurotrack.services.spec import parse_vary
from neurotrack.workflows.league.catalog import Condition, ReferenceDef, RoleChange
from neurotrack.workflows.league.entrants import Entrant

FORCE_ROLES = ("disturbance", "step", "coulomb")  # their peak: the peak force per force coordinate; limit's, per input


@dataclass(frozen=True)
class Peaks:
    """The plant's nominal peak force (per force coordinate) and input (per input) on one reference."""

    force: tuple[float, ...]
    input: tuple[float, ...]


def placed(entrant: Entrant, ref: ReferenceDef) -> tuple[dict[str, Any], Scenario] | str:
    """The pair's document on ``ref`` and its built scenario, or why none of ``ref``'s forms fits the pair."""
    if not ref.forms:
        doc = copy.deepcopy(entrant.doc)
        return doc, build_scenario(doc, source=entrant.scenario)
    why = []
    for form in ref.forms:
        doc = copy.deepcopy(entrant.doc)
        doc["reference"] = copy.deepcopy(form["reference"])
        if ref.t_final is not None:
            doc.setdefault("sim", {})["t_final"] = ref.t_final
        try:
            if "initial" in form:
                doc = _set_initial(doc, entrant, form["initial"])
            return doc, build_scenario(doc, source=entrant.scenario)
        except ConfigError as exc:
            why.append(str(exc))
    return f"no form fits ({'; '.join(why)})"


def _set_initial(doc: dict[str, Any], entrant: Entrant, value: Any) -> dict[str, Any]:
    keys = _role_keys(entrant, "initial")
    if not keys:
        raise ConfigError(f"plant '{entrant.plant}' declares no initial coordinates")
    return apply_overrides(doc, [(f"plant.{keys[0]}", value)])


def _role_keys(entrant: Entrant, role: str) -> tuple[str, ...]:
    return tuple(lookup("plant", entrant.plant).uncertain_keys.get(role, ()))


def cell_rng(league_seed: int, entrant: Entrant, reference: str, condition: str, seed: int) -> np.random.Generator:
    key = hashlib.sha256(f"{entrant.name}|{reference}|{condition}".encode()).digest()
    return np.random.default_rng([league_seed, int.from_bytes(key[:4], "little"), seed])


def cell_overrides(entrant: Entrant, base: Scenario, cond: Condition, seeded: Condition, peaks: Peaks,
                   rng: np.random.Generator) -> tuple[list[tuple[str, Any]], list[str]]:
    """The overrides of one cell on the placed scenario ``base`` and notes on what of the condition did not
    apply (a role the plant lacks, a model the law does not have)."""
    pairs: list[tuple[str, Any]] = []
    notes: list[str] = []
    model_keys = set(base.table["controller"].get("model", {}))
    for change in (*seeded.changes, *cond.changes):
        keys = _role_keys(entrant, change.role)
        if change.target == "model":
            if entrant.oracle:
                notes.append(f"model.{change.role}: the oracle has no model of its own")
                continue
            keys = tuple(k for k in keys if k in model_keys)
        if not keys:
            notes.append(f"{change.target}.{change.role}: " + ("the plant has none" if not _role_keys(
                entrant, change.role) else "the law's model has none"))
            continue
        scale = _draw(change.scale, rng)
        section = "plant" if change.target == "truth" else "controller.model"
        for key in keys:
            nominal = np.asarray(table_get(base.table, f"plant.{key}" if change.target == "truth"
                                           else f"controller.model.{key}"), float)
            value, note = _changed(nominal, change, scale, rng, peaks)
            pairs.append((f"{section}.{key}", value.tolist()))
            if note:
                notes.append(note)
    for key, value in cond.sets:
        pairs.append((key, _draw(value, rng)))
    return pairs, notes


def _changed(nominal: np.ndarray, change: RoleChange, scale: float, rng: np.random.Generator,
             peaks: Peaks) -> tuple[np.ndarray, str | None]:
    """nominal × scale + add + add_peak × P, or peak × P, and a note when the peak could not apply. P is taken
    elementwise where the key has one entry per force coordinate or input, as its largest entry where the key is
    one number; a key of another shape (the Mecanum robot's per-wheel friction: not in its force coordinates)
    gets no peak term. A limit is never loosened beyond the plant's own."""
    peak = np.asarray(peaks.force if change.role in FORCE_ROLES else peaks.input, float)
    if peak.shape == nominal.shape:
        p = peak
    elif nominal.ndim == 0:
        p = np.asarray(peak.max() if peak.size else 0.0)
    else:
        p = None
    note = (f"{change.target}.{change.role}: the peak term left out ({nominal.size} entries, not one a force "
            f"coordinate or input)") if p is None and change.reads_peaks else None
    if change.peak is not None:
        value = nominal * 1.0 if p is None else change.peak * p
    else:
        add = np.asarray([_draw(change.add, rng) for _ in range(max(nominal.size, 1))], float).reshape(nominal.shape)
        value = nominal * scale + add + (0.0 if p is None else change.add_peak * p)
    if change.role == "limit":
        value = np.minimum(value, nominal)
    return value, note


def _draw(value: Any, rng: np.random.Generator) -> Any:
    """A number as it is; a distribution's text (``choice(0.7, 1.3)``) drawn once."""
    if isinstance(value, str) and "(" in value:
        return parse_vary(f"league.value={value}").draw(rng)
    return value


# The league judges tracking and effort: the Lyapunov candidate, which no row reads, is not recorded (its
# evaluation on the true plant is a share of every program: docs/benchmarks.md, the league's programs).
UNRECORDED = (("sim.record_lyapunov", False),)


def cell_scenario(doc: dict[str, Any], pairs: list[tuple[str, Any]], where: str) -> Scenario:
    """A cell's scenario: the pair's document on its reference with the cell's overrides (``UNRECORDED`` first,
    so a cell may record V again); a refusal names the cell."""
    try:
        return build_scenario(apply_overrides(doc, [*UNRECORDED, *pairs]), source=where)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
