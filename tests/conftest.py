"""Session-wide fixtures: compiled runs of the first paper shared across tests (JIT is slow)."""

from __future__ import annotations

import os
import tempfile
from collections import Counter

import jax
import pytest

from neurotrack.infra.host import configure

os.environ.setdefault("MPLBACKEND", "Agg")
# The persistent compilation cache in a directory of this session's own (shared with the subprocesses the
# tests start), not the user's cache.
os.environ.setdefault("NEUROTRACK_CACHE_DIR", tempfile.mkdtemp(prefix="neurotrack-test-cache-"))


# As the command line does: host settings before JAX starts, float64 for the eager checks of laws and plants
# (each simulated run sets its own precision; tests/test_import.py checks a library user's interpreter).
configure()
jax.config.update("jax_enable_x64", True)


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: long paper runs (still run by .ci/run; skip with -m 'not slow')")


def pytest_collection_modifyitems(config, items):
    """The modules with the most slow tests first: pytest-xdist hands out whole modules (``--dist loadfile``) in
    this order (``--no-loadscope-reorder``), so the long ones start at once and the short ones fill the cores at
    the end, instead of one core running a long module alone while the other waits."""
    slow = Counter(item.path for item in items if item.get_closest_marker("slow"))
    items.sort(key=lambda item: -slow[item.path])  # stable: each module's own order, and collection order among equals


@pytest.fixture(scope="session")
def paper1_runs():
    """The default scenario with and without learning (60 s, dt 1 ms), run once per session."""
    from neurotrack.results.runner import run_scenario

    learn = run_scenario("wmr-mlp-computed-torque")
    frozen = run_scenario("wmr-mlp-computed-torque", ["controller.gains.F=0", "controller.gains.G=0",
                                                      "controller.network.init_scale=0"])
    return learn, frozen
