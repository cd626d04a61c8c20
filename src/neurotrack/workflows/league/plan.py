"""A league's plan: every pair's cells on every reference, as plain data (a ``Group`` a pair), and the peaks."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from typing import Any

from neurotrack.infra.errors import ConfigError
from neurotrack.scenarios.loader import apply_overrides
from neurotrack.services.manifest import table_hash
from neurotrack.workflows.league.catalog import Condition, ReferenceDef
from neurotrack.workflows.league.cells import Peaks, cell_overrides, cell_rng, cell_scenario, placed
from neurotrack.workflows.league.entrants import Entrant, entrants
from neurotrack.workflows.league.peaks import nominal_peaks
from neurotrack.workflows.league.pool import map_jobs
from neurotrack.workflows.league.spec import LeagueSpec, resolve
from neurotrack.workflows.league.tuning import Tuned, doc_key

NO_PEAKS = Peaks((), ())  # what a cell is given where no condition reads the peaks (``plan``)
ROW_VERSION = "league-rows/9"  # bump when the rows of a group are computed differently (4: on one device; 5: the
# engine's one-copy loops and its random numbers drawn ahead; 6: a pair's references one program, the length as data,
# one block a program; 7: a block of one pick evaluates its reference alone; 8: a pair's shipped and tuned groups in
# the same batches: rounding-level moves; 9: a job a plant class and law as it runs, computed torque and its oracle
# and a law on two robots of one class in the same batches and programs: rounding-level moves)


@dataclass
class Group:
    """One pair on every reference: its cells as (row labels, overrides) on the reference's placed document, and
    the key of its file (plain data: a worker process builds and runs it). A pair's cells run together, so that
    the references of one shape (every shipped one but the paper's) share one compiled program."""

    entrant: Entrant
    docs: dict[str, dict[str, Any]]           # reference -> the pair's document on it
    cells: list[tuple[dict[str, Any], list[tuple[str, Any]]]]
    notes: dict[str, list[str]]               # condition -> what of it did not apply
    key: str = ""

    @property
    def name(self) -> str:
        tuned = "--tuned" if self.entrant.gains == "tuned" else ""
        return f"{self.entrant.robot.replace(':', '-')}--{self.entrant.controller}{tuned}"

    def scenarios(self) -> list[Any]:
        return [cell_scenario(self.docs[labels["reference"]], pairs,
                              f"{self.entrant.name} on {labels['reference']} under {labels['condition']}")
                for labels, pairs in self.cells]


def plan(spec: LeagueSpec, workers: int = 1) -> tuple[list[Group], dict[str, str], dict[str, Peaks],
                                                      list[Condition]]:
    """Every group to run, the (pair, reference) combinations that do not apply (and why), the peaks used (none
    where no condition reads them).
    Every cell's overrides are checked here, on one seed per condition: a condition a pair refuses fails the
    league before anything runs."""
    cat, conds, refs = resolve(spec)
    players = entrants(list(spec.plants) if spec.plants else None,
                       list(spec.controllers) if spec.controllers else None)
    placed_: dict[str, list[tuple[ReferenceDef, dict, Any]]] = {}
    skipped: dict[str, str] = {}
    need: dict[str, tuple[Entrant, dict[str, dict]]] = {}   # robot -> (a law on it, {reference: its document})
    # a reference the user asked for -> why it fits no pair so far (gone once one fits)
    unfit: dict[str, set[str]] = {ref.name: set() for ref in refs if ref.name in cat.asked}
    for e in players:
        for ref in refs:
            got = placed(e, ref)
            if isinstance(got, str):
                skipped[f"{e.name} on {ref.name}"] = got
                if ref.name in unfit:
                    unfit[ref.name].add(got)
                continue
            unfit.pop(ref.name, None)
            placed_.setdefault(e.name, []).append((ref, *got))
            need.setdefault(e.robot, (e, {}))[1].setdefault(ref.name, got[0])
    _refuse_unfit(unfit)
    # the oracle's runs only where a condition is scaled by them (not --quick's nominal, payload, wrong-model)
    if not any(c.reads_peaks for c in (cat.seeded, *conds)):
        need = {}
    jobs = [(e, list(docs.values())) for e, docs in need.values()]
    found = map_jobs(_peaks_job, jobs, workers)
    peaks = {f"{robot}|{ref}": pk for (robot, (_, docs)), per_ref in zip(need.items(), found, strict=True)
             for ref, pk in zip(docs, per_ref, strict=True)}
    groups = [_group(e, placed_[e.name], conds, cat.seeded, peaks, spec) for e in players if e.name in placed_]
    return groups, skipped, peaks, conds


def _refuse_unfit(unfit: dict[str, set[str]]) -> None:
    """Refuse a reference the user asked for (``--references``, ``--reference``) that no pair of the league can
    run (a mistyped kind, a bad value, forms for other robots only): a league without it would look complete."""
    if not unfit:
        return
    name, why = next(iter(unfit.items()))
    reasons = sorted(why) or ["no pair is selected"]
    more = f" (and {len(reasons) - 1} other reason(s))" if len(reasons) > 1 else ""
    raise ConfigError(f"reference '{name}': fits none of this league's pairs: {reasons[0]}{more}")


def _peaks_job(job: tuple[Entrant, list[dict]]) -> list[Peaks]:
    return nominal_peaks(*job)


def _group(e: Entrant, on: list[tuple[ReferenceDef, dict, Any]], conds: list[Condition], seeded: Condition,
           peaks: dict[str, Peaks], spec: LeagueSpec) -> Group:
    cells, notes, hashes = [], {}, [ROW_VERSION]
    for ref, doc, base in on:
        hashes.append(table_hash(base))
        for cond in conds:
            if cond.references and ref.name not in cond.references:
                continue
            for s in range(spec.seeds):
                rng = cell_rng(spec.seed, e, ref.name, cond.name, s)
                pk = peaks[f"{e.robot}|{ref.name}"] if peaks else NO_PEAKS
                pairs, why = cell_overrides(e, base, cond, seeded, pk, rng)
                if any(k == "sim.mode" for k, _ in pairs) or dict(pairs).get("sim.noise_std"):
                    pairs.append(("sim.noise_seed", 1000 * spec.seed + s))
                if s == 0:  # refused here, before anything runs
                    cell_scenario(doc, pairs, f"{e.name} on {ref.name} under {cond.name}")
                notes[cond.name] = why
                labels = {"pair": e.name, "robot": e.robot, "plant": e.plant, "controller": e.controller,
                          "family": e.family, "gains_from": e.gains_from, "reference": ref.name,
                          "condition": cond.name, "seed": s}
                cells.append((labels, pairs))
    g = Group(e, {ref.name: doc for ref, doc, _ in on}, cells, notes)
    hashes.append(json.dumps([g.docs, cells], sort_keys=True, default=str))
    g.key = hashlib.sha256(json.dumps(hashes).encode()).hexdigest()
    return g


def with_tuned(groups: list[Group], tuned: dict[str, Tuned], gains: str) -> tuple[list[Group], dict[str, str]]:
    """The groups at the gains asked for (``gains``: "shipped", "tuned" or "both"): each pair with tuned gains
    for its document (``Tuned.doc_key``) gets a group of the same cells at those gains; and why a pair has none
    (no study, a study that found no finite gains, or a stale one: tuned on another document)."""
    out: list[Group] = []
    why: dict[str, str] = {}
    for g in groups:
        t = tuned.get(g.entrant.name)
        if t is None or not t.gains or t.doc_key != doc_key(g.entrant.doc):
            if gains != "shipped":
                why[g.entrant.name] = ("no tuned gains" if t is None else "its study found no finite gains"
                                       if not t.gains else "stale: tuned on another document of the pair")
            out.append(g)
            continue
        if gains != "tuned":
            out.append(g)
        if gains != "shipped":
            out.append(_tuned_group(g, t))
    return out, why


def _tuned_group(g: Group, t: Tuned) -> Group:
    pairs = sorted(t.gains.items())
    e = dataclasses.replace(g.entrant, gains="tuned", gains_from=f"tuned ({t.trials} trials)",
                            doc=apply_overrides(g.entrant.doc, pairs))
    docs = {ref: apply_overrides(doc, pairs) for ref, doc in g.docs.items()}
    cells = [({**labels, "gains_from": e.gains_from}, over) for labels, over in g.cells]
    key = hashlib.sha256(json.dumps([g.key, pairs], sort_keys=True, default=str).encode()).hexdigest()
    return Group(e, docs, cells, g.notes, key)
