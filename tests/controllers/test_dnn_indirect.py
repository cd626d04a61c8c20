"""wmr-dnn-indirect (000): the robot converges to the 0.1 m circle; e_id, e_c fall; W_g stays in its set."""

from __future__ import annotations

import numpy as np
import pytest

from neurotrack.errors import ConfigError
from neurotrack.metrics import position_rms_steady
from neurotrack.runner import run_scenario
from neurotrack.scenarios.loader import load_scenario


@pytest.fixture(scope="module")
def run():
    return run_scenario("wmr-dnn-indirect")


def thirds(a: np.ndarray) -> tuple[float, float]:
    n = len(a) // 3
    return float(np.sqrt(np.mean(a[:n] ** 2))), float(np.sqrt(np.mean(a[-n:] ** 2)))


def test_converges_to_the_circle(run) -> None:
    assert not run.diverged
    m = run.metrics()
    assert position_rms_steady(m) < 3e-3          # x, y within millimetres of a 0.1 m circle
    assert m["tracking"]["x"]["max_abs"] > 0.3    # from a start 0.5 m away
    radius = np.hypot(run["x"] - 0.4, run["y"])[run.t > 7.0]
    assert np.all(np.abs(radius - 0.1) < 5e-3)


def test_identification_and_tracking_errors_fall(run) -> None:
    for name in ("norm_eid", "ec_v", "ec_omega"):
        first, last = thirds(run[name])
        assert last < 0.1 * first, name


def test_network_follows_its_reference_exactly(run) -> None:
    # eq. (23): ė_t = A e_t, so e_t decays like e^{−3t} at least.
    t, et = run.t, run["norm_et"]
    assert np.all(et[t > 5.0] <= et[0] * np.exp(-3.0 * 5.0) + 1e-9)


def test_wg_never_reaches_zero_and_weights_stay_bounded(run) -> None:
    ctrl = load_scenario("wmr-dnn-indirect").loop.controller
    w_min, w_max = float(ctrl.w_min), float(ctrl.w_max)
    assert min(run["wg_1"].min(), run["wg_2"].min()) >= w_min * (1 - 1e-6)
    assert run["norm_Wg"].max() <= w_max * (1 + 1e-6)
    assert run["norm_Wf"].max() < 50.0
    assert run["proj_removed"].max() > 0.0          # the projection was needed on the way


def test_wg0_below_w_min_is_refused() -> None:
    with pytest.raises(ConfigError, match="wg0"):
        load_scenario("wmr-dnn-indirect", ["controller.network.wg0=0.001"])
