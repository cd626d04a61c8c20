"""Run a closed loop: ``lax.scan`` over recorded instants, fixed-step RK4 inside.

*continuous*: the controller is evaluated in every RK4 stage and its state integrated with the plant.
*sampled*: every ``sample_time`` the controller reads the plant, its output is held (zero-order hold)
while the plant and reference are integrated over ``sample_time/dt`` RK4 substeps, and its own state
advances by its discrete ``update``.

Divergence (a non-finite state, or |plant state| > ``divergence_limit``) freezes the state; the
result keeps every record before it and says when it happened.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.infra.host import configure, stores_programs
from neurotrack.infra.interrupts import held_interrupts, raise_if_pending
from neurotrack.references.base import RefView
from neurotrack.sim import program_store
from neurotrack.sim.closed_loop import ClosedLoop, State
from neurotrack.sim.integrate import rk4_step
from neurotrack.sim.period import control, diverged, hold_period, period_keys

Array = jax.Array
Derivative = tuple[State, Array, dict[str, Array]]  # (ṡ, u, signals) at a state


def _derivative(loop: ClosedLoop, s: State, t: Array) -> tuple[State, Array, dict[str, Array]]:
    return loop.derivative(s, t)


def _record(loop: ClosedLoop, s: State, t: Array, u: Array, signals: dict[str, Array],
            sdot: State | None = None) -> dict[str, Array]:
    return loop.record(s, t, u, signals, sdot)


# Nested jits, each traced and lowered once for all its calls with the same types: the loop's derivative (the
# first, the RK4 stages), a record, a continuous step and a sampled period (the recorded first of a record
# chunk, the loop over the rest). XLA inlines them, so the program compiled is the one the calls traced one by
# one give, and a scenario traces and lowers 2-4x faster, which is what a warm start without the program
# store (the persistent compilation cache saves compiling, not tracing) spends most of its time on.
_derivative_shared = jax.jit(_derivative)
_record_shared = jax.jit(_record)


def _continuous_step(loop: ClosedLoop, s: State, d: Derivative, k: Array, stage_loop: bool
                     ) -> tuple[State, Derivative]:
    """One RK4 step from step ``k``, handed ``d`` = (ṡ, u, signals) at (s, k·dt); returns the next state and
    its ``d``. The step's last evaluation of the derivative is the next step's first (its k1), so the program
    holds the loop's derivative once per RK4 stage, not once more for a recorded first step."""
    dt = loop.sim.dt
    s_next = rk4_step(lambda x, tt: _derivative_shared(loop, x, tt)[0], s, k * dt, dt, k1=d[0],
                      stage_loop=stage_loop)
    return s_next, _derivative_shared(loop, s_next, (k + 1) * dt)


def _sampled_step(loop: ClosedLoop, s: State, k: Array, stage_loop: bool) -> tuple[State, dict[str, Array]]:
    """Controller period ``k`` (``neurotrack.sim.period``) and its record."""
    t = k * loop.sim.sample_time
    rv = RefView(loop.reference, s["ref"], t)
    u, ctrl, signals = control(loop, s["ctrl"], loop.measure(s["plant"], period_keys(loop, k)[0]), rv)
    rec = _record_shared(loop, s, t, u, signals)
    return {**hold_period(loop, s, u, k, stage_loop), "ctrl": ctrl}, rec


_step_shared = jax.jit(_sampled_step, static_argnums=3)  # see _derivative_shared
_continuous_step_shared = jax.jit(_continuous_step, static_argnums=4)


def run_loop(loop: ClosedLoop, s0: State | None = None, stage_loop: bool = False, cut_every: int | None = None,
             remat: bool = False) -> dict[str, Any]:
    """The whole run as one traceable function (jit / vmap it); ``stage_loop``: see ``rk4_step``.

    For gradients through the run (the tuner's ``--method grad``): ``cut_every`` stops the state's derivative
    at every ``cut_every``-th recorded instant (truncated windows), and ``remat`` recomputes each recorded
    interval in the backward pass (``jax.checkpoint``: one state kept per record, not per step). Neither
    changes the values; with neither, the traced program is the plain run's.
    """
    sim = loop.sim
    m, h = sim.steps_per_record, sim.base_dt  # steps per record, seconds per step
    s0 = loop.initial_state() if s0 is None else s0
    # strongly typed from the start, as the scan would make its carry after a first trace (the chunk traced once)
    s0 = jax.tree_util.tree_map(lambda x: jnp.asarray(x, dtype=jnp.result_type(x)), s0)

    n = sim.n_records
    continuous = sim.mode != "sampled"
    # continuous: the derivative at the state, carried from step to step (see _continuous_step), and one chunk
    # more, whose steps are dropped, for the last record: the program holds one record and one first derivative
    d0 = _derivative_shared(loop, s0, jnp.zeros((), jnp.int32) * sim.dt) if continuous else ()

    def chunk(carry: tuple, j: Array) -> tuple[tuple, dict[str, Array]]:
        s, d, bad, j_bad = carry
        if cut_every:
            cut = (j % cut_every == 0) & (j > 0) & (j < n)
            s, d = jax.tree_util.tree_map(lambda a: jnp.where(cut, jax.lax.stop_gradient(a), a), (s, d))
        k0 = j * m
        if continuous:
            rec = _record_shared(loop, s, k0 * sim.dt, d[1], d[2], d[0])
            s1, d1 = jax.lax.fori_loop(0, m, lambda i, x: _continuous_step_shared(loop, *x, k0 + i, stage_loop),
                                       (s, d))
        else:
            s1, rec = _step_shared(loop, s, k0, stage_loop)
            s1, d1 = jax.lax.fori_loop(1, m, lambda i, x: _step_shared(loop, x, k0 + i, stage_loop)[0], s1), d
        now_bad = diverged(loop, s1) & (j < n)
        newly = now_bad & ~bad
        stay = bad | now_bad | (j == n)
        keep = jax.tree_util.tree_map(lambda a, b: jnp.where(stay, a, b), (s, d), (s1, d1))
        return (*keep, bad | now_bad, jnp.where(newly, j, j_bad)), rec

    init = (s0, d0, jnp.asarray(False), jnp.asarray(n, dtype=jnp.int32))
    body = jax.checkpoint(chunk) if remat else chunk
    (s_end, _, bad, j_bad), recs = jax.lax.scan(body, init, jnp.arange(n + 1 if continuous else n, dtype=jnp.int32))
    if not continuous:  # the last record: measured without noise
        t_end = jnp.asarray(float(n * m * h))  # weakly typed, as a period's time
        u, _, signals, _ = loop.control(s_end, t_end)
        last = _record_shared(loop, s_end, t_end, u, signals)
        recs = jax.tree_util.tree_map(lambda a, b: jnp.concatenate([a, b[None]]), recs, last)
    return {"records": recs, "final": s_end, "diverged": bad, "diverged_record": j_bad}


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


def compiled(fn: Any, *args: Any, precision: str = "float64", wrap: Any = jax.jit) -> tuple[Any, float]:
    """AOT-compile ``wrap(fn)`` for ``args`` once per structure/shape: (executable, compile seconds). With the
    program store on (``neurotrack.infra.host``), a single-device program is loaded from it without tracing.

    A float32 program is traced with 64-bit types off, so every constant and intermediate is 32-bit, and a
    float64 one with them on, whatever the interpreter's default (``jax_enable_x64``).
    """
    configure()
    key = (fn, wrap, precision, _signature(args))
    if key in _COMPILED:
        return _COMPILED[key], 0.0
    t0 = time.perf_counter()
    with held_interrupts(), jax.enable_x64(precision == "float64"):  # Ctrl-C waits for the compile to end
        exe = program_store.compile_stored(fn, args, precision) if wrap is jax.jit and stores_programs() else None
        if exe is None:
            exe = wrap(fn).lower(*args).compile()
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
    out = outs[0]
    if layout:
        out = jax.tree_util.tree_map(lambda *a: _merge(np.stack(a, axis=len(layout) - 2), len(layout))[:n], *outs)
    out = jax.tree_util.tree_map(lambda a: np.asarray(a, np.float64) if np.issubdtype(np.asarray(a).dtype, np.floating)
                                 else np.asarray(a), out)
    return RawRun(records={k: np.asarray(v) for k, v in out["records"].items()},
                  final=jax.tree_util.tree_map(np.asarray, out["final"]),
                  diverged=np.asarray(out["diverged"]), diverged_record=np.asarray(out["diverged_record"]),
                  compile_time_s=t_compile, wall_time_s=wall)


def _initial(loop: ClosedLoop) -> State:
    return loop.initial_state()


def _initial_stacked(loops: ClosedLoop) -> State:
    return jax.vmap(_initial)(loops)


def _initial_float64(fn: Any, loops: ClosedLoop) -> State:
    """The initial state(s) in float64, whatever the run's precision and the interpreter's default: ``fn``
    compiled once per structure, as the run is (through the program store when it is on)."""
    exe, _ = compiled(fn, loops, precision="float64")
    with jax.enable_x64(True):
        return exe(loops)


def simulate(loop: ClosedLoop) -> RawRun:
    """One run, compiled once per loop structure. The initial state (seeded random weights too) is
    made in float64 whatever the run's precision, so a float32 run starts where the float64 one does."""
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


def simulate_batch(loops: list[ClosedLoop] | ClosedLoop, devices: int | None = None) -> RawRun:
    """N runs as one vmapped program, split over the CPU cores; ``loops`` is a list or a stacked description.
    ``devices``: at most that many CPU devices (``batch_layout``). On one, the program is a single-device one,
    which the program store loads without tracing: for a caller whose processes already fill the cores."""
    stacked = stack(loops) if isinstance(loops, list) else loops
    s0 = _initial_float64(_initial_stacked, stacked)
    n = np.shape(jax.tree_util.tree_leaves(s0)[0])[0]
    return _timed(_batched_run, stacked, s0, layout=batch_layout(n, devices))
