"""Build and run an exported C controller: on the host (gcc, loaded through ``ctypes``) and on an AVR (avr-gcc,
``avr-size``, simavr at 16 MHz). The tests, ``scripts/firmware_table.py`` and ``neurotrack replay-log`` use it.
"""

from __future__ import annotations

import ctypes
import json
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

from neurotrack.infra.errors import ConfigError

HOST_FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror")
AVR_FLAGS = ("-std=c99", "-Os", "-Wall", "-Wextra", "-Werror", "-ffunction-sections", "-fdata-sections",
             "-fstack-usage", "-Wl,--gc-sections")
F_CPU = 16_000_000
CHIPS = {  # flash, RAM in bytes
    "atmega328p": (32 * 1024, 2 * 1024),
    "atmega1284p": (128 * 1024, 16 * 1024),
    "atmega2560": (256 * 1024, 8 * 1024),
}
CTYPE = {"float32": ctypes.c_float, "int32": ctypes.c_int32, "uint32": ctypes.c_uint32, "bool": ctypes.c_uint8,
         "int8": ctypes.c_int8, "uint8": ctypes.c_uint8, "int16": ctypes.c_int16, "uint16": ctypes.c_uint16}


def missing_tools(*tools: str) -> list[str]:
    return [t for t in tools if shutil.which(t) is None]


def _run(cmd: list[str], what: str, timeout: float = 300) -> subprocess.CompletedProcess:
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0:
        first = next((ln for ln in (r.stderr or r.stdout).splitlines() if "error" in ln), (r.stderr or "?")[:200])
        raise ConfigError(f"{what}: {cmd[0]} failed ({first.strip()})")
    return r


def build_host(export_dir: Path, out: Path | None = None, cc: str = "gcc") -> Path:
    """The exported source compiled into a shared library (``HOST_FLAGS``, warnings are errors)."""
    export_dir = Path(export_dir)
    info = json.loads((export_dir / "export.json").read_text())
    out = Path(out) if out is not None else export_dir / "libcontroller.so"
    _run([cc, *HOST_FLAGS, "-fPIC", "-shared", "-o", str(out), str(export_dir / info["c"]["source"]), "-lm"],
         f"host build of {info['scenario']}")
    return out


class HostController:
    """An exported controller loaded from its shared library: ``step(y, t) -> u`` as the C calls it."""

    def __init__(self, lib_path: Path, info: dict[str, Any]) -> None:
        self.info = info
        p = info["prefix"]
        self.lib = ctypes.CDLL(str(lib_path))
        fields = [(f["member"], CTYPE[f["dtype"]] * int(np.prod(f["shape"], dtype=int)))
                  for f in info["state"] if int(np.prod(f["shape"], dtype=int))] or [("unused_", ctypes.c_uint8)]
        self.State = type("State", (ctypes.Structure,), {"_fields_": fields})
        self.ny, self.nu = len(info["measurement"]["names"]), len(info["input"]["names"])
        self._init = getattr(self.lib, f"{p}init")
        self._step = getattr(self.lib, f"{p}step")
        self._step.restype = ctypes.c_int
        self._step.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_float, ctypes.c_void_p]
        size = getattr(self.lib, f"{p}state_size")
        size.restype = ctypes.c_size_t
        self.state_size = int(size())
        assert self.state_size == ctypes.sizeof(self.State), (self.state_size, ctypes.sizeof(self.State))
        self.s = self.State()
        self._y = np.zeros(self.ny, np.float32)
        self._u = np.zeros(self.nu, np.float32)
        self.reset()

    def reset(self) -> None:
        self._init(ctypes.byref(self.s))

    def step(self, y: Any, t: float) -> tuple[int, np.ndarray]:
        """(the return code, u as float32) of one call; the state advances only when the code is 0."""
        self._y[:] = np.asarray(y, np.float32)
        rc = self._step(ctypes.byref(self.s), self._y.ctypes.data, ctypes.c_float(np.float32(t)),
                        self._u.ctypes.data)
        return int(rc), self._u.copy()

    @property
    def state_words(self) -> np.ndarray:
        """The state struct as little-endian 32-bit words (as the AVR replay prints it)."""
        raw = bytes(self.s)
        return np.frombuffer(raw[: len(raw) // 4 * 4], "<u4").copy()

    @property
    def state(self) -> dict[str, np.ndarray]:
        """The C state by the runtime's leaf names (``ctrl.W``, ``ref``), copies."""
        out = {}
        for f in self.info["state"]:
            shape = tuple(f["shape"])
            if int(np.prod(shape, dtype=int)):
                out[f["name"]] = np.ctypeslib.as_array(getattr(self.s, f["member"])).reshape(shape).copy()
            else:
                out[f["name"]] = np.zeros(shape, np.dtype(f["dtype"]))
        return out


# --- AVR ---------------------------------------------------------------------------------------------------------

def build_avr(sources: list[Path], out: Path, mcu: str = "atmega328p", defines: tuple[str, ...] = (),
              include: tuple[Path, ...] = ()) -> Path:
    """An AVR ELF from ``sources`` (``AVR_FLAGS``, ``-mmcu``, 16 MHz); the ``.su`` stack files beside it."""
    out = Path(out)
    cmd = ["avr-gcc", *AVR_FLAGS, f"-mmcu={mcu}", f"-DF_CPU={F_CPU}UL", *(f"-D{d}" for d in defines),
           *(f"-I{i}" for i in include), "-o", str(out), *map(str, sources), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=out.parent)
    if r.returncode != 0:
        first = next((ln for ln in r.stderr.splitlines() if "error" in ln), r.stderr[:200])
        raise ConfigError(f"avr build of {out.name}: avr-gcc failed ({first.strip()})")
    return out


def avr_size(elf: Path) -> dict[str, int]:
    """Section sizes of an AVR ELF: flash = .text + .data, static RAM = .data + .bss (``avr-size -A``)."""
    r = _run(["avr-size", "-A", str(elf)], "avr-size")
    sec = {}
    for line in r.stdout.splitlines():
        m = re.match(r"^\.(\w+)\s+(\d+)", line)
        if m:
            sec[m.group(1)] = int(m.group(2))
    text, data, bss = sec.get("text", 0), sec.get("data", 0), sec.get("bss", 0)
    return {"text": text, "data": data, "bss": bss, "flash": text + data, "static_ram": data + bss}


def stack_usage(directory: Path, functions: tuple[str, ...], sources: list[Path]) -> dict[str, int]:
    """Frame bytes of ``functions`` from gcc's ``-fstack-usage`` files of ``sources`` (``NAME.su`` in
    ``directory``, where the build ran)."""
    out: dict[str, int] = {}
    for su in (Path(directory) / f"{Path(src).stem}.su" for src in sources):
        for line in su.read_text().splitlines():
            parts = line.split("\t")
            if len(parts) >= 2:
                fn = parts[0].rsplit(":", 1)[-1]
                if fn in functions:
                    out[fn] = int(parts[1])
    return out


def simavr(elf: Path, mcu: str = "atmega328p", timeout: float = 300) -> str:
    """What the program writes to USART0 when run in simavr at 16 MHz (it ends with ``cli(); sleep_cpu()``)."""
    r = subprocess.run(["simavr", "-m", mcu, "-f", str(F_CPU), str(elf)], capture_output=True, text=True,
                       timeout=timeout)
    return r.stdout + r.stderr
