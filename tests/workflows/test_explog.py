"""The experiment log loader (002, Nexus robot): the bundled file, and every way a log can be wrong."""

import numpy as np
import pytest
import scipy.io

from neurotrack.infra.errors import ConfigError
from neurotrack.scenarios import load_scenario
from neurotrack.workflows.explog import bundled_log_path, load_log, log_pose, reference_pose


def test_bundled_log_loads():
    log = load_log()
    assert bundled_log_path().is_file()
    assert log.t.shape == (400,) and log.speeds.shape == (400, 4) and log.pwm.shape == (400, 4)
    assert log.gain == 1500.0 and log.sample_time == pytest.approx(0.1)
    np.testing.assert_allclose(log.speeds[100:].mean(axis=0), [5.84, 10.91, 10.91, 5.84], atol=0.02)


def _write(tmp_path, **variables):
    p = tmp_path / "log.mat"
    scipy.io.savemat(p, variables)
    return p


def _good():
    return scipy.io.loadmat(bundled_log_path())["v2"].copy()


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_log(tmp_path / "nope.mat")


def test_not_a_mat_file(tmp_path):
    p = tmp_path / "junk.mat"
    p.write_text("time,w1\n0,0\n")
    with pytest.raises(ConfigError, match="not a readable MATLAB"):
        load_log(p)


def test_no_v2(tmp_path):
    with pytest.raises(ConfigError, match=r"no variable 'v2' \(has: data\)"):
        load_log(_write(tmp_path, data=np.zeros((3, 3))))


@pytest.mark.parametrize("v2", [np.zeros((400, 9)), np.zeros((1, 10)), np.zeros((400, 11))])
def test_wrong_shape(tmp_path, v2):
    with pytest.raises(ConfigError, match="expected Nx10"):
        load_log(_write(tmp_path, v2=v2))


@pytest.mark.parametrize("column, value, match", [
    (0, 0.25, "uniform time axis"), (6, 300.0, "PWM counts"), (6, -1.0, "PWM counts"),
    (2, 1e3, "wheel speeds"), (9, 1.0, "gain G"), (3, np.nan, "non-finite")])
def test_unexpected_columns(tmp_path, column, value, match):
    v2 = _good()
    v2[17, column] = value
    with pytest.raises(ConfigError, match=match):
        load_log(_write(tmp_path, v2=v2))


def test_error_is_one_line(tmp_path):
    with pytest.raises(ConfigError) as err:
        load_log(_write(tmp_path, v2=np.zeros((5, 4))))
    assert "\n" not in str(err.value) and "log.mat" in str(err.value)


def test_pose_from_the_log_follows_the_circle():
    """The logged wheel speeds through the forward kinematics stay within centimetres of ξ_d."""
    sc = load_scenario("mecanum-tlnac-wheels")
    log = load_log()
    err = reference_pose(sc.loop.reference, log.t) - log_pose(log, sc.loop.plant)
    rms = np.sqrt(np.mean(err**2, axis=0))
    assert np.all(rms[:2] < 0.15) and rms[2] < 0.15
    assert rms[0] > 1e-2  # … but not the 0.0177 cm of Table II


def test_table_ii_is_not_the_logs_dead_reckoning():
    """The numbers the notes give (mecanum-tlnac-wheels' table_ii): x 7.46 cm, y 4.32 cm, θ 0.059 rad RMS over the
    log, and no 1 s window below 0.15 cm (x), 0.69 cm (y), where Table II says 0.0177 and 0.0015 cm."""
    sc = load_scenario("mecanum-tlnac-wheels")
    log = load_log()
    err = reference_pose(sc.loop.reference, log.t) - log_pose(log, sc.loop.plant)
    np.testing.assert_allclose(np.sqrt(np.mean(err**2, axis=0)), [0.0746, 0.0432, 0.0594], rtol=2e-3)
    n = 10   # 1 s of 0.1 s rows
    windows = np.sqrt(np.lib.stride_tricks.sliding_window_view(err[:, :2] ** 2, n, axis=0).mean(axis=-1))
    assert windows[:, 0].min() > 0.0015 and windows[:, 1].min() > 0.0068   # Table II: 1.77e-4, 1.5e-5 m
