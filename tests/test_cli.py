"""The command line as a user meets it: outputs, exit codes, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

SHORT = ["--set", "sim.t_final=2.0"]


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "neurotrack.cli", *args], capture_output=True, text=True,
                          timeout=300)


def test_list_and_show():
    out = cli("list")
    assert out.returncode == 0 and "wmr-mlp-computed-torque " in out.stdout
    shown = cli("show", "wmr-mlp-computed-torque", "--set", "plant.mass=12")
    assert shown.returncode == 0 and "mass = 12.0" in shown.stdout and "[controller.gains]" in shown.stdout


def test_run_writes_results(tmp_path):
    out = cli("run", "wmr-mlp-computed-torque", *SHORT, "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("scenario", "t_final", "dt", "diverged", "steady_window", "tracking", "effort", "wall_time_s",
                "compile_time_s"):
        assert key in metrics
    assert set(metrics["tracking"]) == {"x", "y", "theta"} and set(metrics["effort"]) == {"tau_r", "tau_l"}
    assert set(metrics["tracking"]["x"]) == {"rms", "max_abs", "iae", "final_abs", "rms_steady", "max_abs_steady",
                                             "settling_time"}
    assert set(metrics["effort"]["tau_r"]) == {"rms", "max_abs", "at_limit_fraction", "tv_per_s"}
    assert "settled" in out.stdout and "TV/s" in out.stdout and "at limit" in out.stdout   # the console tables
    assert metrics["t_final"] == 2.0 and metrics["diverged"] is False
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "t" and {"x", "y", "theta", "x_r", "e_x", "tau_r", "norm_W", "lyapunov"} <= set(header)
    assert "mass = 10.0" in (tmp_path / "scenario.toml").read_text()
    for fig in ("path", "errors", "inputs", "weights"):
        assert (tmp_path / f"{fig}.png").stat().st_size > 1000


@pytest.mark.parametrize(("args", "message"), [
    (["run", "no-such-scenario"], "unknown scenario 'no-such-scenario'"),
    (["run", "wmr-mlp-computed-torque", "--set", "plant.mass=-3"], "plant.mass: must be positive"),
    (["run", "wmr-mlp-computed-torque", "--set", "controller.gains.K9=1"], "unknown key 'controller.gains.K9'"),
    (["run", "wmr-mlp-computed-torque", "--set", "plant.pose0=[1, 2]"], "plant.pose0: expected shape 3"),
    (["run", "wmr-mlp-computed-torque", "--set", "sim.dt=-0.001"], "sim.dt: must be positive"),
    (["show", "wmr-mlp-computed-torque", "--set", "nokey"], "expected KEY=VALUE"),
])
def test_bad_input_exits_2_with_one_line(args, message):
    out = cli(*args)
    assert out.returncode == 2
    assert message in out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_malformed_scenario_file_exits_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\n")
    out = cli("run", str(bad))
    assert out.returncode == 2 and "malformed TOML" in out.stderr and "Traceback" not in out.stderr


def test_diverged_run_exits_3_and_keeps_results(tmp_path):
    # the robot's traction limit (±2 N m) lifted: at its limits the gain saturates instead of diverging
    out = cli("run", "wmr-mlp-computed-torque", *SHORT, "--set", "controller.gains.K4=1e7", "--set",
              "plant.torque_limit=none", "--out", str(tmp_path))
    assert out.returncode == 3, out.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["diverged"] is True and metrics["t_diverged"] < 2.0
    rows = (tmp_path / "timeseries.csv").read_text().splitlines()
    assert len(rows) > 1 and "nan" not in rows[-1].lower()
    assert "diverged at t" in out.stderr and "diverged at t" not in out.stdout  # the warning on stderr


def test_help_is_plain_text_without_type_tags_on_flags():
    out = cli("run", "--help")
    assert out.returncode == 0 and "--no-plots" in out.stdout and "KEY=VALUE" in out.stdout
    assert "<bool>" not in out.stdout and "\x1b[" not in out.stdout


def test_set_file_is_applied_before_set(tmp_path):
    best = tmp_path / "best.toml"
    best.write_text("[controller.gains]\nK4 = 2.5\n\n[plant]\nmass = 11.0\n")
    shown = cli("show", "wmr-mlp-computed-torque", "--set-file", str(best), "--set", "plant.mass=12")
    assert shown.returncode == 0, shown.stderr
    assert "K4 = 2.5" in shown.stdout and "mass = 12.0" in shown.stdout  # the command line's --set wins
    nope = tmp_path / "nope.toml"
    missing = cli("run", "wmr-mlp-computed-torque", "--set-file", str(nope))
    assert missing.returncode == 2 and missing.stderr.strip() == f"error: --set-file {nope}: no such file"
    (tmp_path / "bad.toml").write_text("K4 = = 2\n")
    bad = cli("show", "wmr-mlp-computed-torque", "--set-file", str(tmp_path / "bad.toml"))
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "not a TOML file" in bad.stderr
    (tmp_path / "unknown.toml").write_text("[controller.gains]\nK99 = 1.0\n")
    unknown = cli("show", "wmr-mlp-computed-torque", "--set-file", str(tmp_path / "unknown.toml"))
    assert unknown.returncode == 2 and "K99" in unknown.stderr
