"""Result on hand-made signals: lookup, steady window, metrics, truncation at divergence, files."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from neurotrack.metrics import effort_metrics, tracking_metrics
from neurotrack.results.result import Result
from neurotrack.signals import Columns, Signal
from neurotrack.sim import SimSettings
from neurotrack.sim.simulate import RawRun

T = np.linspace(0.0, 2.0, 21)   # 0.1 s apart


def _result(**kw) -> Result:
    signals = {"t": T, "e_x": np.full_like(T, 0.5), "e_y": np.where(T < 1.5, 2.0, -0.2),
               "u": np.sin(np.pi * T), "x": T**2}
    return Result(**{"scenario": "hand", "signals": signals, "tracked": ("x", "y"), "inputs": ("u",), "dt": 1e-3,
                     "mode": "continuous", "t_final": 2.0, "steady_fraction": 0.25, **kw})


def _fake_scenario(t_final: float = 1.0) -> SimpleNamespace:
    """What ``from_raw`` reads of a scenario: its name, the plant's signal names, the sim settings, TOML."""
    plant = SimpleNamespace(tracked_names=("x",), input_names=("u",), input_limits=lambda: {"u": (-0.5, 0.5)})
    sim = SimSettings(t_final=t_final, dt=0.01, record_dt=0.1, steady_fraction=0.5)
    columns = Columns((Signal("t", "s", "time"), Signal("x", "m", "state"), Signal("e_x", "m", "error", of="x"),
                       Signal("u", "N", "input")))   # what ``ClosedLoop.columns`` declares
    loop = SimpleNamespace(plant=plant, sim=sim, controller=SimpleNamespace(reads_truth=False),
                           columns=lambda recorded=None: columns)
    return SimpleNamespace(name="fake", loop=loop, to_toml=lambda: 'name = "fake"\n')


def _raw(records: dict, diverged, diverged_record, wall: float = 0.6) -> RawRun:
    final = {"plant": np.asarray(records["x"])[..., -1:]}
    return RawRun(records=records, final=final, diverged=np.asarray(diverged),
                  diverged_record=np.asarray(diverged_record), compile_time_s=1.5, wall_time_s=wall)


def test_signals_by_name_and_a_one_line_error_naming_the_others():
    res = _result()
    assert res["e_y"] is res.signals["e_y"] and res.t is T
    with pytest.raises(KeyError) as err:
        res["e_z"]
    assert err.value.args == ("no signal 'e_z' (have: e_x, e_y, t, u, x)",)
    assert err.value.__suppress_context__                 # no chained "During handling..." traceback


def test_the_steady_window_is_the_last_fraction_of_the_run():
    assert _result().steady_window == (1.5, 2.0)
    assert _result(steady_fraction=1.0, t_final=4.0).steady_window == (0.0, 4.0)


def test_metrics_are_the_metrics_functions_over_the_steady_window():
    res = _result()
    m = res.metrics()
    assert m["steady_window"] == [1.5, 2.0]
    assert set(m["tracking"]) == {"x", "y"} and set(m["effort"]) == {"u"}   # tracked names, not e_ signals
    assert m["tracking"]["x"] == tracking_metrics(T, res["e_x"], 1.5)
    assert m["tracking"]["y"] == tracking_metrics(T, res["e_y"], 1.5)
    assert m["effort"]["u"] == effort_metrics(T, res["u"])
    assert m["tracking"]["y"]["rms_steady"] == pytest.approx(0.2, rel=1e-12)   # only t >= 1.5 counts
    assert m["tracking"]["y"]["max_abs"] == 2.0
    assert (m["scenario"], m["t_final"], m["dt"], m["mode"]) == ("hand", 2.0, 1e-3, "continuous")
    assert m["diverged"] is False and m["t_diverged"] is None
    json.dumps(m, allow_nan=False)                        # the documented format is plain JSON


def test_from_raw_keeps_a_whole_run_and_truncates_a_diverged_one():
    t = np.linspace(0.0, 1.0, 11)
    recs = {"t": t, "e_x": 1.0 - t, "x": t, "u": -t}
    whole = Result.from_raw(_raw(recs, False, 10), _fake_scenario())
    assert not whole.diverged and whole.t_diverged is None
    np.testing.assert_array_equal(whole.t, t)
    assert (whole.tracked, whole.inputs, whole.dt, whole.t_final, whole.steady_window) == (
        ("x",), ("u",), 0.01, 1.0, (0.5, 1.0))
    assert (whole.wall_time_s, whole.compile_time_s, whole.scenario_toml) == (0.6, 1.5, 'name = "fake"\n')
    assert whole.input_limits == {"u": (-0.5, 0.5)}      # the plant's, for the share of time at a limit
    # u = -t is at the limit -0.5 from the record at t = 0.5 on; the trapezoid rule (as for the RMS) puts the
    # step halfway between that record and the one before: 0.5 + 0.1/2 of the 1 s run
    assert whole.metrics()["effort"]["u"]["at_limit_fraction"] == pytest.approx(0.55, abs=1e-12)

    cut = Result.from_raw(_raw(recs, True, 3), _fake_scenario())
    assert cut.diverged and cut.t_diverged == pytest.approx(0.4, abs=1e-12)   # the record after the last kept
    for name in recs:
        np.testing.assert_array_equal(cut[name], recs[name][:4])
    m = cut.metrics()
    assert m["diverged"] is True and m["t_diverged"] == pytest.approx(0.4, abs=1e-12)
    assert m["tracking"]["x"]["final_abs"] == pytest.approx(0.7, abs=1e-12)   # the last finite record's error
    assert m["tracking"]["x"]["settling_time"] is None
    # an error of zero throughout is settled from the first record, unless the run diverged: its records stop
    small = Result.from_raw(_raw({**recs, "e_x": np.zeros(11)}, True, 3), _fake_scenario())
    assert small.metrics()["tracking"]["x"]["settling_time"] is None
    assert Result.from_raw(_raw({**recs, "e_x": np.zeros(11)}, False, 10), _fake_scenario()).metrics()[
        "tracking"]["x"]["settling_time"] == 0.0


def test_from_raw_picks_one_run_of_a_batch():
    t = np.linspace(0.0, 1.0, 11)
    recs = {"t": np.tile(t, (3, 1)), "e_x": np.stack([t, 2 * t, 3 * t]), "x": np.stack([-t, -2 * t, -3 * t]),
            "u": np.stack([t, t, t])}
    raw = _raw(recs, [False, True, False], [11, 5, 11], wall=0.6)
    runs = [Result.from_raw(raw, _fake_scenario(), index=i) for i in range(3)]
    assert [r.diverged for r in runs] == [False, True, False]
    assert [len(r.t) for r in runs] == [11, 6, 11]
    assert runs[1].t_diverged == pytest.approx(0.6, abs=1e-12)
    for i, r in enumerate(runs):
        np.testing.assert_array_equal(r["e_x"], (i + 1) * t[: len(r.t)])
        np.testing.assert_array_equal(r.final_state["plant"], [-(i + 1.0)])
        assert r.wall_time_s == pytest.approx(0.2, rel=1e-12)   # the batch's time shared by its runs


def test_to_pandas_is_indexed_by_time_with_one_column_per_signal():
    res = _result()
    df = res.to_pandas()
    assert df.index.name == "t"
    np.testing.assert_array_equal(df.index.to_numpy(), T)
    assert sorted(df.columns) == ["e_x", "e_y", "u", "x"]
    np.testing.assert_array_equal(df["x"].to_numpy(), T**2)


def test_save_writes_metrics_timeseries_and_scenario_without_figures(tmp_path):
    res = _result(scenario_toml='name = "hand"\n')
    written = res.save(tmp_path / "out", plots=False)
    out = tmp_path / "out"
    assert written == [out / "metrics.json", out / "timeseries.csv", out / "scenario.toml"]
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "scenario.toml", "timeseries.csv"]
    assert json.loads((out / "metrics.json").read_text()) == res.metrics()
    back = pd.read_csv(out / "timeseries.csv", index_col="t")
    pd.testing.assert_frame_equal(back, res.to_pandas(), rtol=1e-15, atol=0)
    assert (out / "scenario.toml").read_text() == 'name = "hand"\n'
    # without a scenario text there is nothing to write for it
    assert [p.name for p in _result().save(tmp_path / "bare", plots=False)] == ["metrics.json", "timeseries.csv"]


def test_plot_creates_the_directory_it_is_given(tmp_path):
    out = tmp_path / "figs" / "new"   # the README's res.plot("figs/") on a fresh checkout
    made = _result().plot(out)
    assert made and all(p.parent == out and p.suffix == ".png" and p.stat().st_size > 0 for p in made)


def test_a_result_carries_its_declared_columns_into_metrics_json(tmp_path):
    t = np.linspace(0.0, 1.0, 11)
    recs = {"t": t, "x": t, "e_x": 0.1 * t, "u": -t, "extra": t}   # "extra": recorded, declared by no one
    res = Result.from_raw(_raw(recs, False, 10), _fake_scenario())
    assert list(res.columns) == ["t", "x", "e_x", "u", "extra"] and res.tracked == ("x",)
    signals = res.metrics()["signals"]
    assert signals["e_x"] == {"role": "error", "unit": "m", "of": "x"} and signals["t"] == {"role": "time", "unit": "s"}
    assert signals["extra"] == {"role": "controller", "unit": ""}       # unknown, not guessed from its name
    res.save(tmp_path, plots=False)
    assert json.loads((tmp_path / "metrics.json").read_text())["signals"] == signals
    assert Columns.from_json(signals).errors() == {"x": "e_x"}


def test_the_tracked_errors_are_the_declared_error_columns():
    """The metrics judge the column declared as x's error, whatever its name."""
    t = np.linspace(0.0, 1.0, 11)
    columns = Columns((Signal("t", "s", "time"), Signal("x_err", "m", "error", of="x"), Signal("u", "N", "input")))
    res = Result(scenario="hand", signals={"t": t, "x_err": np.full_like(t, 0.5), "u": t}, tracked=("x",),
                 inputs=("u",), dt=0.1, mode="continuous", t_final=1.0, steady_fraction=0.5, columns=columns)
    assert res.metrics()["tracking"]["x"]["rms"] == pytest.approx(0.5, rel=1e-12)
