#!/usr/bin/env python3
"""Environment steps per second: one gymnasium environment, and a vmapped batch of the functional ones.

*single*: ``TrackingEnv.step`` in a Python loop (the gymnasium API, zero residual, reset when an episode ends),
as an agent in Python drives it. *batched*: ``jax.jit(jax.vmap(FunctionalEnv.step))`` over ``--batch``
environments (sweep samples of the nominal robot), one call per period from Python; *batched, scan*: the same
vmapped step inside one ``lax.scan`` of ``--scan`` periods (an agent whose policy runs on the device too). One
step is one controller period (``sim.sample_time / sim.dt`` RK4 substeps of the closed loop). Compile times are
apart from the rates; float64 (the scenarios' precision); the batch runs on one XLA device (one core on a CPU),
with the RK4 stages as a loop (``stage_loop``, as the engine's batches). Each scenario at its own sample time
(``wmr-dnn-indirect*``: 2 ms, docs/gym.md).

    python scripts/env_steps.py [--scenarios NAME ...] [--batch 1000] [--seconds 3] [--out runs/env_steps.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from datetime import date
from pathlib import Path

import numpy as np

OVERRIDES: dict[str, list[str]] = {}  # per scenario, for a run at other settings


def single(name: str, seconds: float) -> dict[str, float]:
    """Steps per second of one gymnasium environment, and its first reset + step (compile) time."""
    from neurotrack.envs import TrackingEnv

    env = TrackingEnv(name, overrides=OVERRIDES.get(name, []))
    zero = np.zeros(env.action_space.shape, dtype=env.dtype)
    t0 = time.perf_counter()
    env.reset(seed=0)
    env.step(zero)
    compile_s = time.perf_counter() - t0
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(100):
            _, _, term, trunc, _ = env.step(zero)
            if term or trunc:
                env.reset()
        steps += 100
    return {"compile": compile_s, "rate": steps / (time.perf_counter() - t0)}


def batched(name: str, n: int, seconds: float, scan: int) -> dict[str, float]:
    """Environment steps per second of ``n`` vmapped environments: one call a period, and ``scan`` periods a call."""
    import jax
    import jax.numpy as jnp

    from neurotrack.envs import FunctionalEnv

    fenv = FunctionalEnv.make(name, OVERRIDES.get(name, []), stage_loop=True)
    params = fenv.params(seed=0, n=n)
    reset = jax.jit(jax.vmap(fenv.reset, in_axes=(None, 0)))
    step = jax.jit(jax.vmap(fenv.step))
    actions = jnp.zeros((n, len(params.loop.plant.input_names)))

    def periods(state, _):
        return step(state, actions)[0], None

    many = jax.jit(lambda s: jax.lax.scan(periods, s, None, length=scan)[0])
    t0 = time.perf_counter()
    state, _ = jax.block_until_ready(reset(None, params))
    state = jax.block_until_ready(step(state, actions)[0])
    compile_step = time.perf_counter() - t0
    t0 = time.perf_counter()
    state = jax.block_until_ready(many(state))
    compile_scan = time.perf_counter() - t0
    calls, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        state = jax.block_until_ready(step(state, actions)[0])
        calls += 1
    rate = calls * n / (time.perf_counter() - t0)
    calls, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        state = jax.block_until_ready(many(state))
        calls += 1
    return {"compile": compile_step, "rate": rate, "compile_scan": compile_scan,
            "rate_scan": calls * scan * n / (time.perf_counter() - t0)}


def _cpu() -> str:
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
        return next(line.split(":", 1)[1].strip() for line in lines if line.startswith("model name"))
    except (OSError, StopIteration):
        return platform.processor() or platform.machine()


def table(rows: dict[str, dict[str, dict[str, float]]], n: int, scan: int) -> list[str]:
    lines = [f"| scenario | substeps | single (steps/s) | compile (s) | batched ×{n} (env-steps/s) | compile (s) | "
             f"batched ×{n}, scan of {scan} (env-steps/s) | compile (s) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for name, r in rows.items():
        s, b = r["single"], r["batched"]
        lines.append(f"| {name} | {r['substeps']} | {s['rate']:,.0f} | {s['compile']:.1f} | {b['rate']:,.0f} | "
                     f"{b['compile']:.1f} | {b['rate_scan']:,.0f} | {b['compile_scan']:.1f} |")
    return lines


def main(argv: list[str] | None = None) -> None:
    import neurotrack

    neurotrack.configure()  # the XLA host settings, before JAX starts
    import jax

    jax.config.update("jax_enable_x64", True)
    from neurotrack.envs.episodes import Episodes
    from neurotrack.scenarios import list_scenarios

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="*", default=None, help="names (default: every bundled scenario)")
    ap.add_argument("--batch", type=int, default=1000, help="environments in the vmapped batch")
    ap.add_argument("--scan", type=int, default=100, help="periods per call in the scanned batch")
    ap.add_argument("--seconds", type=float, default=3.0, help="time spent measuring each rate")
    ap.add_argument("--out", type=Path, default=Path("runs/env_steps.md"))
    args = ap.parse_args(argv)
    names = args.scenarios or [n for n, _ in list_scenarios()]
    rows = {}
    for name in names:
        sim = Episodes(name, OVERRIDES.get(name, [])).base.loop.sim
        rows[name] = {"substeps": sim.substeps, "single": single(name, args.seconds),
                      "batched": batched(name, args.batch, args.seconds, args.scan)}
        print(f"{name}: {rows[name]}", file=sys.stderr, flush=True)
    cmd = " ".join(sys.argv[1:] if argv is None else argv)
    lines = [f"Measured {date.today().isoformat()} on {_cpu()}, {os.cpu_count()} cores, {jax.default_backend()}, "
             f"Python {platform.python_version()}, jax {jax.__version__}: `python scripts/env_steps.py {cmd}`", "",
             *table(rows, args.batch, args.scan), ""]
    text = "\n".join(lines)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
