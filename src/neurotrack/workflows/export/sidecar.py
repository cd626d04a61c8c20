"""``export.json``: every input and output tensor of an exported step (order, shape, dtype, units, components),
the initial state's values and how to call it."""

from __future__ import annotations

from typing import Any

from neurotrack.workflows.export.step import PRECISION, ControllerStep
from neurotrack.workflows.export.tensors import nested_list

FILE = "export.json"
SCHEMA = 1


def sidecar(step: ControllerStep, fmt: str) -> dict[str, Any]:
    """The sidecar of ``step`` exported as ``fmt`` (the file entries are added by the writer)."""
    sc, loop = step.scenario, step.loop
    return {
        "schema": SCHEMA, "format": fmt, "scenario": sc.name, "precision": PRECISION,
        "sample_time": float(loop.sim.sample_time),
        "call": ("once every sample_time with the inputs in order; hold u until the next call; feed every "
                 "next_state.* back as state.* on the next call, starting from initial_state"),
        "plant": loop.plant.kind, "controller": sc.table["controller"]["kind"],
        "reference": {"kind": sc.table["reference"]["kind"], "parameters": sc.table["reference"],
                      "inputs": "reference.KEY is the reference sample's KEY at t and reference.KEY.dN its N-th time "
                                "derivative (the scenario's reference: ControllerStep.reference_inputs)"},
        "inputs": [t.to_json(PRECISION) for t in step.inputs],
        "outputs": [t.to_json(PRECISION) for t in step.outputs],
        "initial_state": {name: nested_list(v) for name, v in step.initial.items()},
        "initial_state_note": ("the controller started on the scenario's initial plant state; a controller that "
                               "starts on its first measurement (e.g. an identifier's estimate) is started on the "
                               "robot's with ControllerRuntime.initial_state(measurement)"),
    }
