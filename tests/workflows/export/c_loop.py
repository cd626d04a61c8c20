"""The exported C controller (host build, ``ctypes``) closing the sampled loop against the simulated plant for a
whole run, with the float32 ``ControllerRuntime`` checked beside it at every period.

Each period the C steps on the plant's measurement with its own state and its u drives the plant
(``sim.period.hold_period``, as the sampled engine moves it); the C's state before each call is recorded. The
runtime is then handed the C's state before every call and steps on the same measurement and time, so u and the
next state compare one period's arithmetic (a whole run's trajectories part by float32's rounding on a sensitive
law, as the float32 and float64 runtimes do). Its per-call program (``ControllerRuntime``'s own jitted step) runs
over all the recorded periods at once, scanned (``lax.map``: the same unbatched program per period, one dispatch
for the run instead of one per period); the first ``DIRECT`` periods are stepped through ``ControllerRuntime.step``
itself as well. The records are the engine's ``plant_record`` at its record instants (and the last, as
``run_loop`` makes it), so ``Result.metrics`` applies to the C's own closed loop.
"""

from __future__ import annotations

import ctypes
import functools
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from jax.flatten_util import ravel_pytree

from neurotrack.results.result import Result
from neurotrack.runtime import ControllerRuntime
from neurotrack.runtime.state_file import named_leaves
from neurotrack.scenarios import load_scenario
from neurotrack.sim.period import hold_period
from neurotrack.workflows.export.c_build import HostController, build_host
from neurotrack.workflows.export.to_c import write_c

DIRECT = 5  # periods also stepped through ControllerRuntime.step (the public call), not only its program scanned


def build(name: str, root: Path) -> HostController:
    """Export ``name`` into ``root/name`` and load its host build."""
    d = root / name
    d.mkdir(parents=True, exist_ok=True)
    write_c(load_scenario(name), d)
    return HostController(build_host(d), json.loads((d / "export.json").read_text()))


def _programs(loop, layout):
    """(the initial vector, advance, record keys, where the state starts in a vector) of ``loop``, jitted with the
    loop closed over (its parameters are constants of the program). A vector (float64, the one transfer a period)
    holds a state's measurement in ``layout`` order, ``plant_record`` at its time with zero inputs (the record's
    inputs are the u the C gives then, put in after the run) and the state itself (plant, reference and the input on
    hold, flattened). ``advance(x, u, k)`` moves the plant of state ``x`` over period ``k``
    (``sim.period.hold_period``, as the sampled engine does): the new state's vector."""
    sim, plant = loop.sim, loop.plant
    nu = len(plant.input_names)
    with jax.enable_x64(True):
        s0 = jax.jit(lambda: {"plant": plant.initial_state(), "ref": loop.reference.initial_state(),
                              "hold": jnp.zeros(nu)})()  # loop.initial_state's, without the controller's
        x0, unravel = ravel_pytree(s0)
        keys = list(jax.eval_shape(lambda: loop.plant_record(s0, 0.0, jnp.zeros(nu))))

        def advance(x, u, k):  # k = -1: x as it is (its vector at t = 0), one program for both
            s = unravel(x)
            s1 = jax.lax.cond(k >= 0, lambda: hold_period(loop, s, u, k), lambda: s)
            rec = loop.plant_record(s1, (k + 1) * sim.sample_time, jnp.zeros(nu))
            y = layout.flatten_traced(plant.measure(s1["plant"]))
            return jnp.concatenate([jnp.asarray(y, jnp.float64), jnp.stack([rec[k] for k in keys]),
                                    ravel_pytree(s1)[0]])

        step = jax.jit(advance)
        return np.asarray(step(x0, np.zeros(nu), np.int32(-1))), step, keys, layout.size + len(keys)


def _struct_dtype(c: HostController) -> np.dtype:
    """The C state struct as a NumPy structured dtype (its members at their ctypes offsets)."""
    names, formats, offsets = [], [], []
    for f in c.info["state"]:
        size = int(np.prod(f["shape"], dtype=int))
        if size:
            names.append(f["member"])
            formats.append((np.dtype(f["dtype"]), (size,)))
            offsets.append(getattr(c.State, f["member"]).offset)
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": ctypes.sizeof(c.State)})


def _c_states(c: HostController, raw: list[bytes]) -> list[np.ndarray]:
    """The recorded C states (``bytes`` of the struct) as one (periods, *shape) array per state leaf, in the
    runtime's leaf order."""
    rows = np.frombuffer(b"".join(raw), dtype=_struct_dtype(c))
    out = []
    for f in c.info["state"]:
        shape = (len(raw), *f["shape"])
        out.append(rows[f["member"]].reshape(shape) if int(np.prod(f["shape"], dtype=int))
                   else np.zeros(shape, np.dtype(f["dtype"])))
    return out


@functools.cache
def _mapped(rt: ControllerRuntime):
    """``rt``'s per-call program scanned over a stack of calls (one jitted function per runtime)."""
    program = rt._program
    return jax.jit(lambda a: jax.lax.map(lambda x: program(*x), a))


@functools.cache
def _setup(name: str):
    """(the float32 sampled runtime of ``name``, its loop's ``_programs``): built and compiled once per process,
    for every test that closes ``name``'s loop."""
    rt = ControllerRuntime(load_scenario(name, ["sim.precision=float32", "sim.mode=sampled"]))
    return rt, _programs(rt.loop, rt.layout)


def _scanned(rt: ControllerRuntime, leaves: list[np.ndarray], ys: np.ndarray, ts: np.ndarray):
    """``rt``'s per-call program on every (state, y, t): (u and the finite flag, the next state's leaves)."""
    packing = rt._packing
    groups: list[list[np.ndarray]] = [[] for _ in packing.dtypes]
    for (g, _, _), leaf in zip(packing.leaves, leaves, strict=True):
        groups[g].append(leaf.reshape(len(leaf), -1).astype(packing.dtypes[g]))
    sv = tuple(np.concatenate(p, axis=1) if p else np.zeros((len(ys), 0), d)
               for p, d in zip(groups, packing.dtypes, strict=True))
    with jax.enable_x64(rt.precision == "float64"):
        out, nxt = _mapped(rt)((sv, ys.astype(rt._dtype), ts.astype(rt._dtype)))
        out, nxt = np.asarray(out, np.float64), tuple(np.asarray(v) for v in nxt)
    after = [nxt[g][:, off:off + int(np.prod(shape, dtype=int))].reshape(len(ys), *shape)
             for g, off, shape in packing.leaves]
    return out, after


def _flat(leaves: list[np.ndarray]) -> np.ndarray:
    return np.concatenate([np.asarray(v, np.float64).reshape(len(v), -1) for v in leaves], axis=1)


def _scaled(err: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Per period, max |err| / max(1, the channel's largest |value| over the run)."""
    return np.max(err / np.maximum(1.0, np.max(np.abs(values), axis=0)), axis=1, initial=0.0)


def closed_loop(name: str, c: HostController, steps: int | None = None, yardstick: bool = False) -> dict:
    """``{"u", "state"}``: per period the scaled error of u and the max error of the next state, C vs float32
    runtime (and ``u64``/``state64``, float64 vs float32 runtime on the same state, with ``yardstick``);
    ``direct_u``: the first ``DIRECT`` periods' scaled errors of u against ``ControllerRuntime.step`` itself;
    ``finite``: the runtime's flag that u and its next state are finite, per period; ``result``: the C loop's
    records; ``rc``, ``y``, ``u_c``: the C's return codes, measurements and inputs (one more than the checked
    periods: the last record's call)."""
    rt, (v, advance, keys, at) = _setup(name)
    loop, sim = rt.loop, rt.loop.sim
    ts = sim.sample_time
    per_record = round(sim.record_dt / ts)
    n = round(sim.t_final / ts) if steps is None else steps
    ny = rt.layout.size
    c.reset()
    raw, rcs, ys, ucs, rec_k, rec_v = [], [], [], [], [], []
    times = (np.arange(n + 1) * ts).astype(np.float32)
    with jax.enable_x64(True):
        for k in range(n + 1):
            y = v[:ny].astype(np.float32)
            raw.append(bytes(c.s))
            rc, u = c.step(y, times[k])
            ys.append(y)
            ucs.append(u)
            rcs.append(rc)
            if k % per_record == 0 or k == n:
                rec_k.append(k)
                rec_v.append(v[ny:at])
            if k == n:
                break
            v = np.asarray(advance(v[at:], u.astype(np.float64), np.int32(k)))
        raw.append(bytes(c.s))
    u_c, ks, table = np.array(ucs), np.array(rec_k), np.array(rec_v)
    recs = {key: table[:, i] for i, key in enumerate(keys)}
    recs.update({key: u_c[ks, i].astype(np.float64) for i, key in enumerate(loop.plant.input_names)})
    plant = loop.plant
    result = Result(scenario=name, signals={key: np.asarray(val) for key, val in recs.items()},
                    tracked=tuple(plant.tracked_names), inputs=tuple(plant.input_names), dt=sim.dt, mode=sim.mode,
                    t_final=sim.t_final, steady_fraction=sim.steady_fraction, input_limits=dict(plant.input_limits()))

    names = [f["name"] for f in c.info["state"]]
    assert names == list(named_leaves(rt.state)), (names, list(named_leaves(rt.state)))
    states = _c_states(c, raw)  # states[i][k]: leaf i before call k (after call k - 1)
    before = [x[:n] for x in states]
    after_c = _flat([x[1:n + 1] for x in states])
    ys_a = np.array(ys)
    out_rt, after_rt = _scanned(rt, before, ys_a[:n], times[:n])
    u_rt = out_rt[:, :-1]
    res = {"u": _scaled(np.abs(u_c[:n] - u_rt), u_rt), "state": np.max(np.abs(after_c - _flat(after_rt)), axis=1,
                                                                        initial=0.0),
           "finite": out_rt[:, -1] == 1.0, "result": result, "rc": np.array(rcs), "y": ys_a, "u_c": u_c}
    direct = []
    for k in range(min(DIRECT, n)):  # the public call on the same state and measurement
        rt.state = jax.tree_util.tree_unflatten(jax.tree_util.tree_structure(rt.state), [x[k] for x in before])
        direct.append(np.abs(u_c[k] - rt.step(ys_a[k], times[k])))
    res["direct_u"] = _scaled(np.array(direct).reshape(-1, u_rt.shape[1]), u_rt)
    if yardstick:
        rt64 = ControllerRuntime(load_scenario(name, ["sim.mode=sampled"]))
        out64, after64 = _scanned(rt64, before, ys_a[:n], times[:n])
        res["u64"] = _scaled(np.abs(out64[:, :-1] - u_rt), u_rt)
        res["state64"] = np.max(np.abs(_flat(after64) - _flat(after_rt)), axis=1, initial=0.0)
    return res


# --- the closed-loop test of one default scenario (test_c_closed_loop_joints.py and _wheels.py share it) ----------
#
# Per-period bounds (scaled errors, absolute below 1 and relative to the input's range above: ``_scaled``), measured
# over the whole runs: the C agrees with the float32 runtime to at most 4.6e-6 (wmr-torque-rbf; most laws 1e-7 to
# 1e-6), as closely as the float64 runtime agrees with the float32 one on the same state (5.4e-6 there): the two
# float32 programs round differently (XLA contracts multiply-adds into FMAs and has its own tanh, exp and sums), so
# 1e-5 is pinned. mecanum-tlnac (Γ = 1500 on weights of 1e5) agrees to 2.0e-4, its float64 runtime to 1.7e-4: 1e-3.
# mecanum-tlnac-wheels truncates to whole PWM counts: one count (12/254 V of 12 V) at a few periods.
#
# Metrics (tracking RMS, steady RMS, input RMS) agree with the float32 engine's within 1e-3 relative + 1e-4 absolute
# (measured: 1.1e-3 on arm-sliding-mode's chattering q2), 2e-2 on the quantized wheels law; wmr-torque-rbf's steady x
# error is 0.5 mm in the engine and 1.0 mm in the C loop (the robust term's chatter on e_c = w − w_c, where one
# float32 ulp of w is 2.4e-7 rad/s times δ/ε = 10 N m per rad/s): 1 mm absolute there. Two loops are chaotic in
# float32: their runs part by rounding whatever runs them (the float32 and float64 engines' mecanum-tlnac runs end
# with an x RMS of 0.09 and 0.28 m; pendulum-rnn-pi's float32 runtime against the float64 plant ends at 0.96 rad
# where the engine's float32 run ends at 0.046). On those the C's whole run is checked step by step as every other,
# and its tracking and input RMS against the engine's over the start the runs share (``WINDOW``: pendulum-rnn-pi's
# 20 s within 1e-3; mecanum-tlnac's 2 s, whose runs part within it by 13 % of y's RMS, within three times the float64
# engine's distance from the float32 one, or 2e-2).

U_TOL = {"mecanum-tlnac": 1e-3, "mecanum-tlnac-wheels": 12.0 / 254.0 / 12.0 + 1e-6}
METRIC_RTOL = {"mecanum-tlnac-wheels": 2e-2, "mecanum-tlnac": 2e-2}
METRIC_ATOL = {"wmr-torque-rbf": 1e-3}  # its steady x error, 0.5-1 mm, is the robust term's chatter
WINDOW = {"mecanum-tlnac": 2.0, "pendulum-rnn-pi": 20.0}  # seconds of a chaotic run whose metrics are compared
FAST = {"mecanum-tlnac-wheels", "arm-pid"}


def joint_space(name: str) -> bool:
    """The arm's and the pendulum's scenarios (test_c_closed_loop_joints.py); the wheeled robots' are the rest."""
    return name.startswith(("arm-", "pendulum-"))


def _window(res: Result, t_end: float) -> Result:
    keep = res.signals["t"] <= t_end + 1e-9
    return Result(scenario=res.scenario, signals={k: v[keep] for k, v in res.signals.items()}, tracked=res.tracked,
                  inputs=res.inputs, dt=res.dt, mode=res.mode, t_final=t_end, steady_fraction=res.steady_fraction,
                  input_limits=res.input_limits)


def check_closed_loop(name: str, c: HostController) -> None:
    """The C closes ``name``'s sampled loop for a whole run: never refused, u (and the next state) as the float32
    runtime's at every period, the run's metrics as the float32 sampled engine's."""
    from neurotrack.results.runner import run_scenario

    out = closed_loop(name, c)
    assert (out["rc"] == 0).all(), f"nt_step refused period {int(np.argmax(out['rc'] != 0))}"
    assert out["finite"].all(), f"the runtime's step is not finite at period {int(np.argmin(out['finite']))}"
    tol = U_TOL.get(name, 1e-5)
    for u in (out["u"], out["direct_u"]):
        if name == "mecanum-tlnac-wheels":  # whole counts: one count off at a few periods
            assert np.max(u) <= tol and np.mean(u > 1e-6) <= 0.01, (np.max(u), np.mean(u > 1e-6))
        else:
            assert np.max(u) <= tol, (np.max(u), int(np.argmax(u)))

    window = WINDOW.get(name)
    engine = run_scenario(name, ["sim.mode=sampled", "sim.precision=float32",
                                 *([f"sim.t_final={window}"] if window else [])])
    mine = (_window(out["result"], window) if window else out["result"]).metrics()
    ref = engine.metrics()
    rtol, atol = METRIC_RTOL.get(name, 1e-3), METRIC_ATOL.get(name, 1e-4)
    spread = None  # a chaotic run: the float64 engine's distance from the float32 one is a yardstick too
    if window:
        spread = run_scenario(name, ["sim.mode=sampled", f"sim.t_final={window}"]).metrics()
    for group, qs in (("tracking", ("rms",) if window else ("rms", "rms_steady")), ("effort", ("rms",))):
        for k, m in ref[group].items():
            for q in qs:
                a, b = m[q], mine[group][k][q]
                bound = rtol * abs(a) + atol
                if spread is not None:
                    bound = max(bound, 3 * abs(spread[group][k][q] - a))
                assert abs(a - b) <= bound, (group, k, q, a, b, bound)
