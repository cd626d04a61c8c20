"""The exported C controller (host build, ``ctypes``) closing the sampled loop against the simulated plant for a
whole run, with the float32 ``ControllerRuntime`` checked beside it at every period.

Each period the C steps on the plant's measurement with its own state and its u drives the plant
(``sim.period.hold_period``, as the sampled engine moves it); the runtime is handed the C's state before the
call and steps on the same measurement, so u and the next state compare one period's arithmetic (a whole run's
trajectories part by float32's rounding on a sensitive law, as the float32 and float64 runtimes do). The records
are the engine's ``plant_record`` at its record instants (and the last, as ``run_loop`` makes it), so
``Result.metrics`` applies to the C's own closed loop.
"""

from __future__ import annotations

import json
from pathlib import Path

import jax
import numpy as np

from neurotrack.results.result import Result
from neurotrack.runtime import ControllerRuntime
from neurotrack.runtime.state_file import named_leaves
from neurotrack.scenarios import load_scenario
from neurotrack.sim.period import hold_period
from neurotrack.workflows.export.c_build import HostController, build_host
from neurotrack.workflows.export.to_c import write_c


def _programs(loop):
    """(initial state, measure, hold, record) of ``loop`` jitted with the loop closed over: its parameters are
    constants of the programs, not arguments flattened and transferred on every call."""
    with jax.enable_x64(True):
        return (jax.jit(loop.initial_state)(), jax.jit(loop.plant.measure),
                jax.jit(lambda s, u, k: hold_period(loop, s, u, k)),
                jax.jit(lambda s, t, u: loop.plant_record(s, t, u)))


def build(name: str, root: Path) -> HostController:
    """Export ``name`` into ``root/name`` and load its host build."""
    d = root / name
    d.mkdir(parents=True, exist_ok=True)
    write_c(load_scenario(name), d)
    return HostController(build_host(d), json.loads((d / "export.json").read_text()))


def _scaled(err: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Per period, max |err| / max(1, the channel's largest |value| over the run)."""
    return np.max(err / np.maximum(1.0, np.max(np.abs(values), axis=0)), axis=1, initial=0.0)


def closed_loop(name: str, c: HostController, steps: int | None = None, yardstick: bool = False,
                every_after: tuple[int, int] = (2000, 10)) -> dict:
    """``{"u", "state"}``: per period the scaled error of u and the next state, C vs float32 runtime (and
    ``u64``/``state64``, float64 vs float32 runtime on the same state, with ``yardstick``); ``result``: the C
    loop's records; ``rc``, ``y``, ``u_c``: the C's return codes, measurements and inputs. The runtime checks
    every period up to ``every_after[0]``, then every ``every_after[1]``-th (the C closes the loop at every one)."""
    sc = load_scenario(name, ["sim.precision=float32", "sim.mode=sampled"])
    rt = ControllerRuntime(sc)
    rt64 = ControllerRuntime(load_scenario(name, ["sim.mode=sampled"])) if yardstick else None
    treedef = jax.tree_util.tree_structure(rt.state)
    loop, sim = rt.loop, rt.loop.sim
    ts = sim.sample_time
    per_record = round(sim.record_dt / ts)
    n = round(sim.t_final / ts) if steps is None else steps
    c.reset()
    us, du, ds, du64, ds64, rcs, recs, ys, ucs = [], [], [], [], [], [], [], [], []
    flat = lambda d: np.concatenate([np.ravel(v) for v in d.values()])  # noqa: E731
    s, measure, hold, record = _programs(loop)
    with jax.enable_x64(True):
        for k in range(n + 1):
            t = np.float32(k * ts)
            y = rt.layout.flatten(measure(s["plant"])).astype(np.float32)
            before = c.state
            rc, u = c.step(y, t)
            ys.append(y)
            ucs.append(u)
            rcs.append(rc)
            if k % per_record == 0 or k == n:
                recs.append(jax.device_get(record(s, k * ts, u.astype(np.float64))))
            if k == n:
                break
            if k >= every_after[0] and k % every_after[1]:
                s = hold(s, u.astype(np.float64), np.int32(k))
                continue
            tree = jax.tree_util.tree_unflatten(treedef, list(before.values()))
            rt.state = tree
            u_rt = rt.step(y, t)
            after = flat(c.state)
            after_rt = flat(named_leaves(rt.state))
            us.append(u_rt)
            du.append(np.abs(u - u_rt))
            ds.append(np.abs(after - after_rt))
            if rt64 is not None:
                rt64.state = tree
                du64.append(np.abs(rt64.step(y, t) - u_rt))
                ds64.append(np.abs(flat(named_leaves(rt64.state)) - after_rt))
            s = hold(s, u.astype(np.float64), np.int32(k))
    signals = {key: np.array([r[key] for r in recs]) for key in recs[0]}
    plant = loop.plant
    result = Result(scenario=name, signals=signals, tracked=tuple(plant.tracked_names),
                    inputs=tuple(plant.input_names), dt=sim.dt, mode=sim.mode, t_final=sim.t_final,
                    steady_fraction=sim.steady_fraction, input_limits=dict(plant.input_limits()))
    us_a, states = np.array(us), None
    out = {"u": _scaled(np.array(du), us_a), "result": result, "rc": np.array(rcs), "y": np.array(ys),
           "u_c": np.array(ucs)}
    states = np.array(ds)
    out["state"] = np.max(states, axis=1, initial=0.0) if states.size else np.zeros(len(us))
    if rt64 is not None:
        out["u64"] = _scaled(np.array(du64), us_a)
        s64 = np.array(ds64)
        out["state64"] = np.max(s64, axis=1, initial=0.0) if s64.size else np.zeros(len(us))
    return out
