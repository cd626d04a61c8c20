"""``neurotrack replay-log``: writes its table (CSV, JSON) and fails in one line on a bad log."""

import csv
import json
import sys

import pytest
from typer.testing import CliRunner

from neurotrack import cli


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay")
    result = CliRunner().invoke(cli.app, ["replay-log", "--out", str(out), "--no-plots"])
    assert result.exit_code == 0, result.output
    return out, result.output


def test_writes_table(out_dir):
    out, printed = out_dir
    with open(out / "replay_table.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["wheel"] for r in rows] == ["1", "2", "3", "4"]
    for key in ("speed_rms_diff", "speed_ss_sim", "speed_ss_log", "pwm_rms_diff", "pwm_ss_sim", "pwm_ss_log",
                "pwm_replay_rms_diff"):
        assert all(float(r[key]) == float(r[key]) for r in rows)  # present and not NaN
    assert abs(float(rows[1]["speed_ss_log"]) - 10.91) < 0.05
    assert abs(float(rows[0]["pwm_ss_log"]) - 31.5) < 1.0
    data = json.loads((out / "replay.json").read_text())
    assert set(data["pose_rms"]) == {"log_forward_kinematics", "sim"}
    assert (out / "sim" / "metrics.json").is_file() and not (out / "replay_overlay.png").exists()
    assert "vs log" in printed


def test_bad_log_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["neurotrack", "replay-log", "--log", str(tmp_path / "missing.mat")])
    with pytest.raises(SystemExit) as ex:
        cli.main()
    assert ex.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: log file") and "\n" not in err
