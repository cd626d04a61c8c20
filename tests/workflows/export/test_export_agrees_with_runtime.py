"""The ONNX model (onnxruntime) and the deserialized StableHLO agree with the float32 runtime over 1,000 periods
against the simulated plant, for every bundled default scenario's controller.

Each period all three get the runtime's state and the same measurement, reference sample and time, and u and the
next state are compared (scaled errors: absolute below 1, relative to the signal's range over the run above it;
``export_agreement``). The bound is 1e-6, or twice float32's own error where that is larger: the float64 runtime
on the same inputs shows where float32 cannot resolve 1e-6 (high gains on small differences of large numbers:
1e-5 of u on wmr-torque-rbf, where the robust term's δ/ε = 10 N m per rad/s acts on e_c = w − w_c and one float32
ulp of w ≈ 3.4 rad/s is 2.4e-7 rad/s, and on mecanum-tlnac), and two float32 programs that round differently
agree no better than each agrees with the exact result. mecanum-tlnac-wheels truncates to whole PWM counts with
weights that grow to 8e5 (float32 resolves 0.06 of them): at a few periods its counts differ by a count or a
few, as float32's do from float64's.
"""

from __future__ import annotations

import numpy as np
import pytest
from export_agreement import FORMATS, agreement

STEPS = 1000
QUANTIZED = {"mecanum-tlnac-wheels": 12.0 / 254.0}  # volts of one PWM count
SCENARIOS = [pytest.param("pendulum-rnn-pi", id="pendulum-rnn-pi")] + [
    pytest.param(n, id=n, marks=pytest.mark.slow) for n in
    ("wmr-mlp-computed-torque", "wmr-torque-rbf", "mecanum-tlnac", "mecanum-tlnac-wheels", "wmr-dnn-indirect")]


@pytest.mark.parametrize("name", SCENARIOS)
def test_exports_agree_with_the_float32_runtime(name, tmp_path):
    err = agreement(name, [], STEPS, tmp_path)
    for fmt in FORMATS:
        state_bound = max(1e-6, 2 * float(np.max(err["float32.state"])))
        assert np.max(err[f"{fmt}.state"]) <= state_bound, (fmt, np.max(err[f"{fmt}.state"]), state_bound)
        u_bound = max(1e-6, 2 * float(np.max(err["float32.u"])))
        off = err[f"{fmt}.u"] > u_bound
        if name in QUANTIZED:  # a few periods at a count boundary, by a few counts (12 V full scale)
            assert np.mean(off) <= 0.01 and np.max(err[f"{fmt}.u"]) * 12.0 <= 5 * QUANTIZED[name], \
                (fmt, np.mean(off), np.max(err[f"{fmt}.u"]))
        else:
            assert not off.any(), (fmt, np.max(err[f"{fmt}.u"]), u_bound)
