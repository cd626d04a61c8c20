"""Compiled run programs kept on disk under a key made without tracing, so a warm process skips JAX's tracing
and lowering too, not only XLA's compile.

JAX's persistent cache (``neurotrack.infra.host``) finds an executable by its lowered program, so a warm process
still traces and lowers the run to learn that it has it. This store finds it by what
determines that program instead:

* the function run (its module and name: a module-level function, as the engine compiles);
* the arguments' structure: every node's class and static options (the descriptions' ``option`` fields),
  every leaf's shape, dtype and weak type. Parameter *values* are arguments, not part of the program: a
  changed gain or mass finds the same entry;
* the code that traces it: the content of every file of each package a node's class comes from (all of
  neurotrack for its own classes, a plug-in's package for its) and of every module imported from outside
  the standard library and site-packages (the user's scripts, a plug-in's helpers);
* the precision, the versions of Python, JAX, jaxlib and NumPy, JAX's configuration, ``XLA_FLAGS``, the
  devices and the host's CPU (its model and instruction-set flags: XLA:CPU compiles for the CPU it runs on, so
  a store shared by machines, a home directory a cluster mounts, must not hand AVX-512 code to an AVX2 host).

What cannot be keyed safely is not stored, and runs through JAX as before: a class defined in a function or
in code without a file (a notebook cell), an option that is not plain data (a string, number, flag or a
tuple of them). It is on for the command line (``neurotrack.cli.entry``) and opt-in for a program
(``neurotrack.configure(store_programs=True)``): a library caller that patches functions at run time (a
test's monkeypatch) changes the program without changing any file. Results are bit-identical: it is the
executable XLA compiled for that program.

An executable loaded from JAX's cache cannot be serialized again (XLA:CPU drops kernels: running what it
wrote fails with ``Function ... not found``), so the store compiles a program it does not have with JAX's
persistent cache off, and keeps it only when XLA compiled it in this process (not when JAX's in-memory cache
handed back one it had loaded). A program JAX's cache has (compiled by a library caller, or before an update
of neurotrack or of a plug-in changed the key) is thus compiled once more, as in a cold start, and then
loaded from the store. The entries (``neurotrack.sim.stored_programs``) are written whole; one
that cannot be loaded is compiled instead, with a one-line warning, and left as an empty marker so that it is
not stored again; the command line loads a warm run's entries ahead, on a thread. The directory is
``programs/`` in the compilation cache directory; it can be deleted at any time.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import platform
import sys
import sysconfig
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import jax
import numpy as np

from neurotrack.sim import stored_programs

_PLAIN = (type(None), bool, int, float, str)
_BY_VERSION = ("builtins", "jax", "jaxlib", "numpy")


class _UnkeyableError(Exception):
    """Something the key cannot describe exactly: the program is not stored."""


def _class_name(cls: type) -> str:
    """``module.qualname``, for a class whose code is in a file (or a builtin)."""
    module = sys.modules.get(cls.__module__)
    if "<locals>" in cls.__qualname__ or (cls.__module__ != "builtins" and getattr(module, "__file__", None) is None):
        raise _UnkeyableError(f"class {cls.__qualname__} of {cls.__module__}")
    return f"{cls.__module__}.{cls.__qualname__}"


def _plain(value: Any) -> str:
    """An exact, process-independent text of a static value; _UnkeyableError for anything else."""
    if isinstance(value, _PLAIN):
        return repr(value)
    if isinstance(value, type):
        return _class_name(value)
    if isinstance(value, tuple | list):
        return f"{type(value).__name__}({', '.join(_plain(v) for v in value)})"
    raise _UnkeyableError(f"static value of type {type(value).__name__}")


def _structure(treedef: Any, classes: set[type]) -> str:
    """Every node's class and static data, depth first; the leaves as '*'."""
    data = treedef.node_data()
    if data is None:
        return "*"
    cls, aux = data
    classes.add(cls)
    return f"{_class_name(cls)}[{_plain(aux)}]({','.join(_structure(c, classes) for c in treedef.children())})"


def _function(fn: Any) -> str:
    """``module.qualname`` of a module-level function (a lambda, a closure or a partial is not keyed)."""
    qualname = getattr(fn, "__qualname__", None)
    if qualname is None or "<" in qualname:
        raise _UnkeyableError(f"function {fn!r}")
    return f"{fn.__module__}.{qualname}"


@functools.cache
def _library_dirs() -> tuple[str, ...]:
    """The standard library's and site-packages' directories, as named and as resolved."""
    paths = sysconfig.get_paths()
    dirs = {paths[k] for k in ("stdlib", "platstdlib", "purelib", "platlib") if k in paths}
    return tuple(sorted({os.path.join(d, "") for d in dirs} | {os.path.join(os.path.realpath(d), "") for d in dirs}))


@functools.cache
def _package_digest(root: str) -> str:
    """The content of every Python file under a package directory (read once per process)."""
    h = hashlib.sha256()
    for path in sorted(Path(root).rglob("*.py")):
        h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def _file_digest(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def code_fingerprint(modules: set[str]) -> str:
    """The packages of ``modules`` (those of the run's function and of its arguments' classes) and every
    module imported from outside the standard library and site-packages (see the module doc), by content.
    JAX, jaxlib and NumPy are in the key by version."""
    roots: set[str] = set()
    for name in modules:
        top = sys.modules.get(name.partition(".")[0])
        if top is None or top.__name__ in _BY_VERSION:
            continue
        path = getattr(top, "__path__", None)
        if path:
            roots.update(os.path.realpath(p) for p in path)
        elif getattr(top, "__file__", None):
            roots.add(os.path.realpath(top.__file__))
    parts = [f"{root}:{_package_digest(root) if os.path.isdir(root) else _file_digest(root)}" for root in sorted(roots)]
    covered = tuple(r.rstrip(os.sep) + os.sep for r in roots if os.path.isdir(r))
    libraries = _library_dirs()
    for name, module in sorted(list(sys.modules.items()), key=lambda kv: kv[0]):
        file = getattr(module, "__file__", None)
        if not file or file.startswith(libraries):  # most modules: no need to resolve the path
            continue
        real = os.path.realpath(file)
        if real.startswith(libraries) or real.startswith(covered) or real in roots or not os.path.isfile(real):
            continue
        parts.append(f"{name}:{real}:{_file_digest(real)}")
    return "\n".join(parts)


@functools.cache
def host_cpu() -> str:
    """The host's CPU as XLA:CPU compiles for it: the architecture, and on Linux the first processor's model and
    instruction-set flags (``/proc/cpuinfo``)."""
    lines = [platform.machine(), platform.processor()]
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            info = f.read().split("\n\n", 1)[0]
    except OSError:
        return "\n".join(lines)
    for line in info.splitlines():
        key, _, value = line.partition(":")
        if key.strip() in ("model name", "flags", "Features", "CPU part"):
            lines.append(f"{key.strip()}: {value.strip()}")
    return "\n".join(lines)


def _environment() -> str:
    import jaxlib

    devices = jax.devices()
    config = repr(sorted((k, v) for k, v in jax.config.values.items() if k != "jax_compilation_cache_dir"))
    return "\n".join([f"format {stored_programs.FORMAT}", sys.version, jax.__version__, jaxlib.__version__,
                      np.__version__, os.environ.get("XLA_FLAGS", ""), jax.default_backend(), str(len(devices)),
                      devices[0].device_kind, config, host_cpu()])


def program_key(fn: Any, args: tuple, precision: str, options: dict[str, Any] | None = None) -> str | None:
    """The store's key of ``jit(fn)(*args)`` in ``precision`` (compiled with XLA's ``options``), or None when it
    cannot be made safely."""
    leaves, treedef = jax.tree_util.tree_flatten(args)
    classes: set[type] = set()
    try:
        parts = [_function(fn), precision, _plain(tuple(sorted((options or {}).items()))),
                 _structure(treedef, classes)]
        with jax.enable_x64(precision == "float64"):  # a leaf's type is the one the run traces it with
            avals = [jax.typeof(leaf) for leaf in leaves]
    except (_UnkeyableError, TypeError):
        return None
    parts += [f"{a.dtype}{list(a.shape)}{'~' if a.weak_type else ''}" for a in avals]
    modules = {cls.__module__ for cls in classes} | {fn.__module__}
    parts += [code_fingerprint(modules), _environment()]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


_events = {"compiles": 0, "cache hits": 0}


def _count_hit(event: str, **_: Any) -> None:
    if event == "/jax/compilation_cache/cache_hits":
        _events["cache hits"] += 1


def _count_compile(event: str, secs: float, **_: Any) -> None:
    if event == "/jax/core/compile/backend_compile_duration":
        _events["compiles"] += 1


@functools.cache
def _listen() -> None:
    """Count XLA compiles and JAX cache hits from the store's first compile on (not on import: importing
    changes nothing)."""
    jax.monitoring.register_event_listener(_count_hit)
    jax.monitoring.register_event_duration_secs_listener(_count_compile)


def _compiled_here(fn: Any, args: tuple, precision: str, options: dict[str, Any] | None = None
                   ) -> tuple[Any, bool]:
    """``jit(fn)`` compiled for ``args`` (with XLA's ``options``), and whether XLA compiled it in this call: not
    loaded from JAX's cache, nor handed back from JAX's in-memory one (where it may have come from that cache
    before)."""
    _listen()
    before = dict(_events)
    with jax.enable_x64(precision == "float64"):
        exe = jax.jit(fn).lower(*args).compile(options)
    fresh = _events["compiles"] > before["compiles"] and _events["cache hits"] == before["cache hits"]
    return exe, fresh


def compile_stored(fn: Any, args: tuple, precision: str, options: dict[str, Any] | None = None) -> Any | None:
    """``jit(fn)`` compiled for ``args`` (with XLA's ``options``) through the store: loaded when it has the
    program, else compiled by XLA (not loaded from JAX's cache, see the module doc) and stored. None when the
    program cannot be keyed (the caller compiles it as usual)."""
    key = program_key(fn, args, precision, options)
    if key is None:
        return None
    exe = None if stored_programs.failed_before(key) else stored_programs.load(key)
    if exe is not None:
        stored_programs.note_used(key)
        return exe
    if stored_programs.failed_before(key):  # never stored again: compiled as any program, JAX's cache and all
        return _compiled_here(fn, args, precision, options)[0]
    with _without_jax_cache():  # what XLA loaded from there cannot be written again
        exe, fresh = _compiled_here(fn, args, precision, options)
    if fresh:
        stored_programs.save(key, exe)
        stored_programs.note_used(key)
    return exe


@contextlib.contextmanager
def _without_jax_cache() -> Iterator[None]:
    """JAX's persistent cache off for a compile (JAX decides once per process whether it uses its cache, so
    that decision is reset before and after)."""
    from jax.experimental.compilation_cache import compilation_cache

    enabled = jax.config.jax_enable_compilation_cache
    compilation_cache.reset_cache()
    jax.config.update("jax_enable_compilation_cache", False)
    try:
        yield
    finally:
        jax.config.update("jax_enable_compilation_cache", enabled)
        compilation_cache.reset_cache()
