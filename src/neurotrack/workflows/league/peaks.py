"""The nominal peak force and input of a plant on a reference: what "20 % of the peak torque" is scaled by.

It is what following the reference takes: the oracle (the computed-torque law handed the true plant, which
tracks the nominal plant exactly after its transient) is run on the nominal plant, and the peak is the largest
|force| per force coordinate (``Mechanical.force_names``, the signals it records) and |input| per input over
the steady window (the last ``sim.steady_fraction`` of the run: the initial transient measures the start, not the
path). One run per (robot, reference), the same for every law on that robot.
"""

from __future__ import annotations

import numpy as np

from neurotrack.registry import kinds, lookup
from neurotrack.results.runner import run_by_structure
from neurotrack.scenarios.loader import Scenario, apply_overrides, build_scenario
from neurotrack.workflows.league.cells import Peaks
from neurotrack.workflows.league.entrants import Entrant


def oracle_kind() -> str:
    """The registered law that reads the truth (there is one: ``computed-torque-oracle``)."""
    return next(k for k in kinds("controller") if lookup("controller", k).reads_truth)


def nominal_peaks(entrant: Entrant, docs: list[dict]) -> list[Peaks]:
    """The peaks of the plant of ``entrant`` on each reference placed in ``docs`` (any law's documents of it); the
    references of one compiled structure run as one batch."""
    scs = [build_scenario(apply_overrides(doc, [("controller.kind", oracle_kind())]),
                          source=f"{entrant.scenario} (nominal peaks)") for doc in docs]
    return [peaks_of(sc, r) for sc, r in zip(scs, run_by_structure(scs), strict=True)]


def peaks_of(sc: Scenario, result) -> Peaks:  # noqa: ANN001 - a Result
    t = result.signals["t"]
    steady = t >= result.steady_window[0]
    plant = sc.loop.plant
    force = tuple(float(np.max(np.abs(result.signals[n][steady]))) for n in plant.force_names)
    inputs = tuple(float(np.max(np.abs(result.signals[n][steady]))) for n in plant.input_names)
    return Peaks(force, inputs)
