"""What defines a study: the scenario, its overrides, the search space, the robust set, the objective.

A scenario's ``[tune]`` table gives the defaults, so ``neurotrack tune NAME`` alone works::

    [tune]
    objective = "position.rms_steady"
    param = ["controller.gains.K4=loguniform(0.1,100)", ...]   # as --param takes them
    robust = ["plant.mass=uniform(8,12)", ...]                  # as --robust (the sweep's --vary) takes them
    robust_samples = 16
    risk = "mean"
    effort_weight = 0.0                                          # optional
    effort = "rms"                                               # optional: what the weight prices, rms | peak
    grad_window = 10.0                                           # optional: truncated gradient windows, s

A command-line option replaces the table's entry as a whole (``--param`` given once replaces every
``param``). The spec is stored with the study (``neurotrack.tune`` in its user attributes), and a study
resumed with a different spec is refused; ``--trials`` and ``--batch`` may change between runs.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from neurotrack.infra.errors import ConfigError
from neurotrack.scenarios.loader import find_scenario
from neurotrack.workflows.tune.objective import EFFORTS

FORMAT = "neurotrack-tune/1"
TABLE_KEYS = ("objective", "param", "robust", "robust_samples", "risk", "effort_weight", "effort",
              "grad_window")
METHODS = ("optuna", "grad")
SAMPLERS = ("tpe", "cmaes", "random")
MAX_SEED = 2**32
# what may differ between the runs of one study (everything else must match to resume)
NOT_COMPARED = ("holdout_seed", "lr", "clip", "grad_mode", "prune", "prune_factor")
# fields a study stored before they existed had, in effect, these values
OLDER = {"effort": "rms"}


@dataclass(frozen=True)
class TuneSpec:
    scenario: str
    overrides: tuple[str, ...]
    params: tuple[str, ...]
    robust: tuple[str, ...]
    robust_samples: int
    objective: str
    risk: str
    effort_weight: float
    seed: int
    method: str = "optuna"
    sampler: str = "tpe"
    prune: bool = True
    prune_factor: float = 2.0          # prune a candidate over this times the best on the first rung
    holdout_seed: int = 1
    grad_window: float | None = None   # seconds: the state's gradient is cut at this spacing
    lr: float = 0.1                    # Adam's step, in log-gain units (a 10 % change per step at most, about)
    clip: float = 1.0                  # global-norm clip of ∇ log J
    grad_mode: str = "auto"
    effort: str = "rms"                # what effort_weight prices: rms (sqrt Σ INPUT.rms²) | peak (max INPUT.max_abs)
    base: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)  # the scenario's raw document
    format: str = FORMAT

    @classmethod
    def create(cls, scenario: str, overrides: list[str] | None = None, params: list[str] | None = None,
               robust: list[str] | None = None, robust_samples: int | None = None, objective: str | None = None,
               risk: str | None = None, effort_weight: float | None = None, seed: int = 0, method: str = "optuna",
               sampler: str = "tpe", prune: bool = True, holdout_seed: int | None = None,
               grad_window: float | None = None, lr: float = 0.1, clip: float = 1.0,
               grad_mode: str = "auto", prune_factor: float = 2.0, effort: str | None = None) -> TuneSpec:
        """A spec from command-line values, the scenario's ``[tune]`` table filling what is not given."""
        doc = find_scenario(scenario)
        doc.setdefault("name", Path(scenario).stem)
        table = doc.get("tune", {})
        if not isinstance(table, dict):
            raise ConfigError(f"{scenario}: 'tune' must be a table")
        unknown = [k for k in table if k not in TABLE_KEYS]
        if unknown:
            raise ConfigError(f"{scenario}: unknown key 'tune.{unknown[0]}' (known: {', '.join(TABLE_KEYS)})")
        params = list(params) if params else _strings(table.get("param", []), "tune.param", scenario)
        if not params:
            raise ConfigError(f"{scenario}: nothing to tune: give --param KEY=SPACE (the scenario has no "
                              "[tune] param list)")
        robust = list(robust) if robust is not None else _strings(table.get("robust", []), "tune.robust", scenario)
        samples = robust_samples if robust_samples is not None else table.get("robust_samples", 16 if robust else 1)
        priced = effort if effort is not None else table.get("effort", "rms")
        effort = effort_weight if effort_weight is not None else table.get("effort_weight", 0.0)
        if priced not in EFFORTS:
            raise ConfigError(f"--effort {priced!r}: expected rms or peak")
        window = grad_window if grad_window is not None else table.get("grad_window")
        _check_number(samples, "--robust-samples", integer=True, low=1)
        _check_number(effort, "--effort-weight", low=0)
        if window is not None:
            _check_number(window, "--grad-window", positive=True)
        _check_number(lr, "--lr", positive=True)
        _check_number(clip, "--clip", positive=True)
        _check_number(prune_factor, "--prune-factor", low=1)
        if not 0 <= seed < MAX_SEED:
            raise ConfigError(f"--seed: must be in [0, 2**32), got {seed}")
        holdout = (seed + 1) % MAX_SEED if holdout_seed is None else holdout_seed
        if not 0 <= holdout < MAX_SEED:
            raise ConfigError(f"--holdout-seed: must be in [0, 2**32), got {holdout}")
        if holdout == seed:
            raise ConfigError(f"--holdout-seed: must differ from --seed ({seed}): the held-out set is a fresh one")
        if method not in METHODS:
            raise ConfigError(f"--method {method!r}: expected one of {', '.join(METHODS)}")
        if sampler not in SAMPLERS:
            raise ConfigError(f"--sampler {sampler!r}: expected one of {', '.join(SAMPLERS)}")
        if grad_mode not in ("auto", "forward", "reverse"):
            raise ConfigError(f"--grad-mode {grad_mode!r}: expected auto, forward or reverse")
        return cls(scenario=scenario, overrides=tuple(overrides or ()), params=tuple(p.strip() for p in params),
                   robust=tuple(r.strip() for r in robust), robust_samples=int(samples),
                   objective=str(objective or table.get("objective", "position.rms_steady")),
                   risk=str(risk or table.get("risk", "mean")), effort_weight=float(effort), seed=int(seed),
                   method=method, sampler=sampler, prune=bool(prune), prune_factor=float(prune_factor),
                   holdout_seed=int(holdout),
                   grad_window=None if window is None else float(window), lr=float(lr), clip=float(clip),
                   grad_mode=grad_mode, effort=str(priced), base=doc)

    @property
    def name(self) -> str:
        return str(self.base.get("name", Path(self.scenario).stem))

    def compared(self) -> dict[str, Any]:
        """The fields two runs of one study must agree on (the scenario by its resolved hash, set by the setup)."""
        d = self.to_dict()
        for k in (*NOT_COMPARED, "base"):
            d.pop(k, None)
        if self.method == "optuna":
            d.pop("grad_window", None)
        return d

    def spec_id(self) -> str:
        """8 hex digits naming the study: the default ``--out`` of two different studies differs."""
        d = self.compared()
        d["base"] = self.base
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:8]

    def differences(self, stored: dict[str, Any]) -> list[str]:
        """'field: stored → this' for every compared field that differs from a stored spec."""
        mine = self.compared()
        out = []
        for k in sorted(set(mine) | set(stored)):
            if k in NOT_COMPARED or k in ("base", "base_sha256"):
                continue
            a, b = stored.get(k, OLDER.get(k)), mine.get(k)
            if a != b:
                out.append(f"{k}: {json.dumps(a)} → {json.dumps(b)}")
        return out

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        for k in ("overrides", "params", "robust"):
            d[k] = list(d[k])
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TuneSpec:
        names = {f.name for f in fields(cls)}
        kw = {k: v for k, v in d.items() if k in names}
        for k in ("overrides", "params", "robust"):
            kw[k] = tuple(kw.get(k, ()))
        return cls(**kw)


def _strings(value: Any, where: str, scenario: str) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"{scenario}: '{where}' must be a list of strings")
    return list(value)


def _check_number(value: Any, option: str, integer: bool = False, low: float | None = None,
                  positive: bool = False) -> None:
    ok = isinstance(value, int) if integer else isinstance(value, int | float)
    ok = ok and not isinstance(value, bool) and value == value and abs(value) != float("inf")
    if ok and low is not None:
        ok = value >= low
    if ok and positive:
        ok = value > 0
    if not ok:
        want = "an integer" if integer else "a finite number"
        bound = f" ≥ {low:g}" if low is not None else " > 0" if positive else ""
        raise ConfigError(f"{option}: must be {want}{bound}, got {value!r}")
