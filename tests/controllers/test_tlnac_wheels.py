"""Per-wheel TLNAC as on the robot (002 sec. IV, firmware): against the firmware's logged output, and
the sampled simulation of the 40 s experiment."""

import numpy as np
import pytest

from neurotrack.runner import run_scenario
from neurotrack.scenarios import load_scenario
from neurotrack.workflows.explog import load_log, replay_controller

DESIRED = np.array([5.840, 10.915, 10.915, 5.840])


@pytest.fixture(scope="module")
def log():
    return load_log()


def test_firmware_law_reproduces_logged_pwm_with_network_off(log):
    """Fed the logged speeds, the controller gives the logged PWM (to a few counts) when G = 0 …"""
    sc = load_scenario("mecanum-tlnac-wheels", ["controller.gains.Gamma_W=0.0"])
    pwm = replay_controller(sc.loop, log)
    np.testing.assert_array_equal(pwm[0], log.pwm[0])  # (233, 254, 254, 233): kp·(e + Λ·0.1e), clipped
    rms = np.sqrt(np.mean((pwm - log.pwm) ** 2, axis=0))
    assert np.all(rms < 6.0)


def test_logged_pwm_is_not_the_g1500_law(log):
    """… and not with the log's stated G = 1500: Ŵ += 0.1·1500·(…)·r pins wheels 1 and 4 at 254."""
    sc = load_scenario("mecanum-tlnac-wheels")
    pwm = replay_controller(sc.loop, log)
    rms = np.sqrt(np.mean((pwm - log.pwm) ** 2, axis=0))
    assert rms[0] > 150 and rms[3] > 150
    assert np.all(pwm[10:, [0, 3]] == 254)


@pytest.fixture(scope="module")
def runs():
    paper = run_scenario("mecanum-tlnac-wheels")
    off = run_scenario("mecanum-tlnac-wheels", ["controller.gains.Gamma_W=0.0"])
    low = run_scenario("mecanum-tlnac-wheels", ["controller.gains.Gamma_W=0.0", "controller.gains.Kv=12.0",
                                                "controller.gains.Kp=72.0"])
    return paper, off, low


def _speeds(res):
    return np.stack([res[f"w{i}"] for i in range(1, 5)], axis=1)


def test_sampled_run_records_wheels_and_pwm(runs):
    paper, _, _ = runs
    assert paper.mode == "sampled" and paper.t[-1] == pytest.approx(40.0) and np.diff(paper.t)[0] == pytest.approx(0.1)
    m = paper.metrics()["tracking"]
    assert {"x", "y", "theta", "w1", "w2", "w3", "w4"} <= set(m)
    for i in range(1, 5):
        p = paper[f"pwm{i}"]
        assert np.all((p >= 0) & (p <= 254)) and np.all(p == np.round(p))
        np.testing.assert_allclose(paper[f"u{i}"], p * 12.0 / 254.0)
        np.testing.assert_allclose(paper[f"wd{i}"], DESIRED[i - 1], atol=1e-3)


def test_reaches_the_log_steady_speeds_on_average(runs, log):
    """Mean wheel speeds settle on the desired ones within the log's rise time (≤ 0.3 s to 90 %)."""
    for res in runs:
        w = _speeds(res)
        st = res.t >= 10.0
        np.testing.assert_allclose(w[st].mean(axis=0), log.speeds[100:].mean(axis=0), atol=0.3)
        for i in range(4):
            assert res.t[np.nonzero(w[:, i] >= 0.9 * DESIRED[i])[0][0]] <= 0.3


def test_firmware_gain_limit_cycles_on_the_nominal_motor(runs):
    """kp = 25 counts per rad/s at 0.1 s is beyond Jury's bound kp·g < 2/(2 + ΛT) for the nominal motor
    (g = (12/254)/(K_b r_e) = 0.055 rad/s per count → kp < 14): 0/254 limit cycle on wheels 1 and 4;
    kp = 12 (Λ kept at 6) settles. The robot's log does settle (speed std 0.1-0.2 rad/s)."""
    _, off, low = runs
    st = off.t >= 10.0
    assert np.all(_speeds(off)[st][:, [0, 3]].std(axis=0) > 2.0)
    assert np.all(_speeds(low)[st].std(axis=0) < 0.05)
