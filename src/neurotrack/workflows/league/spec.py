"""What a league runs (``LeagueSpec``: the command's selection) and the conditions and references it resolves to."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from neurotrack.infra.errors import ConfigError
from neurotrack.workflows.league.catalog import (
    PAPER,
    Catalog,
    Condition,
    ReferenceDef,
    shipped,
    user_conditions,
    user_references,
)

QUICK_CONDITIONS = ("nominal", "payload", "wrong-model")
GAINS = ("both", "shipped", "tuned")
DEFAULT_BUDGET = 32
QUICK_REFERENCES = (PAPER,)


@dataclass(frozen=True)
class LeagueSpec:
    """What a league runs: the command's selection, resolved."""

    plants: tuple[str, ...] | None = None
    controllers: tuple[str, ...] | None = None
    conditions: tuple[str, ...] | None = None      # names; None: every shipped one (quick: QUICK_CONDITIONS)
    references: tuple[str, ...] | None = None
    user_conditions: tuple[str, ...] = ()          # --condition texts
    user_references: tuple[str, ...] = ()
    seeds: int = 3
    seed: int = 0
    quick: bool = False
    tune: bool = False                             # tune every pair first (``tuning``), else use a tuned-gains file
    budget: int = DEFAULT_BUDGET                   # trials a pair, with --tune
    gains: str = "both"                            # which gains run: both, shipped, tuned
    tuned_file: str | None = None                  # --tuned FILE (default: the shipped tuned.toml)


def resolve(spec: LeagueSpec) -> tuple[Catalog, list[Condition], list[ReferenceDef]]:
    """The catalog with the user's additions and the chosen conditions and references, in order."""
    if spec.seeds < 1:
        raise ConfigError(f"--seeds: must be at least 1, got {spec.seeds}")
    if spec.budget < 1:
        raise ConfigError(f"--budget: must be at least 1, got {spec.budget}")
    if spec.gains not in GAINS:
        raise ConfigError(f"--gains {spec.gains!r}: expected one of {', '.join(GAINS)}")
    if spec.tune and spec.gains == "shipped":
        raise ConfigError("--tune: not with --gains shipped (which runs no tuned gains)")
    if spec.tune and spec.tuned_file:
        raise ConfigError("--tuned: not with --tune (which tunes afresh and writes OUT/tuned.toml)")
    if spec.tuned_file and not Path(spec.tuned_file).is_file():
        raise ConfigError(f"--tuned {spec.tuned_file}: no such file")
    cat = shipped()
    extra_c, extra_r = user_conditions(list(spec.user_conditions)), user_references(list(spec.user_references))
    conds = {**cat.conditions, **extra_c}
    refs = {**cat.references, **extra_r}
    c_names = list(spec.conditions or (QUICK_CONDITIONS if spec.quick else
                                       [n for n, c in cat.conditions.items() if c.default]))
    r_names = list(spec.references or (QUICK_REFERENCES if spec.quick else cat.references))
    c_names += [n for n in extra_c if n not in c_names]
    r_names += [n for n in extra_r if n not in r_names]
    for option, names, known in (("--conditions", c_names, conds), ("--references", r_names, refs)):
        unknown = [n for n in names if n not in known]
        if unknown:
            raise ConfigError(f"{option}: unknown {', '.join(unknown)} (known: {', '.join(known)})")
    for name in c_names:
        unknown = [r for r in conds[name].references if r not in refs]
        if unknown:
            raise ConfigError(f"condition '{name}': references unknown {', '.join(unknown)} (known: {', '.join(refs)})")
    asked = frozenset(spec.references or ()) | frozenset(extra_r)
    return Catalog(conds, refs, cat.seeded, asked), [conds[n] for n in c_names], [refs[n] for n in r_names]
