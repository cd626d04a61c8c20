"""A run's records are sized before anything is compiled: too large is one line, a large batch runs in parts."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from neurotrack.infra.errors import ConfigError
from neurotrack.results.runner import run_batch, run_scenario
from neurotrack.scenarios import load_scenario
from neurotrack.sim.budget import draw_bytes, record_bytes, runs_that_fit

NAME = "wmr-mlp-computed-torque"


def test_the_size_is_counted_from_the_signals():
    loop = load_scenario(NAME, ["sim.t_final=2"]).loop
    assert record_bytes(loop) == 201 * len(loop.signal_names()) * 8


@pytest.mark.parametrize("t_final, message", [
    ("1e6", r"sim\.t_final: the records of one run would take 22\.4 GB \(100000001 instants × 28 signals\)"),
    ("1e9", r"sim\.t_final: 1e\+09 s is 1e\+12 steps of 0\.001 s, more than one run can count"),
])
def test_a_run_too_large_is_refused_before_compiling(t_final, message):
    with pytest.raises(ConfigError, match=message):
        run_scenario(NAME, [f"sim.t_final={t_final}"])


def test_the_limit_is_configurable(monkeypatch):
    monkeypatch.setenv("NEUROTRACK_MAX_RECORD_MB", "0.01")
    with pytest.raises(ConfigError, match="more than the limit of 10.5 kB"):
        run_scenario(NAME, ["sim.t_final=2"])
    monkeypatch.setenv("NEUROTRACK_MAX_RECORD_MB", "lots")
    with pytest.raises(ConfigError, match="NEUROTRACK_MAX_RECORD_MB: expected a number"):
        run_scenario(NAME, ["sim.t_final=2"])


def test_a_batch_over_the_limit_runs_in_parts_with_the_same_results(monkeypatch):
    scenarios = [load_scenario(NAME, ["sim.t_final=0.5", f"plant.mass={m}"]) for m in (8.0, 9.0, 10.0, 11.0, 12.0)]
    whole = run_batch(scenarios)
    per_run = record_bytes(scenarios[0].loop)
    monkeypatch.setenv("NEUROTRACK_MAX_RECORD_MB", str(2.5 * per_run / 2**20))  # two runs at a time
    assert runs_that_fit(scenarios[0].loop, 5) == 2
    parts = run_batch(scenarios)
    assert len(parts) == 5
    for a, b in zip(whole, parts, strict=True):
        np.testing.assert_allclose(a["x"], b["x"], rtol=0, atol=1e-12)
    assert len({float(r["x"][-1]) for r in parts}) == 5  # five different robots, none duplicated by the padding


def test_the_command_line_refuses_it_in_one_line():
    done = subprocess.run([sys.executable, "-m", "neurotrack.cli", "run", NAME, "--set", "sim.t_final=1e9"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "sim.t_final" in done.stderr


def test_a_sampled_run_counts_its_random_numbers_drawn_ahead():
    """Every period's measurement noise and jitter draw is made before the loop: (records + 1) × periods a record ×
    (measured values + 1) numbers, 0 for a continuous run; over the limit, one line names them."""
    sampled = load_scenario("arm-pid", ["sim.mode=sampled", "sim.sample_time=0.01", "sim.record_dt=0.02",
                                        "sim.t_final=2"]).loop
    assert draw_bytes(sampled) == 101 * 2 * (4 + 1) * 8  # q and q̇ of two joints measured
    assert draw_bytes(load_scenario("arm-pid", ["sim.t_final=2"]).loop) == 0
    assert runs_that_fit(sampled, 10) == 10


def test_a_sampled_run_whose_draws_do_not_fit_is_refused(monkeypatch):
    loop = load_scenario("arm-pid", ["sim.mode=sampled", "sim.sample_time=0.01", "sim.t_final=2"]).loop
    monkeypatch.setenv("NEUROTRACK_MAX_RECORD_MB", str((record_bytes(loop) + draw_bytes(loop) / 2) / 2**20))
    with pytest.raises(ConfigError, match="of random numbers drawn ahead, more than the limit"):
        runs_that_fit(loop)
