"""The report reads a run's declared columns (metrics.json's "signals"), and falls back on the plant's table and
the names for a run directory written before runs declared them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from neurotrack.results.plotting import axis_label
from neurotrack.scenarios import load_scenario
from neurotrack.workflows.animate.source import RunOnDisk
from neurotrack.workflows.report.plots import error_columns, reference_columns, run_columns
from neurotrack.workflows.report.run_figures import tracked


def _run(with_signals: bool) -> RunOnDisk:
    scenario = load_scenario("mecanum-tlnac-wheels")
    columns = scenario.loop.columns()
    signals = {n: np.zeros(3) for n in columns}
    metrics = {"tracking": {n: {} for n in scenario.loop.plant.tracked_names}}
    if with_signals:
        metrics["signals"] = columns.to_json()
    return RunOnDisk("run", Path("."), signals, metrics, scenario.to_toml())


def test_the_report_reads_the_declared_units():
    run = _run(True)
    cols = run_columns(run)
    assert axis_label("pwm1", cols) == "pwm1 (count)" and axis_label("wd1", cols) == "wd1 (rad/s)"
    assert axis_label("norm_W", cols) == "norm_W" and axis_label("lyapunov", cols) == "lyapunov"
    assert error_columns(run)["x"] == "e_x" and tracked(run)[:3] == ["x", "y", "theta"]
    assert reference_columns(run) == {"x": "x_r", "y": "y_r", "theta": "theta_r"}


def test_an_old_run_directory_falls_back_on_the_names():
    run = _run(False)
    cols = run_columns(run)
    assert axis_label("e_x", cols) == "e_x (m)" and axis_label("pwm1", cols) == "pwm1"   # unknown then
    assert error_columns(run)["x"] == "e_x" and tracked(run) == tracked(_run(True))
    assert {"x", "y", "theta"} <= set(reference_columns(run))
