"""The same study on a Dask cluster (a LocalCluster of this process) equals the in-process one, trial for trial."""

from __future__ import annotations

import pandas as pd
import pytest

from neurotrack.workflows.tune import TuneSpec, tune

distributed = pytest.importorskip("distributed")

SPEC = {"params": ["controller.gains.K4=loguniform(0.5,50)"], "robust": ["plant.mass=uniform(8,12)"],
        "robust_samples": 2, "seed": 8, "prune": False}


def test_dask_study_equals_in_process_study(tmp_path):
    spec = TuneSpec.create("wmr-mlp-computed-torque", ["sim.t_final=1.0"], **SPEC)
    local = tune(spec, tmp_path / "local", trials=6, batch=2, plots=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        remote = tune(spec, tmp_path / "dask", trials=6, batch=2, plots=False, scheduler=c.scheduler_address)
    assert remote.summary["run"]["scheduler"] == c.scheduler_address
    a, b = (pd.read_parquet(d / "runs.parquet") for d in (tmp_path / "local", tmp_path / "dask"))
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    pd.testing.assert_frame_equal(local.trials, remote.trials, check_exact=True)
