"""The controller's period as C99 (``neurotrack export --format c``): a header and a source with no heap, no
mutable globals and no library beyond ``<math.h>``, ``<stdint.h>`` and ``<stddef.h>`` (and, on an AVR,
``<avr/pgmspace.h>`` to keep the constants in flash).

The C is emitted from the jaxpr of the runtime's own per-call program (``sim.period``: ``control`` — the
controller's step, ``plant.saturate`` and its discrete ``update``, the pieces the ONNX/StableHLO step is made
of — and ``reference_period``, the reference's own state moved over the period), traced in float32 with every
parameter-only value folded into a constant (``c_emit``). ``nt_step`` has ``ControllerRuntime.step``'s contract:
u saturated, the state (weights, estimates, integrators, the reference's state) advanced by one sample time,
and a non-zero return with the state kept when an output or the new state is not finite.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import numpy as np

from neurotrack.infra.errors import ConfigError
from neurotrack.references.base import RefView
from neurotrack.runtime import state_file
from neurotrack.runtime.controller_runtime import require_deployable, sampled
from neurotrack.runtime.initial import initial_state
from neurotrack.runtime.layout import MeasurementLayout, measurement_layout
from neurotrack.runtime.units import input_unit, measurement_unit
from neurotrack.scenarios.loader import Scenario
from neurotrack.sim.closed_loop import ClosedLoop
from neurotrack.sim.period import control, reference_period
from neurotrack.sim.simulate import to_precision
from neurotrack.workflows.export.c_emit import CTYPES, Emitter, UnsupportedError, Val, c_literal
from neurotrack.workflows.export.tensors import nested_list

PRECISION = "float32"
TARGETS = ("host", "avr")
_PREFIX = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass
class Field:
    """One leaf of the runtime's state: its name (``ctrl.W``), C member, shape and dtype."""

    name: str
    member: str
    shape: tuple[int, ...]
    dtype: str

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=int))


@dataclass
class PeriodProgram:
    """The runtime's per-call program of a scenario as a closed jaxpr over (state leaves..., y, t)."""

    scenario: Scenario
    loop: ClosedLoop  # sampled
    layout: MeasurementLayout
    closed: Any
    fields: list[Field]
    initial: dict[str, np.ndarray]  # by field name

    @property
    def law(self) -> str:
        return str(self.scenario.table["controller"]["kind"])


def _member(name: str, taken: set[str]) -> str:
    m = re.sub(r"[^A-Za-z0-9_]", "_", name)
    m = m if re.match(r"[A-Za-z_]", m) else f"s_{m}"
    while m in taken:
        m += "_"
    taken.add(m)
    return m


def period_program(sc: Scenario) -> PeriodProgram:
    """Trace ``sc``'s runtime period (float32) into a closed jaxpr (one-line ConfigError for an oracle)."""
    require_deployable(sc)
    loop = sampled(sc.loop)
    loop32 = jax.tree_util.tree_map(np.asarray, to_precision(loop, PRECISION))
    s0 = initial_state(loop, PRECISION)
    named = state_file.named_leaves(s0)
    leaves, treedef = jax.tree_util.tree_flatten(s0)
    taken: set[str] = set()
    fields = [Field(n, _member(n, taken), tuple(a.shape), np.dtype(a.dtype).name) for n, a in named.items()]
    bad = [f.name for f in fields if f.dtype not in CTYPES]
    if bad:
        raise ConfigError(f"export --format c: {sc.name}'s state {', '.join(bad)} has a type C does not get")
    layout = measurement_layout(loop.plant)
    n = len(leaves)

    def fn(*args: Any) -> tuple:
        with jax.ensure_compile_time_eval():  # parameter-only values become constants, as in the runtime
            state = jax.tree_util.tree_unflatten(treedef, list(args[:n]))
            y, t = layout.to_dict(args[n]), args[n + 1]
            u, ctrl, _ = control(loop32, state["ctrl"], y, RefView(loop32.reference, state["ref"], t))
            nxt = {"ctrl": ctrl, "ref": reference_period(loop32, state["ref"], t)}
            return (u, *jax.tree_util.tree_leaves(nxt))

    specs = [jax.ShapeDtypeStruct(np.shape(x), np.asarray(x).dtype) for x in leaves]
    specs += [jax.ShapeDtypeStruct((layout.size,), np.float32), jax.ShapeDtypeStruct((), np.float32)]
    with jax.enable_x64(False):
        closed = jax.make_jaxpr(fn)(*specs)
    return PeriodProgram(sc, loop, layout, closed, fields, dict(named))


def load_initial(prog: PeriodProgram, path: str | Path) -> dict[str, np.ndarray]:
    """The initial state from a ``ControllerRuntime.save_state`` file, checked against the program's fields."""
    arrays, meta = state_file.load(path)
    where = f"--state {path} (scenario {meta.get('scenario', '?')})"
    return state_file.fitted(arrays, {f.name: f for f in prog.fields}, where)


def c_string(s: str) -> str:
    out = []
    for b in s.encode():
        c = chr(b)
        out.append(f"\\{b:03o}" if b >= 128 or b < 32 or c in '"\\?' else c)
    return '"' + "".join(out) + '"'


def _comment(s: str) -> str:
    return s.replace("*/", "* /")


@dataclass
class CProgram:
    """The emitted files' text and what the sidecar says of them."""

    header: str
    source: str
    names: dict[str, str]  # header, source
    info: dict[str, Any]


def check_prefix(prefix: str) -> str:
    if not _PREFIX.fullmatch(prefix):
        raise ConfigError(f"--prefix: {prefix!r} is not the start of a C identifier (letters, digits, _)")
    return prefix


def emit_c(prog: PeriodProgram, prefix: str = "nt_", initial: dict[str, np.ndarray] | None = None) -> CProgram:
    """The header and source of ``prog`` with C names prefixed by ``prefix`` (macros by its upper case)."""
    check_prefix(prefix)
    p, P = prefix, prefix.upper()
    sc, layout, plant = prog.scenario, prog.layout, prog.loop.plant
    initial = prog.initial if initial is None else initial
    y_units = [measurement_unit(n, plant) for n in layout.names]
    u_names = list(plant.input_names)
    u_units = [input_unit(n, plant) for n in u_names]
    ny, nu = layout.size, len(u_names)
    fields = [f for f in prog.fields if f.size]
    em = Emitter(P, p)
    args = [Val(f.shape, f.dtype, "array" if f.size else "empty", f"s->{f.member}") for f in prog.fields]
    args += [Val((ny,), "float32", "array", "y"), Val((), "float32", "scalar", "t")]
    try:
        outs = em.run(prog.closed.jaxpr, prog.closed.consts, args)
    except UnsupportedError as e:
        raise ConfigError(f"export --format c: {sc.name} ({prog.law}): no C for the operation '{e}'") from None
    em.copy_into(Val((nu,), "float32", "array", "uo"), outs[0])  # type: ignore[arg-type]
    for f, v in zip(prog.fields, outs[1:], strict=True):
        if f.size:
            em.copy_into(Val(f.shape, f.dtype, "array", f"n.{f.member}"), v)  # type: ignore[arg-type]
    decls, places = em.arena()
    body = em.finish(em.lines, places)
    em.lines = []
    for f in fields:
        em.copy_into(Val(f.shape, f.dtype, "array", f"s->{f.member}"), em.const(np.asarray(initial[f.name])))
    init_body = em.lines

    guard = f"{P}CONTROLLER_H"
    hname, cname = f"{p}controller.h", f"{p}controller.c"
    y_doc = "\n".join(f" *   y[{i:2d}] {n} ({u or '-'})" for i, (n, u) in enumerate(zip(layout.names, y_units,
                                                                                          strict=True)))
    u_doc = "\n".join(f" *   u[{i:2d}] {n} ({un or '-'})" for i, (n, un) in enumerate(zip(u_names, u_units,
                                                                                          strict=True)))
    members = [f"    {CTYPES[f.dtype]} {f.member}[{f.size}];  /* {_comment(f.name)}, shape {tuple(f.shape)} */"
               for f in fields] or ["    uint8_t unused_;  /* this controller keeps no state */"]
    header = f"""/* {hname}: the {prog.law} controller of scenario {_comment(sc.name)} ({plant.kind} plant), float32.
 * Generated by `neurotrack export {_comment(sc.name)} --format c`; see export.json. Do not edit: export again.
 *
 * Call {p}init once, then {p}step once every {P}SAMPLE_TIME seconds with the measurement sampled at t and
 * hold u until the next call. {p}step returns 0, or non-zero with the state left as it was when u or the new
 * state would not be finite. No heap, no globals but constants; <math.h>, <stdint.h>, <stddef.h> only.
 *
 * Measurement y ({P}NY):
{y_doc}
 * Input u ({P}NU), saturated:
{u_doc}
 */
#ifndef {guard}
#define {guard}

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {{
#endif

#define {P}NY {ny}
#define {P}NU {nu}
#define {P}SAMPLE_TIME {c_literal(prog.loop.sim.sample_time, "float32")}

typedef struct {p}state {p}state;

/* weights, estimates, integrators and the reference's state */
struct {p}state {{
{chr(10).join(members)}
}};

size_t {p}state_size(void);
void {p}init({p}state *s);
int {p}step({p}state *s, const float y[{P}NY], float t, float u[{P}NU]);

extern const char *const {p}measurement_names[{P}NY];
extern const char *const {p}measurement_units[{P}NY];
extern const char *const {p}input_names[{P}NU];
extern const char *const {p}input_units[{P}NU];

#ifdef __cplusplus
}}
#endif

#endif /* {guard} */
"""
    finite = [f"    for (int i = 0; i < {P}NU; i++) if (!isfinite(uo[i])) return 1;"]
    finite += [f"    for (int i = 0; i < {f.size}; i++) if (!isfinite(n.{f.member}[i])) return 1;"
               for f in fields if f.dtype == "float32"]
    def table(name: str, items: list[str], n: str) -> str:
        return f"const char *const {p}{name}[{n}] = {{{', '.join(c_string(x) for x in items)}}};"

    loads = "\n".join(
        f"#define {P}LD{k}(a, i) (({t})pgm_read_{r}(&(a)[i]))" for k, t, r in (
            ("F", "float", "float"), ("I32", "int32_t", "dword"), ("U32", "uint32_t", "dword"),
            ("I16", "int16_t", "word"), ("U16", "uint16_t", "word"), ("I8", "int8_t", "byte"),
            ("U8", "uint8_t", "byte")))
    host_loads = "\n".join(f"#define {P}LD{k}(a, i) ((a)[i])" for k in ("F", "I32", "U32", "I16", "U16", "I8", "U8"))
    source = f"""/* {cname}: see {hname}. Generated by neurotrack from the runtime's period program (its jaxpr). */
#include <math.h>

#include "{hname}"

#if defined(__AVR__)
#include <avr/pgmspace.h>
#define {P}FLASH PROGMEM
{loads}
#else
#define {P}FLASH
{host_loads}
#endif

{table("measurement_names", list(layout.names), f"{P}NY")}
{table("measurement_units", y_units, f"{P}NY")}
{table("input_names", u_names, f"{P}NU")}
{table("input_units", u_units, f"{P}NU")}

{chr(10).join(em.consts)}

{chr(10).join(em.helpers.values())}

size_t {p}state_size(void) {{
    return sizeof({p}state);
}}

void {p}init({p}state *s) {{
{chr(10).join(init_body) if init_body else "    s->unused_ = 0;" if not fields else ""}
}}

int {p}step({p}state *s, const float y[{P}NY], float t, float u[{P}NU]) {{
    {p}state n;
    float uo[{P}NU];
    (void)s;
    (void)y;
    (void)t;
{chr(10).join("    " + d for d in decls)}
{"    n.unused_ = 0;" if not fields else ""}
{chr(10).join(body)}
{chr(10).join(finite)}
    *s = n;
    for (int i = 0; i < {P}NU; i++) u[i] = uo[i];
    return 0;
}}
"""
    info = {
        "schema": 1, "format": "c", "scenario": sc.name, "precision": PRECISION, "prefix": prefix,
        "sample_time": float(prog.loop.sim.sample_time), "plant": plant.kind, "controller": prog.law,
        "call": (f"{p}init(&s) once; then every sample_time: {p}step(&s, y, t, u) with the measurement y sampled at "
                 f"t; hold u until the next call; a non-zero return keeps the state (u or the state not finite)"),
        "measurement": {"names": list(layout.names), "units": y_units},
        "input": {"names": u_names, "units": u_units},
        "state": [{"name": f.name, "member": f.member, "shape": list(f.shape), "dtype": f.dtype}
                  for f in prog.fields],
        "initial_state": {n: nested_list(np.asarray(v)) for n, v in initial.items()},
        "c": {"file": hname, "source": cname, "lines": source.count("\n") + header.count("\n"),
              "constants": len(em.consts)},
    }
    return CProgram(header, source, {"header": hname, "source": cname}, info)


def write_c(sc: Scenario, out_dir: Path, prefix: str = "nt_", state: str | Path | None = None,
            target: str = "host") -> dict[str, Any]:
    """Write the header, source (and for ``target="avr"`` the firmware ``main.c`` and Arduino sketch) and
    ``export.json`` into ``out_dir``; the sidecar."""
    from neurotrack.workflows.export.c_avr import check_firmware_law, firmware_files

    if target not in TARGETS:
        raise ConfigError(f"--target: {target!r} is not one of {', '.join(TARGETS)}")
    check_prefix(prefix)
    if target == "avr":
        check_firmware_law(sc)
    prog = period_program(sc)
    initial = load_initial(prog, state) if state is not None else None
    c = emit_c(prog, prefix, initial)
    out_dir = Path(out_dir)
    (out_dir / c.names["header"]).write_text(c.header)
    (out_dir / c.names["source"]).write_text(c.source)
    info = c.info
    if state is not None:
        info["initial_state_from"] = str(state)
    if target == "avr":
        files = firmware_files(prog, prefix)
        for name, text in files.items():
            (out_dir / name).write_text(text)
        info["avr"] = {"files": sorted(files), "mcu": "atmega328p", "f_cpu": 16_000_000}
    (out_dir / "export.json").write_text(json.dumps(info, indent=2))
    return info


VARIANT_SUFFIXES = ("-tuned", "-paper-gains", "-scalar-gains")


def default_scenarios() -> list[str]:
    """The bundled scenarios that are no variant of another (``NAME-tuned``, ``NAME-paper-gains``, ...)."""
    from neurotrack.scenarios.loader import bundled_scenarios

    names = sorted(bundled_scenarios())
    return [n for n in names if not any(n.endswith(s) and n[:-len(s)] in names for s in VARIANT_SUFFIXES)]
