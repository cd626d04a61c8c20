"""``--record FILE.mcap``: both nodes record a standard ROS 2 MCAP of their topics, whole even after Ctrl-C, and
``replay-log --log FILE.mcap`` compares a simulation with a recorded Mecanum run."""

from __future__ import annotations

import csv
import json
import sys
import time
import tomllib

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("rclpy", reason="ROS 2 (the ros extra) cannot be imported", exc_type=ImportError)
pytest.importorskip("mcap_ros2", reason="the mcap packages (the ros extra) cannot be imported", exc_type=ImportError)

from nav_msgs.msg import Odometry  # noqa: E402
from ros2_nodes import ros_env, start, wait_all  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

import neurotrack  # noqa: E402
from neurotrack import cli  # noqa: E402
from neurotrack.scenarios import load_scenario  # noqa: E402
from neurotrack.workflows.ros2 import topics  # noqa: E402
from neurotrack.workflows.ros2.recording import (  # noqa: E402
    Recorder,
    read_recording,
    scenario_metadata,
    schema_text,
    stamp_ns,
)

NAME, SECONDS, PERIOD = "mecanum-tlnac-wheels", 3.0, 0.1  # the fastest Mecanum loop: 10 Hz
PERIODS = round(SECONDS / PERIOD)
TIMEOUT_S = 240
MEASURED = (topics.ODOM, topics.JOINT_STATES)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A lock-step run of both nodes, each recording; the robot's --out for the values it reports."""
    where = tmp_path_factory.mktemp("recorded")
    env = ros_env()
    sim = start(["ros2-sim", NAME, "--duration", str(SECONDS), "--out", str(where / "run"), "--no-plots",
                 "--record", str(where / "sim.mcap")], env, where, "sim")
    ctl = start(["ros2", NAME, "--trigger", "measurement", "--duration", str(SECONDS),
                 "--record", str(where / "ctl.mcap")], env, where, "ctl")
    assert wait_all([sim, ctl], TIMEOUT_S) == [0, 0], f"sim {sim.log()}\ncontroller {ctl.log()}"
    return where, sim, ctl


def _by_stamp(messages):
    """{stamp ns: message}: a measurement sent again (same stamp) is one sample."""
    return {stamp_ns(m.header.stamp): m for _, _, m in messages}


def test_both_nodes_record_their_topics_with_the_values_the_robot_reports(recorded):
    where, sim, ctl = recorded
    df = pd.read_csv(where / "run" / "timeseries.csv")
    assert not list(where.glob("*.partial"))
    rs, rc = (read_recording(where / f, log_time_order=False) for f in ("sim.mcap", "ctl.mcap"))
    # one cdr channel per topic each node publishes or subscribes to, ROS 2 schemas
    assert set(rs.schemas) == {topics.CLOCK, *MEASURED, topics.INPUT}
    assert set(rc.schemas) == {*MEASURED, topics.INPUT}
    assert set(rs.encodings.values()) == set(rc.encodings.values()) == {"cdr"}
    assert rs.schemas[topics.ODOM] == "nav_msgs/msg/Odometry" and rc.schemas[topics.INPUT] == \
        "std_msgs/msg/Float64MultiArray"
    for rec, node in ((rs, "neurotrack_sim"), (rc, "neurotrack_controller")):
        md = rec.metadata
        assert md["scenario"] == NAME and md["node"] == node and md["neurotrack_version"] == neurotrack.__version__
        assert tomllib.loads(md["scenario_toml"])["plant"]["kind"] == "mecanum"
        for topic, msgs in rec.messages.items():  # as written: log and publish times never go back
            for k in (0, 1):
                times = np.array([m[k] for m in msgs])
                assert np.all(np.diff(times) >= 0), (topic, k)
    assert tomllib.loads(rs.metadata["scenario_toml"])["sim"]["t_final"] == SECONDS  # --duration sets it
    assert rc.metadata["trigger"] == "measurement" and float(rc.metadata["duration"]) == SECONDS
    # every period once: stamps k·T, one input each (the controller steps once per stamp)
    stamps = np.arange(PERIODS + 1) * round(PERIOD * 1e9)
    for rec in (rs, rc):
        for topic in MEASURED:  # a measurement sent again (unanswered for 1 s) is recorded again, same stamp
            assert np.array_equal(sorted(_by_stamp(rec.messages[topic])), stamps), topic
        assert [lt for lt, _, _ in rec.messages[topics.INPUT]] == list(stamps)
    assert f"{PERIODS + 1} steps" in ctl.stdout
    for rec, node, name in ((rs, sim, "sim.mcap"), (rc, ctl, "ctl.mcap")):
        assert f"wrote {where / name} ({sum(len(v) for v in rec.messages.values())} messages)" in node.stdout
    # the values are the robot's: wheel speeds and pose at each stamp, the input held over each period
    assert len(df) == PERIODS + 1
    joints, odom = _by_stamp(rs.messages[topics.JOINT_STATES]), _by_stamp(rs.messages[topics.ODOM])
    speeds = np.array([joints[s].velocity for s in stamps])
    np.testing.assert_allclose(speeds, df[["w1", "w2", "w3", "w4"]], rtol=0, atol=1e-12)
    np.testing.assert_allclose([odom[s].pose.pose.position.x for s in stamps], df["x"], rtol=0, atol=1e-12)
    inputs = np.array([m.data for _, _, m in rs.messages[topics.INPUT]])
    np.testing.assert_allclose(inputs, df[["u1", "u2", "u3", "u4"]], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(inputs, [m.data for _, _, m in rc.messages[topics.INPUT]])
    assert np.any(np.abs(np.diff(speeds, axis=0)) > 0.1)  # a run that moves, not a constant


def _replay(args):
    result = CliRunner().invoke(cli.app, ["replay-log", NAME, "--no-plots", *args])
    assert result.exit_code == 0, result.output
    return result.output


def _rows(out):
    with open(out / "replay_table.csv") as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_replay_log_compares_a_simulation_with_a_recording(recorded, tmp_path):
    where = recorded[0]
    same, other = tmp_path / "same", tmp_path / "perturbed"
    printed = _replay(["--log", str(where / "ctl.mcap"), "--out", str(same)])
    _replay(["--log", str(where / "ctl.mcap"), "--out", str(other), "--set", "plant.m1=4.0"])
    assert "a recording of mecanum-tlnac-wheels" in printed
    data = json.loads((same / "replay.json").read_text())
    assert data["log_scenario"] == NAME and data["log_gain_G"] == 1500.0
    assert json.loads((same / "sim" / "metrics.json").read_text())["t_final"] == SECONDS  # covers the recording
    a, b = _rows(same), _rows(other)
    # the same scenario in lock-step is the recorded run; the controller replayed on it gives its inputs
    assert np.all(a["speed_rms_diff"] < 1e-9) and np.all(a["pwm_rms_diff"] < 1e-6)
    assert np.all(a["pwm_replay_rms_diff"] < 1e-6)
    assert np.all(a["speed_ss_log"] > 1.0)  # the log's wheels turn
    assert np.all(b["speed_rms_diff"] > 1e3 * np.maximum(a["speed_rms_diff"], 1e-9))


def _fake_recording(path, scenario, joints=True, names=("wheel1", "wheel2", "wheel3", "wheel4")):
    """Three periods of a JointState (optional) and an input, written by the recorder itself."""
    with Recorder(path, scenario_metadata(load_scenario(scenario), "test")) as rec:
        js, inp = rec.channel(topics.JOINT_STATES, JointState), rec.channel(topics.INPUT, Float64MultiArray)
        for k in range(3):
            stamp = k * 100_000_000
            if joints:
                msg = JointState(name=list(names), velocity=[1.0] * len(names))
                msg.header.stamp.nanosec = stamp
                js.write(msg, stamp)
            inp.write(Float64MultiArray(data=[1.0] * 4), stamp)
    return path


@pytest.mark.parametrize(("kind", "message"), [
    ("wmr", "records 'wmr-mlp-computed-torque', plant.kind 'diffdrive'; replay-log compares a Mecanum robot"),
    ("no-joints", "no wheel speeds (no sensor_msgs/msg/JointState messages)"),
    ("other-joints", "no wheel speeds (/neurotrack/joint_states has no velocities of wheel1"),
    ("junk", "not a readable MCAP file"),
])
def test_a_recording_replay_log_cannot_use_is_one_line(tmp_path, monkeypatch, capsys, kind, message):
    path = tmp_path / "rec.mcap"
    if kind == "junk":
        path.write_bytes(b"not an mcap file")
    else:
        _fake_recording(path, "wmr-mlp-computed-torque" if kind == "wmr" else NAME, joints=kind != "no-joints",
                        names=("wheel_left", "wheel_right") if kind != "other-joints" else ("wheel1", "caster"))
    monkeypatch.setattr(sys, "argv", ["neurotrack", "replay-log", "--log", str(path)])
    with pytest.raises(SystemExit) as ex:
        cli.main()
    err = capsys.readouterr().err.strip()
    assert ex.value.code == 2 and "\n" not in err, err
    assert err.startswith("error: log file") and message in err, err


def test_the_recorder_is_finished_whatever_ends_its_block(tmp_path):
    path = tmp_path / "cut.mcap"
    with pytest.raises(KeyboardInterrupt), Recorder(path, {"scenario": "x"}) as rec:
        odom = rec.channel("/odom", Odometry)
        for k in range(5):
            odom.write(Odometry(), k, k + 1)
        assert rec.partial.is_file() and not path.exists()
        raise KeyboardInterrupt
    assert path.is_file() and not rec.partial.exists()
    back = read_recording(path)
    assert [(lt, pt) for lt, pt, _ in back.messages["/odom"]] == [(k, k + 1) for k in range(5)]
    assert back.metadata["scenario"] == "x"


def test_the_schema_lists_each_dependency_once_after_a_separator_line():
    text = schema_text("nav_msgs", "Odometry")
    for dep in ("std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Pose", "geometry_msgs/Vector3"):
        assert text.count(f"\n{'=' * 80}\nMSG: {dep}\n") == 1, dep
    assert text.startswith("# This represents an estimate of a position and velocity")


def test_ctrl_c_leaves_both_recordings_whole(tmp_path):
    env = ros_env()
    files = {n: tmp_path / f"{n}.mcap" for n in ("sim", "ctl")}
    sim = start(["ros2-sim", NAME, "--real-time", "--record", str(files["sim"])], env, tmp_path, "sim")
    ctl = start(["ros2", NAME, "--trigger", "measurement", "--record", str(files["ctl"])], env, tmp_path, "ctl")
    for node, ready in ((sim, "waiting for a controller"), (ctl, "a step per measurement stamp")):
        assert node.wait_for_output(ready, TIMEOUT_S), node.log()
    time.sleep(5.0)  # a few periods of the robot in real time (10 Hz)
    for node in (sim, ctl):
        node.interrupt()
    assert wait_all([sim, ctl], 60, ok=(130,)) == [130, 130], f"{sim.log()}\n{ctl.log()}"
    assert sim.stderr.strip() == "interrupted" and ctl.stderr.strip() == "interrupted"
    assert not list(tmp_path.glob("*.partial"))
    for path in files.values():
        rec = read_recording(path)
        assert rec.metadata["scenario"] == NAME
        n = len(rec.messages[topics.INPUT])
        assert n > 0 and len(_by_stamp(rec.messages[topics.JOINT_STATES])) >= n, path


@pytest.mark.parametrize(("args", "message"), [
    (["ros2-sim", NAME, "--record", "{tmp}/missing/run.mcap"], "--record {tmp}/missing/run.mcap: the directory"),
    (["ros2", NAME, "--record", "{tmp}/run.bag"], "name it *.mcap"),
    (["ros2", NAME, "--record", "{tmp}"], "name it *.mcap"),
    (["ros2-sim", NAME, "--record", "{tmp}/dir.mcap"], "is a directory"),
])
def test_a_bad_record_path_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys, args, message):
    (tmp_path / "dir.mcap").mkdir()
    argv = [a.replace("{tmp}", str(tmp_path)) for a in args]
    monkeypatch.setattr(sys, "argv", ["neurotrack", *argv])
    with pytest.raises(SystemExit) as ex:
        cli.main()
    err = capsys.readouterr().err.strip()
    assert ex.value.code == 2 and "\n" not in err, err
    assert err.startswith("error: --record") and message.replace("{tmp}", str(tmp_path)) in err, err
