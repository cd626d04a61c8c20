"""One run as one row of the per-run table: sample index, varied values, divergence, flat metrics.

Columns: ``sample``; one per ``--vary`` spec (``plant.mass``, ``plant.pose0[1]``) and ``sim.noise_seed``
when it is derived; ``diverged``, ``t_diverged`` (NaN when the run did not diverge); ``SIGNAL.METRIC``
for every tracking metric of every tracked error (``x.rms_steady``, ``theta.max_abs``, ...) and every
effort metric of every input (``tau_r.rms``); ``position_rms_steady`` when x and y are tracked.
Timings are left out on purpose: a row depends only on the sample, so rows compare exactly.
"""

from __future__ import annotations

import math
from typing import Any

from neurotrack.metrics import position_rms_steady
from neurotrack.results import Result

POSITION = "position_rms_steady"


def result_row(sample: int, values: dict[str, Any], result: Result) -> dict[str, Any]:
    m = result.metrics()
    row: dict[str, Any] = {"sample": int(sample), **values, "diverged": bool(m["diverged"]),
                           "t_diverged": math.nan if m["t_diverged"] is None else float(m["t_diverged"])}
    for group in ("tracking", "effort"):
        for name, stats in m[group].items():
            row.update({f"{name}.{k}": float(v) for k, v in stats.items()})
    if {"x", "y"} <= m["tracking"].keys():
        row[POSITION] = position_rms_steady(m)
    return row


def steady_columns(columns: list[str]) -> list[str]:
    """The columns a sweep is judged by: position_rms_steady first, then each tracked signal's rms_steady."""
    return ([POSITION] if POSITION in columns else []) + [c for c in columns if c.endswith(".rms_steady")]
