"""Run a closed loop: ``lax.scan`` over recorded instants, fixed-step RK4 inside.

*continuous*: the controller is evaluated in every RK4 stage and its state integrated with the plant.
*sampled*: every ``sample_time`` the controller reads the plant, its output is held (zero-order hold)
while the plant and reference are integrated over ``sample_time/dt`` RK4 substeps, and its own state
advances by its discrete ``update``; every period's random numbers (noise, jitter) are drawn before the loop.

Each loop holds one copy of what it repeats (the derivative, a period, a record): the compiled program's size
is what XLA's compile time follows (docs/benchmarks.md, the league's programs).

Divergence (a non-finite state, or |plant state| > ``divergence_limit``) freezes the state; the
result keeps every record before it and says when it happened.

A batch may also run with its length as data (``run_segment``: calls of ``SEGMENT_RECORDS`` records each, from
the carry the call before left), so that runs of one structure and different lengths are one program.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.description import shared_leaves, shared_values
from neurotrack.infra.host import configure, stores_programs
from neurotrack.infra.interrupts import held_interrupts, raise_if_pending
from neurotrack.references.base import RefView
from neurotrack.sim import program_store
from neurotrack.sim.closed_loop import ClosedLoop, State
from neurotrack.sim.integrate import rk4_stages, where, zeros_shaped
from neurotrack.sim.period import control, diverged, hold_period, period_draws

Array = jax.Array
Derivative = tuple[State, Array, dict[str, Array]]  # (ṡ, u, signals) at a state


def _derivative(loop: ClosedLoop, s: State, t: Array) -> tuple[State, Array, dict[str, Array]]:
    return loop.derivative(s, t)


def _record(loop: ClosedLoop, s: State, t: Array, u: Array, signals: dict[str, Array],
            sdot: State | None = None) -> dict[str, Array]:
    return loop.record(s, t, u, signals, sdot)


def _control(loop: ClosedLoop, c: Any, y: Any, z: Array, t: Array) -> tuple[Array, Any, dict[str, Array]]:
    return control(loop, c, y, RefView(loop.reference, z, t))


# Nested jits, each traced and lowered once for all its calls with the same types: the loop's derivative, a
# record, a sampled period's control (and a segment's chunk, ``_segment_chunk_shared``), so that shaping a loop's
# carry (``zeros_shaped``, ``jax.eval_shape``) and the loop itself trace them once. XLA inlines them, so the program
# compiled is the one the calls traced one by one give; a scenario traces and lowers faster, which is what a warm
# start without the program store (the persistent compilation cache saves compiling, not tracing) spends most of its
# time on, and a cold league program a third of its compile (docs/benchmarks.md).
_derivative_shared = jax.jit(_derivative)
_record_shared = jax.jit(_record)
_control_shared = jax.jit(_control)


def _continuous_steps(loop: ClosedLoop, s: State, k0: Array, stage_loop: bool) -> tuple[State, Derivative]:
    """``sim.steps_per_record`` RK4 steps from step ``k0`` and (ṡ, u, signals) at their start (what the record at
    step ``k0`` reads): a loop over the steps around ``rk4_stages``' loop over one evaluation of the derivative,
    the first step's first kept. The program holds the loop's derivative once, where a k1 carried from the step
    before held it three times (the stages, the next step's k1, the run's first)."""
    h = loop.sim.dt

    def rate_and_all(x: State, t: Array) -> tuple[State, Derivative]:
        d = _derivative_shared(loop, x, t)
        return d[0], d

    def step(i: Array, carry: tuple[State, Derivative]) -> tuple[State, Derivative]:
        x, first = carry
        x1, d = rk4_stages(rate_and_all, x, (k0 + i) * h, h, stage_loop)
        return x1, where(i == 0, d, first)

    first = zeros_shaped(lambda x: rate_and_all(x, k0 * h)[1], s)
    return jax.lax.fori_loop(0, loop.sim.steps_per_record, step, (s, first))


def _sampled_period(loop: ClosedLoop, s: State, k: Array, draws: tuple[Any, Array], stage_loop: bool
                    ) -> tuple[State, tuple[Array, dict[str, Array]]]:
    """Controller period ``k`` (``neurotrack.sim.period``) with its random numbers ``draws`` (``period_draws``), and
    its input and signals (what its record reads)."""
    y = loop.measure(s["plant"], noise=draws[0])
    u, ctrl, signals = _control_shared(loop, s["ctrl"], y, s["ref"], k * loop.sim.sample_time)
    return {**hold_period(loop, s, u, k, stage_loop, jitter=draws[1]), "ctrl": ctrl}, (u, signals)


def _sampled_steps(loop: ClosedLoop, s: State, k0: Array, draws: tuple[Any, Array], stage_loop: bool
                   ) -> tuple[State, tuple[Array, dict[str, Array]]]:
    """``sim.steps_per_record`` controller periods from period ``k0`` (``draws``: theirs, one row a period) and the
    first one's input and signals: one loop over one copy of the period."""

    def period(i: Array, carry: tuple) -> tuple:
        x, first = carry
        row = jax.tree_util.tree_map(lambda a: a[i], draws)
        x1, out = _sampled_period(loop, x, k0 + i, row, stage_loop)
        return x1, where(i == 0, out, first)

    # shaped by the controller's step alone: tracing the whole period for its shape lengthened a sampled
    # program's tracing (docs/benchmarks.md)
    first = zeros_shaped(lambda x: _control_shared(loop, x["ctrl"], loop.measure(x["plant"]), x["ref"],
                                                   k0 * loop.sim.sample_time)[::2], s)
    return jax.lax.fori_loop(0, loop.sim.steps_per_record, period, (s, first))


def _run_draws(loop: ClosedLoop, s0: State) -> tuple[Any, Array]:
    """Every period's random numbers (``period_draws``), made before the loop in one vectorized pass: one row a
    record chunk (n_records + 1), one a period in it; the last chunk's first period, whose measurement is the run's
    last record, without noise (zeros: y + σ·0 is y). Drawn in the loop, their generation (Threefry, the normal's
    inverse error function) was repeated in the period loop's program, which XLA then compiled far longer."""
    sim = loop.sim
    y = loop.plant.measure(s0["plant"])
    ks = jnp.arange((sim.n_records + 1) * sim.steps_per_record, dtype=jnp.int32)
    noise, jitter = jax.tree_util.tree_map(
        lambda a: a.reshape(sim.n_records + 1, sim.steps_per_record, *a.shape[1:]),
        jax.vmap(lambda k: period_draws(loop, k, y))(ks))
    return jax.tree_util.tree_map(lambda a: a.at[sim.n_records, 0].set(0.0), noise), jitter


def _chunk_fn(loop: ClosedLoop, n: Any, stage_loop: bool, cut_every: int | None = None) -> Any:
    """One recorded interval of a run of ``n`` + 1 (``n``: a count or data): the record at its start, then its
    steps, dropped where the state diverged or past ``n`` (the last record's steps; a segment's chunks past it)."""
    sim = loop.sim
    m = sim.steps_per_record  # engine steps (RK4 steps or controller periods) per record
    continuous = sim.mode != "sampled"

    def chunk(carry: tuple, xs: tuple) -> tuple[tuple, dict[str, Array]]:
        (s, bad, j_bad), (j, draws) = carry, xs
        if cut_every:
            cut = (j % cut_every == 0) & (j > 0) & (j < n)
            s = where(cut, jax.lax.stop_gradient(s), s)
        k0 = j * m
        if continuous:
            s1, d = _continuous_steps(loop, s, k0, stage_loop)
            rec = _record_shared(loop, s, k0 * sim.dt, d[1], d[2], d[0])
        else:
            s1, (u, signals) = _sampled_steps(loop, s, k0, draws, stage_loop)
            rec = _record_shared(loop, s, k0 * sim.sample_time, u, signals)
        now_bad = diverged(loop, s1) & (j < n)
        newly = now_bad & ~bad
        stay = bad | now_bad | (j >= n)
        keep = where(stay, s, s1)
        return (keep, bad | now_bad, jnp.where(newly, j, j_bad)), rec

    return chunk


def _strong(s0: State) -> State:
    # strongly typed from the start, as the scan would make its carry after a first trace (the chunk traced once)
    return jax.tree_util.tree_map(lambda x: jnp.asarray(x, dtype=jnp.result_type(x)), s0)


def run_loop(loop: ClosedLoop, s0: State | None = None, stage_loop: bool = False, cut_every: int | None = None,
             remat: bool = False) -> dict[str, Any]:
    """The whole run as one traceable function (jit / vmap it); ``stage_loop``: see ``rk4_step``.

    For gradients through the run (the tuner's ``--method grad``): ``cut_every`` stops the state's derivative
    at every ``cut_every``-th recorded instant (truncated windows), and ``remat`` recomputes each recorded
    interval in the backward pass (``jax.checkpoint``: one state kept per record, not per step). Neither
    changes the values; with neither, the traced program is the plain run's.
    """
    sim = loop.sim
    s0 = _strong(loop.initial_state() if s0 is None else s0)
    n = sim.n_records
    chunk = _chunk_fn(loop, n, stage_loop, cut_every)
    init = (s0, jnp.asarray(False), jnp.asarray(n, dtype=jnp.int32))
    body = jax.checkpoint(chunk) if remat else chunk
    # one chunk more than records, whose steps are dropped, for the last record (sampled: its noise drawn as zeros)
    draws = () if sim.mode != "sampled" else _run_draws(loop, s0)
    (s_end, bad, j_bad), recs = jax.lax.scan(body, init, (jnp.arange(n + 1, dtype=jnp.int32), draws))
    return {"records": recs, "final": s_end, "diverged": bad, "diverged_record": j_bad}


# Records a call of a run's segment program holds (``run_segment``): a run of any length is its calls
SEGMENT_RECORDS = 500


def _segment_draws(loop: ClosedLoop, y: Any, j0: Array, n: Array) -> tuple[Any, Array]:
    """``_run_draws`` for the chunks ``j0`` … ``j0`` + ``SEGMENT_RECORDS`` − 1 of a run of ``n`` + 1: the same
    numbers (each period's own keys), chunk ``n``'s first period without noise. All ``SEGMENT_RECORDS`` chunks'
    draws, the last call's past its count too: the program has one shape (drawn in the loop, they compile far
    longer, ``_run_draws``)."""
    m = loop.sim.steps_per_record
    ks = j0 * m + jnp.arange(SEGMENT_RECORDS * m, dtype=jnp.int32)
    noise, jitter = jax.vmap(lambda k: period_draws(loop, k, y))(ks)
    noise = jax.tree_util.tree_map(
        lambda a: jnp.where((ks == n * m).reshape(-1, *(1,) * (a.ndim - 1)), 0.0, a), noise)
    return jax.tree_util.tree_map(lambda a: a.reshape(SEGMENT_RECORDS, m, *a.shape[1:]), (noise, jitter))


def _segment_chunk(loop: ClosedLoop, n: Array, carry: tuple, xs: tuple) -> tuple[tuple, dict[str, Array]]:
    return _chunk_fn(loop, n, stage_loop=True)(carry, xs)


_segment_chunk_shared = jax.jit(_segment_chunk)  # a nested jit, as ``_derivative_shared``: traced once


def run_segment(loop: ClosedLoop, carry: tuple, j0: Array, count: Array, n: Array) -> tuple[tuple, dict]:
    """Chunks ``j0`` … ``j0`` + ``count`` − 1 (``count`` ≤ ``SEGMENT_RECORDS``) of ``run_loop``'s run of ``n`` + 1
    chunks, from its ``carry`` (state, diverged, diverged_record): the next carry and the records, in buffers of
    ``SEGMENT_RECORDS`` of which the first ``count`` are the run's. The run's length is data here, not the
    program's: runs of one structure and any length are calls of one program (``simulate_batch``'s
    ``length_as_data``). RK4 stages as a loop, as in a batch."""
    sampled = loop.sim.mode == "sampled"
    draws = _segment_draws(loop, loop.plant.measure(carry[0]["plant"]), j0, n) if sampled else ()

    def xs(i: Array) -> tuple:
        return j0 + i, jax.tree_util.tree_map(lambda a: a[i], draws)

    def body(i: Array, c: tuple) -> tuple:
        state, recs = c
        state, rec = _segment_chunk_shared(loop, n, state, xs(i))
        return state, jax.tree_util.tree_map(lambda b, r: b.at[i].set(r), recs, rec)

    shapes = jax.eval_shape(_segment_chunk_shared, loop, n, carry, xs(jnp.int32(0)))[1]
    recs = jax.tree_util.tree_map(lambda a: jnp.zeros((SEGMENT_RECORDS, *a.shape), a.dtype), shapes)
    return jax.lax.fori_loop(0, count, body, (carry, recs))


@dataclass
class RawRun:
    """What ``simulate`` returns before it becomes a Result: numpy arrays, timings."""

    records: dict[str, np.ndarray]
    final: Any
    diverged: np.ndarray
    diverged_record: np.ndarray
    compile_time_s: float
    wall_time_s: float
    extra: dict[str, Any] = field(default_factory=dict)


_COMPILED: dict[Any, Any] = {}


def _signature(tree: Any) -> Any:
    leaves, treedef = jax.tree_util.tree_flatten(tree)
    return treedef, tuple((np.shape(x), np.asarray(x).dtype.str) for x in leaves)


def to_precision(tree: Any, precision: str) -> Any:
    """Cast floating leaves to float32 (and integers to int32) for a float32 run; identity for float64."""
    if precision == "float64":
        return tree

    def cast(x: Any) -> Any:
        a = np.asarray(x)
        if np.issubdtype(a.dtype, np.floating):
            return a.astype(np.float32)
        return a.astype(np.int32) if np.issubdtype(a.dtype, np.integer) else a

    return jax.tree_util.tree_map(cast, tree)


def compiled(fn: Any, *args: Any, precision: str = "float64", wrap: Any = jax.jit,
             options: dict[str, Any] | None = None) -> tuple[Any, float]:
    """AOT-compile ``wrap(fn)`` for ``args`` once per structure/shape: (executable, compile seconds). With the
    program store on (``neurotrack.infra.host``), a single-device program is loaded from it without tracing.
    ``options``: XLA's compile options (``Lowered.compile``), part of the program's key.

    A float32 program is traced with 64-bit types off, so every constant and intermediate is 32-bit, and a
    float64 one with them on, whatever the interpreter's default (``jax_enable_x64``).
    """
    configure()
    key = (fn, wrap, precision, _signature(args), tuple(sorted((options or {}).items())))
    if key in _COMPILED:
        return _COMPILED[key], 0.0
    t0 = time.perf_counter()
    with held_interrupts(), jax.enable_x64(precision == "float64"):  # Ctrl-C waits for the compile to end
        stored = wrap is jax.jit and stores_programs()
        exe = program_store.compile_stored(fn, args, precision, options) if stored else None
        if exe is None:
            exe = wrap(fn).lower(*args).compile(options)
    raise_if_pending()
    _COMPILED[key] = exe
    return exe, time.perf_counter() - t0


def _timed(fn: Any, loop: ClosedLoop, s0: State, layout: tuple[int, ...] = ()) -> RawRun:
    """Compile (cached) and run. ``layout`` (batches): the leading batch axis becomes (devices, blocks,
    block) or (blocks, block); ``fn`` then runs one block (the devices' share with several devices, when it
    is pmapped over the first axis), once per block."""
    precision = loop.sim.precision
    args = (to_precision(loop, precision), to_precision(s0, precision))
    n = np.shape(jax.tree_util.tree_leaves(s0)[0])[0] if layout else 0
    blocks = [args]
    if layout:
        args = jax.tree_util.tree_map(lambda a: _split(a, layout), args)
        blocks = [jax.tree_util.tree_map(lambda a, b=b: _block(a, b, len(layout)), args) for b in range(layout[-2])]
    wrap = jax.pmap if len(layout) == 3 else jax.jit
    exe, t_compile = compiled(fn, *blocks[0], precision=precision, wrap=wrap)
    t0 = time.perf_counter()
    with jax.enable_x64(precision == "float64"):
        outs = [jax.block_until_ready(exe(*b)) for b in blocks]  # one at a time: blocks sized for a core's caches
    wall = time.perf_counter() - t0  # the run; merging and conversion to float64 below are not timed
    return _raw(_joined(outs, layout, n) if layout else outs[0], t_compile, wall)


def _joined(outs: list[Any], layout: tuple[int, ...], n: int) -> Any:
    """The blocks' outputs, each (block, ...) or (devices, block, ...), as the batch's (``n``, ...): padding cut."""
    return jax.tree_util.tree_map(lambda *a: _merge(np.stack(a, axis=len(layout) - 2), len(layout))[:n], *outs)


def _raw(out: dict[str, Any], t_compile: float, wall: float) -> RawRun:
    """``run_loop``'s output as numpy arrays, floating ones in float64 (a float32 run's too)."""
    out = jax.tree_util.tree_map(lambda a: np.asarray(a, np.float64) if np.issubdtype(np.asarray(a).dtype, np.floating)
                                 else np.asarray(a), out)
    return RawRun(records=dict(out["records"]), final=out["final"], diverged=out["diverged"],
                  diverged_record=out["diverged_record"], compile_time_s=t_compile, wall_time_s=wall)


def _initial(loop: ClosedLoop) -> State:
    return loop.initial_state()


def _initial_stacked(loops: ClosedLoop) -> State:
    return jax.vmap(_initial)(loops)


# An initial state's program runs once a run or block: what it costs is its compile. XLA compiles it several times
# faster at optimization level 1 than at its default (a seeded draw of random weights most), and gave the same
# states, bit for bit, for every league program's (docs/benchmarks.md; a test checks bundled scenarios and a
# league pair's cells, which level 0 rounds otherwise).
INITIAL_STATE_OPTIONS = {"xla_backend_optimization_level": 1}


def _initial_float64(fn: Any, loops: ClosedLoop) -> State:
    """The initial state(s) in float64, whatever the run's precision and the interpreter's default: ``fn``
    compiled once per structure, as the run is (through the program store when it is on)."""
    exe, _ = compiled(fn, loops, precision="float64", options=INITIAL_STATE_OPTIONS)
    with jax.enable_x64(True):
        return exe(loops)


def simulate(loop: ClosedLoop) -> RawRun:
    """One run, compiled once per loop structure. The initial state (seeded random weights too) is
    made in float64 whatever the run's precision, so a float32 run starts where the float64 one does."""
    loop = loop.as_run()  # the settings as the run reads them: runs that differ only elsewhere share the program
    return _timed(run_loop, loop, _initial_float64(_initial, loop))


def _batched_run(loops: ClosedLoop, s0: State) -> dict[str, Any]:
    """One block of runs (block, ...), vmapped. RK4 stages as a loop: as fast as unrolled in a batch, and
    compiled in half the time. The blocks of a batch are calls of this one program, not a ``lax.map`` in
    it: a loop around the runs' loops made XLA compile 3-4x longer (1000 runs of ``wmr-dnn-indirect``:
    70 s as 8 blocks of 63 per core, 24 s as one), and compiling stays the same whatever the batch size."""
    return jax.vmap(lambda lp, x: run_loop(lp, x, stage_loop=True))(loops, s0)


def stack(loops: list[ClosedLoop]) -> ClosedLoop:
    """N descriptions of one structure -> one description whose leaves have a leading batch axis."""
    # on the host: a device stack per leaf would dispatch (and compile) one small program per leaf shape
    return jax.tree_util.tree_map(lambda *xs: np.stack([np.asarray(x) for x in xs]), *loops)


def _split(a: Any, layout: tuple[int, ...]) -> np.ndarray:
    """(N, ...) -> (*layout, ...), padding with copies of the last run."""
    a = np.asarray(a)
    pad = int(np.prod(layout)) - a.shape[0]
    if pad:
        a = np.concatenate([a, np.repeat(a[-1:], pad, axis=0)])
    return a.reshape(*layout, *a.shape[1:])


def _merge(a: Any, lead: int) -> np.ndarray:
    """(*layout, ...) -> (prod(layout), ...): the ``lead`` leading axes into one."""
    a = np.asarray(a)
    return a.reshape(int(np.prod(a.shape[:lead])), *a.shape[lead:])


def _block(a: np.ndarray, b: int, lead: int) -> np.ndarray:
    """Block ``b`` of a split array: (devices, block, ...) of (devices, blocks, block, ...), or (block, ...)."""
    return a[:, b] if lead == 3 else a[b]


def host_devices() -> int:
    """CPU devices to split a batch over (one per core, see ``neurotrack.infra.host``); 1 on accelerators."""
    return jax.local_device_count() if jax.default_backend() == "cpu" else 1


# Runs vmapped together on one CPU core. Larger blocks outgrow the core's caches: a batch of 1000 of
# wmr-mlp-computed-torque cost 0.88 µs per robot-step as two blocks of 500 and 0.58 µs as blocks of 50.
CPU_BLOCK = 64


def batch_layout(n: int, devices: int | None = None) -> tuple[int, ...]:
    """How ``n`` runs are laid out: (devices, blocks, block) over the CPU cores, or (1, n) on an accelerator.
    ``devices``: at most that many CPU devices (default: every one); on one, (blocks, block)."""
    devices = max(1, min(host_devices(), n, host_devices() if devices is None else devices))
    if jax.default_backend() != "cpu":
        return (1, n)
    per = -(-n // devices)
    blocks = -(-per // CPU_BLOCK)
    block = -(-per // blocks)  # balanced: the least padding
    return (devices, blocks, block) if devices > 1 else (blocks, block)


def simulate_batch(loops: list[ClosedLoop] | ClosedLoop, devices: int | None = None, block: int | None = None,
                   length_as_data: bool = False) -> RawRun:
    """N runs as one vmapped program, split over the CPU cores; ``loops`` is a list or a stacked description.
    ``devices``: at most that many CPU devices (``batch_layout``). On one, the program is a single-device one,
    which the program store loads without tracing: for a caller whose processes already fill the cores.

    ``block`` (one device): the runs vmapped together, the batch being blocks of it (the last padded);
    ``length_as_data``: the run's length is not the program's (``run_segment``), so batches of one structure and
    block run one program whatever their lengths (the league's paper and shipped references); a block whose runs
    have one value of each shared parameter (``param(shared=True)``: ``Selected``'s pick) is given them unbatched,
    so a branch on one runs one side."""
    # as ``simulate``; a list's loops each, so that laws run as one class (``Controller.as_run``) stack together
    stacked = stack([lp.as_run() for lp in loops]) if isinstance(loops, list) else loops.as_run()
    n = np.shape(jax.tree_util.tree_leaves(stacked)[0])[0]
    layout = batch_layout(n, devices) if block is None else _blocks_of(n, block, devices)
    if length_as_data:
        if len(layout) != 2:
            raise ValueError("a batch with its length as data runs on one device (devices=1)")
        return _timed_segments(stacked, layout)
    return _timed(_batched_run, stacked, _initial_float64(_initial_stacked, stacked), layout=layout)


def _blocks_of(n: int, block: int, devices: int | None) -> tuple[int, int]:
    """(blocks, block): ``n`` runs in blocks of ``block`` on one device, the last padded."""
    if block < 1 or min(host_devices(), devices or host_devices()) > 1:
        raise ValueError(f"a batch's block is for one device and at least 1 run, got {block} on {devices} devices")
    return (-(-n // block), block)


def _batched_segment(loops: ClosedLoop, shared: tuple | None, carry: tuple, j0: Array, count: Array, n: Array
                     ) -> tuple[tuple, dict]:
    """``run_segment`` of one block of runs (block, ...), vmapped; where it is, how far and the length: data, alike
    for the block. ``shared``: the values of the loop's shared parameters (``shared_leaves``), one for the block,
    unbatched; None where the block's runs differ in them."""
    def one(lp: ClosedLoop, c: tuple) -> tuple[tuple, dict]:
        return run_segment(lp if shared is None else _with_shared(lp, shared), c, j0, count, n)

    return jax.vmap(one)(loops, carry)


def _with_shared(tree: Any, values: tuple) -> Any:
    leaves, treedef = jax.tree_util.tree_flatten(tree)
    it = iter(values)
    return treedef.unflatten([next(it) if s else x for x, s in zip(leaves, shared_leaves(tree), strict=True)])


def _shared_of(block: Any) -> tuple | None:
    """The block's shared parameters, one value each (the first run's), or None where its runs differ in one."""
    values = shared_values(block)
    if not all(np.all(np.asarray(a) == np.asarray(a)[:1]) for a in values):
        return None
    return tuple(np.asarray(a)[0] for a in values)


def _timed_segments(loops: ClosedLoop, layout: tuple[int, int]) -> RawRun:
    """``_timed`` with the run's length as data: each block's run as calls of ``_batched_segment``, compiled for a
    loop whose length is one segment's, whatever this one's. The initial states are made a block at a time from
    that loop too: one program for every batch of the structure and block, not one a batch's size."""
    precision, n = loops.sim.precision, loops.sim.n_records
    one_segment = dataclasses.replace(loops.sim, t_final=SEGMENT_RECORDS * loops.sim.record_dt)
    program = jax.tree_util.tree_map(lambda a: _split(a, layout), dataclasses.replace(loops, sim=one_segment))
    runs = np.shape(jax.tree_util.tree_leaves(loops)[0])[0]
    blocks = []
    for b in range(layout[0]):
        lp = jax.tree_util.tree_map(lambda a, b=b: a[b], program)
        blocks.append((to_precision(lp, precision), to_precision(_initial_float64(_initial_stacked, lp), precision)))
    scalar = np.int32
    start = (blocks[0][1], np.zeros(layout[1], bool), np.full(layout[1], n, np.int32))
    shared = [_shared_of(lp) for lp, _ in blocks]
    t_compile, exes = 0.0, {}
    for kind in {sh is None: sh for sh in shared}.values():  # a program for blocks of one shared value and/or mixed
        exes[kind is None], t = compiled(_batched_segment, blocks[0][0], kind, start, scalar(0), scalar(1),
                                         scalar(n), precision=precision)
        t_compile += t
    t0 = time.perf_counter()
    outs = []
    with jax.enable_x64(precision == "float64"):
        for (lp, x), sh in zip(blocks, shared, strict=True):
            carry, parts, exe = (x, start[1], start[2]), [], exes[sh is None]
            for j0 in range(0, n + 1, SEGMENT_RECORDS):
                carry, recs = exe(lp, sh, carry, scalar(j0), scalar(min(SEGMENT_RECORDS, n + 1 - j0)), scalar(n))
                parts.append(recs)
            outs.append(jax.block_until_ready((carry, parts)))  # one block at a time, as ``_timed``
    wall = time.perf_counter() - t0  # the run; cutting, joining and conversion below are not timed, as in ``_timed``
    outs = [{"records": jax.tree_util.tree_map(lambda *a: np.concatenate(a, axis=1)[:, :n + 1], *parts),
             "final": carry[0], "diverged": carry[1], "diverged_record": carry[2]} for carry, parts in outs]
    return _raw(_joined(outs, layout, runs), t_compile, wall)
