"""The figures' pipeline: drawn in a process of their own (the same PNGs, every listed file written before the
answer, a failure drawn here instead, nothing written after giving up), imported without JAX or a matplotlib
backend, and timeseries.csv as pandas writes it."""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from neurotrack.results import figure_worker
from neurotrack.results.figures import FigureData, draw_all, figure_names
from neurotrack.results.plotting import figure_data, plant_from_toml, plot_result, plt
from neurotrack.results.result import Result, write_csv
from neurotrack.scenarios import load_scenario


@pytest.fixture(scope="module")
def arm_result() -> Result:
    """A short run of the two-link arm: path-less, so errors, inputs (with limits), weights, Lyapunov, phase."""
    from neurotrack.results.runner import run_scenario

    return run_scenario("arm-mlp-lewis", ["sim.t_final=0.5"])


@pytest.fixture(autouse=True)
def _whatever_the_load(monkeypatch):
    """The figure process starts in these tests whether or not a core of the shared machine is idle."""
    monkeypatch.setenv(figure_worker.ENV, "1")


@pytest.fixture
def worker():
    """A figure process as the command line starts one; ended after the test whatever happened."""
    if figure_worker._cores() < 2:
        pytest.skip("one core: the command line starts no figure process")
    assert figure_worker.prestart(["run", "x", "--out", "d"])
    assert figure_worker.ready(timeout=120)                            # warmed up (the run would be done by now)
    yield figure_worker._worker
    figure_worker.discard()


@pytest.mark.parametrize(("argv", "wanted"), [
    (["run", "wmr-mlp-computed-torque", "--out", "d"], True), (["run", "x", "--out=d", "--set", "a=1"], True),
    (["run", "x"], False), (["run", "x", "--out", "d", "--no-plots"], False), (["run", "x", "--out", "d", "--help"],
                                                                                  False),
    (["sweep", "x", "--out", "d"], False), ([], False)])
def test_only_a_run_that_saves_figures_starts_the_figure_process(argv, wanted):
    assert figure_worker.wants_figures(argv) is wanted


def test_the_figure_process_is_off_with_its_switch_and_without_an_idle_core(monkeypatch):
    monkeypatch.setenv(figure_worker.ENV, "0")
    monkeypatch.setattr(figure_worker, "idle_core", lambda: True)
    assert not figure_worker.prestart(["run", "x", "--out", "d"])
    monkeypatch.delenv(figure_worker.ENV)
    monkeypatch.setattr(figure_worker, "idle_core", lambda: False)    # a loaded machine: drawn in the command
    assert not figure_worker.prestart(["run", "x", "--out", "d"])
    assert figure_worker._worker is None


@pytest.mark.parametrize(("looks", "idle"), [([1], True), ([2, 1], True), ([2, 2, 1], True), ([2, 2, 2], False),
                                             ([3, 2, 2, 1], False)])
def test_a_core_is_idle_when_any_look_finds_one(monkeypatch, looks, idle):
    seen = iter(looks)
    monkeypatch.setattr(figure_worker, "_cores", lambda: 2)
    monkeypatch.setattr(figure_worker, "_running", lambda: next(seen))   # this process among them
    assert figure_worker.idle_core(gap_s=0.0) is idle


def test_the_figure_process_draws_the_same_pngs_and_lists_each_once_written(arm_result, worker, tmp_path):
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir()
    there.mkdir()
    data = figure_data(arm_result, plant_from_toml(arm_result.scenario_toml))
    names = figure_names(data)
    assert names == ["errors", "inputs", "weights", "lyapunov", "phase"]
    drawn_here = draw_all(data, here)
    drawn_there = figure_worker.render(data, there)
    assert drawn_there is not None and worker.poll() is not None       # drawn there, and the process has ended
    assert [p.name for p in drawn_there] == [p.name for p in drawn_here] == [f"{n}.png" for n in names]
    for a, b in zip(drawn_here, drawn_there, strict=True):
        assert a.read_bytes() == b.read_bytes()                         # the same image, pixel for pixel
    assert figure_worker.render(data, there) is None                    # it draws once


def test_a_failed_figure_process_is_drawn_here(arm_result, worker, tmp_path, monkeypatch):
    data = figure_data(arm_result, plant_from_toml(arm_result.scenario_toml))
    bad = FigureData(data.scenario, {**data.signals, "e_q1": "not an array"}, data.errors, data.inputs)
    assert figure_worker.render(bad, tmp_path) is None                  # its error: nothing to rely on
    assert worker.poll() is not None
    # through plot_result: the process fails (it cannot write), the figures are drawn here and all listed
    assert figure_worker.prestart(["run", "x", "--out", "d"]) and figure_worker.ready(timeout=120)
    gone = tmp_path / "gone"
    made = []
    real_submit = figure_worker.submit

    def submit_elsewhere(d, out):
        made.append(real_submit(d, gone / "never"))                    # a directory that does not exist there
        return made[-1]

    monkeypatch.setattr(figure_worker, "submit", submit_elsewhere)
    paths = plot_result(arm_result, tmp_path / "run")
    assert made == [True] and not gone.exists()
    assert [p.name for p in paths] == [f"{n}.png" for n in figure_names(data)] and all(p.is_file() for p in paths)


def test_nothing_is_written_after_giving_up(arm_result, worker, tmp_path):
    data = figure_data(arm_result, plant_from_toml(arm_result.scenario_toml))
    assert figure_worker.submit(data, tmp_path)
    figure_worker.discard()                                             # Ctrl-C while it draws
    assert worker.poll() is not None
    before = sorted(p.name for p in tmp_path.iterdir())
    time.sleep(1.5)                                                     # its fork ended too: nothing more comes
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_the_fork_ends_with_a_figure_process_killed_mid_drawing(arm_result, worker, tmp_path):
    data = figure_data(arm_result, plant_from_toml(arm_result.scenario_toml))
    assert figure_worker.submit(data, tmp_path)
    deadline = time.monotonic() + 60
    while not any(tmp_path.glob("*.png")) and time.monotonic() < deadline:   # both drawing: a figure is out
        time.sleep(0.002)
    worker.kill()                                                       # no handler runs: SIGKILL
    worker.wait()
    before = sorted(p.name for p in tmp_path.iterdir())
    time.sleep(1.5)
    assert before and sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_figure_process_not_yet_ready_is_left_and_the_figures_drawn_here(arm_result, tmp_path):
    if figure_worker._cores() < 2:
        pytest.skip("one core: the command line starts no figure process")
    assert figure_worker.prestart(["run", "x", "--out", "d"])
    proc = figure_worker._worker
    paths = plot_result(arm_result, tmp_path)                          # at once: it is still importing matplotlib
    assert proc.poll() is not None and figure_worker._worker is None
    assert [p.name for p in paths] == ["errors.png", "inputs.png", "weights.png", "lyapunov.png", "phase.png"]


def test_an_unused_figure_process_ends_with_its_input(worker):
    worker.stdin.close()                                                # the parent ended without a job
    assert worker.wait(timeout=60) == 0


def test_the_pipeline_imports_no_jax_and_no_backend_is_set_at_import():
    code = ("import sys, matplotlib\n"
            "import neurotrack.results.figure_worker, neurotrack.results.figures\n"
            "assert 'jax' not in sys.modules and 'matplotlib.pyplot' not in sys.modules, 'imported early'\n"
            "import neurotrack.cli, neurotrack.results.plotting, neurotrack.results.result\n"
            "assert matplotlib.rcParams._get_backend_or_none() is None, matplotlib.rcParams['backend']\n")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr


def test_a_run_with_out_writes_every_figure_it_has(tmp_path):
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "neurotrack.cli", "run", "wmr-mlp-computed-torque", "--set",
                           "sim.t_final=1", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"wrote {out}/" in done.stdout
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["errors.png", "inputs.png", "lyapunov.png", "path.png", "weights.png"]
    for p in out.glob("*.png"):
        image = plt.imread(p)
        assert image.ndim == 3 and image.shape[0] > 300 and image.std() > 0   # a whole, drawn image


def test_timeseries_csv_is_what_pandas_writes(tmp_path):
    t = np.linspace(0.0, 1.0, 7)
    odd = np.array([0.0, -0.0, 1e-5, 1e22, np.nan, np.inf, 1 / 3])
    for signals in ({"t": t, "a": np.sin(t), "b": odd}, {"t": t, "a": t.astype(np.float32)}, {"a": odd, "t": t}):
        write_csv(signals, tmp_path / "mine.csv")
        pd.DataFrame(signals).set_index("t").to_csv(tmp_path / "pandas.csv")
        assert (tmp_path / "mine.csv").read_bytes() == (tmp_path / "pandas.csv").read_bytes()


def test_a_run_result_saves_what_pandas_writes(tmp_path):
    res = Result("hand", {"t": np.linspace(0, 1, 5), "e_x": np.linspace(-1, 1, 5) / 3, "u": np.ones(5)},
                 ("x",), ("u",), 1e-3, "continuous", 1.0, 0.5,
                 scenario_toml=load_scenario("wmr-mlp-computed-torque", ["sim.t_final=1"]).to_toml())
    written = res.save(tmp_path, plots=False)
    assert [p.name for p in written] == ["metrics.json", "timeseries.csv", "scenario.toml"]
    assert (tmp_path / "timeseries.csv").read_text() == res.to_pandas().to_csv()


def test_ctrl_c_while_the_figures_are_drawn_leaves_nothing(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "neurotrack.cli", "run", "wmr-mlp-computed-torque", "--set",
                             "sim.t_final=2", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    for line in proc.stdout:
        if "steady window" in line:  # the metrics are printed: the files and figures are being written
            break
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    if proc.returncode == 0:  # it finished first: then it is complete
        assert sorted(p.name for p in out.glob("*.png")) == ["errors.png", "inputs.png", "lyapunov.png", "path.png",
                                                              "weights.png"]
        return
    assert proc.returncode == 130, (proc.returncode, err)
    assert err.strip() == "interrupted"
    time.sleep(2.0)                       # the figure process and its fork are gone: nothing comes afterwards
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == []


def test_the_heavier_share_is_as_light_as_any_sharing_makes_it():
    rng = np.random.default_rng(0)
    for n in range(1, 7):
        names = [f"f{i}" for i in range(n)]
        for _ in range(20):
            load = dict(zip(names, (int(w) for w in rng.integers(1, 30, n)), strict=True))
            a, b = figure_worker.split(names, list(load.values()))
            total = sum(load.values())
            best = min(max(sum(load[x] for x in share), total - sum(load[x] for x in share))
                       for k in range(n + 1) for share in itertools.combinations(names, k))
            assert max(sum(load[x] for x in a), sum(load[x] for x in b)) == best
            assert sorted(a + b) == names and a == sorted(a) and b == sorted(b)
