"""Produce docs/ablations.md: does each paper's network do the work? (issue 13)

Runs ``neurotrack ablate`` (the workflow ``neurotrack.workflows.ablate.ablate``, what the command calls) on every
default scenario at every standard level, the disturbance-size ranges of the scenarios where the network does not
matter, the per-wheel firmware's learning rate against the robot's log, the RBF's robust gain δ (a curve), the
pendulum's recurrent model against gravity, masses and a payload, whether the estimates converge (identifier
weights, p̂), TLNAC's weights over 600 s with each leakage option, and the exact sign law's V growth; prints each
table and writes them all.

    python scripts/ablate_all.py                      # everything (about 10 min on 2 busy cores)
    python scripts/ablate_all.py --robust 8           # the main tables with 8 drawn robots per cell
    python scripts/ablate_all.py --skip-long          # without the 600 s leakage runs
    python scripts/ablate_all.py --out /tmp/ablations.md
    python scripts/ablate_all.py --only delta,pendulum   # these sections again, the rest kept from the doc

The figures go to ``img/`` beside --out (docs/img/ablations-*.png by default).

Every number in the document comes from this script; the prose around the tables says what they show and was
written from them (rerun after a change to a scenario or a law, and read the tables again).
"""

from __future__ import annotations

import argparse
import itertools
import re
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from neurotrack.infra.host import configure

configure()

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

from neurotrack.metrics import lyapunov_metrics, position_rms_steady  # noqa: E402
from neurotrack.results.runner import run_batch, run_scenario  # noqa: E402
from neurotrack.scenarios import load_scenario  # noqa: E402
from neurotrack.workflows.ablate import ablate, markdown_tables, parse_levels  # noqa: E402
from neurotrack.workflows.explog import load_log, replay_controller  # noqa: E402

DEFAULTS = ("wmr-mlp-computed-torque", "wmr-torque-rbf", "mecanum-tlnac", "mecanum-tlnac-wheels", "wmr-dnn-indirect",
            "pendulum-rnn-pi")
RANGE = "unmodelled-x0,unmodelled-x1,unmodelled-x2,unmodelled-x4,unmodelled-x8"
READING = {
    "wmr-mlp-computed-torque": (
        "The network does the work: with its weights frozen (Ŵ(0) = 0, so its output is 0: learning-off, "
        "network-removed and baseline coincide) the PD velocity loop K4 e_c alone leaves decimetres; with learning "
        "the robot tracks to about a centimetre, at every level. The robust term is off in the scenario (K_z = 0), "
        "so robust-off is the scenario itself. The paper's gains fail for another reason (the velocity loop's lag "
        "m/K4 = 20 s, not friction: see the scenario's notes, paper_gains)."),
    "wmr-torque-rbf": (
        "With δ = 0.5, the bound of the RBF's approximation error of d(t) (measured ≤ 0.42 N m; the paper's δ = 10 "
        "is ten times the whole disturbance), the RBF does the work: freezing its weights (learning-off; "
        "network-removed is the same scenario, Ŵ(0) = 0) multiplies the error by the contribution below. "
        "tau-nn-off is the paper's 'without τ_NN' (RBF and δ term off) and baseline also freezes p̂. "
        "adaptation-off (p̂ frozen at 0.6 p) costs little: the RBF, an adaptive bias near e_c = 0, takes up the "
        "parameter error too. The paper's δ = 10 ships as wmr-torque-rbf-paper-gains; its table is below."),
    "mecanum-tlnac": (
        "The network does almost all the work: without it the PD + robust term cannot supply the motors' back-EMF "
        "damping D ξ̇ (decimetres); with it the circle is tracked to tens of micrometres. The robust term's small "
        "gains (K_x = K_y = K_z = 0.001) change little. network.enabled is a static option, so the ablations run "
        "as two compiled programs."),
    "mecanum-tlnac-wheels": (
        "The firmware's network makes the per-wheel loop worse at every level: with Γ_W = 1500 and the firmware's "
        "Euler step of 0.1 s, Ŵ += 0.1·1500·(Φ̂ − Φ̂'V̂ᵀx)·r moves by hundreds of counts a period and the wheels "
        "fall into a 0/254 PWM limit cycle; without it the PI law (K_v = 25, K_p = 150) holds the mean speeds (its "
        "own limit cycle on wheels 1 and 4 on this nominal motor, see the scenario's notes). The learning-rate "
        "table below sweeps Γ_W from 0.001 to 1500. There is no robust-off row: the firmware's E·sign(r) = 0.001 "
        "counts is erased by the truncation of the PWM to an integer (E = 0 is the same run)."),
    "wmr-dnn-indirect": (
        "The law is the network's inverse (u = (W_g S')⁻¹(…)), so there is no network-free law to compare with: "
        "learning-off runs the inverse of the initial network (W_f = W_g = 0.01), which leaves decimetres. Both "
        "laws matter: with W_f frozen (the friction and drift term) the error is tens of times larger, with W_g "
        "frozen (the input gain, M̄⁻¹) a few times."),
    "pendulum-rnn-pi": (
        "The learning does nothing measurable (learning-off ratios 1.00-1.03 at every level), and the "
        "disturbance-size range below shows it stays so up to 8× the scenario's disturbance and friction. The "
        "recurrent model's fixed dynamics do matter: model-state-off (the law reads the plant's state x_p in place "
        "of the model's x) multiplies the error by the ratio in its row. See the section on the pendulum, which "
        "also moves gravity, the masses and a payload."),
}


def timed(label: str, fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    print(f"  [{label}: {time.perf_counter() - t0:.0f} s]", flush=True)
    return out


def effort(r) -> tuple[float, float]:
    """What a run's error cost: its largest input |u| (max over the inputs of max_abs) and its RMS effort
    sqrt(Σ INPUT.rms²), the figures the main tables (``markdown_tables``) give beside every error."""
    m = r.metrics()["effort"]
    return max(v["max_abs"] for v in m.values()), float(np.sqrt(sum(v["rms"] ** 2 for v in m.values())))


def effort_text(r) -> str:
    return "{:.3g}, {:.3g}".format(*effort(r))


def contribution_line(study) -> str:
    return "Network contribution (learning-off / full): " + ", ".join(
        f"{lv} **{r:.3g}×**" for lv, r in study.contribution().items()) + "."


def main_tables(robust: int, varies: list[str]) -> tuple[str, dict[str, tuple[float, dict | None]]]:
    out = ["## The six default scenarios, at every level\n",
           "Levels: `nominal`; `unmodelled-x2`: the truth's friction and disturbance doubled; `model-30%` / "
           "`model+30%`: the controller's model 30 % wrong in every mass and inertia (through `controller.model.*` "
           "where the law reads masses, torque-rbf; where it reads none — every law that learns its model of the "
           "dynamics — its belief cannot be wrong and the truth moves instead: truth = nominal / (1 ± 0.3)).\n"]
    nominal = {}
    for name in DEFAULTS:
        cmd = f"neurotrack ablate {name} --baselines" + (f" --robust {robust}" if robust else "")
        print(cmd, flush=True)
        study = timed(name, ablate, name, parse_levels(None), samples=robust, varies=varies, baselines=True)
        text = markdown_tables(study)
        print(text)
        out += [f"### {name}\n", f"`{cmd}` ({len(study.plan.cells)} runs, {study.programs} compiled "
                f"program{'s' * (study.programs != 1)})\n", text, contribution_line(study) + "\n",
                READING[name] + "\n"]
        nominal[name] = (study.contribution()["nominal"], study.best_classical().get("nominal"))
    return "\n".join(out), nominal


def robust_section(samples: int) -> str:
    name = "wmr-mlp-computed-torque"
    cmd = f"neurotrack ablate {name} --robust {samples}"
    print(cmd, flush=True)
    study = timed(cmd, ablate, name, parse_levels(None), samples=samples)
    text = markdown_tables(study)
    print(text)
    return (f"## With drawn robots: `{cmd}`\n\n"
            f"{samples} robots per cell, drawn from the scenario's `[tune] robust` list "
            f"({', '.join(study.plan.varies)}, "
            "the same draws in every cell, as a sweep's samples), the levels applied on top of each; "
            f"{len(study.plan.cells)} runs in {study.programs} compiled program(s):\n\n" + text + "\n"
            + contribution_line(study) + "\n")


def ranges() -> str:
    out = ["## Over a range of disturbance sizes\n",
           "Where the network does not earn its place, does it start to when the plant has more of what it is there "
           "to compensate? `unmodelled-xK` scales the truth's friction and disturbance amplitudes by K (K = 0: "
           "none).\n"]
    for name, only, why, note in (
            ("pendulum-rnn-pi", ["learning-off"], "the pendulum's viscous friction and its disturbance torque",
             "The learning stays idle at every size."),
            ("mecanum-tlnac-wheels", ["learning-off"], "the per-wheel viscous and Coulomb friction",
             "The network makes the wheels worse at every size until, at 8×, the friction defeats both laws."),
            ("wmr-torque-rbf-paper-gains", ["learning-off", "tau-nn-off"],
             "the paper's disturbance d(t) = (sin 0.25t, cos 0.25t) N m, with the paper's δ = 10",
             "With the paper's δ = 10 the RBF starts to matter only when the disturbance outgrows δ (from d × 4); "
             "removing τ_NN as a whole (RBF and δ term, the paper's comparison) costs what the δ term did.")):
        cmd = f"neurotrack ablate {name} --levels {RANGE} --only {','.join(only)}"
        print(cmd, flush=True)
        study = timed(name, ablate, name, parse_levels(RANGE), only=only)
        text = markdown_tables(study)
        print(text)
        out += [f"### {name}: {why} × K\n", f"`{cmd}`\n", text, contribution_line(study) + " " + note + "\n"]
    return "\n".join(out)


DELTAS = (0.0, *np.round(np.logspace(-1, 1, 17), 3))     # 0, then 0.1 … 10 N m, 8 a decade


def delta_table(img: Path) -> str:
    deltas, amps = DELTAS, (1.0, 2.0, 4.0)
    cells = list(itertools.product(deltas, amps, (None, "controller.gains.Gamma_w=0.0")))
    scs = [load_scenario("wmr-torque-rbf", [f"controller.gains.delta={d}", f"plant.disturbance_amp=[{a}, {a}]",
                                            *([g] if g else [])]) for d, a, g in cells]
    res = timed("δ table", run_batch, scs)
    err = {c: position_rms_steady(r.metrics()) for c, r in zip(cells, res, strict=True)}
    cost = {c: effort_text(r) for c, r in zip(cells, res, strict=True)}
    contrib = {(d, a): err[(d, a, "controller.gains.Gamma_w=0.0")] / err[(d, a, None)] for d in deltas for a in amps}
    head = "| δ (N m) | " + " | ".join(f"d × {a:g}: full (mm) | peak, RMS effort (N m) | contribution"
                                      for a in amps) + " |\n"
    head += "| ---: |" + " ---: | ---: | ---: |" * len(amps) + "\n"
    rows = "".join(f"| {d:g} | " + " | ".join(f"{1e3 * err[(d, a, None)]:.3g} | {cost[(d, a, None)]} | "
                                              f"{contrib[(d, a)]:.3g}" for a in amps) + " |\n" for d in deltas)
    text = head + rows
    print(text)
    fig = Figure(figsize=(6.4, 3.6), layout="constrained")
    ax = fig.add_subplot()
    for a, mark in zip(amps, "os^", strict=True):
        ax.semilogx([d for d in deltas if d > 0], [contrib[(d, a)] for d in deltas if d > 0], marker=mark,
                    label=f"d(t) × {a:g} (|d| = {a:g} N m)")
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.axvline(0.5, color="0.3", ls=":", lw=1.0)
    ax.text(0.52, ax.get_ylim()[1] * 0.95, "shipped δ = 0.5", va="top", fontsize=8)
    ax.set_xlabel("robust gain δ (N m)")
    ax.set_ylabel("network contribution\n(error Γ_w = 0 / error full)")
    ax.set_title("wmr-torque-rbf: the RBF's contribution against δ", fontsize=10)
    ax.legend(fontsize=8)
    path = img / "ablations-rbf-delta.png"
    fig.savefig(path, dpi=110)
    def below(level: float) -> str:
        first = {a: min((d for d in deltas if contrib[(d, a)] < level), default=None) for a in amps}
        return ", ".join(f"{d:g} (d × {a:g})" if d is not None else f"none up to 10 (d × {a:g})"
                         for a, d in first.items())
    where = f"below 2× from δ = {below(2.0)} and below 1.1× from δ = {below(1.1)}"
    return ("## wmr-torque-rbf: the robust gain δ decides whether the RBF matters\n\n"
            "Steady position RMS of the full law, what it cost (the largest torque |τ| and the RMS effort "
            "sqrt(Σ τ_rms²)), and the network contribution (Γ_w = 0 / full), against δ "
            f"({len(deltas) - 1} values from 0.1 to 10 N m, log-spaced, and 0) and the disturbance's size (the paper's "
            f"d(t) × 1, 2, 4), every other setting the scenario's (one vmapped batch of {len(cells)} runs; "
            f"the curve: `{path.parent.name}/{path.name}`):\n\n"
            f"![the RBF's contribution against δ]({path.parent.name}/{path.name})\n\n" + text + "\n"
            "The contribution is a curve, not a number: the 4.04× of the tables above holds at the shipped δ = 0.5 "
            f"only. It falls steadily with δ, {where}: the RBF stops mattering once δ is a few times the "
            "disturbance's amplitude (|d| = 1, 2, 4 N m). The full law's error hardly depends on δ: what δ does not "
            "compensate, the RBF does. The paper's δ = 10 is ten times the disturbance, where the RBF is idle. The "
            "scenario ships δ = 0.5, above the RBF's measured approximation error (‖ε‖ ≤ 0.42 N m after the start), "
            "the role the theory gives it (V̇ ≤ −e_cᵀK_De_c − (δ − ‖ε‖)‖e_c‖).\n")


def wheels_table() -> str:
    log = load_log()
    Gs = (0.0, 0.001, 0.01, 0.1, 1.0, 10.0, 100.0, 1500.0)
    gains = ((25.0, 150.0), (12.0, 72.0))
    cells = list(itertools.product(gains, Gs))
    scs = [load_scenario("mecanum-tlnac-wheels", [f"controller.gains.Kv={kv}", f"controller.gains.Kp={kp}",
                                                  f"controller.gains.Gamma_W={g}"]) for (kv, kp), g in cells]
    res = timed("Γ_W table", run_batch, scs)
    lines = ["| K_v, K_p | Γ_W | position RMS, t ≥ 26.7 s (cm) | peak, RMS effort (V) | wheel speed std, t ≥ 10 s "
             "(rad/s) | firmware on the log's speeds: PWM RMS vs the log (counts) |\n"
             "| --- | ---: | ---: | ---: | --- | --- |\n"]
    for ((kv, kp), g), sc, r in zip(cells, scs, res, strict=True):
        st = r.t >= 10.0
        std = ", ".join(f"{r[f'w{i}'][st].std():.2f}" for i in range(1, 5))
        rep = "–"
        if kv == 25.0:
            pwm = replay_controller(sc.loop, log)
            rep = ", ".join(f"{x:.0f}" for x in np.sqrt(np.mean((pwm - log.pwm) ** 2, axis=0)))
        lines.append(f"| {kv:g}, {kp:g} | {g:g} | {100 * position_rms_steady(r.metrics()):.3g} | {effort_text(r)} | "
                     f"{std} | {rep} |\n")
    log_std = ", ".join(f"{x:.2f}" for x in log.speeds[100:].std(axis=0))
    text = "".join(lines)
    print(text)
    pos = {(kv, g): 100 * position_rms_steady(r.metrics()) for ((kv, _), g), r in zip(cells, res, strict=True)}
    best = {kv: min(Gs, key=lambda g, kv=kv: pos[(kv, g)]) for kv, _ in gains}
    def gain(kv: float) -> str:
        return f", {pos[(kv, 0.0)] / pos[(kv, best[kv])]:.3g}× better" if best[kv] else ""
    said = " ".join(f"With K_v = {kv:g} the best Γ_W is {best[kv]:g} ({pos[(kv, best[kv])]:.3g} cm against "
                    f"{pos[(kv, 0.0)]:.3g} cm with the network off{gain(kv)})." for kv, _ in gains)
    f8_text, f8_said = figure_eight_table()
    return ("## mecanum-tlnac-wheels: the firmware's learning rate against the robot's log\n\n"
            "The sampled firmware (0.1 s) on the nominal motor model at each Γ_W (the log says G = 1500), with the "
            f"firmware's gains and with K_v = 12, K_p = 72 (Λ = 6, inside Jury's bound). The log's own wheel "
            f"speeds have a standard deviation of {log_std} rad/s after 10 s. The wheel motors identified from the "
            "log (a plant variant) and the limit cycle, this sweep and the replay on them: [motors.md](motors.md) "
            "(`python scripts/identify_motors.py --write`).\n\n" + text + "\n"
            "The firmware law replayed on the logged speeds reproduces the logged PWM only for Γ_W ≤ 0.1 (a few "
            "counts; from Γ_W = 10 wheels 1 and 4 are pinned at 254): the robot ran with its network effectively "
            f"off, whatever the log's G column says. In simulation: {said} Small learning rates change the position "
            "error by a few per cent either way and shake the wheels (the speed spread grows with Γ_W), large ones "
            "break the loop. On a faster stable loop (K_v = 6, K_p = 225, retuned with Γ_W down to 1e-3: "
            "[tuning.md](tuning.md)) a small Γ_W does help, 1.4× at the millimetre level. The desired wheel speeds "
            "are constant, so the integral term already cancels what the "
            "per-wheel friction does at them, and the network, updated by forward Euler at 0.1 s with Γ_W·0.1 counts "
            "per unit error, has little left to learn and can add a discrete-time instability. A negative result: "
            "on this experiment the per-wheel network cannot earn its place; the task-space TLNAC (mecanum-tlnac) "
            "shows what the network does where the PD law cannot supply the damping.\n\n"
            "**On a path whose wheel speeds change all the time** (the figure-eight, "
            f"`--set {' --set '.join(FIGURE_EIGHT)}`: a 1 m lemniscate in 30 s at a fixed heading, 60 s, desired "
            "wheel speeds sweeping −8.4 … 8.4 rad/s; the PWM allowed to go negative, which the firmware's 0…254 "
            "cannot), steady position RMS (mm) and wheel-speed error RMS (rad/s, the mean over the wheels, "
            "t ≥ 10 s); then the largest voltage |u| and the RMS effort sqrt(Σ u_rms²) (V):\n\n"
            + f8_text + "\n" + f8_said + "\n")


FIGURE_EIGHT = ("reference.kind=lemniscate", "reference.a=1.0", "reference.period=30.0", "reference.heading=fixed",
                "reference.heading0=0.0", "plant.pose0=[0.0, 0.0, 0.0]", "sim.t_final=60.0",
                "controller.firmware.pwm_min=-254.0")


def figure_eight_table() -> tuple[str, str]:
    gains = {"25, 150 (firmware)": ("controller.gains.Kv=25.0", "controller.gains.Kp=150.0"),
             "12, 72": ("controller.gains.Kv=12.0", "controller.gains.Kp=72.0"),
             "6.0, 225 (retuned, tuning.md)": ("controller.gains.Kv=5.989833495176261",
                                               "controller.gains.Kp=224.70999894606533")}
    Gs = (0.0, 0.001, 0.01, 0.1, 1.0, 1500.0)
    cells = list(itertools.product(gains, Gs))
    res = timed("figure-eight", run_batch, [load_scenario("mecanum-tlnac-wheels", [*FIGURE_EIGHT, *gains[k],
                                                                                   f"controller.gains.Gamma_W={g}"])
                                            for k, g in cells])
    pos, spd, cost = {}, {}, {}
    for c, r in zip(cells, res, strict=True):
        cost[c] = effort_text(r)
        st = r.t >= 10.0
        e = np.stack([r[f"w{i}"] - r[f"wd{i}"] for i in range(1, 5)], axis=1)[st]
        pos[c], spd[c] = 1e3 * position_rms_steady(r.metrics()), float(np.sqrt(np.mean(e**2)))
    head = ("| K_v, K_p | " + " | ".join(f"Γ_W = {g:g}" for g in Gs) + " |\n| --- |" + " ---: |" * len(Gs) + "\n")
    rows = "".join(f"| {k} | " + " | ".join(f"{pos[(k, g)]:.3g} mm, {spd[(k, g)]:.2g}; {cost[(k, g)]} V" for g in Gs)
                   + " |\n" for k in gains)
    best = {k: max(pos[(k, 0.0)] / pos[(k, g)] for g in Gs if g > 0) for k in gains}
    said = ("The network's best contribution (error with Γ_W = 0 / the best Γ_W > 0) is "
            + ", ".join(f"{b:.3g}× ({k})" for k, b in best.items())
            + ": where the wheel speeds change all the time the network does not help either. Its input "
            "x_i = [φ̃_i, φ̃'_i, 1] holds the errors only, not the desired speed or its rate, so what it can learn "
            "is one more function of the error, not the friction and back-EMF at the wheel's operating point.")
    print(head + rows)
    return head + rows, said


PENDULUM_LEVELS = {
    "nominal": [], "g − 30 %": ["plant.g=6.867"], "g + 30 %": ["plant.g=12.753"],
    "m1, m2 − 30 %": ["plant.m1=0.7", "plant.m2=0.7"], "m1, m2 + 30 %": ["plant.m1=1.3", "plant.m2=1.3"],
    "payload 0.5 kg": ["plant.m2=1.5"], "payload 1 kg": ["plant.m2=2.0"], "payload 2 kg": ["plant.m2=3.0"],
    "g, m1, m2 + 30 % and 1 kg": ["plant.g=12.753", "plant.m1=1.3", "plant.m2=2.3"],
}
PENDULUM_ABLATIONS = {"full": [], "learning-off": ["controller.gains.eta=0.0"],
                      "model-state-off": ["controller.network.model_state=false"],
                      "model-state-off, learning-off": ["controller.network.model_state=false",
                                                        "controller.gains.eta=0.0"]}


def pendulum_section() -> str:
    cells = list(itertools.product(PENDULUM_LEVELS, PENDULUM_ABLATIONS))
    scs = [load_scenario("pendulum-rnn-pi", [*PENDULUM_LEVELS[lv], *PENDULUM_ABLATIONS[ab]]) for lv, ab in cells]
    res = timed("pendulum levels", run_batch, scs)
    q = {c: tuple(r.metrics()["tracking"][n]["rms_steady"] for n in ("q1", "q2")) for c, r in zip(cells, res,
                                                                                                    strict=True)}
    cost = {lv: effort_text(r) for (lv, ab), r in zip(cells, res, strict=True) if ab == "full"}
    lines = ["| truth | full: q1, q2 (mrad) | full: peak, RMS effort (N m) | learning-off / full | model-state-off / "
             "full | model-state-off, learning-off / full |\n| --- | --- | ---: | --- | --- | --- |\n"]
    for lv in PENDULUM_LEVELS:
        f = q[(lv, "full")]

        def ratio(ab: str, f: tuple = f, lv: str = lv) -> str:
            return ", ".join(f"{a / b:.3g}" for a, b in zip(q[(lv, ab)], f, strict=True))
        lines.append(f"| {lv} | {1e3 * f[0]:.3g}, {1e3 * f[1]:.3g} | {cost[lv]} | {ratio('learning-off')} | "
                     f"{ratio('model-state-off')} | {ratio('model-state-off, learning-off')} |\n")
    text = "".join(lines)
    print(text)
    lo = [q[(lv, "learning-off")][i] / q[(lv, "full")][i] for lv in PENDULUM_LEVELS for i in (0, 1)]
    ms = [q[(lv, "model-state-off")][i] / q[(lv, "full")][i] for lv in PENDULUM_LEVELS for i in (0, 1)]
    both = [q[(lv, "model-state-off, learning-off")][i] / q[(lv, "full")][i] for lv in PENDULUM_LEVELS
            for i in (0, 1)]
    nom = q[("nominal", "full")]
    nom_ms, nom_both = q[("nominal", "model-state-off")], q[("nominal", "model-state-off, learning-off")]
    return ("## pendulum-rnn-pi: what does the work, and why eq. (24) does not\n\n"
            "The learning (Ŵ', eq. 24) adds nothing here; the recurrent model's *fixed* dynamics do matter. The "
            "`model-state-off` ablation (`--set controller.network.model_state=false`, declared by the law, so "
            "`neurotrack ablate pendulum-rnn-pi` runs it: the table above) hands the law (29) and eq. (24) the "
            "plant's x_p in place of the model's state x. With Ŵ ≈ 0 what the model adds to the PI law is "
            "−(A + I)(x − x_p) = (λ − 1)(x − x_p), whose actuated rows feed back x_v − q̇_p with x_v' = −λx_v + u, a "
            "first-order filter of the law's own output: a fixed lag compensator, learned or not. Without it the "
            f"steady error grows from {1e3 * nom[0]:.3g}, {1e3 * nom[1]:.3g} mrad (q1, q2) to {1e3 * nom_ms[0]:.3g}, "
            f"{1e3 * nom_ms[1]:.3g} mrad ({nom_ms[0] / nom[0]:.3g}×, {nom_ms[1] / nom[1]:.3g}×), and to "
            f"{1e3 * nom_both[0]:.3g}, {1e3 * nom_both[1]:.3g} mrad ({nom_both[0] / nom[0]:.3g}×, "
            f"{nom_both[1] / nom[1]:.3g}×) with the learning frozen too: once the model's dynamics are gone, "
            "eq. (24) does work (its −Ŵσ(x_r) feedforward integrates the error), which they otherwise do.\n\n"
            "The uncertainty the paper names, at a scale that should matter: the truth's gravity and link masses "
            "± 30 % and a payload at the second link's tip (the point mass m2 grows; the law reads no parameter of "
            "the pendulum, so only the truth moves). `q1.rms_steady`, `q2.rms_steady` over 100–200 s, ratios to "
            f"`full` for q1, q2 (one vmapped batch of {len(cells)} runs):\n\n" + text + "\n"
            f"At every level the learning's contribution stays {min(lo):.3g}-{max(lo):.3g}× while the model's "
            f"dynamics are worth {min(ms):.3g}-{max(ms):.3g}× ({min(both):.3g}-{max(both):.3g}× with the learning "
            "frozen as well). Where learning starts (Ŵ = 0, the neural model on the plant), eq. (24) acts on the "
            "tracking only through the feedforward −Ŵσ(x_r): its effect on the candidate's rate is exactly "
            "−η σ(x)ᵀσ(x_r) e_vᵀM(q)⁻¹e_v (checked to 1e-9 at 64 states by "
            "`tests/controllers/test_rnn_pi.py`). Integrated, Ŵσ(x_r) ≈ η∫e σᵀσ dt: in the actuated rows the "
            "integral of the rate error, i.e. one more position feedback, of gain ησᵀσ ≤ 4η = 4, beside the matrix "
            "PD/PI gains (k_p = 25, k_d = 10, k_i = 5) and the robust term Υ(½ + ½‖Ŵ‖²)e, which already hold the "
            "error to a few hundredths of a radian. And the recurrent model cannot learn the pendulum: its position "
            "rows ẋ = −20x + (Ŵσ(x))_pos decay to zero where the plant's angles integrate its rates, and the law "
            "learns from the tracking error e, not from the model's error x − x_p. The disturbance-size table "
            "above shows the learning staying idle from no disturbance to 8× the scenario's. A negative result "
            "for the learning, not for the network: neither friction and disturbances (×0 … ×8) nor gravity, "
            "masses and payload (± 30 %, up to 2 kg) make eq. (24) matter under these gains, while the recurrent "
            "model's fixed dynamics carry a factor of five or more of the tracking.\n")


def convergence_section(img: Path) -> str:
    """Do the estimates converge (issue 25)? wmr-dnn-indirect's identifier weights; wmr-torque-rbf's p̂ → p."""
    dnn = timed("dnn 60 s", run_scenario, "wmr-dnn-indirect", ["sim.t_final=60"])
    sc = load_scenario("wmr-dnn-indirect")
    ctrl, truth = sc.loop.controller, sc.loop.plant
    t = dnn.t
    at = {s: int(np.searchsorted(t, s - 1e-9)) for s in (5.0, 10.0, 30.0, 60.0)}
    rows = ["| weight | 5 s | 10 s | 30 s | 60 s | change over 50-60 s |\n| --- | ---: | ---: | ---: | ---: | ---: |\n"]
    last = t >= 50.0
    for n in ("norm_Wf", "wg_1", "wg_2", "norm_eid"):
        rows.append(f"| {n} | " + " | ".join(f"{dnn[n][i]:.4g}" for i in at.values())
                    + f" | {np.ptp(dnn[n][last]):.2g} |\n")
    # the input gain the identifier settles on at the circle's operating point, against the truth's M̄⁻¹
    v, w = float(dnn["v"][-1]), float(dnn["omega"][-1])
    s_prime = 1.0 / (1.0 + np.exp(-ctrl.slope * np.array([v, w]))) + ctrl.zeta
    g_hat = np.array([dnn["wg_1"][-1], dnn["wg_2"][-1]]) * s_prime
    g_true = 1.0 / np.array([float(truth.mass), float(truth.inertia)])
    # an open-loop identification phase (the paper's "adequate initial values"): sines excite v, ω over a range
    ident = timed("dnn 10 s identification", run_scenario, "wmr-dnn-indirect",
                  ["sim.t_final=10", "controller.identification_time=10.0"])
    x_id = np.array([ident["v"][-1], ident["omega"][-1]])
    g_id = (np.array([ident["wg_1"][-1], ident["wg_2"][-1]])
            * (1.0 / (1.0 + np.exp(-ctrl.slope * x_id)) + ctrl.zeta))
    rbf_cases = {"the scenario (d(t), RBF, δ = 0.5)": [],
                 "d = 0, RBF on": ["plant.disturbance_amp=[0.0, 0.0]"],
                 "d(t), no τ_NN": ["controller.network.enabled=false"],
                 "d = 0, no τ_NN": ["plant.disturbance_amp=[0.0, 0.0]", "controller.network.enabled=false"]}
    rbf = dict(zip(rbf_cases, timed("p̂ runs", run_batch, [load_scenario("wmr-torque-rbf", s)
                                                         for s in rbf_cases.values()]), strict=True))
    p = np.asarray(load_scenario("wmr-torque-rbf").loop.plant.base_parameters())

    def p_err(r):
        ph = np.stack([r[f"p_hat{i}"] for i in (1, 2, 3)], axis=1)
        return np.linalg.norm(ph - p, axis=1) / np.linalg.norm(p)

    def excitation(r, t0: float, t1: float) -> tuple[float, float]:
        """(λ_min, λ_max) of ∫Y_cᵀY_c dt over [t0, t1) (Y_c of eq. 17 from the recorded w_c, ẇ_c by differences)."""
        tt, wr, wl, th = r.t, r["w_c_right"], r["w_c_left"], r["omega"]
        dwr, dwl = np.gradient(wr, tt), np.gradient(wl, tt)
        Y = np.zeros((len(tt), 2, 3))
        Y[:, 0] = np.stack([dwr, dwl, th * wl], axis=1)
        Y[:, 1] = np.stack([dwl, dwr, -th * wr], axis=1)
        m = (tt >= t0) & (tt < t1)
        lam = np.linalg.eigvalsh(np.einsum("tij,tik->jk", Y[m], Y[m]) * (tt[1] - tt[0]))
        return float(lam[0]), float(lam[-1])

    base = rbf["the scenario (d(t), RBF, δ = 0.5)"]
    whole = (0.0, 50.0 + 1e-9)
    ex = {w: excitation(base, *w) for w in ((0.0, 5.0), (5.0, 25.0), (25.0, 35.0), (35.0, 50.0 + 1e-9), whole)}
    prow = ["| run | ‖p̂ − p‖/‖p‖ at 0, 10, 25, 50 s | p̂/p at 50 s |\n| --- | --- | --- |\n"]
    for k, r in rbf.items():
        e = p_err(r)
        idx = [int(np.searchsorted(r.t, s - 1e-9)) for s in (0.0, 10.0, 25.0, 50.0)]
        ph = np.array([r[f"p_hat{i}"][-1] for i in (1, 2, 3)])
        prow.append(f"| {k} | " + ", ".join(f"{e[i]:.3g}" for i in idx) + " | "
                    + ", ".join(f"{x:.3g}" for x in ph / p) + " |\n")
    fig = Figure(figsize=(9.6, 3.6), layout="constrained")
    a1, a2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for n in ("norm_Wf", "wg_1", "wg_2"):
        a1.plot(t, dnn[n], label=n)
    a1.set_xlabel("t (s)")
    a1.set_yscale("log")
    a1.set_title("wmr-dnn-indirect, 60 s: identifier weights", fontsize=10)
    a1.legend(fontsize=8)
    for k, r in rbf.items():
        a2.plot(r.t, p_err(r), label=k)
    a2.set_xlabel("t (s)")
    a2.set_ylabel("‖p̂ − p‖ / ‖p‖")
    a2.set_title("wmr-torque-rbf: does p̂ approach p?", fontsize=10)
    a2.legend(fontsize=7)
    path = img / "ablations-convergence.png"
    fig.savefig(path, dpi=110)
    text = "".join(rows) + "\n" + "".join(prow)
    print(text)
    e_scn, e_clean = p_err(base)[-1], p_err(rbf["d = 0, no τ_NN"])[-1]
    return ("## Do the estimates converge?\n\n"
            f"![identifier weights and p̂]({path.parent.name}/{path.name})\n\n"
            "**The indirect-DNN paper's identifier** (`neurotrack run wmr-dnn-indirect --set sim.t_final=60`): "
            "the weights settle. ‖W_f‖ and the input gains w_g,i, with the identification error ‖e_id‖:\n\n"
            + "".join(rows) + "\n"
            "They settle, but not on the plant's values: on the circle the velocity subsystem sits at one "
            f"operating point (v, ω) = ({v:.3g} m/s, {w:.3g} rad/s), where W_f S(x) + W_g S'(x) u = f + g u is one "
            "equation per state for two unknowns (a row of W_f and w_g,i). The identifier's input gain there, "
            f"w_g,i S'(x_i) = {g_hat[0]:.3g}, {g_hat[1]:.3g}, is not the truth's M̄⁻¹ = {g_true[0]:.3g}, "
            f"{g_true[1]:.3g} ({g_hat[0] / g_true[0]:.2g}×, {g_hat[1] / g_true[1]:.2g}×): the reference does not "
            "excite the input gain apart from the drift, and e_id → 0 on a whole family of weights. Excitation "
            "alone would not fix it: after 10 s of the open-loop identification phase "
            "(`--set controller.identification_time=10`, sines on both inputs) the input gain at its last state is "
            f"{g_id[0]:.3g}, {g_id[1]:.3g}, no nearer. The network's W_g S'(x) varies with x where the robot's M̄⁻¹ is "
            "constant, and W_f S(x) is no Coulomb friction: there are no true weights for it to converge to on "
            "this robot (on `dnn-plant`, the plant that is the network, the tests check the identification "
            "theorem exactly).\n\n"
            "**Hoang et al.'s p̂ → p** (`neurotrack run wmr-torque-rbf`, and with `plant.disturbance_amp=[0.0, 0.0]` "
            "and/or `controller.network.enabled=false`): the paper claims p̂ → p. Over the whole run the regressor "
            f"is excited in every direction: ∫Y_cᵀY_c dt over 0–50 s has λ_min = {ex[whole][0]:.3g} "
            f"(λ_max {ex[whole][1]:.3g}), though each phase alone excites one or two directions "
            "(λ_min, λ_max over 0–5 s, the start off the path; 5–25 s, straight; 25–35 s, the U-turn; 35–50 s: "
            + "; ".join(f"{lo:.2g}, {hi:.3g}" for w, (lo, hi) in ex.items() if w != whole) + "). "
            "With the plant the model assumes "
            f"(d = 0, no τ_NN) p̂ does approach p (‖p̂ − p‖/‖p‖ {e_clean:.2g} at 50 s, from 0.4); in the scenario it "
            f"does not ({e_scn:.2g}):\n\n" + "".join(prow) + "\n"
            "Not for want of excitation: the disturbance d(t) is no combination of Y_c's columns, so p̂'s gradient "
            "law fits it and drifts (d(t) without τ_NN), and the RBF, an adaptive bias near e_c = 0, cancels "
            "Y_c p̃ itself, so e_c → 0 with p̂ wrong and p̂'s law stops (d = 0 with the RBF). p2 = "
            f"{p[1]:.2g} is three orders below p1, p3: its ratio p̂2/p2 says little; the norm is the measure.\n")


def leakage_table() -> str:
    modes = {"none (the paper's)": [], "σ-modification, σ = 1e-4": ["controller.leakage.mode=sigma",
                                                                    "controller.leakage.sigma=1e-4"],
             "e-modification, κ = 1e-3": ["controller.leakage.mode=e-mod", "controller.leakage.kappa=1e-3"],
             "projection, ‖Ŵ‖ ≤ 200, ‖V̂‖ ≤ 20": ["controller.leakage.mode=projection", "controller.leakage.bound=200",
                                                   "controller.leakage.bound_hidden=20"],
             "projection, ‖Ŵ‖ ≤ 300, ‖V̂‖ ≤ 20": ["controller.leakage.mode=projection", "controller.leakage.bound=300",
                                                   "controller.leakage.bound_hidden=20"],
             "projection, ‖Ŵ‖ ≤ 300, ‖V̂‖ ≤ 20, exact (rate = inf)": [
                 "controller.leakage.mode=projection", "controller.leakage.bound=300",
                 "controller.leakage.bound_hidden=20", "controller.leakage.rate=inf"],
             "projection, ‖Ŵ‖ ≤ 20, ‖V̂‖ ≤ 20": ["controller.leakage.mode=projection", "controller.leakage.bound=20",
                                                  "controller.leakage.bound_hidden=20"]}
    lines = ["| leakage | ‖Ŵ‖ at 30, 120, 300, 600 s | ‖V̂‖ at 30, 120, 300, 600 s | x, y RMS over 400-600 s (mm) | "
             "peak, RMS effort (V) |\n| --- | --- | --- | --- | ---: |\n"]
    for label, sets in modes.items():
        r = timed(label, run_scenario, "mecanum-tlnac", ["sim.t_final=600", "sim.record_dt=1.0", *sets])
        idx = [int(np.searchsorted(r.t, s)) for s in (30.0, 120.0, 300.0, 600.0)]
        W = ", ".join(f"{r['norm_W'][i]:.3g}" for i in idx)
        V = ", ".join(f"{r['norm_V'][i]:.3g}" for i in idx)
        tr = r.metrics()["tracking"]
        lines.append(f"| {label} | {W} | {V} | {1e3 * tr['x']['rms_steady']:.3g}, "
                     f"{1e3 * tr['y']['rms_steady']:.3g} | {effort_text(r)} |\n")
    text = "".join(lines)
    print(text)
    return ("## Bounded weights over long runs (mecanum-tlnac, 600 s)\n\n"
            "`--set sim.t_final=600` with each `controller.leakage.mode` (networks/leakage.py; the slow test "
            "`tests/networks/test_leakage.py` checks the same runs):\n\n" + text + "\n"
            "The paper's laws (7b)–(7c) have no leakage and their weights drift without bound: the tracking error "
            "itself never excites every direction of Ŵ and V̂, and what it leaves integrates, and the tracking "
            "degrades with it. Each of the three options stops the drift; the projection at a bound near what the "
            "network needs (‖Ŵ‖ ≤ 200) tracks better than the paper's law did over its 30 s (the nominal table "
            "above), e-modification holds the weights and the error near the paper's, σ-modification pays for its "
            "constant leak with a bias. These 600 s runs are sensitive to rounding: when a weight burst comes moves "
            "with the compiled program's fusion of multiply-adds (the table is this build's). The projection bounds "
            "the drift, not the error: a bound well above the need (300) lets Ŵ drift up to it and the tracking "
            "degrade on the way, a bound below it (20) cripples the network. Its face must attract "
            "(leakage.rate, 100 1/s by default): the exact switching projection (rate = inf) does not keep the "
            "bound under fixed-step RK4 at Γ = 1500, each tangential step on the sphere adding to the norm.\n")


def lyapunov_section() -> str:
    base = ["controller.lyapunov.terms=velocity", "sim.t_final=10", "sim.record_dt=0.001", "sim.lyapunov_rate=true"]
    lines = ["| robust term | max V̇ at the records | steps where V rose | Σ rises | largest climb / max V |\n"
             "| --- | ---: | ---: | ---: | ---: |\n"]
    for label, eps in (("exact sign e_c/‖e_c‖ (robust.eps = 0)", 0.0), ("boundary layer, ε = 0.05", 0.05)):
        for name in ("wmr-torque-rbf-paper-gains", "wmr-torque-rbf"):
            r = timed(label, run_scenario, name, [*base, f"controller.robust.eps={eps}"])
            m = lyapunov_metrics(r["lyapunov"])
            delta = float(load_scenario(name).loop.controller.delta)
            lines.append(f"| {label}, δ = {delta:g} | {r['lyapunov_dot'].max():.3g} | "
                         f"{100 * np.mean(np.diff(r['lyapunov']) > 0):.0f} % | {m['rise']:.3g} | "
                         f"{m['rise_fraction']:.3g} |\n")
    text = "".join(lines)
    print(text)
    return ("## V growth as a metric: the exact sign law in RK4\n\n"
            "wmr-torque-rbf's velocity candidate V = ½e_cᵀMe_c + ½p̃ᵀΓ⁻¹p̃ over the first 10 s at dt = 1 ms, recorded "
            "every step with its exact rate (`metrics.lyapunov_metrics`; `neurotrack ablate` writes its "
            "`lyapunov.max_rise` and `lyapunov.rise_fraction` for every run):\n\n" + text + "\n"
            "With the paper's δ = 10 (> ‖d‖, so V̇ ≤ −e_cᵀK_De_c − (δ − ‖d − Ŵᵀφ‖)‖e_c‖ ≤ 0 in theory) and the "
            "exact sign law, V̇ ≤ 0 at every recorded state, yet V rises in about half of the steps: the sign term "
            "switches across e_c = 0 inside RK4's stages (chattering), an integration artefact the rate cannot show "
            "and the growth metric does. The boundary layer rises too, but by its own rate: inside the layer "
            "δ‖e_c‖²/(‖e_c‖ + ε) no longer dominates e_cᵀd (V̇ > 0 there, as the recorded rate says). With δ = 0.5 "
            "this candidate, which lacks the RBF's weight-error term (its ideal weights are unknown), is not a "
            "Lyapunov function of the loop: V̇ > 0 is allowed, and the mutation tests check the RBF's law on a plant "
            "whose disturbance the RBF represents exactly. "
            "In sampled mode `sim.lyapunov_rate = true` is refused (V has no rate when the controller's state jumps "
            "once a period); recorded once a period, the increments of `lyapunov` are its ΔV per period, which the "
            "same metric sums.\n")


HEADER = """# Does the network do the work? Ablations of the five papers' controllers

Produced by `python scripts/ablate_all.py` (issue 13): every table is `neurotrack ablate` or a batch of runs
over the same core, at the settings shown. **Network contribution** = steady-window error with the weights
frozen at their initial values (`learning-off`) / the error of the full law. The standard ablations (each
controller declares those that apply to it, `Controller.ablations`): `full`; `learning-off` (every learning rate
0); `network-removed` (the network's output term zero); `robust-off` (the robust term's gains 0);
`adaptation-off` (a parameter estimate frozen: torque-rbf's p̂); `baseline` (every learned term removed, the
robust term kept). An ablation that resolves to the same scenario as an earlier one is marked `(= that one)`
and not run twice. The headline error is `position.rms_steady` (x, y steady RMS combined, metres; the
pendulum: `q1.rms_steady`, rad), over each scenario's steady window. **Against the classical baselines**
(`--baselines`, issue 23): every classical law that can drive the scenario's plant runs beside the ablations
with its default gains on the same plant, reference and levels; `full ÷ best classical` is the paper's law's
error over the best of them (below 1: the paper's law wins). The baselines are not tuned here (nor, yet, in
the league); `computed-torque-oracle` is handed the true plant, a non-deployable bound, never "best". Beside
every error stands what it cost (issue 25): the run's largest input |u| (peak) and its RMS effort
sqrt(Σ INPUT.rms²), in the plant's input unit (N m, or V on the Mecanum robots). The robots run at their actuator
limits (each scenario's `[notes] limits`: ±2 N m on the MLP paper's robot, ±98 / ±49 N m on the pendulum, ...), so
a peak equal to the limit is an input that saturated.

Summary at the nominal level:

{summary}
**The league** ([league.md](league.md), `neurotrack league`) asks the same of every law on every robot, under seven
conditions and five references with seeds: each neural law against the best classical law of each cell:

<!-- league: generated by scripts/league_docs.py; tests/test_docs_league.py checks it -->
{league}<!-- /league -->
"""


def league_block() -> str:
    """The league's quote (``scripts/league_docs.py`` writes the same), from docs/league/league.parquet."""
    rows = Path(__file__).resolve().parent.parent / "docs" / "league" / "league.parquet"
    if not rows.is_file():
        return ""
    import pandas as pd

    from neurotrack.workflows.league.outputs import claims
    from neurotrack.workflows.league.stats import cell_table

    return claims(cell_table(pd.read_parquet(rows)))


def summary_rows(texts: dict[str, tuple[float, dict | None]]) -> str:
    rows = ("| scenario | network contribution (nominal) | verdict | full ÷ best classical (nominal) |\n"
            "| --- | ---: | --- | ---: |\n")
    for name, (r, best) in texts.items():
        verdict = ("the network does the work" if r >= 2 else
                   "the network makes it worse (a negative result, below)" if r < 0.5 else
                   "the learning does not matter (a negative result, below)")
        against = f"{best['ratio']:.3g} ({best['law']})" if best else "–"
        rows += f"| {name} | {r:.3g}× | {verdict} | {against} |\n"
    return rows


# The document's sections in order: key (for --only), the heading it starts with, what writes it.
SECTIONS = ("main", "robust", "delta", "ranges", "wheels", "pendulum", "convergence", "lyapunov", "leakage")
HEADINGS = {
    "main": "## The six default scenarios, at every level",
    "robust": "## With drawn robots: ",
    "delta": "## wmr-torque-rbf: the robust gain δ decides whether the RBF matters",
    "ranges": "## Over a range of disturbance sizes",
    "wheels": "## mecanum-tlnac-wheels: the firmware's learning rate against the robot's log",
    "pendulum": "## pendulum-rnn-pi: ",
    "convergence": "## Do the estimates converge?",
    "lyapunov": "## V growth as a metric: the exact sign law in RK4",
    "leakage": "## Bounded weights over long runs (mecanum-tlnac, 600 s)",
}
FOOTER = re.compile(r"\n*_Generated in .*_\n*$", re.S)


def old_sections(doc: Path) -> tuple[str, dict[str, str]]:
    """The existing document's preamble (title and summary) and its sections by key (--only keeps them)."""
    text = FOOTER.sub("\n", doc.read_text()) if doc.exists() else ""
    blocks = re.split(r"(?m)^(?=## )", text)
    found = {}
    for block in blocks[1:]:
        for key, head in HEADINGS.items():
            if block.startswith(head):
                found[key] = block.rstrip("\n") + "\n"
    return blocks[0].rstrip("\n") + "\n", found


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent.parent / "docs" / "ablations.md")
    ap.add_argument("--robust", type=int, default=0, help="drawn robots per cell of the main tables (0: nominal)")
    ap.add_argument("--vary", action="append", default=[], help="--vary of --robust (default: each [tune] robust)")
    ap.add_argument("--skip-long", action="store_true", help="skip the 600 s leakage runs")
    ap.add_argument("--only", default="", help=f"comma-separated sections to run again ({', '.join(SECTIONS)}); "
                                               "the others are kept from --out as they are")
    args = ap.parse_args()
    only = [k.strip() for k in args.only.split(",") if k.strip()] or list(SECTIONS)
    unknown = sorted(set(only) - set(SECTIONS))
    if unknown:
        ap.error(f"--only: unknown section(s) {', '.join(unknown)} (known: {', '.join(SECTIONS)})")
    if args.skip_long and "leakage" in only and args.only:
        ap.error("--only leakage with --skip-long: nothing to run")
    img = args.out.parent / "img"
    img.mkdir(parents=True, exist_ok=True)
    preamble, kept = old_sections(args.out)
    missing = [k for k in SECTIONS if k not in only and k not in kept and not (k == "leakage" and args.skip_long)]
    if missing:
        ap.error(f"--only: {args.out} has no section {', '.join(missing)} to keep: run it too")
    t0 = time.perf_counter()
    writers = {"robust": lambda: robust_section(8), "delta": lambda: delta_table(img), "ranges": ranges,
               "wheels": wheels_table, "pendulum": pendulum_section, "convergence": lambda: convergence_section(img),
               "lyapunov": lyapunov_section, "leakage": leakage_table}
    parts = {}
    if "main" in only:
        body, nominal = main_tables(args.robust, args.vary)
        preamble, parts["main"] = HEADER.format(summary=summary_rows(nominal), league=league_block()), body
    for key in SECTIONS[1:]:
        if key == "leakage" and args.skip_long:
            continue
        parts[key] = writers[key]() if key in only else kept[key]
    ran = "" if set(only) == set(SECTIONS) else f" --only {','.join(k for k in SECTIONS if k in only)}"
    if "main" not in only:
        parts["main"] = kept["main"]
    out = [preamble] + [parts[k] for k in SECTIONS if k in parts]
    out.append(f"\n_Generated in {time.perf_counter() - t0:.0f} s by `python scripts/ablate_all.py"
               f"{f' --robust {args.robust}' if args.robust else ''}{ran}`._\n")
    args.out.write_text("\n".join(out))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
