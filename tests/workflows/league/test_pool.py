"""The league's worker processes: jobs in order, each process with the collector set for tracing."""

from __future__ import annotations

from neurotrack.workflows.league.pool import TRACING_GC_THRESHOLDS, map_jobs

# evaluated in the worker (``eval`` pickles by name): what its collector is set to
PROBE = "(__import__('gc').get_threshold(), __import__('gc').get_freeze_count() > 0, __import__('os').getpid())"


def test_spawned_workers_run_jobs_in_order_with_the_collector_set_for_tracing():
    import gc
    import os

    before = gc.get_threshold()
    out = list(map_jobs(eval, [PROBE] * 4, workers=2))
    assert all(thresholds == TRACING_GC_THRESHOLDS and frozen for thresholds, frozen, _ in out)
    assert os.getpid() not in {pid for *_, pid in out}
    assert gc.get_threshold() == before  # the calling process is left as it was
    assert list(map_jobs(eval, ["1 + 1", "2 * 3"], workers=2)) == [2, 6]
