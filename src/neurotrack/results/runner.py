"""Scenario → Result: the one function the CLI, the workflows, the tests and the benchmarks call."""

from __future__ import annotations

from typing import Any

from neurotrack.results.result import Result
from neurotrack.scenarios.loader import Scenario, load_scenario
from neurotrack.sim.budget import runs_that_fit
from neurotrack.sim.simulate import simulate, simulate_batch
from neurotrack.sim.structure import program_signature


def run_scenario(scenario: Scenario | str, overrides: list[str] | list[tuple[str, Any]] | None = None) -> Result:
    """Run one scenario (by name/path with overrides, or already built); its records must fit in memory."""
    sc = load_scenario(scenario, overrides) if isinstance(scenario, str) else scenario
    runs_that_fit(sc.loop)
    return Result.from_raw(simulate(sc.loop), sc)


def run_batch(scenarios: list[Scenario], devices: int | None = None, block: int | None = None,
              length_as_data: bool = False) -> list[Result]:
    """Run scenarios of one structure as one vmapped batch, one Result each; a batch whose records would not
    fit in memory runs as equal sub-batches that do (the last one padded: one compiled program). ``devices``:
    at most that many CPU devices; ``block``, ``length_as_data``: see ``sim.simulate.simulate_batch``."""
    per = runs_that_fit(scenarios[0].loop, len(scenarios))
    results: list[Result] = []
    for start in range(0, len(scenarios), per):
        part = scenarios[start:start + per]
        padded = part + [part[-1]] * (min(per, len(scenarios)) - len(part))
        raw = simulate_batch([sc.loop for sc in padded], devices, block=block, length_as_data=length_as_data)
        results += [Result.from_raw(raw, sc, index=i) for i, sc in enumerate(part)]
    return results


def run_by_structure(scenarios: list[Scenario]) -> list[Result]:
    """Run scenarios of possibly different compiled structures: one ``run_batch`` per structure, the Results in
    the order of ``scenarios``."""
    by_sig: dict[str, list[int]] = {}
    for i, sc in enumerate(scenarios):
        by_sig.setdefault(repr(program_signature(sc.loop)), []).append(i)
    out: list[Result | None] = [None] * len(scenarios)
    for idx in by_sig.values():
        for i, r in zip(idx, run_batch([scenarios[i] for i in idx]), strict=True):
            out[i] = r
    return [r for r in out if r is not None]
