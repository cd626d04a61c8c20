"""The exported C on a simulated AVR: sizes of the firmware, cycles of a step, and the robot's log replayed
through the chip (``neurotrack replay-log --chip``, the tests, ``scripts/firmware_table.py``).

The chip reads the same measurement rows as the host: for the log, the scenario's initial measurement with the
logged wheel speeds in place of the wheel rates (``explog.replay_controller``'s input), at the logged times.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.runtime.layout import measurement_layout
from neurotrack.scenarios.loader import Scenario
from neurotrack.workflows.export import c_build
from neurotrack.workflows.export.c_avr import parse_replay, replay_main
from neurotrack.workflows.export.to_c import write_c

TOOLS = ("avr-gcc", "avr-size", "simavr")
STACK_MARGIN = 32  # bytes beyond the frames of main and nt_step: libm's calls, the return addresses, the ISR


def require_tools() -> None:
    missing = c_build.missing_tools(*TOOLS)
    if missing:
        raise ConfigError(f"the AVR toolchain is missing ({', '.join(missing)}): apt-get install gcc-avr avr-libc "
                          "simavr")


def log_rows(sc: Scenario, speeds: np.ndarray) -> np.ndarray:
    """Measurement rows (float32): the scenario's initial measurement with the wheel rates replaced by ``speeds``."""
    plant = sc.loop.plant
    layout = measurement_layout(plant)
    y0 = layout.flatten(plant.measure(plant.initial_state()))
    rows = np.tile(y0, (len(speeds), 1))
    first = list(layout.names).index("w1")
    rows[:, first:first + 4] = speeds
    return rows.astype(np.float32)


def export_for_chip(sc: Scenario, out_dir: Path, target: str = "avr") -> dict[str, Any]:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return write_c(sc, out_dir, target=target)


def sizes(elf: Path, directory: Path, prefix: str, mcu: str, sources: list[Path]) -> dict[str, Any]:
    """Flash, static RAM, stack frames (of ``main`` and the step, from ``sources``' ``-fstack-usage`` files) and
    the RAM they add up to, and whether that fits ``mcu``."""
    s = c_build.avr_size(elf)
    frames = c_build.stack_usage(directory, ("main", f"{prefix}step"), sources)
    ram = s["static_ram"] + sum(frames.values()) + STACK_MARGIN
    flash_max, ram_max = c_build.CHIPS[mcu]
    return {**s, "frames": frames, "ram": ram, "mcu": mcu, "fits": s["flash"] <= flash_max and ram <= ram_max}


def run_rows(info: dict[str, Any], directory: Path, rows: np.ndarray, times: np.ndarray, mcu: str = "atmega328p",
             timeout: float = 600) -> dict[str, Any]:
    """The controller in ``directory`` stepped on ``rows`` in simavr: ``{"u", "rc", "cycles", "size"}``."""
    require_tools()
    directory = Path(directory)
    (directory / "replay_main.c").write_text(replay_main(info, rows, times))
    sources = [directory / "replay_main.c", directory / info["c"]["source"]]
    elf = c_build.build_avr(sources, directory / f"replay-{mcu}.elf", mcu)
    out = parse_replay(c_build.simavr(elf, mcu, timeout), len(info["input"]["names"]))
    if len(out["u"]) != len(rows):
        raise ConfigError(f"simavr: {len(out['u'])} of {len(rows)} steps ran on the {mcu} (a crash: the stack "
                          "ran into the data?)")
    return {**out, "size": sizes(elf, directory, info["prefix"], mcu, sources)}


def firmware_size(directory: Path, info: dict[str, Any], mcu: str = "atmega328p") -> dict[str, Any]:
    """Sizes of the shipped ``main.c`` firmware built with the controller."""
    require_tools()
    directory = Path(directory)
    sources = [directory / "main.c", directory / info["c"]["source"]]
    elf = c_build.build_avr(sources, directory / f"fw-{mcu}.elf", mcu)
    return sizes(elf, directory, info["prefix"], mcu, sources)


def counts(u: np.ndarray, sc: Scenario) -> np.ndarray:
    """Inputs (volts) back to PWM counts, as the firmware's main.c rounds them."""
    ctrl = sc.loop.controller
    c = np.asarray(u, np.float32) * np.float32(float(ctrl.pwm_max) / float(ctrl.volts_at_max))
    return np.where(c < 0, c - np.float32(0.5), c + np.float32(0.5)).astype(np.int32).astype(float)


def replay_log_on_chip(sc: Scenario, log: Any, directory: Path, mcu: str = "atmega328p") -> dict[str, Any]:
    """The log's wheel speeds through the exported firmware law on a simulated ``mcu``: ``{"pwm" (N × 4 counts),
    "u", "cycles", "size", "firmware"}``."""
    require_tools()
    info = export_for_chip(sc, directory)
    ran = run_rows(info, Path(directory), log_rows(sc, log.speeds), np.asarray(log.t, np.float32), mcu)
    fw = firmware_size(Path(directory), info, mcu)
    (Path(directory) / "chip.json").write_text(json.dumps({"size": ran["size"], "firmware": fw,
                                                           "cycles_max": int(ran["cycles"].max())}, indent=2))
    return {**ran, "pwm": counts(ran["u"], sc), "firmware": fw}
