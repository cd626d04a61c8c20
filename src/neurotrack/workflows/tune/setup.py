"""A spec made concrete and checked against its scenario, before anything is run or written.

The robust set is a sweep plan (``SweepPlan``: sample i's values from ``rng([seed, i])``, its own measurement
noise seed when the scenario is noisy, the sweep's checks of static keys and ranges); a set with no
``--robust`` spec and no noise is one nominal run, whatever ``--robust-samples`` says. Each ``--param`` is
checked on the base scenario: its key must be a traced leaf (a static option would change the compiled
program between candidates), both ends of its range (every value of a choice) must build, and it may not
also be a ``--robust`` key. The held-out set is the same plan with ``holdout_seed``; the paper's gains are the
bundled ``NAME-paper-gains`` scenario where there is one, with the same overrides and robust set.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import Any

from neurotrack.infra.errors import ConfigError
from neurotrack.scenarios.loader import list_scenarios
from neurotrack.services.manifest import SweepManifest, table_hash
from neurotrack.services.sampling import SweepPlan, current_value, set_element
from neurotrack.services.validate import check_duplicates, validate_plan
from neurotrack.sim.structure import program_signature
from neurotrack.workflows.tune.candidates import RunBuilder, leaf_path
from neurotrack.workflows.tune.objective import Objective
from neurotrack.workflows.tune.space import ParamSpec, parse_param, parse_robust, relabel_vary
from neurotrack.workflows.tune.spec import TuneSpec

PAPER_SUFFIX = "-paper-gains"


@dataclass
class TuneSetup:
    spec: TuneSpec
    params: list[ParamSpec]
    objective: Objective
    builder: RunBuilder          # the tuning set
    samples: int                 # robust samples per candidate (1 when nothing varies)

    @classmethod
    def create(cls, spec: TuneSpec) -> TuneSetup:
        params = [parse_param(p) for p in spec.params]
        robust = [parse_robust(r) for r in spec.robust]
        _check_duplicates(params, [r.key for r in robust])
        plan = robust_plan(spec, spec.scenario, spec.seed)
        base = plan.base
        plant = base.loop.plant
        objective = Objective.create(spec.objective, spec.risk, spec.effort_weight, tuple(plant.tracked_names),
                                     tuple(plant.input_names), spec.effort)
        builder = RunBuilder(plan, params)
        for p in params:
            _check_param(builder, p)
        if spec.method == "grad":
            _check_grad(params, objective)
        return cls(spec=spec, params=params, objective=objective, builder=builder, samples=plan.manifest.samples)

    @property
    def base_sha256(self) -> str:
        return self.builder.plan.manifest.base_sha256

    def shipped_values(self) -> dict[str, Any]:
        """The base scenario's own values of the tuned keys (by column)."""
        return values_of(self.builder.base, self.params)

    def holdout_builder(self) -> RunBuilder:
        return RunBuilder(robust_plan(self.spec, self.spec.scenario, self.spec.holdout_seed), self.params)

    def paper_builder(self, seed: int) -> RunBuilder | None:
        """The bundled ``NAME-paper-gains`` scenario on the robust set of ``seed``, if there is one."""
        name = self.spec.name + PAPER_SUFFIX
        if name not in {n for n, _ in list_scenarios()} or self.spec.scenario.endswith(".toml"):
            return None
        return RunBuilder(robust_plan(self.spec, name, seed), self.params)


def robust_plan(spec: TuneSpec, scenario: str, seed: int) -> SweepPlan:
    """The robust set of ``scenario`` as a sweep plan (validated; errors name ``--robust``)."""
    def make(samples: int) -> SweepPlan:
        if scenario == spec.scenario and spec.base:  # the spec's own copy of the document: a Dask worker needs no file
            m = SweepManifest(scenario=scenario, overrides=tuple(spec.overrides), varies=tuple(spec.robust), seed=seed,
                              samples=samples, chunk=samples, scenario_doc=copy.deepcopy(spec.base))
            manifest = dataclasses.replace(m, base_sha256=table_hash(m.base_scenario()))
        else:
            manifest = SweepManifest.create(scenario, list(spec.overrides), list(spec.robust), seed, samples, samples)
        p = SweepPlan(manifest)
        validate_plan(p)
        return p

    plan = relabel_vary(lambda: make(spec.robust_samples), "--robust")
    if not spec.robust and not plan.noise_seeds and spec.robust_samples > 1:
        plan = relabel_vary(lambda: make(1), "--robust")  # nothing varies: one run says it all
    return plan


def values_of(sc: Any, params: list[ParamSpec]) -> dict[str, Any]:
    """A scenario's values at the params' keys (array elements by index)."""
    out = {}
    for p in params:
        v = current_value(sc, p.vary)
        for k in p.index or ():
            v = v[k]
        out[p.column] = v
    return out


def _check_duplicates(params: list[ParamSpec], robust_keys: list[str]) -> None:
    check_duplicates([p.vary for p in params], "--param", "tuned")
    for p in params:
        if p.key in robust_keys:
            raise ConfigError(f"--param '{p.text}': '{p.key}' is also varied by --robust; a key is tuned or "
                              "varied, not both")


def _check_param(builder: RunBuilder, p: ParamSpec) -> None:
    """The key is a traced leaf; both ends (every choice) build and keep the compiled structure."""
    base = builder.base
    try:
        leaf_path(base.loop, p.key)
    except ConfigError as exc:
        raise ConfigError(f"--param '{p.text}': {exc}") from None
    for value in p.endpoints():
        pair: tuple[str, Any] = (p.key, value)
        if p.index is not None:
            arr = copy.deepcopy(relabel_vary(lambda: current_value(base, p.vary), "--param", p.text))
            relabel_vary(lambda arr=arr, value=value: set_element(arr, p.vary, value), "--param", p.text)
            pair = (p.key, arr)
        try:
            sc = builder.plan.build([pair])
        except ConfigError as exc:
            raise ConfigError(f"--param '{p.text}': {exc}") from None
        if program_signature(sc.loop) != builder.signature:
            raise ConfigError(f"--param '{p.text}': the value {value!r} changes the compiled program's structure; "
                              "--param may tune numeric values only")


def _check_grad(params: list[ParamSpec], objective: Objective) -> None:
    for p in params:
        if not p.continuous:
            raise ConfigError(f"--param '{p.text}': --method grad tunes continuous values only (uniform or "
                              f"loguniform), not {p.dist}")
    if not objective.smooth:
        raise ConfigError(f"--objective {objective.metric}: --method grad needs a smooth objective (an rms or "
                          "rms_steady metric, or position.rms_steady)")
