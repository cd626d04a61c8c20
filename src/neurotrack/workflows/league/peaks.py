"""The nominal peak force and input of a plant on a reference: what "20 % of the peak torque" is scaled by.

It is what following the reference takes: the oracle (the computed-torque law handed the true plant, which
tracks the nominal plant exactly after its transient) is run on the nominal plant, and the peak is the largest
|force| per force coordinate (``Mechanical.force_names``, the signals it records) and |input| per input over
the steady window (the last ``sim.steady_fraction`` of the run: the initial transient measures the start, not the
path). One run per (plant, reference), the same for every law on that plant.
"""

from __future__ import annotations

import numpy as np

from neurotrack.registry import kinds, lookup
from neurotrack.results.runner import run_batch
from neurotrack.scenarios.loader import Scenario, apply_overrides, build_scenario
from neurotrack.workflows.league.cells import Peaks
from neurotrack.workflows.league.entrants import Entrant


def oracle_kind() -> str:
    """The registered law that reads the truth (there is one: ``computed-torque-oracle``)."""
    return next(k for k in kinds("controller") if lookup("controller", k).reads_truth)


def nominal_peaks(entrant: Entrant, doc: dict) -> Peaks:
    """The peaks of the plant of ``entrant`` on the reference placed in ``doc`` (any law's document of it)."""
    oracle_doc = apply_overrides({k: v for k, v in doc.items()}, [("controller.kind", oracle_kind())])
    sc = build_scenario(oracle_doc, source=f"{entrant.scenario} (nominal peaks)")
    return peaks_of(sc, run_batch([sc])[0])


def peaks_of(sc: Scenario, result) -> Peaks:  # noqa: ANN001 - a Result
    t = result.signals["t"]
    steady = t >= result.steady_window[0]
    plant = sc.loop.plant
    force = tuple(float(np.max(np.abs(result.signals[n][steady]))) for n in plant.force_names)
    inputs = tuple(float(np.max(np.abs(result.signals[n][steady]))) for n in plant.input_names)
    return Peaks(force, inputs)
