"""What a study minimizes: one metric of each run, plus weighted effort, reduced over the robust set.

    score(run)     = METRIC + w · effort                                              (--effort-weight w)
                   = +inf when the run diverged (or a metric is not finite): never NaN; w = 0: the metric alone
    effort         rms:  sqrt(Σ_inputs (INPUT.rms)²)      the RMS effort                  (--effort rms, default)
                   peak: max_inputs INPUT.max_abs         the largest |input| of the run  (--effort peak)
    objective      = risk(score over the robust samples)
    risk           mean | max | cvarNN: the mean of the worst ⌈(1 − NN/100)·n⌉ scores (at least one), as the
                   sweep's cvar95; cvar90 of 16 samples is the mean of the worst 2

METRIC is any metric of ``metrics.json`` as a result-set column, ``SIGNAL.METRIC``: a tracked error's
``rms``, ``max_abs``, ``iae``, ``final_abs``, ``rms_steady``, ``max_abs_steady``, ``settling_time``
(``x.rms_steady``), an input's ``rms``, ``max_abs``, ``at_limit_fraction`` or ``tv_per_s`` (``tau_r.rms``), or
``position.rms_steady`` (planar robots). A diverged run makes the objective +inf under every risk, and so does
a run that never settles when the metric is a settling time (NaN in the row). The gradient method needs a
smooth metric: the RMS ones; with the peak effort its gradient is the largest instant's (a subgradient, as the
``max`` risk's). The peak prices the transient that the RMS averages away: the pendulum tuned without a price
asked for 9× the shipped peak torque in its first second with 1.5× the RMS effort (docs/tuning.md).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.metrics import EFFORT_KEYS, TRACKING_KEYS, tail_count
from neurotrack.results.result_set import DIVERGED, POSITION

SMOOTH = ("rms", "rms_steady")
EFFORTS = ("rms", "peak")
_CVAR = re.compile(r"^cvar(?P<level>\d{1,2})$")


@dataclass(frozen=True)
class Objective:
    metric: str
    risk: str = "mean"
    effort_weight: float = 0.0
    inputs: tuple[str, ...] = ()  # the plant's inputs, for the effort term
    effort: str = "rms"           # rms | peak: which effort the weight prices

    @classmethod
    def create(cls, metric: str, risk: str, effort_weight: float, tracked: tuple[str, ...],
               inputs: tuple[str, ...], effort: str = "rms") -> Objective:
        """An objective checked against a plant's tracked errors and inputs; one-line errors."""
        known = available_metrics(tracked, inputs)
        if metric not in known:
            raise ConfigError(f"--objective {metric!r}: not a metric of this scenario (known: {', '.join(known)})")
        parse_risk(risk)
        if not (math.isfinite(effort_weight) and effort_weight >= 0):
            raise ConfigError(f"--effort-weight: must be a finite number ≥ 0, got {effort_weight}")
        if effort not in EFFORTS:
            raise ConfigError(f"--effort {effort!r}: expected rms or peak")
        return cls(metric=metric, risk=risk, effort_weight=float(effort_weight), inputs=tuple(inputs), effort=effort)

    @property
    def smooth(self) -> bool:
        """Whether the metric is a smooth function of the records (what the gradient method needs)."""
        return self.metric == POSITION or self.metric.rpartition(".")[2] in SMOOTH

    @property
    def signal(self) -> str:
        return self.metric.rpartition(".")[0]

    @property
    def kind(self) -> str:
        return self.metric.rpartition(".")[2]

    def score(self, row: dict[str, Any]) -> float:
        """One run's score (+inf for a diverged run or a non-finite value)."""
        if row[DIVERGED]:
            return math.inf
        value = float(row[self.metric])
        if self.effort_weight:
            value += self.effort_weight * self.effort_of(row)
        return value if math.isfinite(value) else math.inf

    def effort_of(self, row: dict[str, Any]) -> float:
        """The priced effort of one run's row: sqrt(Σ INPUT.rms²) or max INPUT.max_abs."""
        if self.effort == "peak":
            return max((float(row[f"{u}.max_abs"]) for u in self.inputs), default=0.0)
        return math.sqrt(sum(float(row[f"{u}.rms"]) ** 2 for u in self.inputs))

    def reduce(self, scores: list[float] | np.ndarray) -> float:
        """The risk of a set of scores (+inf when any is)."""
        return reduce(scores, self.risk)

    def describe(self) -> str:
        priced = "peak effort" if self.effort == "peak" else "effort"
        effort = f" + {self.effort_weight:g}·{priced}" if self.effort_weight else ""
        return f"{self.risk} of {self.metric}{effort}"


def available_metrics(tracked: tuple[str, ...], inputs: tuple[str, ...]) -> list[str]:
    out = [POSITION] if {"x", "y"} <= set(tracked) else []
    out += [f"{n}.{k}" for n in tracked for k in TRACKING_KEYS]
    return out + [f"{u}.{k}" for u in inputs for k in EFFORT_KEYS]


def parse_risk(risk: str) -> tuple[str, float | None]:
    """``mean`` | ``max`` | ``cvarNN`` (0 < NN < 100) -> (kind, level); a one-line error otherwise."""
    if risk in ("mean", "max"):
        return risk, None
    m = _CVAR.match(risk)
    if m is None or not 0 < int(m.group("level")) < 100:
        raise ConfigError(f"--risk {risk!r}: expected mean, max or cvarNN (NN in 1..99, e.g. cvar90)")
    return "cvar", int(m.group("level")) / 100


def reduce(scores: list[float] | np.ndarray, risk: str) -> float:
    v = np.asarray(scores, dtype=float)
    if not len(v):
        return math.inf
    v = np.where(np.isfinite(v), v, np.inf)
    kind, level = parse_risk(risk)
    if kind == "mean":
        return float(np.mean(v))
    if kind == "max":
        return float(np.max(v))
    assert level is not None
    return float(np.mean(np.sort(v)[-tail_count(len(v), level):]))


def risk_weights(scores: np.ndarray, risk: str) -> np.ndarray:
    """d risk / d score_i: the weights by which per-sample gradients combine (a subgradient for max and CVaR:
    the worst sample, the worst ⌈(1 − level)·n⌉, ties broken by index)."""
    n = len(scores)
    kind, level = parse_risk(risk)
    if kind == "mean":
        return np.full(n, 1.0 / n)
    k = 1 if kind == "max" else tail_count(n, level)  # type: ignore[arg-type]
    w = np.zeros(n)
    w[np.argsort(scores, kind="stable")[-k:]] = 1.0 / k
    return w
