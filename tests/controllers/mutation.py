"""What the law-mutation tests share: the mutants and the Lyapunov check a law passes and its mutants fail.

Every learned law's rate passes through ``Controller.law_rate``; ``with_law_factors`` multiplies it by a
traced factor, so a controller's correct law and its mutants are one compiled program. The tests of each
controller run its law on a plant whose unknown part the network represents exactly, starting *on* the
reference with the network wrong: the correct law keeps V non-increasing (its weight-error term cancels the
cross term of V̇), a flipped law (factor −1) doubles the cross term, a frozen one (factor 0) leaves it, and
either makes V rise as soon as the error builds up. Each test module lists what it covers in
``LAW_MUTATIONS`` (controller kind, learned quantity); ``test_law_mutations.py`` checks that every learned
law of every registered controller is in one of them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from neurotrack.controllers.base import with_law_factors
from neurotrack.metrics import lyapunov_metrics
from neurotrack.sim.closed_loop import ClosedLoop
from neurotrack.sim.simulate import simulate

MUTANTS = {"flipped": -1.0, "frozen": 0.0}
CORRECT = "correct"


def lyapunov_holds(rec: dict[str, np.ndarray], rel: float = 1e-2) -> bool:
    """V̇ ≤ rel·max|V̇| at every recorded instant (the Taylor remainder of a hidden-layer law may leave a
    trace above 0), V never climbs by more than rel of its largest value, and V ends below its start."""
    V, Vdot = rec["lyapunov"], rec["lyapunov_dot"]
    if not (np.all(np.isfinite(V)) and np.all(np.isfinite(Vdot))):
        return False
    scale = float(np.max(np.abs(Vdot)))
    return (float(np.max(Vdot)) <= rel * scale and lyapunov_metrics(V)["rise_fraction"] <= rel
            and float(V[-1]) < float(V[0]))


def factors(quantity: str, mutant: str) -> dict[str, float]:
    """The law factors of a mutant of ``quantity`` (``correct``: none)."""
    return {} if mutant == CORRECT else {quantity: MUTANTS[mutant]}


def mutant_records(quantity: str, plant: Any, controller: Any, reference: Any, sim: Any
                   ) -> dict[tuple[str, str], dict[str, np.ndarray]]:
    """{(quantity, mutant): records} of the correct law and each mutant of ``quantity`` on one closed loop."""
    def run(mutant: str) -> dict[str, np.ndarray]:
        ctrl = with_law_factors(controller, factors(quantity, mutant))
        return simulate(ClosedLoop(plant=plant, controller=ctrl, reference=reference, sim=sim)).records

    return {(quantity, m): run(m) for m in (CORRECT, *MUTANTS)}
