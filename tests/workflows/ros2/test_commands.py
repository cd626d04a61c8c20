"""``neurotrack ros2`` / ``ros2-sim`` refuse bad input in one line, exit 2, before they wait for anything."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytest.importorskip("rclpy", reason="ROS 2 (the ros extra) cannot be imported", exc_type=ImportError)

from ros2_nodes import ros_env  # noqa: E402


@pytest.mark.parametrize(("args", "message"), [
    (["ros2", "wmr-mlp-computed-torque", "--trigger", "sometimes"], "--trigger: 'sometimes' is not one of timer"),
    (["ros2-sim", "wmr-mlp-computed-torque", "--set", "plant.mass=-3"], "plant.mass: must be positive"),
    (["ros2", "wmr-mlp-computed-torque", "--duration", "5", "stray"], "unexpected argument 'stray'"),
])
def test_bad_input_is_one_line_and_exit_2(args, message):
    done = subprocess.run([sys.executable, "-m", "neurotrack.cli", *args], capture_output=True, text=True,
                          env=ros_env(), timeout=120)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {message}"), done.stderr
