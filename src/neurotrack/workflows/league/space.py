"""The search space a league tunes each pair over, generated from the law itself: every gain a decade either side.

A *gain* is each ``controller.gains.*`` value of the pair's scenario (its resolved table: the law's defaults
filled in) that is a traced number, or an array of them, and positive: a zero gain (an integral term the
shipped scenario leaves off) stays off, a flag or a size is no gain; an array counts when none of it is
negative and some of it positive (a diagonal gain matrix keeps its zeros). A gain the controller declares
unused on this plant (``Controller.unused_keys``: the other task's gains, Kanayama's K1–K3 on an arm) is left
out. Each gets one factor f = 10**z, z uniform in [-1, 1] (``DECADES`` either side), that scales the whole
value: an array keeps the shipped ratios between its elements, so every law has one dimension per gain it reads,
and no law is given a wider or finer space than another. z = 0 everywhere is the shipped gains (the study's
first trial).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.scenarios.loader import Scenario
from neurotrack.workflows.tune.candidates import leaf_path

DECADES = 1.0
PREFIX = "controller.gains."


@dataclass(frozen=True)
class Gain:
    key: str                     # controller.gains.NAME
    shipped: Any                 # a float, or nested lists of floats (the scenario's shape)

    def value(self, z: float) -> Any:
        """The gain at log10-factor ``z`` (the shipped value × 10**z), in the shipped shape."""
        return (np.asarray(self.shipped, float) * 10.0 ** float(z)).tolist()


def search_space(sc: Scenario) -> list[Gain]:
    """The gains of the built scenario ``sc`` that a league tunes (this module's docstring), by name."""
    gains = sc.table.get("controller", {}).get("gains", {})
    unused = {"controller." + k for k in sc.loop.controller.unused_keys}
    out = []
    for name in sorted(gains):
        value = gains[name]
        key = PREFIX + name
        if isinstance(value, bool) or not _positive(value) or key in unused:
            continue
        try:
            leaf_path(sc.loop, key)
        except ConfigError:   # a static option under gains: part of the compiled program, not tuned
            continue
        out.append(Gain(key, np.asarray(value, float).tolist()))
    return out


def overrides(space: list[Gain], z: dict[str, float]) -> list[tuple[str, Any]]:
    """The candidate with log10-factors ``z`` (by key; a key left out: 0) as dotted overrides."""
    return [(g.key, g.value(z.get(g.key, 0.0))) for g in space]


def _positive(value: Any) -> bool:
    try:
        arr = np.asarray(value, float)
    except (TypeError, ValueError):
        return False
    return arr.size > 0 and bool(np.all(np.isfinite(arr)) and np.all(arr >= 0) and np.any(arr > 0))
