"""A group's cells as few compiled programs: one per structure the engine compiles, whatever their reference and
length.

A pair's cells differ in structure by their reference (the paper's is its own class or shape, the shipped forms
share one) and by their length (the paper's scenario's, the shipped forms' 40 s), and their batches in size; each
difference was a program (docs/benchmarks.md, the league's programs). Here the two references become one (the
one in the other's form, ``Reference.widened_to``, where it has one: a sinusoid's components; else
``references.selected.Selected``, where the two give the same samples), the length is data
(``simulate_batch(length_as_data=True)``) and every batch of a program runs in blocks of one size, so the paper's
reference and the shipped ones are calls of one program: one for the continuous loop, one for the sampled. A batch
holds cells of one pick, so that a block's program evaluates the picked reference alone (``Selected``).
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
from neurotrack.sim.simulate import batch_layout
from neurotrack.sim.structure import program_signature


def _structure(ref: Reference) -> str:
    return repr(program_signature(ref))


def one_reference(scenarios: list[Scenario]) -> list[Scenario]:
    """The scenarios with one reference structure where they had two: the one in the other's form where it has
    one (``Reference.widened_to``: one reference evaluated, as before), else both, selecting (``Selected``: each
    its own reference picked, the other structure's first one beside it); as they are otherwise."""
    templates: dict[str, Reference] = {}
    for sc in scenarios:
        templates.setdefault(_structure(sc.loop.reference), sc.loop.reference)
    if len(templates) != 2:
        return scenarios
    (ka, a), (kb, b) = sorted(templates.items())  # the same order in every group of the pair: one program

    def widened(ref: Reference) -> Reference:
        mine = _structure(ref)
        return (ref.widened_to(b) if mine == ka else ref.widened_to(a)) or ref

    if _structure(widened(a)) == kb or _structure(widened(b)) == ka:
        return [_with_reference(sc, widened(sc.loop.reference)) for sc in scenarios]
    if not selectable(a, b):
        return scenarios
    return [_with_reference(sc, Selected(sc.loop.reference, b, 0.0) if _structure(sc.loop.reference) == ka
                            else Selected(a, sc.loop.reference, 1.0)) for sc in scenarios]


def _with_reference(sc: Scenario, ref: Reference) -> Scenario:
    return dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, reference=ref))


def segment_program(sc: Scenario) -> str:
    """What the scenario's program is with its length as data (its signature, the length set alike)."""
    loop = sc.loop.as_run()
    return repr(program_signature(dataclasses.replace(loop, sim=dataclasses.replace(loop.sim, t_final=1.0))))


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
