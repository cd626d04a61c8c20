"""Tracking and effort metrics over a run and over its steady window.

``metrics.json`` (written by ``Result.save``) is a documented format other tools read::

    {"scenario": str, "oracle": bool, "t_final": float, "dt": float, "mode": str, "diverged": bool,
     "t_diverged": float | null, "steady_window": [t0, t1],
     "tracking": {SIGNAL: {"rms", "max_abs", "iae", "final_abs", "rms_steady", "max_abs_steady",
                           "settling_time"}},                                  (tracking_metrics below)
     "effort": {INPUT: {"rms", "max_abs", "at_limit_fraction", "tv_per_s"}},   (effort_metrics below)
     "lyapunov": {"initial", "final", "max", "rise", "max_rise", "rise_fraction"},   (lyapunov_metrics below)
     "wall_time_s": float, "compile_time_s": float,
     "signals": {COLUMN: {"role": str, "unit": str[, "of": str]}}}   (every recorded column, as declared)

``signals`` (absent in a run directory written before runs declared their columns) gives each column of
``timeseries.csv`` its role (``signals.COLUMN_ROLES``: time, state, recorded, reference, error, input,
command, controller, lyapunov), its unit (SI; ``"1"`` unitless, ``"mixed"`` a sum of terms in different units,
``"count"`` raw actuator counts, ``""`` unknown) and, for a reference or an error, the signal it is ``of``.

``oracle`` is true when the controller was handed the true plant as its model (``Controller.reads_truth``, the
``computed-torque-oracle``): a non-deployable reference, labelled so in every table.

SIGNAL is a tracked error (reference − actual) named by the plant; INPUT a plant input. Every time average
and integral is the trapezoid rule over the records (``sim.record_dt`` apart), |e| interpolated linearly::

    rms, max_abs, iae, final_abs: float      sqrt(mean e²), max |e|, ∫|e| dt, |e(T)| over the whole run
    rms_steady, max_abs_steady: float        the same over the steady window (NaN when it holds no record)
    settling_time: float | null              the earliest t after which |e| stays within the band
                                             (below) for the rest of the run; null when it never does:
                                             the last record is outside the band (a residual error larger
                                             than the band), e(0) is not finite, or the run diverged (its
                                             records stop there: ``Result.metrics``)

The settling band is absolute and per signal, set by the scenario, never by the controller judged, so a
league of controllers run on one scenario is held to one band (``settling_band``)::

    band = max(SETTLING_FRACTION · |e(0)|, SETTLING_FLOOR) = max(0.05 · |e(0)|, 1e-3 in the signal's unit)

The textbook "5 % (2 %) settling" (Ogata, *Modern Control Engineering*, ch. 5, the transient-response
specifications) is a fraction of the step; here the step is the initial error e(0) = reference(0) − actual(0),
which the scenario's initial state and reference fix. A fraction of the run's peak |e| would widen the band
for the law with the larger overshoot, rewarding it. The floor (1 mm, 1 mrad, 1 mm/s, 1 mrad/s: SI units)
gives a signal that starts on its reference (e(0) = 0, or 6e-17 of rounding) a band it can reach. The
crossing is interpolated between the last record outside the band and the next one (|e| linear, as in
``iae``); a run that never leaves the band settles at its first record.

Effort, per input u, over the whole run (u as recorded: after the plant's ``saturate``)::

    rms, max_abs: float                      sqrt(mean u²), max |u|
    at_limit_fraction: float                 the share of the run's time at an actuator limit: u within
                                             AT_LIMIT_RTOL (1e-9) · |limit| of the lower or upper limit of
                                             ``plant.input_limits()`` (time-weighted as rms); 0.0 for an
                                             input without a finite limit
    tv_per_s: float                          the total variation per second Σ_k |u_k+1 − u_k| / (t_N − t_0):
                                             chattering (4·A·f for a smooth A sin 2πft recorded finely; a
                                             sign law of ±A switching every record: 2·A / record_dt).
                                             Variation between records is not seen; 0.0 for one record

An input at its limit for more than AT_LIMIT_WARN_FRACTION (10 %) of the run is warned about, in ``run``'s
summary and in the report (``saturation_warning``): a law that asks for more than the actuator gives beyond
its transient is tracking as the saturated loop lets it, not as its analysis says. The line is drawn above
what a transient takes: the bundled Mecanum circle (``mecanum-tlnac``) spends 1–2.5 % of its run at ±12 V
while it pulls in its initial error; the firmware's wheel loops (``mecanum-tlnac-wheels``) sit there 49–89 %.
No warning is given for an input the plant does not limit: without a declared limit or rated effort, what
counts as an implausible peak is physics neurotrack would have to invent.

``lyapunov_metrics(V)`` judges a recorded Lyapunov candidate: where the theory says V never increases, any
rise is a wrong sign, a missing term or an integration artefact (the exact sign law of Hoang et al. 2013
chattering in RK4 at dt = 1 ms). In sampled mode the increments between records one period apart are V's discrete
change per period ΔV_k, the quantity a sampled-data argument bounds::

    {"initial", "final", "max": float,            V(0), V(T), max V
     "rise": float,                               Σ_k max(V_k+1 − V_k, 0): every increase, summed
     "max_rise": float,                           max_k (V_k − min_{j≤k} V_j): the largest climb above the
                                                  lowest value before it (0 for a non-increasing V)
     "rise_fraction": float}                      max_rise / max V (0 when V is 0 throughout)
"""

from __future__ import annotations

import math

import numpy as np

TRACKING_KEYS = ("rms", "max_abs", "iae", "final_abs", "rms_steady", "max_abs_steady", "settling_time")
EFFORT_KEYS = ("rms", "max_abs", "at_limit_fraction", "tv_per_s")
LYAPUNOV_KEYS = ("initial", "final", "max", "rise", "max_rise", "rise_fraction")
SETTLING_FRACTION = 0.05   # of |e(0)|: the band's part set by the step the scenario starts with
SETTLING_FLOOR = 1e-3      # in the signal's SI unit: a band for a signal that starts on its reference
AT_LIMIT_RTOL = 1e-9       # u counts as at a limit within this fraction of the limit's magnitude
AT_LIMIT_WARN_FRACTION = 0.10  # an input at its limit for more of the run than this share is warned about


def _rms(t: np.ndarray, e: np.ndarray) -> float:
    """sqrt((1/ΔT) ∫ e² dt) by the trapezoid rule (a single sample: its magnitude)."""
    if len(t) < 2 or t[-1] == t[0]:
        return float(np.sqrt(np.mean(e**2))) if len(e) else float("nan")
    return float(np.sqrt(np.trapezoid(e**2, t) / (t[-1] - t[0])))


def _time_mean(t: np.ndarray, v: np.ndarray) -> float:
    """(1/ΔT) ∫ v dt by the trapezoid rule (no time span: the mean of the samples)."""
    if len(t) < 2 or t[-1] == t[0]:
        return float(np.mean(v)) if len(v) else float("nan")
    return float(np.trapezoid(v, t) / (t[-1] - t[0]))


def settling_band(e: np.ndarray, fraction: float = SETTLING_FRACTION, floor: float = SETTLING_FLOOR) -> float:
    """max(fraction · |e(0)|, floor): the absolute band of the module docstring (NaN for a non-finite e(0))."""
    e0 = abs(float(e[0])) if len(e) else float("nan")
    return max(fraction * e0, floor) if math.isfinite(e0) else float("nan")


def settling_time(t: np.ndarray, e: np.ndarray, band: float) -> float | None:
    """The earliest t after which |e| ≤ band for the rest of the run (None: it never settles).

    The crossing is interpolated between the last record outside the band and the next one (|e| linear); a
    non-finite record counts as outside, a NaN band as never reached."""
    a = np.abs(np.asarray(e, float))
    outside = ~(a <= band)  # NaN (a sample or the band) counts as outside
    if not len(a) or outside[-1]:
        return None
    if not outside.any():
        return float(t[0])
    k = int(np.flatnonzero(outside)[-1])
    if not math.isfinite(a[k]):
        return float(t[k + 1])
    s = (a[k] - band) / (a[k] - a[k + 1])  # a[k] > band ≥ a[k+1]: 0 < s ≤ 1
    return float(t[k] + s * (t[k + 1] - t[k]))


def tracking_metrics(t: np.ndarray, e: np.ndarray, t_steady: float) -> dict[str, float | None]:
    """RMS, max |e|, IAE, final |e| over the run; RMS and max |e| over t ≥ t_steady; the settling time to
    ``settling_band(e)`` (None when it never settles)."""
    steady = t >= t_steady
    ts, es = t[steady], e[steady]
    return {
        "rms": _rms(t, e),
        "max_abs": float(np.max(np.abs(e))),
        "iae": float(np.trapezoid(np.abs(e), t)) if len(t) > 1 else 0.0,
        "final_abs": float(abs(e[-1])),
        "rms_steady": _rms(ts, es) if len(ts) else float("nan"),
        "max_abs_steady": float(np.max(np.abs(es))) if len(es) else float("nan"),
        "settling_time": settling_time(t, e, settling_band(e)),
    }


def at_limit_fraction(t: np.ndarray, u: np.ndarray, limits: tuple[float, float] | None) -> float:
    """The share of the run's time with u within AT_LIMIT_RTOL·|limit| of a finite limit of ``limits``
    (lower, upper); 0.0 without a finite limit."""
    if limits is None:
        return 0.0
    lo, hi = (float(v) for v in limits)
    finite = [abs(v) for v in (lo, hi) if math.isfinite(v)]
    if not finite:
        return 0.0
    tol = AT_LIMIT_RTOL * max(finite)
    u = np.asarray(u, float)
    at = np.zeros(u.shape, bool)
    if math.isfinite(hi):
        at |= u >= hi - tol
    if math.isfinite(lo):
        at |= u <= lo + tol
    return _time_mean(t, at.astype(float))


def tv_per_s(t: np.ndarray, u: np.ndarray) -> float:
    """Σ|Δu| / (t_N − t_0), the total variation per second (0.0 for a single record or no time span)."""
    if len(t) < 2 or t[-1] == t[0]:
        return 0.0
    return float(np.sum(np.abs(np.diff(u))) / (t[-1] - t[0]))


def effort_metrics(t: np.ndarray, u: np.ndarray, limits: tuple[float, float] | None = None) -> dict[str, float]:
    """RMS, max |u|, the share of time at a limit of ``limits`` (lower, upper; None: none), the total variation
    per second."""
    return {"rms": _rms(t, u), "max_abs": float(np.max(np.abs(u))),
            "at_limit_fraction": at_limit_fraction(t, u, limits), "tv_per_s": tv_per_s(t, u)}


def saturated_inputs(metrics: dict) -> dict[str, float]:
    """{input: at_limit_fraction} of the inputs of a ``metrics.json`` at their limit for more than
    AT_LIMIT_WARN_FRACTION of the run, in the plant's input order."""
    return {name: float(m["at_limit_fraction"]) for name, m in metrics.get("effort", {}).items()
            if float(m.get("at_limit_fraction") or 0.0) > AT_LIMIT_WARN_FRACTION}


def saturation_warning(metrics: dict) -> str | None:
    """One line naming the inputs at their actuator limit for more than AT_LIMIT_WARN_FRACTION of the run and
    their shares (None when there are none)."""
    sat = saturated_inputs(metrics)
    if not sat:
        return None
    shares = ", ".join(f"{name} {100 * share:.3g} %" for name, share in sat.items())
    return (f"warning: inputs at their actuator limit for more than {100 * AT_LIMIT_WARN_FRACTION:g} % of the run: "
            f"{shares}; the law asks for more than the actuators give and tracks as the saturated loop lets it")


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
