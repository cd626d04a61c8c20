"""Replay: a simulated Mecanum run next to the Nexus robot's experiment log (López & Llama).

Runs the scenario (default ``mecanum-tlnac-wheels``), overlays simulated and measured wheel speeds and
PWM over time (``replay_overlay.png``), and tabulates per wheel the RMS difference sim − log and the
steady-state means of both (``replay_table.csv``; everything, with the pose from the log's forward
kinematics and the controller replayed on the logged speeds, in ``replay.json``).

The log may be a ROS 2 recording (``--log run.mcap``, ``explog.load_recording``); the simulation then covers
the recording (``sim.t_final`` = its last sample, down to a whole ``record_dt``, unless ``--set sim.t_final=…``
says otherwise).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.results.runner import run_scenario
from neurotrack.scenarios import load_scenario
from neurotrack.workflows import explog

COLUMNS = (("wheel", "wheel"), ("speed_rms_diff", "ω rms sim−log"), ("speed_ss_sim", "ω ss sim"),
           ("speed_ss_log", "ω ss log"), ("rise90_sim", "t90 sim"), ("rise90_log", "t90 log"),
           ("pwm_rms_diff", "PWM rms sim−log"), ("pwm_ss_sim", "PWM ss sim"), ("pwm_ss_log", "PWM ss log"),
           ("pwm_replay_rms_diff", "PWM rms replay−log"), ("pwm_chip_rms_diff", "PWM rms chip−log"),
           ("pwm_chip_replay_max_diff", "PWM max |chip−replay|"))


def replay(scenario: str, overrides: list[str], log_path: str | None, chip: Path | None = None) -> dict[str, Any]:
    """Run the scenario and compare it with the log; the figures' data and the table as a dict. ``chip``: a
    directory to export the firmware law's C into and replay the log through it on a simulated ATmega328p
    (simavr; ``workflows.export.chip``), its PWM beside the logged and the replayed."""
    sc = load_scenario(scenario, overrides)
    plant = sc.loop.plant
    if not plant.log_replay:
        raise ConfigError(f"plant.kind: replay-log compares a Mecanum robot, not '{plant.kind}'")
    log = explog.load_log(log_path, volts_per_count=float(plant.supply) / explog.PWM_RANGE[1])
    if log.recorded:  # the run covers the recording (whole record_dt), the user's sim.t_final (later) wins
        record_dt = sc.loop.sim.record_dt
        t_final = max(1, int(np.floor(log.t[-1] / record_dt + 1e-9))) * record_dt
        sc = load_scenario(scenario, [("sim.t_final", float(t_final)), *overrides])
        plant = sc.loop.plant
    res = run_scenario(sc)
    t_steady = res.steady_window[0]
    speeds = np.stack([res[f"w{i}"] for i in explog.WHEELS], axis=1)
    volts_per_count = float(plant.supply) / explog.PWM_RANGE[1]
    pwm = explog.sim_pwm(res.signals, volts_per_count)
    rows = explog.compare(res.t, speeds, pwm, log, t_steady)
    replayed = on_chip = None
    if chip is not None and not sc.loop.controller.firmware_replay:
        raise ConfigError(f"--chip: {sc.loop.controller.kind} is not a per-wheel firmware law")
    if sc.loop.controller.firmware_replay:
        replayed = explog.replay_controller(sc.loop, log)
        for i, row in enumerate(rows):
            row["pwm_replay_rms_diff"] = float(np.sqrt(np.mean((replayed[:, i] - log.pwm[:, i]) ** 2)))
    if chip is not None:
        from neurotrack.workflows.export.chip import replay_log_on_chip

        on_chip = replay_log_on_chip(sc, log, chip)
        for i, row in enumerate(rows):
            row["pwm_chip_rms_diff"] = float(np.sqrt(np.mean((on_chip["pwm"][:, i] - log.pwm[:, i]) ** 2)))
            row["pwm_chip_replay_max_diff"] = float(np.max(np.abs(on_chip["pwm"][:, i] - replayed[:, i])))
    ref = explog.reference_pose(sc.loop.reference, log.t)
    pose_log = explog.log_pose(log, plant)
    m = res.metrics()["tracking"]
    pose = {"log_forward_kinematics": explog.pose_rms(ref - pose_log, log.t, t_steady),
            "sim": {n: {"rms": m[n]["rms"], "rms_steady": m[n]["rms_steady"]} for n in ("x", "y", "theta")}}
    return {"scenario": sc.name, "log": log.source, "log_scenario": log.scenario, "log_gain_G": log.gain,
            "steady_from_s": t_steady,
            "diverged": res.diverged, "wheels": rows, "pose_rms": pose,
            "log_power_check": explog.shaft_power_check(log, plant, t_steady),
            **({"chip": {"mcu": on_chip["size"]["mcu"], "firmware": on_chip["firmware"],
                         "cycles_per_step_max": int(on_chip["cycles"].max()),
                         "cycles_per_step_mean": float(on_chip["cycles"].mean())}} if on_chip else {}),
            "_plot": {"t_sim": res.t, "speeds_sim": speeds, "pwm_sim": pwm, "t_log": log.t,
                      "speeds_log": log.speeds, "pwm_log": log.pwm, "pwm_replay": replayed,
                      "pwm_chip": None if on_chip is None else on_chip["pwm"]},
            "_result": res}


def plot_overlay(data: dict[str, Any], path: Path, t_max: float | None = None) -> Path:
    """4 × 2 panels: wheel speed and PWM of each wheel, simulated vs measured (and replayed)."""
    import matplotlib.pyplot as plt

    p = data["_plot"]
    fig, axes = plt.subplots(4, 2, figsize=(11, 9), sharex=True)
    for i in range(4):
        a, b = axes[i]
        a.plot(p["t_sim"], p["speeds_sim"][:, i], "C1-", lw=0.8, alpha=0.8, label="sim")
        a.plot(p["t_log"], p["speeds_log"][:, i], "k-", lw=0.8, label="log")
        a.set_ylabel(f"ω{i + 1} (rad/s)")
        b.plot(p["t_sim"], p["pwm_sim"][:, i], "C1-", lw=0.8, alpha=0.8, label="sim")
        b.plot(p["t_log"], p["pwm_log"][:, i], "k-", lw=0.8, label="log")
        if p["pwm_replay"] is not None:
            b.plot(p["t_log"], p["pwm_replay"][:, i], "C2--", lw=0.8, label="controller on logged ω")
        if p.get("pwm_chip") is not None:
            b.plot(p["t_log"], p["pwm_chip"][:, i], "C3:", lw=1.0, label="ATmega328p (simavr) on logged ω")
        b.set_ylabel(f"PWM{i + 1} (counts)")
        for ax in (a, b):
            ax.grid(True, alpha=0.3)
            if t_max is not None:
                ax.set_xlim(0.0, t_max)
    axes[0, 0].legend(fontsize=8)
    axes[0, 1].legend(fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    fig.suptitle(f"{data['scenario']} (sim) vs the robot's log (the log's G column: {data['log_gain_G']:g})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_outputs(data: dict[str, Any], out: Path, plots: bool) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    keys = [k for k, _ in COLUMNS if any(k in r for r in data["wheels"])]
    keys += [k for k in data["wheels"][0] if k not in keys]
    table = out / "replay_table.csv"
    with open(table, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(data["wheels"])
    js = out / "replay.json"
    js.write_text(json.dumps({k: v for k, v in data.items() if not k.startswith("_")}, indent=2))
    written = [table, js]
    written += data["_result"].save(out / "sim", plots=plots)
    if plots:
        written.append(plot_overlay(data, out / "replay_overlay.png"))
        written.append(plot_overlay(data, out / "replay_overlay_start.png", t_max=3.0))
    return written


