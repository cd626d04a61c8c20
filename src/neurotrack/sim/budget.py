"""How much memory a run's records take, known before anything is compiled, and the limit they must fit.

A run records every signal (float64 on the host) at every recorded instant: (n_records + 1) × signals × 8
bytes, and a batch that for each of its runs. A sampled run also holds every period's random numbers, drawn
before its loop (``neurotrack.sim.simulate``): (n_records + 1) × periods a record × (measurement + 1) × 8
bytes. ``--set sim.t_final=1e6`` at the default 10 ms would ask for gigabytes, ``1e9`` for more than a 32-bit
step counter holds: both are refused here with one line naming ``sim.t_final``/``sim.record_dt`` and the size,
before tracing. Batches larger than the limit run in sub-batches that fit. The limit is a quarter of this
machine's memory, or ``NEUROTRACK_MAX_RECORD_MB``.
"""

from __future__ import annotations

import os

import jax
import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.sim.closed_loop import ClosedLoop

BYTES = 8                      # float64 on the host
FEW_SIGNALS = 200              # more than any bundled loop records: below this bound no trace is needed
MAX_STEPS = 2**31 - 1          # the int32 step counter of the scan


def record_limit() -> int:
    """Bytes the records of one run or batch may take: ``NEUROTRACK_MAX_RECORD_MB``, else ¼ of the memory."""
    env = os.environ.get("NEUROTRACK_MAX_RECORD_MB")
    if env:
        try:
            return int(float(env) * 2**20)
        except ValueError:
            raise ConfigError(f"NEUROTRACK_MAX_RECORD_MB: expected a number of megabytes, got {env!r}") from None
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 4
    except (ValueError, OSError, AttributeError):
        return 4 * 2**30


def record_bytes(loop: ClosedLoop) -> int:
    """Bytes of one run's records (exact: the signals are counted by tracing one record's shapes)."""
    return (loop.sim.n_records + 1) * len(loop.signal_names()) * BYTES


def draw_bytes(loop: ClosedLoop) -> int:
    """Bytes of a sampled run's random numbers, every period's measurement noise and jitter draw (0 continuous)."""
    sim = loop.sim
    if sim.mode != "sampled":
        return 0
    size = sum(int(np.prod(a.shape)) for a in jax.tree_util.tree_leaves(
        jax.eval_shape(lambda: loop.plant.measure(loop.plant.initial_state()))))
    return (sim.n_records + 1) * sim.steps_per_record * (size + 1) * BYTES


def runs_that_fit(loop: ClosedLoop, n: int = 1) -> int:
    """How many runs like ``loop`` fit in the limit at once (at most ``n``); a ConfigError when not even one."""
    sim = loop.sim
    steps = sim.n_records * sim.steps_per_record
    if steps > MAX_STEPS:
        raise ConfigError(f"sim.t_final: {sim.t_final:g} s is {steps:.3g} steps of {sim.base_dt:g} s, more than "
                          f"one run can count ({MAX_STEPS}); shorten sim.t_final")
    limit = record_limit()
    periods = sim.steps_per_record if sim.mode == "sampled" else 0  # a record's periods of random numbers
    if n * (sim.n_records + 1) * (1 + periods) * FEW_SIGNALS * BYTES <= limit:
        return n  # small enough whatever the loop records and measures: skip the trace
    records, draws = record_bytes(loop), draw_bytes(loop)
    per_run = records + draws
    if per_run > limit:
        drawn = f" and {_size(draws)} of random numbers drawn ahead" if draws else ""
        raise ConfigError(f"sim.t_final: the records of one run would take {_size(records)} ({sim.n_records + 1} "
                          f"instants × {records // BYTES // (sim.n_records + 1)} signals){drawn}, more than the "
                          f"limit of {_size(limit)}; shorten sim.t_final, raise sim.record_dt, or set "
                          "NEUROTRACK_MAX_RECORD_MB")
    return max(1, min(n, limit // per_run))


def _size(n: int) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n} B"
