"""A job's cells as few compiled programs: one per structure the engine compiles, whatever their reference and
length.

A pair's cells differ in structure by their reference (the paper's is its own class or shape, the shipped forms
share one) and by their length (the paper's scenario's, the shipped forms' 40 s), and their batches in size; each
difference was a program (docs/benchmarks.md, the league's programs). Here the references of cells whose programs
differ only by them become one (one in another's form, ``Reference.widened_to``, where it has one: a sinusoid's
components; else ``references.selected.Selected``, where they give the same samples), the length is data
(``simulate_batch(length_as_data=True)``) and every batch of a program runs in blocks of one size, so the paper's
reference and the shipped ones are calls of one program: one for the continuous loop, one for the sampled. So are
two robots of one plant class on their papers' paths, and two laws with one step (``Controller.as_run``: computed
torque and its oracle), where a job holds them both (``run.program_jobs``). A batch holds cells of one pick, so that
a block's program evaluates the picked reference alone (``Selected``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from neurotrack.description import shared_values
from neurotrack.references.base import Reference
from neurotrack.references.selected import Selected, selectable
from neurotrack.scenarios.loader import Scenario
from neurotrack.sim.closed_loop import ClosedLoop
from neurotrack.sim.simulate import batch_layout
from neurotrack.sim.structure import program_signature


def _structure(ref: Reference) -> str:
    return repr(program_signature(ref))


def _any_length(sc: Scenario) -> ClosedLoop:
    """The scenario's loop as the engine runs it, its length set alike (``simulate_batch(length_as_data=True)``)."""
    loop = sc.loop.as_run()
    return dataclasses.replace(loop, sim=dataclasses.replace(loop.sim, t_final=1.0))


def _beside_reference(sc: Scenario) -> str:
    """The scenario's program but for its reference and length: the cells that can be one program."""
    loop = _any_length(sc)
    return repr(program_signature((loop.plant, loop.controller, loop.sim)))


def one_reference(scenarios: list[Scenario]) -> list[Scenario]:
    """The scenarios with one reference structure wherever their programs differed only by it (``_alike``), as
    they are otherwise: a job's cells on the papers' references and the shipped ones, and on two robots of one
    plant class (the two differential drives' papers' paths)."""
    by: dict[str, list[int]] = {}
    for i, sc in enumerate(scenarios):
        by.setdefault(_beside_reference(sc), []).append(i)
    out = list(scenarios)
    for idx in by.values():
        for i, sc in zip(idx, _alike([scenarios[i] for i in idx]), strict=True):
            out[i] = sc
    return out


def _templates(scenarios: list[Scenario]) -> dict[str, Reference]:
    """Each reference structure and its first reference, in the structures' order (the same in every job)."""
    found: dict[str, Reference] = {}
    for sc in scenarios:
        found.setdefault(_structure(sc.loop.reference), sc.loop.reference)
    return dict(sorted(found.items()))


def _alike(scenarios: list[Scenario]) -> list[Scenario]:
    """The references in one structure: each in another's form where it has one (``Reference.widened_to``: one
    reference evaluated, as before), until none has; then, where more than one form is left and they give the
    same samples, each cell's own picked among the forms' first ones (``Selected``, nested past two)."""
    while len(templates := _templates(scenarios)) > 1:
        found = next(((k, b) for k, a in templates.items() for kb, b in templates.items()
                      if kb != k and _structure(a.widened_to(b) or a) == kb), None)
        if found is None:
            break
        kind, form = found
        widened = [_with_reference(sc, sc.loop.reference.widened_to(form) or sc.loop.reference)
                   if _structure(sc.loop.reference) == kind else sc for sc in scenarios]
        if len(_templates(widened)) == len(templates):  # a cell of that structure without the form: as it was
            break
        scenarios = widened
    keys, forms = list(templates), list(templates.values())
    if len(forms) < 2 or not all(selectable(forms[0], f) for f in forms[1:]):
        return scenarios
    return [_with_reference(sc, _selection(forms, keys.index(_structure(sc.loop.reference)), sc.loop.reference))
            for sc in scenarios]


def _selection(forms: list[Reference], i: int | None, own: Reference | None) -> Reference:
    """``forms`` as one reference, ``own`` in place of ``forms[i]`` and picked (none where ``i`` is None):
    ``Selected(first, rest)``, the rest selected alike."""
    if len(forms) == 1:
        return own if i == 0 and own is not None else forms[0]
    if i == 0:
        return Selected(own, _selection(forms[1:], None, None), 0.0)
    return Selected(forms[0], _selection(forms[1:], None if i is None else i - 1, own), 0.0 if i is None else 1.0)


def _with_reference(sc: Scenario, ref: Reference) -> Scenario:
    return dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, reference=ref))


def segment_program(sc: Scenario) -> str:
    """What the scenario's program is with its length as data (its signature, the length set alike)."""
    return repr(program_signature(_any_length(sc)))


def batches(scenarios: list[Scenario]) -> list[tuple[list[int], int]]:
    """The scenarios' batches, as indices, and the block each runs in: one batch per program, length and shared
    parameters (``Selected``'s pick: a block of one pick evaluates one reference), the batches of one program in
    blocks of one size: of the blocks ``batch_layout`` would give each batch alone, the one that runs the fewest
    robot-records, padding included (``_block``)."""
    by: dict[str, dict[tuple[int, str], list[int]]] = {}
    for i, sc in enumerate(scenarios):
        kind = (sc.loop.sim.as_run().n_records, _shared_values(sc))
        by.setdefault(segment_program(sc), {}).setdefault(kind, []).append(i)
    out = []
    for kinds in by.values():
        block = _block([(n, len(idx)) for (n, _), idx in kinds.items()])
        out += [(idx, block) for idx in kinds.values()]
    return out


def _shared_values(sc: Scenario) -> str:
    return repr([np.asarray(a).tolist() for a in shared_values(sc.loop)])


def _block(runs: list[tuple[int, int]]) -> int:
    """The block for batches of ``k`` runs of ``n`` records each (``runs``: (n, k) a batch): the one padding costs
    least (a long paper run's batch padded to the shipped forms' block would run twice; the shipped forms cut to a
    short batch's block run in narrower, slower blocks: docs/benchmarks.md, the league's programs), the wider one
    of a tie."""
    def cost(b: int) -> int:
        return sum(-(-k // b) * b * n for n, k in runs)

    return min({batch_layout(k, 1)[-1] for _, k in runs}, key=lambda b: (cost(b), -b))


def run_batches(scenarios: list[Scenario], run: Callable[..., list[Any]]) -> list[tuple[list[int], list[Any]]]:
    """``run(scenarios, devices=1, block=, length_as_data=True)`` for each of ``batches``, with its indices."""
    placed = one_reference(scenarios)
    return [(idx, run([placed[i] for i in idx], devices=1, block=block, length_as_data=True))
            for idx, block in batches(placed)]
