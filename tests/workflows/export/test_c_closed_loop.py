"""The exported C (gcc -std=c99 -O2 -Wall -Wextra -Werror, loaded through ctypes) closes the sampled loop of every
default scenario against the simulated plant for a whole run: it never refuses a step, its u agrees with the
float32 ``ControllerRuntime`` handed the same state and measurement at every period, and the run's metrics agree
with ``neurotrack run --set sim.mode=sampled``.

Per-period bounds (scaled errors, absolute below 1 and relative to the input's range above: ``c_loop``), measured
over the whole runs: the C agrees with the float32 runtime to at most 4.6e-6 (wmr-torque-rbf; most laws 1e-7 to
1e-6), as closely as the float64 runtime agrees with the float32 one on the same state (5.4e-6 there): the two
float32 programs round differently (XLA contracts multiply-adds into FMAs and has its own tanh, exp and sums), so
1e-5 is pinned. mecanum-tlnac (Γ = 1500 on weights of 1e5) agrees to 2.0e-4, its float64 runtime to 1.7e-4: 1e-3.
mecanum-tlnac-wheels truncates to whole PWM counts: one count (12/254 V of 12 V) at a few periods.

Metrics (tracking RMS, steady RMS, input RMS) agree with the float32 engine's within 1e-3 relative + 1e-4 absolute
(measured: 1.1e-3 on arm-sliding-mode's chattering q2), 2e-2 on the quantized wheels law; wmr-torque-rbf's steady x
error is 0.5 mm in the engine and 1.0 mm in the C loop (the robust term's chatter on e_c = w − w_c, where one
float32 ulp of w is 2.4e-7 rad/s times δ/ε = 10 N m per rad/s): 1 mm absolute there. Two loops are chaotic in
float32: their runs part by rounding whatever runs them (the float32 and float64 engines' mecanum-tlnac runs end
with an x RMS of 0.09 and 0.28 m; pendulum-rnn-pi's float32 runtime against the float64 plant ends at 0.96 rad where
the engine's float32 run ends at 0.046). On those the C's whole run is checked step by step as every other, and its
tracking and input RMS against the engine's over the start the runs share (``WINDOW``: pendulum-rnn-pi's 20 s within
1e-3; mecanum-tlnac's 2 s, whose runs part within it by 13 % of y's RMS, within three times the float64 engine's
distance from the float32 one, or 2e-2).
"""

from __future__ import annotations

import numpy as np
import pytest
from c_loop import build, closed_loop

from neurotrack.results.result import Result
from neurotrack.results.runner import run_scenario
from neurotrack.workflows.export.c_build import missing_tools
from neurotrack.workflows.export.to_c import default_scenarios

DEFAULTS = default_scenarios()

U_TOL = {"mecanum-tlnac": 1e-3, "mecanum-tlnac-wheels": 12.0 / 254.0 / 12.0 + 1e-6}
METRIC_RTOL = {"mecanum-tlnac-wheels": 2e-2, "mecanum-tlnac": 2e-2}
METRIC_ATOL = {"wmr-torque-rbf": 1e-3}  # its steady x error, 0.5-1 mm, is the robust term's chatter
WINDOW = {"mecanum-tlnac": 2.0, "pendulum-rnn-pi": 20.0}  # seconds of a chaotic run whose metrics are compared
FAST = {"mecanum-tlnac-wheels", "arm-pid"}

pytestmark = pytest.mark.skipif(bool(missing_tools("gcc")), reason="no gcc on this machine")


@pytest.fixture(scope="session")
def c_builds(tmp_path_factory):
    """Each default scenario's C, built once for the session."""
    root = tmp_path_factory.mktemp("c-export")
    cache: dict = {}

    def get(name):
        if name not in cache:
            cache[name] = build(name, root)
        return cache[name]

    return get


def _window(res: Result, t_end: float) -> Result:
    keep = res.signals["t"] <= t_end + 1e-9
    return Result(scenario=res.scenario, signals={k: v[keep] for k, v in res.signals.items()}, tracked=res.tracked,
                  inputs=res.inputs, dt=res.dt, mode=res.mode, t_final=t_end, steady_fraction=res.steady_fraction,
                  input_limits=res.input_limits)


@pytest.mark.parametrize("name", [pytest.param(n, id=n, marks=() if n in FAST else pytest.mark.slow)
                                  for n in DEFAULTS])
def test_the_c_closes_the_loop_as_the_runtime_does(name, c_builds):
    out = closed_loop(name, c_builds(name))
    assert (out["rc"] == 0).all(), f"nt_step refused period {int(np.argmax(out['rc'] != 0))}"
    tol = U_TOL.get(name, 1e-5)
    if name == "mecanum-tlnac-wheels":  # whole counts: one count off at a few periods
        assert np.max(out["u"]) <= tol and np.mean(out["u"] > 1e-6) <= 0.01, (np.max(out["u"]),
                                                                             np.mean(out["u"] > 1e-6))
    else:
        assert np.max(out["u"]) <= tol, (np.max(out["u"]), int(np.argmax(out["u"])))

    window = WINDOW.get(name)
    engine = run_scenario(name, ["sim.mode=sampled", "sim.precision=float32",
                                 *([f"sim.t_final={window}"] if window else [])])
    mine = (_window(out["result"], window) if window else out["result"]).metrics()
    ref = engine.metrics()
    rtol, atol = METRIC_RTOL.get(name, 1e-3), METRIC_ATOL.get(name, 1e-4)
    spread = None  # a chaotic run: the float64 engine's distance from the float32 one is a yardstick too
    if window:
        spread = run_scenario(name, ["sim.mode=sampled", f"sim.t_final={window}"]).metrics()
    for group, qs in (("tracking", ("rms",) if window else ("rms", "rms_steady")), ("effort", ("rms",))):
        for k, m in ref[group].items():
            for q in qs:
                a, b = m[q], mine[group][k][q]
                bound = rtol * abs(a) + atol
                if spread is not None:
                    bound = max(bound, 3 * abs(spread[group][k][q] - a))
                assert abs(a - b) <= bound, (group, k, q, a, b, bound)
