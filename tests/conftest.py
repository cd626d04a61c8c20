"""Session-wide fixtures: compiled runs of the first paper shared across tests (JIT is slow)."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def paper1_runs():
    """The default scenario with and without learning (60 s, dt 1 ms), run once per session."""
    from neurotrack.runner import run_scenario

    learn = run_scenario("wmr-mlp-computed-torque")
    frozen = run_scenario("wmr-mlp-computed-torque", ["controller.gains.F=0", "controller.gains.G=0",
                                                      "controller.network.init_scale=0"])
    return learn, frozen
