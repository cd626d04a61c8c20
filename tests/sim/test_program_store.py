"""The program store: its key covers the program (structure, options, shapes, precision, code) and not the
parameter values; what it cannot key is not stored; a loaded program is the compiled one, found without
tracing, also when loaded ahead on a thread; a torn entry is compiled again; what JAX's cache had is compiled
again to be stored; and the command line uses it."""

from __future__ import annotations

import functools
import importlib
import os
import subprocess
import sys
import textwrap
import warnings

import jax
import numpy as np
import pytest

from neurotrack.scenarios import load_scenario
from neurotrack.sim import program_store, stored_programs

simulate = importlib.import_module("neurotrack.sim.simulate")

NAME = "wmr-mlp-computed-torque"
SHORT = ["sim.t_final=0.5", "sim.record_dt=0.05"]


def _args(overrides: list[str]) -> tuple[tuple, str]:
    """The arguments and precision ``simulate`` compiles a run for."""
    loop = load_scenario(NAME, [*SHORT, *overrides]).loop
    precision = loop.sim.precision
    s0 = simulate._initial_float64(simulate._initial, loop)
    return (simulate.to_precision(loop, precision), simulate.to_precision(s0, precision)), precision


def _key(*overrides: str) -> str | None:
    args, precision = _args(list(overrides))
    return program_store.program_key(simulate.run_loop, args, precision)


def test_the_key_covers_the_program_and_not_the_values():
    base = _key()
    assert base is not None and base == _key()
    # parameters are arguments of the program: the heavier robot, other gains, another belief run the same one
    assert _key("plant.mass=13", "controller.gains.K4=7", "controller.model.wheel_radius=0.06") == base
    # options, shapes and precision are the program
    changed = {_key("sim.t_final=0.6"), _key("controller.network.n_hidden=9"), _key("sim.precision=float32"),
               _key("sim.mode=sampled"), _key("controller.lyapunov.terms=velocity")}
    assert base not in changed and len(changed) == 5


def test_xla_options_are_part_of_the_key():
    """A program compiled with other XLA options (the initial states' lower optimization level) is another
    executable: never handed out for the default's."""
    args, precision = _args([])
    base = program_store.program_key(simulate.run_loop, args, precision)
    assert program_store.program_key(simulate.run_loop, args, precision, {}) == base
    level = program_store.program_key(simulate.run_loop, args, precision, {"xla_backend_optimization_level": 1})
    assert level is not None and level != base


def test_another_cpu_is_another_key(monkeypatch):
    """XLA:CPU compiles for the host's instruction set: a store a cluster's machines share must not hand one's
    AVX-512 program to another's AVX2."""
    base = _key()
    monkeypatch.setattr(program_store, "host_cpu", lambda: "x86_64\nflags: fpu sse sse2 avx avx2 fma")
    assert _key() != base


def test_what_cannot_be_keyed_is_not_stored():
    @jax.tree_util.register_pytree_node_class
    class Local:  # defined in a function: its behaviour may hang on values no file shows
        def tree_flatten(self):
            return [np.zeros(2)], None

        @classmethod
        def tree_unflatten(cls, aux, children):
            return cls()

    assert program_store.program_key(simulate.run_loop, (Local(),), "float64") is None
    args, precision = _args([])
    assert program_store.program_key(lambda *a: a, args, precision) is None
    assert program_store.program_key(functools.partial(simulate.run_loop, stage_loop=True), args, precision) is None
    with pytest.raises(program_store._UnkeyableError):
        program_store._plain(object())  # an option that is not plain data


def test_editing_a_module_outside_the_libraries_changes_the_key(tmp_path, monkeypatch):
    (tmp_path / "store_probe_helper.py").write_text("GAIN = 1.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.import_module("store_probe_helper")
    try:
        before = _key()
        (tmp_path / "store_probe_helper.py").write_text("GAIN = 2.0\n")
        assert _key() != before
    finally:
        sys.modules.pop("store_probe_helper", None)


def _trace_count() -> list[int]:
    count = [0]

    def listen(event: str, secs: float, **_: object) -> None:
        if event == "/jax/core/compile/jaxpr_trace_duration":
            count[0] += 1

    jax.monitoring.register_event_duration_secs_listener(listen)
    return count


def test_a_stored_program_is_the_compiled_one_and_loads_without_tracing(tmp_path, monkeypatch):
    monkeypatch.setenv("NEUROTRACK_CACHE_DIR", str(tmp_path))
    args, precision = _args(["sim.t_final=0.45", "plant.mass=11"])  # a program no other test compiles
    with jax.enable_x64(True):
        compiled = program_store.compile_stored(simulate.run_loop, args, precision)
        assert len(list((tmp_path / "programs").glob("*.program"))) == 1
        traces = _trace_count()

        def no_compile(*_):
            raise AssertionError("the stored program was compiled again")

        monkeypatch.setattr(program_store, "_compiled_here", no_compile)
        loaded = program_store.compile_stored(simulate.run_loop, args, precision)
        assert traces[0] == 0, "the stored program was traced again"
        assert loaded is not compiled
        first, second = (jax.block_until_ready(exe(*args)) for exe in (compiled, loaded))
    for a, b in zip(jax.tree_util.tree_leaves(first), jax.tree_util.tree_leaves(second), strict=True):
        np.testing.assert_array_equal(a, b)


def test_an_entry_that_cannot_load_is_compiled_with_one_warning_and_not_stored_again(tmp_path, monkeypatch):
    monkeypatch.setenv("NEUROTRACK_CACHE_DIR", str(tmp_path))
    args, precision = _args(["sim.t_final=0.4"])
    key = program_store.program_key(simulate.run_loop, args, precision)
    entry = tmp_path / "programs" / f"{key}.program"
    entry.parent.mkdir()
    entry.write_bytes(b"damaged")
    with pytest.warns(RuntimeWarning, match="cannot load stored program") as caught, jax.enable_x64(True):
        out = jax.block_until_ready(program_store.compile_stored(simulate.run_loop, args, precision)(*args))
    assert len(caught) == 1 and np.all(np.isfinite(out["final"]["plant"]))
    assert entry.read_bytes() == b""  # the marker: this program is compiled, never stored again
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = program_store.compile_stored(simulate.run_loop, args, precision)
    assert again is not None and entry.read_bytes() == b""


def test_the_command_line_finds_a_warm_run_without_tracing_it(tmp_path):
    env = {**os.environ, "NEUROTRACK_CACHE_DIR": str(tmp_path), "JAX_LOG_COMPILES": "1"}
    env.pop("XLA_FLAGS", None)
    cmd = [sys.executable, "-m", "neurotrack.cli", "run", NAME, *[a for s in SHORT for a in ("--set", s)],
           "--set", "plant.mass=12", "--no-plots"]
    runs = [subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300) for _ in range(2)]
    for done in runs:
        assert done.returncode == 0, done.stderr
    cold, warm = runs
    assert "Finished tracing run_loop" in cold.stderr and "Finished tracing _initial" in cold.stderr
    assert "Finished tracing" not in warm.stderr, textwrap.shorten(warm.stderr, 500)  # neither program traced
    drop_timing = [line for line in cold.stdout.splitlines() if "compile" not in line]
    assert drop_timing == [line for line in warm.stdout.splitlines() if "compile" not in line]
    assert len(list((tmp_path / "programs").glob("*.program"))) == 2  # the run and its initial state
    recent = list((tmp_path / "programs" / "recent").iterdir())  # what the next such process loads ahead
    assert len(recent) == 1
    assert sorted(recent[0].read_text().split()) == sorted(p.stem for p in (tmp_path / "programs").glob("*.program"))


def test_a_program_that_jax_cache_has_is_compiled_again_stored_and_then_loaded(tmp_path):
    """XLA cannot write again what it loaded (that entry would not run): the store compiles what it lacks
    without JAX's cache, even when JAX's cache has it (here from a library run), and stores that."""
    env = {**os.environ, "NEUROTRACK_CACHE_DIR": str(tmp_path), "JAX_LOG_COMPILES": "1"}
    env.pop("XLA_FLAGS", None)
    code = ("import sys, neurotrack as nt; nt.configure(store_programs=sys.argv[1] == 'store'); "
            f"r = nt.run_scenario({NAME!r}, {[*SHORT, 'sim.t_final=0.3']!r}); print(repr(float(r['x'][-1])))")
    runs = []
    for mode in ("library", "store", "store"):
        runs.append(subprocess.run([sys.executable, "-c", code, mode], capture_output=True, text=True, env=env,
                                   timeout=300))
        assert runs[-1].returncode == 0, runs[-1].stderr
        if mode == "library":
            assert not (tmp_path / "programs").exists()
    assert len({done.stdout for done in runs}) == 1
    assert "Persistent compilation cache hit" not in runs[1].stderr  # compiled by XLA, not loaded from JAX's
    assert len(list((tmp_path / "programs").glob("*.program"))) == 2  # the run and its initial state
    assert "Finished tracing" not in runs[2].stderr  # loaded from the store


def _fresh_recent(monkeypatch) -> None:
    """A process's load-ahead state, as the command line's start leaves it."""
    monkeypatch.setattr(stored_programs, "_ahead", {})
    monkeypatch.setattr(stored_programs, "_recent", {"path": None, "keys": [], "used": []})


def test_a_program_loaded_ahead_is_the_stored_one_used_for_its_key_only(tmp_path, monkeypatch):
    monkeypatch.setenv("NEUROTRACK_CACHE_DIR", str(tmp_path))
    args, precision = _args(["sim.t_final=0.35"])  # a program no other test compiles
    key = program_store.program_key(simulate.run_loop, args, precision)
    _fresh_recent(monkeypatch)
    stored_programs.load_ahead("cwd\0run x")  # a first process: nothing to load ahead, the keys it uses kept
    assert not stored_programs._ahead
    with jax.enable_x64(True):
        compiled = program_store.compile_stored(simulate.run_loop, args, precision)
    recent = list((tmp_path / "programs" / "recent").iterdir())
    assert len(recent) == 1 and recent[0].read_text().split() == [key]

    _fresh_recent(monkeypatch)  # the next process of the same invocation
    stored_programs.load_ahead("cwd\0run x")
    slot = stored_programs._ahead[key]
    assert slot.done.wait(60) and slot.value is not None  # loaded by the thread

    def not_here(*_):
        raise AssertionError("loaded again, not taken from the thread")

    monkeypatch.setattr(stored_programs, "_loaded_executable", not_here)
    monkeypatch.setattr(stored_programs, "_write_whole", not_here)  # the same keys: the list is not rewritten
    monkeypatch.setattr(program_store, "_compiled_here", not_here)
    with jax.enable_x64(True):
        loaded = program_store.compile_stored(simulate.run_loop, args, precision)
        first, second = (jax.block_until_ready(exe(*args)) for exe in (compiled, loaded))
    for a, b in zip(jax.tree_util.tree_leaves(first), jax.tree_util.tree_leaves(second), strict=True):
        np.testing.assert_array_equal(a, b)
    assert key not in stored_programs._ahead

    _fresh_recent(monkeypatch)  # another invocation (another --set value): the last invocation's programs
    stored_programs.load_ahead("cwd\0run y")
    assert list(stored_programs._ahead) == [key]
    later = stored_programs._recent_path("cwd\0run z")
    later.write_text("0" * 64)  # the newest list, of a program not stored
    os.utime(later, (later.stat().st_mtime + 10,) * 2)
    _fresh_recent(monkeypatch)
    stored_programs.load_ahead("cwd\0run x")  # its own list first
    assert list(stored_programs._ahead) == [key]
    _fresh_recent(monkeypatch)
    stored_programs.load_ahead("cwd\0run w")  # the newest list: nothing there to load
    assert not stored_programs._ahead


def test_a_damaged_entry_loaded_ahead_warns_once_as_any(tmp_path, monkeypatch):
    monkeypatch.setenv("NEUROTRACK_CACHE_DIR", str(tmp_path))
    args, precision = _args(["sim.t_final=0.25"])
    key = program_store.program_key(simulate.run_loop, args, precision)
    programs = tmp_path / "programs"
    (programs / "recent").mkdir(parents=True)
    (programs / f"{key}.program").write_bytes(b"damaged")
    recent = stored_programs._recent_path("cwd\0run z")
    recent.write_text(key)
    _fresh_recent(monkeypatch)
    stored_programs.load_ahead("cwd\0run z")
    assert stored_programs._ahead[key].done.wait(60) and stored_programs._ahead[key].value is None
    with pytest.warns(RuntimeWarning, match="cannot load stored program") as caught, jax.enable_x64(True):
        out = jax.block_until_ready(program_store.compile_stored(simulate.run_loop, args, precision)(*args))
    assert len(caught) == 1 and np.all(np.isfinite(out["final"]["plant"]))
    assert (programs / f"{key}.program").read_bytes() == b""


def test_a_batch_on_one_device_is_stored_and_loaded_without_tracing(tmp_path, monkeypatch):
    """The league's batches (``devices=1``): single-device programs, which the store keeps and loads untraced."""
    monkeypatch.setenv("NEUROTRACK_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(simulate, "stores_programs", lambda: True)
    loops = [load_scenario(NAME, [*SHORT, "sim.t_final=0.35", f"plant.mass={m}"]).loop for m in (9.0, 11.0, 12.0)]
    assert len(simulate.batch_layout(3, devices=1)) == 2            # (blocks, block): no device axis
    first = simulate.simulate_batch(loops, devices=1)
    assert list((tmp_path / "programs").glob("*.program"))
    monkeypatch.setattr(simulate, "_COMPILED", {})                  # a new process: nothing compiled in memory
    traces = _trace_count()
    again = simulate.simulate_batch(loops, devices=1)
    assert traces[0] == 0, "a stored batch was traced again"
    for name, v in first.records.items():
        np.testing.assert_array_equal(again.records[name], v)
