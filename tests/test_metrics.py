"""Metrics on hand-made signals whose answers are known in closed form."""

from __future__ import annotations

import numpy as np
import pytest

from neurotrack.metrics import (
    LYAPUNOV_KEYS,
    TRACKING_KEYS,
    effort_metrics,
    lyapunov_metrics,
    position_rms_steady,
    tracking_metrics,
)


def test_a_constant_error():
    t = np.linspace(0.0, 5.0, 51)
    m = tracking_metrics(t, np.full_like(t, -0.3), t_steady=2.0)
    assert tuple(m) == TRACKING_KEYS                     # the documented metrics.json keys, in order
    for key in ("rms", "max_abs", "final_abs", "rms_steady", "max_abs_steady"):
        assert m[key] == pytest.approx(0.3, rel=1e-12), key
    assert m["iae"] == pytest.approx(0.3 * 5.0, rel=1e-12)


def test_a_sine_over_whole_periods():
    t = np.linspace(0.0, 4.0, 4001)                      # two periods of 2 s
    e = 1.5 * np.sin(np.pi * t)
    m = tracking_metrics(t, e, t_steady=2.0)
    # the trapezoid rule is exact for sin² sampled uniformly over whole periods
    assert m["rms"] == pytest.approx(1.5 / np.sqrt(2), rel=1e-12)
    assert m["rms_steady"] == pytest.approx(1.5 / np.sqrt(2), rel=1e-12)
    assert m["max_abs"] == pytest.approx(1.5, rel=1e-6)
    assert m["iae"] == pytest.approx(4 * 2 * 1.5 / np.pi, rel=1e-5)   # 2A/π per half period, O(h²) off
    assert m["final_abs"] == pytest.approx(0.0, abs=1e-12)


def test_the_steady_window_is_t_at_or_after_t_steady():
    t = np.linspace(0.0, 10.0, 101)                      # 0.1 s apart, t = 5.0 exactly on the grid
    e = np.where(t < 5.0, -1.0, 0.1)
    m = tracking_metrics(t, e, t_steady=5.0)
    assert m["rms_steady"] == pytest.approx(0.1, rel=1e-12)
    assert m["max_abs_steady"] == pytest.approx(0.1, rel=1e-12)
    assert m["max_abs"] == 1.0
    # whole run: 49 intervals of e² = 1, one ramp from 1 to 0.01, 50 intervals of 0.01, over 10 s
    assert m["rms"] == pytest.approx(np.sqrt((4.9 + 0.1 * 1.01 / 2 + 0.05) / 10.0), rel=1e-12)
    assert m["iae"] == pytest.approx(4.9 + 0.1 * 1.1 / 2 + 5.0 * 0.1, rel=1e-12)


def test_a_steady_window_past_the_last_sample_is_nan():
    t = np.linspace(0.0, 1.0, 11)
    m = tracking_metrics(t, np.ones_like(t), t_steady=1.5)
    assert np.isnan(m["rms_steady"]) and np.isnan(m["max_abs_steady"])
    assert m["rms"] == pytest.approx(1.0, rel=1e-12)


def test_non_uniform_samples_are_weighted_by_time():
    t = np.array([0.0, 9.0, 10.0])
    e = np.array([1.0, 1.0, -3.0])
    m = tracking_metrics(t, e, t_steady=9.5)
    # ∫e² = 9·1 + 1·(1 + 9)/2 = 14 over 10 s (a mean over samples would give sqrt(11/3))
    assert m["rms"] == pytest.approx(np.sqrt(1.4), rel=1e-12)
    assert m["iae"] == pytest.approx(9.0 + (1.0 + 3.0) / 2, rel=1e-12)   # |e| interpolated linearly
    assert m["max_abs_steady"] == 3.0 and m["rms_steady"] == pytest.approx(3.0, rel=1e-12)   # one sample
    assert m["final_abs"] == 3.0


def test_short_inputs():
    one = tracking_metrics(np.array([2.0]), np.array([-3.0]), t_steady=0.0)
    assert one == {"rms": 3.0, "max_abs": 3.0, "iae": 0.0, "final_abs": 3.0, "rms_steady": 3.0,
                   "max_abs_steady": 3.0}
    same_instant = tracking_metrics(np.array([1.0, 1.0]), np.array([3.0, 4.0]), t_steady=0.0)
    assert same_instant["rms"] == pytest.approx(np.sqrt(12.5), rel=1e-12)   # no time span: the sample RMS
    assert same_instant["iae"] == 0.0


def test_a_non_finite_sample_is_not_hidden():
    t = np.linspace(0.0, 1.0, 11)
    e = np.zeros_like(t)
    e[4] = np.nan
    m = tracking_metrics(t, e, t_steady=0.5)
    assert np.isnan(m["rms"]) and np.isnan(m["max_abs"]) and np.isnan(m["iae"])
    assert m["rms_steady"] == 0.0 and m["max_abs_steady"] == 0.0     # the NaN is before the steady window


def test_effort_of_a_square_wave_and_of_a_negative_peak():
    t = np.linspace(0.0, 2.0, 201)
    square = effort_metrics(t, np.where(np.arange(len(t)) % 2 == 0, 2.0, -2.0))
    assert square == {"rms": pytest.approx(2.0, rel=1e-12), "max_abs": 2.0}
    peak = effort_metrics(np.array([0.0, 1.0, 2.0]), np.array([0.0, -5.0, 3.0]))
    assert peak["max_abs"] == 5.0
    assert peak["rms"] == pytest.approx(np.sqrt((25.0 / 2 + 34.0 / 2) / 2.0), rel=1e-12)


def test_position_rms_steady_combines_x_and_y_steady_rms():
    metrics = {"tracking": {"x": {"rms_steady": 3.0, "rms": 100.0}, "y": {"rms_steady": -4.0, "rms": 100.0},
                            "theta": {"rms_steady": 50.0, "rms": 50.0}}}
    assert position_rms_steady(metrics) == pytest.approx(5.0, rel=1e-15)
    with pytest.raises(KeyError):
        position_rms_steady({"tracking": {"x": {"rms_steady": 1.0}}})


def test_a_non_increasing_lyapunov_candidate_never_rises():
    m = lyapunov_metrics(np.array([3.0, 2.0, 2.0, 0.5, 0.0]))
    assert tuple(m) == LYAPUNOV_KEYS
    assert m == {"initial": 3.0, "final": 0.0, "max": 3.0, "rise": 0.0, "max_rise": 0.0, "rise_fraction": 0.0}


def test_every_rise_is_summed_and_the_largest_climb_is_above_the_lowest_value_before_it():
    m = lyapunov_metrics(np.array([1.0, 0.5, 0.8, 0.2, 0.6, 0.4]))
    assert m["rise"] == pytest.approx(0.3 + 0.4, rel=1e-12)
    assert m["max_rise"] == pytest.approx(0.4, rel=1e-12)          # 0.2 -> 0.6, not 0.5 -> 0.8
    assert m["rise_fraction"] == pytest.approx(0.4, rel=1e-12)     # of max V = 1
    growing = lyapunov_metrics(np.array([0.0, 1.0, 4.0]))
    assert growing["max_rise"] == 4.0 and growing["rise_fraction"] == 1.0


def test_lyapunov_edge_cases():
    assert lyapunov_metrics(np.zeros(4))["rise_fraction"] == 0.0
    assert all(np.isnan(v) for v in lyapunov_metrics(np.array([])).values())
    assert np.isnan(lyapunov_metrics(np.array([1.0, np.nan, 0.5]))["max"])   # a NaN is not hidden


def test_tail_count_is_the_worst_share_rounded_up_and_never_empty():
    from neurotrack.metrics import tail_count

    assert [tail_count(n, 0.95) for n in (1, 19, 20, 21, 40, 41)] == [1, 1, 1, 2, 2, 3]
    assert tail_count(16, 0.90) == 2 and tail_count(10, 0.5) == 5 and tail_count(3, 0.99) == 1
