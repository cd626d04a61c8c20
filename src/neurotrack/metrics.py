"""Tracking and effort metrics over a run and over its steady window.

``metrics.json`` (written by ``Result.save``) is a documented format other tools read::

    {"scenario": str, "t_final": float, "dt": float, "mode": str, "diverged": bool,
     "t_diverged": float | null, "steady_window": [t0, t1],
     "tracking": {SIGNAL: {"rms", "max_abs", "iae", "final_abs", "rms_steady", "max_abs_steady"}},
     "effort": {INPUT: {"rms", "max_abs"}}, "wall_time_s": float, "compile_time_s": float}

SIGNAL is a tracked error (reference − actual) named by the plant; INPUT a plant input.
"""

from __future__ import annotations

import numpy as np

TRACKING_KEYS = ("rms", "max_abs", "iae", "final_abs", "rms_steady", "max_abs_steady")


def _rms(t: np.ndarray, e: np.ndarray) -> float:
    """sqrt((1/ΔT) ∫ e² dt) by the trapezoid rule (a single sample: its magnitude)."""
    if len(t) < 2 or t[-1] == t[0]:
        return float(np.sqrt(np.mean(e**2))) if len(e) else float("nan")
    return float(np.sqrt(np.trapezoid(e**2, t) / (t[-1] - t[0])))


def tracking_metrics(t: np.ndarray, e: np.ndarray, t_steady: float) -> dict[str, float]:
    """RMS, max |e|, IAE, final |e| over the run; RMS and max |e| over t ≥ t_steady."""
    steady = t >= t_steady
    ts, es = t[steady], e[steady]
    return {
        "rms": _rms(t, e),
        "max_abs": float(np.max(np.abs(e))),
        "iae": float(np.trapezoid(np.abs(e), t)) if len(t) > 1 else 0.0,
        "final_abs": float(abs(e[-1])),
        "rms_steady": _rms(ts, es) if len(ts) else float("nan"),
        "max_abs_steady": float(np.max(np.abs(es))) if len(es) else float("nan"),
    }


def effort_metrics(t: np.ndarray, u: np.ndarray) -> dict[str, float]:
    return {"rms": _rms(t, u), "max_abs": float(np.max(np.abs(u)))}


def position_rms_steady(metrics: dict) -> float:
    """sqrt(rms_x² + rms_y²) over the steady window: the planar position error of a run."""
    tr = metrics["tracking"]
    return float(np.hypot(tr["x"]["rms_steady"], tr["y"]["rms_steady"]))
