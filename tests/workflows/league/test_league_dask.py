"""A league on a real Dask cluster (a scheduler and two workers as processes on 127.0.0.1): its studies and groups
run there, and its rows and tuned gains equal the in-process league's."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sweep"))
from dask_processes import cluster as dask_cluster  # noqa: E402  (the sweep tests' cluster processes)
from dask_processes import env  # noqa: E402

from neurotrack.workflows.league.tuned import from_toml  # noqa: E402

pytest.importorskip("distributed")
pytestmark = pytest.mark.slow

ARGS = ["league", "--plants", "two-link-arm", "--controllers", "pid,computed-torque", "--conditions", "nominal",
        "--references", "paper", "--seeds", "1", "--tune", "--budget", "2", "--no-plots"]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("league-cluster")
    with dask_cluster(tmp, tmp / "jax-cache") as address:
        yield address, tmp / "jax-cache"


def test_a_league_on_dask_equals_the_league_here(cluster, tmp_path):
    address, cache = cluster
    runs = {}
    for name, extra in (("here", ["--workers", "1"]), ("dask", ["--scheduler", address])):
        proc = subprocess.run([sys.executable, "-m", "neurotrack.cli", *ARGS, *extra, "--out", str(tmp_path / name)],
                              env=env(cache), capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr
        runs[name] = pd.read_parquet(tmp_path / name / "league.parquet")
    key = ["controller", "gains", "condition", "seed"]
    a, b = (runs[n].sort_values(key).reset_index(drop=True) for n in ("here", "dask"))
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    ta = from_toml((tmp_path / "here" / "tuned.toml").read_text(), "here")[1]
    tb = from_toml((tmp_path / "dask" / "tuned.toml").read_text(), "dask")[1]
    assert {k: v.gains for k, v in ta.items()} == {k: v.gains for k, v in tb.items()}
