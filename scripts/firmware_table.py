"""The table of docs/firmware.md: every default scenario's law exported to C, built for the ATmega328p (avr-gcc
-Os), its flash and RAM (avr-size; RAM = .data + .bss + the stack frames of main and nt_step from -fstack-usage +
32 B), the cycles of a step in simavr at 16 MHz (Timer1), their share of the law's control period, and whether it
fits; for a law that does not, the smallest AVR that does (ATmega2560: 8 KB RAM, then ATmega1284p: 16 KB), and
the Cortex-M4 sizes (arm-none-eabi-gcc -Os -mcpu=cortex-m4 -mfloat-abi=hard) where that compiler is installed.

    python scripts/firmware_table.py            # prints the table
    python scripts/firmware_table.py --write    # and puts it into docs/firmware.md between its markers

The cycles are of steps on the scenario's initial measurement (three periods from t = 0; the per-wheel law: every
period of the shipped log, the largest).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.runtime.layout import measurement_layout
from neurotrack.scenarios import load_scenario
from neurotrack.workflows import explog
from neurotrack.workflows.export import c_build
from neurotrack.workflows.export.chip import log_rows, run_rows, sizes
from neurotrack.workflows.export.to_c import default_scenarios, write_c

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "firmware.md"
BEGIN, END = "<!-- firmware-table: begin (scripts/firmware_table.py --write) -->", "<!-- firmware-table: end -->"
LARGER = ("atmega2560", "atmega1284p")


def cortex_m4(directory: Path, info: dict) -> dict | None:
    if c_build.missing_tools("arm-none-eabi-gcc", "arm-none-eabi-size"):
        return None
    directory = directory / "m4"  # its .su files apart from the AVR's
    directory.mkdir(exist_ok=True)
    obj = directory / "m4.o"
    subprocess.run(["arm-none-eabi-gcc", "-std=c99", "-Os", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard",
                    "-mfpu=fpv4-sp-d16", "-Wall", "-Wextra", "-Werror", "-fstack-usage", "-ffunction-sections",
                    "-c", "-o", str(obj), str(directory.parent / info["c"]["source"])], check=True, cwd=directory)
    out = subprocess.run(["arm-none-eabi-size", "-A", str(obj)], capture_output=True, text=True, check=True).stdout
    sec: dict[str, int] = {}
    for line in out.splitlines():
        m = re.match(r"^\.(text|rodata|data|bss)\S*\s+(\d+)", line)
        if m:
            sec[m.group(1)] = sec.get(m.group(1), 0) + int(m.group(2))
    frame = 0
    for line in (directory / "m4.su").read_text().splitlines():
        if line.split("\t")[0].endswith(f":{info['prefix']}step"):
            frame = int(line.split("\t")[1])
    return {"flash": sec.get("text", 0) + sec.get("rodata", 0) + sec.get("data", 0),
            "ram": sec.get("data", 0) + sec.get("bss", 0) + frame}


def measure(name: str, root: Path) -> dict:
    sc = load_scenario(name)
    d = root / name
    d.mkdir()
    firmware = bool(sc.loop.controller.firmware_replay)
    info = write_c(sc, d, target="avr" if firmware else "host")
    ts = float(info["sample_time"])
    if firmware:
        log = explog.load_log(volts_per_count=float(sc.loop.plant.supply) / explog.PWM_RANGE[1])
        rows, times = log_rows(sc, log.speeds), np.asarray(log.t, np.float32)
    else:
        plant = sc.loop.plant
        y0 = measurement_layout(plant).flatten(plant.measure(plant.initial_state()))
        rows, times = np.tile(y0, (3, 1)).astype(np.float32), np.float32(ts) * np.arange(3, dtype=np.float32)
    row = {"scenario": name, "law": info["controller"], "sample_time": ts, "state_floats": sum(
        int(np.prod(s["shape"])) for s in info["state"]), "m4": cortex_m4(d, info)}
    sources = [d / info["c"]["source"], d / "main.c" if firmware else _bench_main(d, info)]
    for mcu in ("atmega328p", *LARGER):
        probe = c_build.build_avr(sources, d / f"probe-{mcu}.elf", mcu)
        size = sizes(probe, d, info["prefix"], mcu, sources)
        row.setdefault("fit", {})[mcu] = size
        if not size["fits"]:
            row.setdefault("misses", []).append((mcu, size))
            continue
        try:
            ran = run_rows(info, d, rows, times, mcu)
        except ConfigError:  # the timing harness does not fit beside it: measure on the next chip
            row.setdefault("misses", []).append((mcu, size))
            continue
        row.update(mcu=mcu, size=size, cycles=int(ran["cycles"].max()), rc=int(ran["rc"].max()))
        break
    return row


def _bench_main(d: Path, info: dict) -> Path:
    """A main that only calls the controller once (for the sizes of a law that has no firmware main.c)."""
    p = info["prefix"]
    path = d / "size_main.c"
    path.write_text(f"""#include "{info['c']['file']}"
static {p}state state;
int main(void) {{
    float y[{p.upper()}NY] = {{0}}, u[{p.upper()}NU];
    {p}init(&state);
    for (;;) {p}step(&state, y, 0.0f, u);
}}
""")
    return path


def table(rows: list[dict]) -> str:
    head = ("| scenario (law) | period | state floats | flash (B) | RAM (B) | cycles/step | µs at 16 MHz | "
            "share of period | fits the 328p | smallest AVR that fits | Cortex-M4 flash / RAM (B) |")
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        m4 = f"{r['m4']['flash']} / {r['m4']['ram']}" if r.get("m4") else "—"
        if "size" not in r:
            lines.append(f"| {r['scenario']} ({r['law']}) | {r['sample_time'] * 1e3:g} ms | {r['state_floats']} | "
                         "none of " + ", ".join(m for m, _ in r["misses"]) + " | | | | | | no | " + m4 + " |")
            continue
        s, us = r["fit"]["atmega328p"], r["cycles"] / 16.0
        share = us * 1e-6 / r["sample_time"]
        memory = s["fits"]
        fits = "yes" if memory and share < 1 else "no: time" if memory else (
            "no: " + ("flash" if s["flash"] > c_build.CHIPS["atmega328p"][0] else "RAM"))
        smallest = "atmega328p" if memory else next((m for m in LARGER if r["fit"].get(m, {}).get("fits")), "none")
        if share >= 1:
            smallest += " (memory; no 16 MHz AVR in time)"
        where = "" if r["mcu"] == "atmega328p" else f" (timed on the {r['mcu']})"
        lines.append(f"| {r['scenario']} ({r['law']}) | {r['sample_time'] * 1e3:g} ms | {r['state_floats']} | "
                     f"{s['flash']:,} | {s['ram']:,} | {r['cycles']:,}{where} | {us:,.0f} | {share:.1%} | {fits} | "
                     f"{smallest} | {m4} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="put the table into docs/firmware.md")
    ap.add_argument("names", nargs="*", help="scenarios (default: every default scenario)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        rows = []
        for name in args.names or default_scenarios():
            rows.append(measure(name, Path(tmp)))
            print(json.dumps({k: v for k, v in rows[-1].items()}, default=str), file=sys.stderr)
    text = table(rows)
    print(text)
    if args.write:
        doc = DOC.read_text()
        a, b = doc.index(BEGIN) + len(BEGIN), doc.index(END)
        DOC.write_text(doc[:a] + "\n" + text + "\n" + doc[b:])


if __name__ == "__main__":
    main()
