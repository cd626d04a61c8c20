"""A run whose inputs sit at their actuator limits says so (issue 27, part 6): one line in ``run``'s summary
and in the report, naming the inputs above ``metrics.AT_LIMIT_WARN_FRACTION`` and their shares. The shipped
firmware wheel loops of the Nexus robot sit at ±12 V most of the run; the arm's computed torque reaches its elbow's
limit (±113 N m) only in its first tenths of a second, below the share that warns; the dynamic-NN indirect law on
the 10 kg robot of the first WMR scenario asks far more than its wheels' traction limit (±2 N m) and is told so."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

WARNING = "warning: inputs at their actuator limit for more than 10 % of the run: "


def run_cli(name: str, out, *sets: str) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "neurotrack.cli", "run", name, "--no-plots", "--out", str(out),
                           *(a for s in sets for a in ("--set", s))], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return proc


@pytest.fixture(scope="module")
def wheels(tmp_path_factory):
    out = tmp_path_factory.mktemp("saturation") / "wheels"
    return run_cli("mecanum-tlnac-wheels", out), out


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    out = tmp_path_factory.mktemp("saturation") / "arm"
    return run_cli("arm-computed-torque", out), out


def test_a_run_at_its_limits_warns_in_one_line_naming_each_input_and_its_share(wheels):
    proc, out = wheels
    effort = json.loads((out / "metrics.json").read_text())["effort"]
    assert all(e["at_limit_fraction"] > 0.4 for e in effort.values())   # ±12 V most of the run
    lines = [line for line in proc.stderr.splitlines() if line.startswith("warning:")]
    assert len(lines) == 1, proc.stderr
    shares = ", ".join(f"{n} {100 * e['at_limit_fraction']:.3g} %" for n, e in effort.items())
    assert lines[0].startswith(WARNING + shares + ";"), lines[0]
    assert set(re.findall(r"\bu\d\b", lines[0])) == {"u1", "u2", "u3", "u4"}


def test_a_run_at_its_limits_only_in_its_transient_does_not_warn(arm):
    proc, out = arm
    effort = json.loads((out / "metrics.json").read_text())["effort"]
    assert effort["tau2"]["at_limit_fraction"] > 0.0 and effort["tau2"]["max_abs"] == pytest.approx(113.0)
    assert all(e["at_limit_fraction"] < 0.10 for e in effort.values())
    assert "warning" not in proc.stderr + proc.stdout


def test_a_law_asking_more_than_the_robots_traction_is_told_so(tmp_path):
    proc = run_cli("wmr-mlp-computed-torque", tmp_path / "dnn", "controller.kind=dnn-indirect")
    effort = json.loads((tmp_path / "dnn" / "metrics.json").read_text())["effort"]
    assert {n: e["max_abs"] for n, e in effort.items()} == {"tau_r": 2.0, "tau_l": 2.0}   # clipped at ±2 N m
    assert WARNING + "tau_r " in proc.stderr, proc.stderr


def test_the_report_shows_the_warning_and_marks_the_inputs(wheels, arm):
    pytest.importorskip("plotly")
    from neurotrack.workflows.report import report

    page = report(wheels[1], animation=False)
    banner = re.search(r'<p class="banner">([^<]*)</p>', page)
    assert banner and banner.group(1).startswith(WARNING), banner
    assert all(f'<tr class="flag"><td>{n}</td>' in page for n in ("u1", "u2", "u3", "u4"))  # red in the table
    calm = report(arm[1], animation=False)
    assert WARNING not in calm and '<p class="banner">' not in calm and '<tr class="flag">' not in calm
