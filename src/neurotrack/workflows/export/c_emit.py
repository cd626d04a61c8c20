"""C99 from a jaxpr: the body of one function, float32 arithmetic, no heap, every constant a ``static const``.

Each jaxpr variable becomes a C scalar (one element) or a local array (more), declared where it is made. Ops
that move data (slice, transpose, broadcast, concatenate, reshape, ...) are found by applying the primitive
itself to an iota: the index map it returns is written as nested loops when it is affine in the loop indices
(always, for these ops), else unrolled or read from a table. Reductions and ``dot_general`` are loops over the
output's and the contracted axes. ``jit`` and ``custom_jvp_call`` are inlined, ``scan`` and ``while`` become C
loops, ``cond`` an if-chain. Constant arrays sit in flash on an AVR (``PROGMEM``, read through ``<P>LD*``).

What is not emitted raises ``UnsupportedError`` naming the primitive (``to_c`` turns it into one ConfigError line).
Unused equations are dropped first (a dead-code pass per jaxpr), so ``-Wall -Wextra -Werror`` sees no unused
variables.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import jax
import jax.extend.core as jcore
import jax.numpy as jnp
import numpy as np

CTYPES = {"float32": "float", "int32": "int32_t", "uint32": "uint32_t", "bool": "uint8_t", "int8": "int8_t",
          "uint8": "uint8_t", "int16": "int16_t", "uint16": "uint16_t"}
LOADS = {"float32": "F", "int32": "I32", "uint32": "U32", "bool": "U8", "int8": "I8", "uint8": "U8",
         "int16": "I16", "uint16": "U16"}
UNROLL = 16  # a non-affine index map of at most this many elements is written out, a longer one is a table


class UnsupportedError(Exception):
    """A primitive (or a use of one) the emitter does not write: ``str(e)`` names it."""


@dataclass(frozen=True)
class Val:
    """A value in the emitted C: ``kind`` lit (an expression), scalar (a variable), array (an lvalue base, with
    ``offset`` an index expression added to every index), const (a flash array) or empty (no elements)."""

    shape: tuple[int, ...]
    dtype: str
    kind: str
    name: str
    offset: str = ""

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=int))

    def at(self, idx: str | int, load: str = "") -> str:
        if self.kind in ("lit", "scalar"):
            return self.name
        i = _plus(self.offset, idx)
        if self.kind == "const":
            return f"{load}LD{LOADS[self.dtype]}({self.name}, {i})"
        return f"{self.name}[{i}]"


def _plus(a: str | int, b: str | int) -> str:
    parts = [str(x) for x in (a, b) if str(x) not in ("", "0")]
    return " + ".join(parts) if parts else "0"


def c_literal(value: Any, dtype: str) -> str:
    """A C literal of ``value`` as ``dtype`` (float32: the shortest decimal that reads back to the same float)."""
    if dtype == "float32":
        x = np.float32(value)
        if np.isnan(x):
            return "NAN"
        if np.isinf(x):
            return "INFINITY" if x > 0 else "(-INFINITY)"
        s = str(x)
        if "." not in s and "e" not in s:
            s += ".0"
        return f"({s}f)" if s.startswith("-") else f"{s}f"
    if dtype == "bool":
        return "1" if bool(value) else "0"
    v = int(value)
    if dtype.startswith("uint"):
        return f"{v}u"
    if v == -(2 ** 31):
        return "(-2147483647 - 1)"
    return f"({v})" if v < 0 else str(v)


def _dtype(aval: Any) -> str:
    name = np.dtype(aval.dtype).name
    if name not in CTYPES:
        raise UnsupportedError(f"dtype {name}")
    return name


def _affine(m: np.ndarray) -> tuple[int, list[int]] | None:
    """``m`` as base + Σ stride_d · i_d over its axes, or None."""
    base = int(m.flat[0])
    strides = []
    for d, n in enumerate(m.shape):
        strides.append(int(m[(0,) * d + (1,) + (0,) * (m.ndim - d - 1)]) - base if n > 1 else 0)
    grid = base + sum(s * np.arange(n).reshape((-1,) + (1,) * (m.ndim - d - 1))
                      for d, (n, s) in enumerate(zip(m.shape, strides, strict=True)))
    return (base, strides) if np.array_equal(np.broadcast_to(grid, m.shape), m) else None


def _spread(x: Val, shape: tuple[int, ...]) -> np.ndarray:
    """The flat index of ``x`` at every point of ``shape`` (NumPy broadcasting; a scalar everywhere at 0)."""
    if x.size <= 1:
        return np.zeros(shape, np.int64)
    return np.broadcast_to(_iota(x.shape).reshape((1,) * (len(shape) - len(x.shape)) + x.shape), shape)


def _iota(shape: Sequence[int], start: int = 0) -> np.ndarray:
    return (start + np.arange(int(np.prod(shape, dtype=int)), dtype=np.int64)).reshape(tuple(shape))


def _live(jaxpr: Any, used_out: Sequence[bool]) -> tuple[list[Any], set[Any]]:
    """The equations of ``jaxpr`` that the used outputs need, in order, and the variables they read."""
    used = {v for v, u in zip(jaxpr.outvars, used_out, strict=True) if u and not isinstance(v, jcore.Literal)}
    keep = []
    for eqn in reversed(jaxpr.eqns):
        if any(v in used for v in eqn.outvars if not isinstance(v, jcore.DropVar)) or eqn.effects:
            keep.append(eqn)
            used |= {v for v in eqn.invars if not isinstance(v, jcore.Literal)}
    return keep[::-1], used


def _sub_jaxpr(params: dict[str, Any]) -> tuple[Any, list[Any]]:
    for key in ("jaxpr", "call_jaxpr", "fun_jaxpr"):
        if key in params:
            j = params[key]
            return (j.jaxpr, list(j.consts)) if hasattr(j, "consts") else (j, [])
    raise KeyError


INLINED = ("jit", "pjit", "closed_call", "core_call", "custom_jvp_call", "custom_vjp_call", "custom_vjp_call_jaxpr",
           "checkpoint", "remat", "custom_lin")
MOVES = ("slice", "transpose", "broadcast_in_dim", "squeeze", "reshape", "expand_dims", "rev", "copy", "copy_p",
         "split", "concatenate", "stack", "optimization_barrier")
ALIASES = ("copy", "copy_p", "optimization_barrier")


class Emitter:
    """Writes the statements of one C function (``lines``), the file-scope constants (``consts``) and the helper
    functions it used (``helpers``); ``P`` is the macro prefix (``NT_``)."""

    def __init__(self, P: str, p: str) -> None:
        self.P, self.p = P, p
        self.lines: list[str] = []
        self._decls: dict[str, str] = {}
        self._used: set[str] = set()
        self.helpers: dict[str, str] = {}
        self._const_names: dict[tuple, str] = {}
        self._n = 0
        self.depth = 1
        self.debug = False
        self._span: dict[str, list[Any]] = {}  # arena array -> [dtype, size, first line, last line]
        self._loop_starts: list[int] = []

    # --- plumbing ---------------------------------------------------------------------------------------------

    def fresh(self, base: str = "v") -> str:
        self._n += 1
        return f"{base}{self._n}"

    def emit(self, line: str) -> None:
        self.lines.append("    " * self.depth + line)

    def open(self, head: str, repeats: bool = False) -> None:
        self.emit(head + " {")
        self.depth += 1
        if repeats:
            self._loop_starts.append(len(self.lines))

    def close(self, repeats: bool = False) -> None:
        self.depth -= 1
        self.emit("}")
        if repeats:  # what lives from before the loop into it lives to its end: the loop reads it again
            start, end = self._loop_starts.pop(), len(self.lines)
            for span in self._span.values():
                if span[2] < start <= span[3]:
                    span[3] = end

    def arena(self) -> tuple[list[str], dict[str, str]]:
        """The arena declarations (one array a dtype) and every array's place in it: arrays whose lines of
        life do not meet share memory (first fit), so the stack holds what is live at once, not every array."""
        decls, places = [], {}
        for dtype in dict.fromkeys(s[0] for s in self._span.values()):
            spans = sorted(((s[2], s[3], s[1], n) for n, s in self._span.items() if s[0] == dtype))
            placed: list[tuple[int, int, int, int]] = []  # (first, last, offset, size)
            top = 0
            for first, last, size, name in spans:
                busy = sorted((o, o + n) for f, lst, o, n in placed if lst >= first and f <= last)
                off = 0
                for lo, hi in busy:
                    if off + size <= lo:
                        break
                    off = max(off, hi)
                placed.append((first, last, off, size))
                top = max(top, off + size)
                places[name] = f"{self.p}a{LOADS[dtype].lower()} + {off}"
            decls.append(f"{CTYPES[dtype]} {self.p}a{LOADS[dtype].lower()}[{top}];")
        return decls, places

    def finish(self, lines: list[str], places: dict[str, str]) -> list[str]:
        """``lines`` with every array's placeholder replaced by its place in the arena."""
        import re

        return [re.sub(r"@(\w+)@", lambda m: places[m.group(1)], ln) for ln in lines]

    def new(self, shape: Sequence[int], dtype: str) -> Val:
        shape = tuple(int(n) for n in shape)
        name, size = self.fresh(), int(np.prod(shape, dtype=int))
        if size == 0:
            return Val(shape, dtype, "empty", "")
        if size == 1:
            self.emit(f"{CTYPES[dtype]} {name};")
            return Val(shape, dtype, "scalar", name)
        self._span[name] = [dtype, size, len(self.lines), len(self.lines)]
        self.emit(f"{CTYPES[dtype]} *const {name} = @{name}@;")
        return Val(shape, dtype, "array", name)

    def new_like(self, aval: Any) -> Val:
        return self.new(aval.shape, _dtype(aval))

    def const(self, value: Any) -> Val:
        a = np.asarray(value)
        dtype = np.dtype(a.dtype).name
        if dtype == "float64":
            a, dtype = a.astype(np.float32), "float32"
        if dtype not in CTYPES:
            raise UnsupportedError(f"a constant of dtype {dtype}")
        if a.size == 0:
            return Val(a.shape, dtype, "empty", "")
        if a.size == 1:
            return Val(a.shape, dtype, "lit", c_literal(a.reshape(()).item(), dtype))
        key = (dtype, a.shape, a.tobytes())
        if key not in self._const_names:
            name = f"{self.p}k{len(self._const_names)}"
            self._const_names[key] = name
            body = ", ".join(c_literal(x, dtype) for x in a.ravel().tolist())
            self._decls[name] = f"static const {CTYPES[dtype]} {name}[{a.size}] {self.P}FLASH = {{{body}}};"
        return Val(a.shape, dtype, "const", self._const_names[key])

    def helper(self, name: str, code: str) -> str:
        self.helpers.setdefault(name, code)
        return name

    def at(self, v: Val, idx: str | int) -> str:
        if v.kind == "const":
            self._used.add(v.name)
        elif v.name in self._span:
            self._span[v.name][3] = len(self.lines)
        return v.at(idx, self.P)

    @property
    def consts(self) -> list[str]:
        """The declarations of the constant arrays read so far."""
        return [d for n, d in self._decls.items() if n in self._used]

    # --- loops over index maps --------------------------------------------------------------------------------

    def loops(self, maps: Sequence[np.ndarray], stmt: Callable[[list[str]], str],
              bases: Sequence[str] | None = None) -> None:
        """``stmt`` at every point of the maps' common shape; ``maps[k]`` gives the flat index of operand k there
        (added to ``bases[k]``, a C expression)."""
        bases = list(bases or [""] * len(maps))
        shape = maps[0].shape
        total = int(np.prod(shape, dtype=int))
        if total == 0:
            return
        if total == 1:
            self.emit(stmt([_plus(b, int(m.flat[0])) for b, m in zip(bases, maps, strict=True)]) + ";")
            return
        fits = [_affine(m) for m in maps]
        if all(f is not None for f in fits):
            dims = [(n, [f[1][d] for f in fits]) for d, n in enumerate(shape) if n > 1]
            merged: list[tuple[int, list[int]]] = []
            for n, strides in dims:
                if merged and all(sp == s * n for sp, s in zip(merged[-1][1], strides, strict=True)):
                    merged[-1] = (merged[-1][0] * n, strides)
                else:
                    merged.append((n, strides))
            names = []
            for n, _ in merged:
                i = self.fresh("i")
                names.append(i)
                self.open(f"for (int {i} = 0; {i} < {n}; {i}++)")
            idx = []
            for k, f in enumerate(fits):
                terms = [str(f[0]) if f[0] else "", bases[k]]
                for i, (_, strides) in zip(names, merged, strict=True):
                    s = strides[k]
                    terms.append("" if s == 0 else i if s == 1 else f"{s} * {i}")
                idx.append(" + ".join(t for t in terms if t) or "0")
            self.emit(stmt(idx) + ";")
            for _ in merged:
                self.close()
        elif total <= UNROLL:
            for j in range(total):
                self.emit(stmt([_plus(b, int(m.flat[j])) for b, m in zip(bases, maps, strict=True)]) + ";")
        else:
            tables = [self.const(np.asarray(m.ravel(), np.int16 if m.max() < 2 ** 15 else np.int32)) for m in maps]
            j = self.fresh("i")
            self.open(f"for (int {j} = 0; {j} < {total}; {j}++)")
            self.emit(stmt([_plus(b, self.at(t, j)) for b, t in zip(bases, tables, strict=True)]) + ";")
            self.close()

    def assign(self, out: Val, src: Val, src_map: np.ndarray, base: str = "") -> None:
        """out[i] = src[src_map[i]] over out's shape."""
        dst = _iota(out.shape)
        self.loops([dst, np.broadcast_to(src_map, out.shape)],
                   lambda ix: f"{self.at(out, ix[0])} = {self.at(src, ix[1])}", ["", base])

    def elementwise(self, shape: Sequence[int], dtype: str, ins: Sequence[Val], fmt: Callable[..., str]) -> Val:
        out = self.new(shape, dtype)
        maps = [_iota(out.shape)] + [_spread(x, out.shape) for x in ins]
        self.loops(maps, lambda ix: f"{self.at(out, ix[0])} = "
                   + fmt(*(self.at(x, i) for x, i in zip(ins, ix[1:], strict=True))))
        return out

    def copy_into(self, dst: Val, src: Val) -> None:
        if dst.size:
            self.assign(dst, src, _iota(dst.shape) if src.size == dst.size else _spread(src, dst.shape))

    # --- jaxprs -----------------------------------------------------------------------------------------------

    def run(self, jaxpr: Any, consts: Sequence[Any], args: Sequence[Val], used_out: Sequence[bool] | None = None
            ) -> list[Val | None]:
        """Emit ``jaxpr`` on ``args`` (its constants ``consts``); its outputs (None where not used)."""
        used_out = [True] * len(jaxpr.outvars) if used_out is None else list(used_out)
        eqns, live = _live(jaxpr, used_out)
        env: dict[Any, Val] = {}
        for v, c in zip(jaxpr.constvars, consts, strict=True):
            env[v] = self.const(c)
        for v, a in zip(jaxpr.invars, args, strict=True):
            env[v] = a

        def read(a: Any) -> Val:
            if isinstance(a, jcore.Literal):
                return self.const(np.asarray(a.val, dtype=a.aval.dtype))
            return env[a]

        for eqn in eqns:
            used = [v in live for v in eqn.outvars]
            if self.debug:
                self.emit(f"/* {eqn.primitive.name} {[str(v.aval) for v in eqn.invars]} */")
            outs = self.eqn(eqn, [read(a) for a in eqn.invars], used)
            for v, o in zip(eqn.outvars, outs, strict=True):
                if not isinstance(v, jcore.DropVar):
                    env[v] = o
        return [read(a) if u else None for a, u in zip(jaxpr.outvars, used_out, strict=True)]

    def eqn(self, eqn: Any, ins: list[Val], used: list[bool]) -> list[Val]:
        name = eqn.primitive.name
        outs = [v.aval for v in eqn.outvars]
        p = eqn.params
        if name in INLINED:
            jaxpr, consts = _sub_jaxpr(p)
            return self.run(jaxpr, consts, ins, used)  # type: ignore[return-value]
        if name == "scan":
            return self.scan(p, ins, outs)
        if name == "while":
            return self.while_(p, ins, outs)
        if name == "cond":
            return self.cond(p, ins, outs)
        if name in MOVES:
            return self.move(eqn, ins, outs)
        if name in ("reduce_sum", "reduce_max", "reduce_min", "reduce_prod", "reduce_and", "reduce_or"):
            return [self.reduce(name, ins[0], tuple(p["axes"]), outs[0])]
        if name == "dot_general":
            return [self.dot(ins[0], ins[1], p["dimension_numbers"], outs[0])]
        if name == "dynamic_slice":
            return [self.dynamic_slice(ins[0], ins[1:], outs[0])]
        if name == "dynamic_update_slice":
            return [self.dynamic_update_slice(ins[0], ins[1], ins[2:])]
        if name == "iota":
            return [self.const(np.asarray(jax.lax.iota(outs[0].dtype, int(np.prod(outs[0].shape)))).reshape(
                outs[0].shape) if len(outs[0].shape) == 1 else _unsupported(name))]
        if name == "convert_element_type":
            return [self.convert(ins[0], outs[0])]
        if name == "reduce_precision":
            if _dtype(outs[0]) == "float32" and p["exponent_bits"] >= 8 and p["mantissa_bits"] >= 23:
                return [ins[0]]
            raise UnsupportedError(name)
        fmt = self.scalar_op(name, p, _dtype(outs[0]), [x.dtype for x in ins])
        return [self.elementwise(outs[0].shape, _dtype(outs[0]), ins, fmt)]

    # --- structure --------------------------------------------------------------------------------------------

    def move(self, eqn: Any, ins: list[Val], outs: list[Any]) -> list[Val]:
        name = eqn.primitive.name
        if name in ALIASES:
            return list(ins)
        big = max(x.size for x in ins) + 1
        iotas = [jnp.asarray(_iota(x.shape, k * big), jnp.int32) for k, x in enumerate(ins)]
        with jax.enable_x64(False):
            res = eqn.primitive.bind(*iotas, **eqn.params)
        res = [np.asarray(r, np.int64) for r in (res if eqn.primitive.multiple_results else [res])]
        if len(ins) == 1:
            vals = []
            for r, aval in zip(res, outs, strict=True):
                if r.size == ins[0].size and np.array_equal(r.ravel(), _iota((r.size,))) and ins[0].kind != "lit":
                    vals.append(Val(tuple(aval.shape), ins[0].dtype, ins[0].kind, ins[0].name, ins[0].offset))
                    continue
                out = self.new_like(aval)
                self.assign(out, ins[0], r)
                vals.append(out)
            return vals
        out = self.new_like(outs[0])
        r = res[0].ravel()
        for k, x in enumerate(ins):
            if not x.size:
                continue
            pos = np.full(x.size, -1, np.int64)
            sel = r // big == k
            pos[r[sel] - k * big] = np.nonzero(sel)[0]
            if (pos < 0).any():
                raise UnsupportedError(f"{name} that drops part of an operand")
            self.loops([pos.reshape(x.shape), _iota(x.shape)],
                       lambda ix, x=x: f"{self.at(out, ix[0])} = {self.at(x, ix[1])}")
        return [out]

    def reduce(self, name: str, x: Val, axes: tuple[int, ...], aval: Any) -> Val:
        dtype = _dtype(aval)
        out = self.new_like(aval)
        kept = [d for d in range(len(x.shape)) if d not in axes]
        red = [x.shape[d] for d in axes]
        src = _iota(x.shape).transpose(kept + list(axes))
        dst = np.broadcast_to(_iota(out.shape).reshape(out.shape + (1,) * len(axes)), out.shape + tuple(red))
        init, comb = {
            "reduce_sum": ("0", lambda a, b: f"{a} += {b}"),
            "reduce_prod": ("1", lambda a, b: f"{a} *= {b}"),
            "reduce_max": ("-INFINITY" if dtype == "float32" else "", lambda a, b: f"{a} = {self.maxmin('max', dtype)}"
                           f"({a}, {b})"),
            "reduce_min": ("INFINITY" if dtype == "float32" else "", lambda a, b: f"{a} = {self.maxmin('min', dtype)}"
                           f"({a}, {b})"),
            "reduce_and": ("1", lambda a, b: f"{a} = {a} && {b}"),
            "reduce_or": ("0", lambda a, b: f"{a} = {a} || {b}"),
        }[name]
        if not init:
            raise UnsupportedError(f"{name} of {dtype}")
        if dtype == "float32" and init in ("0", "1"):
            init += ".0f"
        self.loops([_iota(out.shape)], lambda ix: f"{self.at(out, ix[0])} = {init}")
        self.loops([dst, src], lambda ix: comb(self.at(out, ix[0]), self.at(x, ix[1])))
        return out

    def dot(self, a: Val, b: Val, dims: Any, aval: Any) -> Val:
        (lc, rc), (lb, rb) = dims
        lf = [d for d in range(len(a.shape)) if d not in lc and d not in lb]
        rf = [d for d in range(len(b.shape)) if d not in rc and d not in rb]
        B = [a.shape[d] for d in lb]
        LF, RF, C = [a.shape[d] for d in lf], [b.shape[d] for d in rf], [a.shape[d] for d in lc]
        space = tuple(B + LF + RF + C)
        ia = _iota(a.shape).transpose(list(lb) + lf + list(lc)).reshape(B + LF + [1] * len(RF) + C)
        ib = _iota(b.shape).transpose(list(rb) + rf + list(rc)).reshape(B + [1] * len(LF) + RF + C)
        out = self.new_like(aval)
        zero = "0.0f" if out.dtype == "float32" else "0"
        self.loops([_iota(out.shape)], lambda ix: f"{self.at(out, ix[0])} = {zero}")
        dst = np.broadcast_to(_iota(out.shape).reshape(out.shape + (1,) * len(C)), space)
        self.loops([dst, np.broadcast_to(ia, space), np.broadcast_to(ib, space)],
                   lambda ix: f"{self.at(out, ix[0])} += {self.at(a, ix[1])} * {self.at(b, ix[2])}")
        return out

    def _starts(self, x: Val, starts: list[Val], sizes: Sequence[int]) -> str:
        strides = [int(np.prod(x.shape[d + 1:], dtype=int)) for d in range(len(x.shape))]
        terms = []
        for d, (s, n) in enumerate(zip(starts, sizes, strict=True)):
            hi = x.shape[d] - n
            if hi == 0:
                continue
            v = self.fresh("b")
            self.emit(f"int {v} = (int){self.at(s, 0)};")
            self.emit(f"{v} = {v} < 0 ? 0 : {v} > {hi} ? {hi} : {v};")
            terms.append(v if strides[d] == 1 else f"{strides[d]} * {v}")
        return " + ".join(terms)

    def dynamic_slice(self, x: Val, starts: list[Val], aval: Any) -> Val:
        if x.kind in ("lit", "scalar"):
            return x
        base = self._starts(x, starts, aval.shape)
        out = self.new_like(aval)
        src = _iota(x.shape)[tuple(slice(0, n) for n in aval.shape)]
        self.assign(out, x, src, f"({base})" if base else "")
        return out

    def dynamic_update_slice(self, x: Val, upd: Val, starts: list[Val]) -> Val:
        out = self.new(x.shape, x.dtype)
        self.copy_into(out, x)
        base = self._starts(x, starts, upd.shape)
        dst = _iota(x.shape)[tuple(slice(0, n) for n in upd.shape)]
        self.loops([dst, _iota(upd.shape)], lambda ix: f"{self.at(out, ix[0])} = {self.at(upd, ix[1])}",
                   [f"({base})" if base else "", ""])
        return out

    def scan(self, p: dict[str, Any], ins: list[Val], outs: list[Any]) -> list[Val]:
        nc, nk, n = p["num_consts"], p["num_carry"], p["length"]
        consts, init, xs = ins[:nc], ins[nc:nc + nk], ins[nc + nk:]
        carry = [self.new(v.shape, v.dtype) for v in init]
        for c, v in zip(carry, init, strict=True):
            self.copy_into(c, v)
        ys = [self.new_like(a) for a in outs[nk:]]
        k = self.fresh("k")
        self.open(f"for (int {k} = 0; {k} < {n}; {k}++)", repeats=True)
        it = f"({n - 1} - {k})" if p["reverse"] else k
        slices = []
        for x in xs:
            shape = x.shape[1:]
            step = int(np.prod(shape, dtype=int))
            if x.kind in ("lit", "scalar"):
                slices.append(Val(shape, x.dtype, x.kind, x.name))
            else:
                slices.append(Val(shape, x.dtype, x.kind, x.name, _plus(x.offset, it if step == 1 else
                                                                        f"{step} * {it}")))
        body = p["jaxpr"]
        res = self.run(body.jaxpr, body.consts, [*consts, *carry, *slices])
        self._set_carry(carry, res[:nk])
        for y, r in zip(ys, res[nk:], strict=True):
            step = int(np.prod(y.shape[1:], dtype=int))
            if y.size:
                off = it if step == 1 else f"{step} * {it}"
                self.loops([_iota(y.shape[1:]), _iota(y.shape[1:]) if r.size > 1 else np.zeros(y.shape[1:], int)],
                           lambda ix, y=y, r=r, off=off: f"{self.at(y, _plus(off, ix[0]))} = {self.at(r, ix[1])}")
        self.close(repeats=True)
        return [*carry, *ys]

    def _set_carry(self, carry: list[Val], res: Sequence[Val | None]) -> None:
        names = {c.name for c in carry if c.kind in ("scalar", "array")}
        staged = []
        for r in res:
            if r is not None and r.kind in ("scalar", "array") and r.name in names:
                t = self.new(r.shape, r.dtype)
                self.copy_into(t, r)
                r = t
            staged.append(r)
        for c, r in zip(carry, staged, strict=True):
            if c.kind == "array" and r is not None and r.kind == "array" and r.name == c.name and not r.offset:
                continue
            self.copy_into(c, r)  # type: ignore[arg-type]

    def while_(self, p: dict[str, Any], ins: list[Val], outs: list[Any]) -> list[Val]:
        cn, bn = p["cond_nconsts"], p["body_nconsts"]
        cconsts, bconsts, init = ins[:cn], ins[cn:cn + bn], ins[cn + bn:]
        carry = [self.new(v.shape, v.dtype) for v in init]
        for c, v in zip(carry, init, strict=True):
            self.copy_into(c, v)
        self.open("for (;;)", repeats=True)
        cj, bj = p["cond_jaxpr"], p["body_jaxpr"]
        (c,) = self.run(cj.jaxpr, cj.consts, [*cconsts, *carry])
        self.emit(f"if (!({self.at(c, 0)})) break;")  # type: ignore[arg-type]
        self._set_carry(carry, self.run(bj.jaxpr, bj.consts, [*bconsts, *carry]))
        self.close(repeats=True)
        return carry

    def cond(self, p: dict[str, Any], ins: list[Val], outs: list[Any]) -> list[Val]:
        index, ops = ins[0], ins[1:]
        res = [self.new_like(a) for a in outs]
        branches = p["branches"]
        for i, br in enumerate(branches):
            last = i == len(branches) - 1
            head = "else" if last else f"if ({self.at(index, 0)} {'<=' if i == 0 else '=='} {i})"
            self.open(head if i == 0 else f"else {head}" if not last else "else")
            for r, v in zip(res, self.run(br.jaxpr, br.consts, ops), strict=True):
                self.copy_into(r, v)  # type: ignore[arg-type]
            self.close()
        return res

    def convert(self, x: Val, aval: Any) -> Val:
        to = _dtype(aval)
        if to == x.dtype:
            return x
        if to == "bool":
            return self.elementwise(aval.shape, to, [x], lambda a: f"({a} != 0)")
        return self.elementwise(aval.shape, to, [x], lambda a: f"({CTYPES[to]})({a})")

    # --- scalar ops -------------------------------------------------------------------------------------------

    def maxmin(self, which: str, dtype: str) -> str:
        name = f"{self.p}{which}_{LOADS[dtype].lower()}"
        t = CTYPES[dtype]
        cmp = ">" if which == "max" else "<"
        nan = "if (a != a) return a;\n    if (b != b) return b;\n    " if dtype == "float32" else ""
        return self.helper(name, f"static {t} {name}({t} a, {t} b) {{\n    {nan}return a {cmp} b ? a : b;\n}}")

    def scalar_op(self, name: str, p: dict[str, Any], dtype: str, in_dtypes: list[str]) -> Callable[..., str]:
        f = dtype == "float32"
        src = in_dtypes[0] if in_dtypes else dtype
        binary = {"add": "+", "add_any": "+", "sub": "-", "mul": "*", "div": "/", "and": "&", "or": "|", "xor": "^",
                  "eq": "==", "ne": "!=", "lt": "<", "le": "<=", "gt": ">", "ge": ">=", "shift_left": "<<",
                  "shift_right_arithmetic": ">>"}
        if name in binary:
            op = binary[name]
            return lambda a, b: f"{a} {op} {b}"
        if name == "rem":
            return (lambda a, b: f"fmodf({a}, {b})") if f else (lambda a, b: f"{a} % {b}")
        if name == "shift_right_logical":
            return lambda a, b: f"(uint32_t){a} >> {b}"
        if name in ("max", "min"):
            h = self.maxmin(name, dtype)
            return lambda a, b: f"{h}({a}, {b})"
        if name in ("lt_to", "le_to", "gt_to", "ge_to"):
            op = {"lt_to": "<", "le_to": "<=", "gt_to": ">", "ge_to": ">="}[name]
            if src != "float32":
                return lambda a, b: f"{a} {op} {b}"
            k = self.helper(f"{self.p}order_key", (
                f"static int32_t {self.p}order_key(float x) {{\n    union {{ float f; int32_t i; }} v;\n"
                "    v.f = x;\n    return v.i < 0 ? (int32_t)~(v.i & 0x7fffffff) : v.i;\n}"))
            return lambda a, b: f"{k}({a}) {op} {k}({b})"
        if name == "neg":
            return lambda a: f"-{a}"
        if name == "not":
            return (lambda a: f"!{a}") if dtype == "bool" else (lambda a: f"~{a}")
        if name == "select_n":
            def sel(pred: str, *cases: str) -> str:
                if len(cases) == 1:
                    return cases[0]
                if len(cases) == 2:
                    return f"{pred} ? {cases[1]} : {cases[0]}"
                return " : ".join(f"{pred} == {i} ? {c}" for i, c in enumerate(cases[:-1])) + f" : {cases[-1]}"
            return sel
        if name == "clamp":
            hmax, hmin = self.maxmin("max", dtype), self.maxmin("min", dtype)
            return lambda lo, x, hi: f"{hmin}({hmax}({x}, {lo}), {hi})"
        if name == "integer_pow":
            return lambda a: _ipow(a, int(p["y"]), f)
        if name == "square":
            return lambda a: f"{a} * {a}"
        if name == "is_finite":
            return lambda a: f"isfinite({a}) != 0"
        if name == "sign":
            if f:
                h = self.helper(f"{self.p}signf", f"static float {self.p}signf(float x) {{\n"
                                "    return x > 0.0f ? 1.0f : x < 0.0f ? -1.0f : x;\n}")
                return lambda a: f"{h}({a})"
            if dtype.startswith("uint"):
                return lambda a: f"({a} > 0)"
            return lambda a: f"(({a} > 0) - ({a} < 0))"
        if name == "abs":
            return (lambda a: f"fabsf({a})") if f else (lambda a: f"({a} < 0 ? -{a} : {a})")
        if name == "logistic" and f:
            return lambda a: f"1.0f / (1.0f + expf(-{a}))"
        if name == "rsqrt" and f:
            return lambda a: f"1.0f / sqrtf({a})"
        if name == "round" and f:
            method = int(getattr(p.get("rounding_method"), "value", p.get("rounding_method", 0)))
            return (lambda a: f"roundf({a})") if method == 0 else (lambda a: f"rintf({a})")
        libm = {"exp": "expf", "exp2": "exp2f", "log": "logf", "log1p": "log1pf", "expm1": "expm1f", "tanh": "tanhf",
                "sin": "sinf", "cos": "cosf", "tan": "tanf", "asin": "asinf", "acos": "acosf", "atan": "atanf",
                "sinh": "sinhf", "cosh": "coshf", "asinh": "asinhf", "acosh": "acoshf", "atanh": "atanhf",
                "sqrt": "sqrtf", "cbrt": "cbrtf", "floor": "floorf", "ceil": "ceilf", "erf": "erff",
                "atan2": "atan2f", "pow": "powf", "nextafter": "nextafterf", "copysign": "copysignf"}
        if name in libm and f:
            fn = libm[name]
            return lambda *a: f"{fn}({', '.join(a)})"
        raise UnsupportedError(name if f or name in libm else f"{name} on {dtype}")


def _ipow(a: str, y: int, f: bool) -> str:
    """``a**y`` by jax's own square-and-multiply order (``lax._integer_pow``)."""
    neg, y = y < 0, abs(y)
    acc, x = None, a
    while y > 0:
        if y & 1:
            acc = x if acc is None else f"({acc} * {x})"
        y >>= 1
        if y > 0:
            x = f"({x} * {x})"
    one = "1.0f" if f else "1"
    acc = acc or one
    return f"({one} / {acc})" if neg else acc


def _unsupported(name: str) -> Any:
    raise UnsupportedError(name)
