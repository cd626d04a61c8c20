"""The league's per-run numbers, from one result-set row, alike on every plant (the ``league.*`` columns).

    league.error_rms_steady   position.rms_steady where x and y are tracked, else the root sum of squares of
                              the steady RMS of the plant's tracked coordinates (q1, q2: joint space), m or rad
    league.error_peak         the largest |error| of those coordinates in the steady window
    league.settling_time      the latest settling time of those coordinates (NaN: one never settled)
    league.iae                the sum of their IAE
    league.effort_rms         root sum of squares of the inputs' RMS
    league.effort_peak        the largest |input|
    league.saturation         the largest share of the run an input spent at its limit
    league.chattering         the sum of the inputs' total variation per second
    league.drift              RMS of those coordinates' error (of the position, on the wheeled robots) over the
                              run's last tenth ÷ over its second tenth: above 1 the error grows with time (the
                              ``long`` condition runs 600 s for it); NaN for a diverged run
    league.weight_growth      the largest, over the law's learned quantities whose norm it records
                              (``Controller.learned``: ``norm_W`` of W), of the mean norm over the last tenth ÷ over
                              the second tenth: a parameter drift that leakage would stop; NaN where none is recorded
    league.diverged           the run diverged (its other numbers cover a truncated run: never compared)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from neurotrack.results.result_set import DIVERGED, POSITION

METRICS = ("error_rms_steady", "error_peak", "settling_time", "iae", "effort_rms", "effort_peak", "saturation",
           "chattering", "drift", "weight_growth")
PREFIX = "league."
UNITS = {"error_rms_steady": "m or rad", "error_peak": "m or rad", "settling_time": "s", "iae": "m s or rad s",
         "effort_rms": "input unit", "effort_peak": "input unit", "saturation": "share", "chattering": "input unit/s",
         "drift": "ratio", "weight_growth": "ratio"}
HEADLINE = PREFIX + "error_rms_steady"


def coordinates(row: dict[str, Any], coordinate_names: tuple[str, ...]) -> tuple[str, ...]:
    """The tracked coordinates the league judges: x, y where both are tracked, else the plant's coordinates."""
    if POSITION in row:
        return ("x", "y")
    return tuple(c for c in coordinate_names if f"{c}.rms_steady" in row)


def league_columns(row: dict[str, Any], coordinate_names: tuple[str, ...], inputs: tuple[str, ...]
                   ) -> dict[str, Any]:
    """The ``league.*`` columns of one result-set row (this module's docstring)."""
    cs = coordinates(row, coordinate_names)
    settle = [row[f"{c}.settling_time"] for c in cs]
    out = {
        "error_rms_steady": row[POSITION] if POSITION in row else _rss(row[f"{c}.rms_steady"] for c in cs),
        "error_peak": max(row[f"{c}.max_abs_steady"] for c in cs),
        "settling_time": math.nan if any(math.isnan(s) for s in settle) else max(settle),
        "iae": sum(row[f"{c}.iae"] for c in cs),
        "effort_rms": _rss(row[f"{u}.rms"] for u in inputs),
        "effort_peak": max(row[f"{u}.max_abs"] for u in inputs),
        "saturation": max(row[f"{u}.at_limit_fraction"] for u in inputs),
        "chattering": sum(row[f"{u}.tv_per_s"] for u in inputs),
    }
    return {**{PREFIX + k: float(v) for k, v in out.items()}, PREFIX + "diverged": bool(row[DIVERGED])}


def _rss(values: Any) -> float:
    return math.sqrt(sum(v * v for v in values))


def drift_columns(result: Any, coordinates_: tuple[str, ...], learned: tuple[str, ...]) -> dict[str, float]:
    """``league.drift`` and ``league.weight_growth`` of one run (this module's docstring) from its signals."""
    t = np.asarray(result.signals["t"], float)
    if result.diverged or len(t) < 10:
        return {PREFIX + "drift": math.nan, PREFIX + "weight_growth": math.nan}
    span = t[-1] - t[0]
    second = (t >= t[0] + 0.1 * span) & (t < t[0] + 0.2 * span)
    last = t >= t[0] + 0.9 * span
    err = np.sqrt(sum(np.asarray(result.signals[f"e_{c}"], float) ** 2 for c in coordinates_))
    drift = _rms(err[last]) / _rms(err[second]) if _rms(err[second]) > 0 else math.nan
    norms = {k.lower(): v for k, v in result.signals.items() if k.startswith("norm_")}
    growth = [np.mean(v[last]) / np.mean(v[second]) for n in learned
              if (v := np.asarray(norms.get(f"norm_{n}".lower(), []), float)).size == t.size and np.mean(v[second]) > 0]
    return {PREFIX + "drift": float(drift), PREFIX + "weight_growth": float(max(growth)) if growth else math.nan}


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(v * v))) if v.size else 0.0
