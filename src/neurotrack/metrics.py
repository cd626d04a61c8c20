"""Tracking and effort metrics over a run and over its steady window.

``metrics.json`` (written by ``Result.save``) is a documented format other tools read::

    {"scenario": str, "t_final": float, "dt": float, "mode": str, "diverged": bool,
     "t_diverged": float | null, "steady_window": [t0, t1],
     "tracking": {SIGNAL: {"rms", "max_abs", "iae", "final_abs", "rms_steady", "max_abs_steady"}},
     "effort": {INPUT: {"rms", "max_abs"}},
     "lyapunov": {"initial", "final", "max", "rise", "max_rise", "rise_fraction"},   (lyapunov_metrics below)
     "wall_time_s": float, "compile_time_s": float}

SIGNAL is a tracked error (reference − actual) named by the plant; INPUT a plant input.

``lyapunov_metrics(V)`` judges a recorded Lyapunov candidate: where the theory says V never increases, any
rise is a wrong sign, a missing term or an integration artefact (the exact sign law of 001 chattering in RK4
at dt = 1 ms). In sampled mode the increments between records one period apart are V's discrete change per
period ΔV_k, the quantity a sampled-data argument bounds::

    {"initial", "final", "max": float,            V(0), V(T), max V
     "rise": float,                               Σ_k max(V_k+1 − V_k, 0): every increase, summed
     "max_rise": float,                           max_k (V_k − min_{j≤k} V_j): the largest climb above the
                                                  lowest value before it (0 for a non-increasing V)
     "rise_fraction": float}                      max_rise / max V (0 when V is 0 throughout)
"""

from __future__ import annotations

import math

import numpy as np

TRACKING_KEYS = ("rms", "max_abs", "iae", "final_abs", "rms_steady", "max_abs_steady")
LYAPUNOV_KEYS = ("initial", "final", "max", "rise", "max_rise", "rise_fraction")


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


def lyapunov_metrics(V: np.ndarray) -> dict[str, float]:
    """How much a recorded Lyapunov candidate V (in time order) ever rose: see the module docstring."""
    V = np.asarray(V, float)
    if not len(V):
        return dict.fromkeys(LYAPUNOV_KEYS, float("nan"))
    steps = np.diff(V)
    climb = V - np.minimum.accumulate(V)
    top = float(np.max(V))
    max_rise = float(np.max(climb))
    return {"initial": float(V[0]), "final": float(V[-1]), "max": top,
            "rise": float(np.sum(np.maximum(steps, 0.0))), "max_rise": max_rise,
            "rise_fraction": max_rise / top if top > 0 else (0.0 if max_rise == 0 else float("inf"))}


def tail_count(n: int, level: float) -> int:
    """How many of ``n`` values a CVaR at ``level`` averages: the worst ⌈(1 − level)·n⌉, at least one (the
    rounding keeps 1 − 0.95 = 0.05000000000000004 from counting one value more)."""
    return max(1, math.ceil(round((1.0 - level) * n, 9)))
