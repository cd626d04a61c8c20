#!/usr/bin/env python3
"""Benchmark of ``neurotrack tune`` (issue 12): a 200-trial study end to end, Optuna's overhead, a gradient step.

    python scripts/tune_bench.py [--trials 200] [--t-final 20] [--samples 16] [--out runs/tune-bench] [--reverse]
                                 [--skip-no-prune] [--gradient-only]

1. A 200-trial Optuna study of ``wmr-mlp-computed-torque`` with its ``[tune]`` table (4 gains; mass and
   inertia perturbed), 20 s runs, 16 robust samples: 3,200 runs without pruning. Timed end to end
   (``tune()``: setup, compile, every batch, the held-out check, every file), once with the default
   pruning and once with ``--no-prune`` (which runs all 3,200). Target: ≤ 3 minutes on 2 cores.
2. Optuna's own overhead per trial: the time inside Optuna (ask, tell, report, should_prune on the working
   study, and writing each trial to the SQLite storage), divided by the trials.
3. One gradient evaluation (the 16 samples, forward mode, 4 gains) against one forward batch of the same 16
   runs through ``run_batch``, both after compiling; the medians of 5, interleaved (a shared machine's load
   changes from second to second). Target: ≤ 4×. ``--reverse`` adds reverse mode (its compile is long).

Prints a Markdown table and writes it (and the numbers as JSON) into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import time
from pathlib import Path

NAME = "wmr-mlp-computed-torque"
UNPRICED = 0.0  # effort_weight: the error alone, as docs/benchmarks.md measured it (the [tune] table prices the peak)


def study(args: argparse.Namespace, prune: bool, out: Path) -> dict:
    from neurotrack.workflows.tune import TuneSpec, tune

    spec = TuneSpec.create(NAME, [f"sim.t_final={args.t_final}"], robust_samples=args.samples, prune=prune, seed=0,
                           effort_weight=UNPRICED)
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    outcome = tune(spec, out, trials=args.trials)
    wall = time.perf_counter() - t0
    s = outcome.summary
    run = s["run"]
    held = outcome.holdout.set_index("gains")
    return {"prune": prune, "wall_s": wall, "trials": s["trials"], "runs": run["runs"], "padded": run["padded"],
            "calls": run["calls"], "batch": run["batch"], "call": run["call"], "compile_s": run["compile_s"],
            "sim_s": run["sim_s"], "build_s": run["build_s"], "rows_s": run["rows_s"], "optuna_s": run["optuna_s"],
            "optuna_s_per_trial": run["optuna_s_per_trial"], "best": s["best"]["value"] if s["best"] else None,
            "holdout_tuned": float(held.loc["tuned", "holdout"]),
            "holdout_shipped": float(held.loc["shipped", "holdout"])}


def gradient(args: argparse.Namespace, tmp: Path) -> dict:
    import numpy as np

    from neurotrack.workflows.tune import TuneSetup, TuneSpec
    from neurotrack.workflows.tune.evaluate import Evaluator, call_size
    from neurotrack.workflows.tune.grad import GradRunner, gradient_program
    from neurotrack.workflows.tune.study import open_study

    spec = TuneSpec.create(NAME, [f"sim.t_final={args.t_final}"], robust_samples=args.samples, method="grad",
                           effort_weight=UNPRICED)
    setup = TuneSetup.create(spec)
    runner = GradRunner(open_study(setup, f"sqlite:///{tmp / 'grad.db'}", "bench"), setup,
                        Evaluator(setup, call_size(setup.samples)))
    items = [(0, setup.shipped_values(), i) for i in range(setup.samples)]
    runner.evaluator.run(items)  # compiles
    out: dict = {"runs": setup.samples, "params": len(setup.params)}
    loops, n_pad = runner._stacked()
    theta = np.zeros(len(setup.params))

    def timed(fn) -> float:
        t0 = time.perf_counter()
        fn()
        return time.perf_counter() - t0

    forward: list[float] = []
    for mode in ("forward", "reverse") if args.reverse else ("forward",):
        program = gradient_program(setup, mode)
        compile_s = timed(lambda program=program: runner._evaluate(program, theta, loops, n_pad))
        times = []
        for _ in range(5):  # interleaved, so that both see the same load of a shared machine
            forward.append(timed(lambda: runner.evaluator.run(items)))
            times.append(timed(lambda program=program: runner._evaluate(program, theta, loops, n_pad)))
        out[mode] = {"compile_s": compile_s, "gradient_s": statistics.median(times), "gradient_all_s": times}
    out["forward_batch_s"] = statistics.median(forward)
    out["forward_all_s"] = forward
    for mode in ("forward", "reverse"):
        if mode in out:
            out[mode]["ratio"] = out[mode]["gradient_s"] / out["forward_batch_s"]
    return out


def table(studies: list[dict], grad: dict, args: argparse.Namespace) -> str:
    n_runs = args.trials * args.samples
    lines = [f"# neurotrack tune benchmark ({NAME}, {args.trials} trials, {args.t_final:g} s runs, "
             f"{args.samples} robust samples: {n_runs} runs unpruned; {os.cpu_count()} cores, load "
             f"{os.getloadavg()[0]:.1f} at the end)", "",
             "| study | wall (s) | runs (+ padding) | pruned | compile (s) | simulation (s) | Optuna (s) | "
             "Optuna per trial (ms) | best (tuning) | held-out: tuned / shipped |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for s in studies:
        lines.append(f"| {'pruned (default)' if s['prune'] else '--no-prune'} | {s['wall_s']:.1f} | {s['runs']} "
                     f"(+{s['padded']}) | {s['trials']['pruned']} | {s['compile_s']:.1f} | {s['sim_s']:.1f} | "
                     f"{s['optuna_s']:.1f} | {1e3 * s['optuna_s_per_trial']:.0f} | {s['best']:.4g} | "
                     f"{s['holdout_tuned']:.4g} / {s['holdout_shipped']:.4g} |")
    lines += ["", f"| gradient ({grad['runs']} samples, {grad['params']} gains) | compile (s) | one gradient (s) | "
                  "one forward batch (s) | ratio |", "| --- | ---: | ---: | ---: | ---: |"]
    for mode in ("forward", "reverse"):
        if mode in grad:
            g = grad[mode]
            lines.append(f"| {mode} mode | {g['compile_s']:.1f} | {g['gradient_s']:.3f} | "
                         f"{grad['forward_batch_s']:.3f} | {g['ratio']:.2f}× |")
    return "\n".join(lines) + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=200)
    p.add_argument("--t-final", type=float, default=20.0)
    p.add_argument("--samples", type=int, default=16)
    p.add_argument("--out", type=Path, default=Path("runs/tune-bench"))
    p.add_argument("--reverse", action="store_true", help="also time reverse mode (compiles for minutes)")
    p.add_argument("--skip-no-prune", action="store_true")
    p.add_argument("--gradient-only", action="store_true", help="skip the two studies")
    args = p.parse_args()

    import jax

    from neurotrack.infra.host import configure

    configure()
    jax.config.update("jax_enable_x64", True)
    args.out.mkdir(parents=True, exist_ok=True)
    studies = [] if args.gradient_only else [study(args, True, args.out / "pruned")]
    if not (args.skip_no_prune or args.gradient_only):
        studies.append(study(args, False, args.out / "no-prune"))
    grad = gradient(args, args.out)
    text = table(studies, grad, args)
    sys.stdout.write(text)
    (args.out / "tune_bench.md").write_text(text)
    (args.out / "tune_bench.json").write_text(json.dumps({"studies": studies, "gradient": grad}, indent=2,
                                                         default=str))


if __name__ == "__main__":
    main()
