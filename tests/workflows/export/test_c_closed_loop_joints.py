"""The exported C (gcc -std=c99 -O2 -Wall -Wextra -Werror, loaded through ctypes) closes the sampled loop of the arm's
and the pendulum's default scenarios against the simulated plant for a whole run: it never refuses a step, its u
agrees with the float32 ``ControllerRuntime`` handed the same state and measurement at every period, and the run's
metrics agree with ``neurotrack run --set sim.mode=sampled``. The check and its bounds: ``c_loop.check_closed_loop``;
the other half (test_c_closed_loop_wheels.py, the wheeled robots') is a file of its own so that pytest-xdist's
workers (``--dist loadfile``) share them.
"""

from __future__ import annotations

import pytest
from c_loop import FAST, build, check_closed_loop, joint_space

from neurotrack.workflows.export.c_build import missing_tools
from neurotrack.workflows.export.to_c import default_scenarios

NAMES = [n for n in default_scenarios() if joint_space(n)]

pytestmark = pytest.mark.skipif(bool(missing_tools("gcc")), reason="no gcc on this machine")


@pytest.mark.parametrize("name", [pytest.param(n, id=n, marks=() if n in FAST else pytest.mark.slow)
                                  for n in NAMES])
def test_the_c_closes_the_loop_as_the_runtime_does(name, tmp_path):
    check_closed_loop(name, build(name, tmp_path))
