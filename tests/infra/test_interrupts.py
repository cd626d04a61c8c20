"""Where a Ctrl-C may not be raised at once, and that the command line's handler raises it just after."""

from __future__ import annotations

import gc
import os
import signal
import subprocess
import sys
import textwrap

import pytest

from neurotrack import cli
from neurotrack.infra import interrupts


def test_an_ordinary_frame_is_safe():
    """Checked on a thread of its own: its stack holds nothing but this function and threading's (the test
    runner's own stack may hold an exec'd string, as pytest-xdist's workers do)."""
    import threading

    seen: list[bool] = []
    thread = threading.Thread(target=lambda: seen.append(interrupts.unsafe_to_raise(sys._getframe())))
    thread.start()
    thread.join()
    assert seen == [False]


def test_an_evaluated_string_a_gc_callback_and_an_import_are_not(tmp_path, monkeypatch):
    assert eval("__import__('neurotrack.infra.interrupts').infra.interrupts.unsafe_to_raise("
                "__import__('sys')._getframe())")
    seen: list[bool] = []

    def callback(phase, info):
        seen.append(interrupts.unsafe_to_raise(sys._getframe()))

    gc.callbacks.append(callback)
    try:
        gc.collect()
    finally:
        gc.callbacks.remove(callback)
    assert seen and all(seen)
    (tmp_path / "probe_module.py").write_text(
        "import sys\nfrom neurotrack.infra import interrupts\nUNSAFE = interrupts.unsafe_to_raise(sys._getframe())\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import probe_module

    assert probe_module.UNSAFE


PROGRAM = """
import os, signal, sys, time
from neurotrack.cli import _catch_interrupts

_catch_interrupts()
try:
    {work}
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:  # the redelivered Ctrl-C lands here
        time.sleep(0.005)
    sys.exit(1)
except KeyboardInterrupt:
    print("raised after", {after}, flush=True)
    sys.exit(130)
"""


def _run(tmp_path, work: str, after: str) -> subprocess.CompletedProcess:
    script = tmp_path / "program.py"
    script.write_text(PROGRAM.format(work=work, after=after))
    return subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60,
                          cwd=tmp_path)


def test_ctrl_c_inside_an_eval_is_raised_after_it_and_the_exit_code_stays_130(tmp_path):
    # raised inside the eval, CPython 3.11 would record it as unhandled and end the process by SIGINT (-2)
    res = _run(tmp_path, "done = []; eval(\"__import__('os').kill(__import__('os').getpid(), 2) or "
                         "done.append(sum([i for i in range(10**6)]))\")", "*done")
    assert (res.returncode, res.stderr.strip(), res.stdout.strip()) == (130, "interrupted",
                                                                         f"raised after {sum(range(10**6))}")


def test_ctrl_c_inside_a_weakref_callback_is_raised_again_after_it_without_a_word(tmp_path):
    # raised inside the callback, Python prints "Exception ignored in ..." and drops it: the run would go on
    program = textwrap.dedent("""
        import weakref
        class Thing: pass
        thing = Thing()
        def gone(_):
            os.kill(os.getpid(), 2)
            sum([i for i in range(10**6)])  # the handler runs in here
        ref = weakref.ref(thing, gone)
        del thing
    """).replace("\n", "\n    ")
    res = _run(tmp_path, program, "'the callback'")
    assert (res.returncode, res.stderr.strip(), res.stdout.strip()) == (130, "interrupted",
                                                                         "raised after the callback")


def test_ctrl_c_inside_an_import_leaves_the_module_whole(tmp_path):
    (tmp_path / "slow_module.py").write_text(textwrap.dedent("""
        import os
        os.kill(os.getpid(), 2)
        TOTAL = sum([i for i in range(10**6)])  # runs to the end: nothing half-initialised
    """))
    res = _run(tmp_path, "import slow_module", "sys.modules['slow_module'].TOTAL")
    assert (res.returncode, res.stderr.strip(), res.stdout.strip()) == (130, "interrupted",
                                                                         f"raised after {sum(range(10**6))}")


def test_an_error_an_extension_makes_of_the_ctrl_c_still_exits_130(monkeypatch, capsys):
    """pybind11 turns a KeyboardInterrupt raised while it converts arguments (rclpy's take_message) into
    ``RuntimeError: Unable to convert call argument``: after a Ctrl-C that is the interrupt, not a crash."""
    def interrupted_in_an_extension():
        interrupts.mark()  # what the handler did before raising
        raise RuntimeError("Unable to convert call argument '0' to Python object")

    def failing():
        raise RuntimeError("a real error")

    before = signal.getsignal(signal.SIGINT)
    try:
        monkeypatch.setattr(interrupts, "_pending", False)
        monkeypatch.setattr(cli, "app", interrupted_in_an_extension)
        with pytest.raises(SystemExit) as done:
            cli.main()
        assert done.value.code == 130
        monkeypatch.setattr(interrupts, "_pending", False)
        monkeypatch.setattr(cli, "app", failing)
        with pytest.raises(RuntimeError, match="a real error"):  # without a Ctrl-C an error is an error
            cli.main()
    finally:
        signal.signal(signal.SIGINT, before)


def test_ctrl_c_while_the_command_line_imports_jax_is_one_line_and_130(tmp_path):
    """``neurotrack`` imports JAX (0.7 s) before ``main()``: its Ctrl-C handling starts before that import."""
    (tmp_path / "imported_at_start.py").write_text(textwrap.dedent("""
        import os
        os.kill(os.getpid(), 2)
        TOTAL = sum([i for i in range(10**6)])  # the handler runs in here: an import, raised after it
    """))
    program = textwrap.dedent("""
        import sys
        import neurotrack.infra.host as host
        real = host.import_jax
        def import_jax():
            import imported_at_start  # noqa: F401
            real()
        host.import_jax = import_jax
        sys.argv = ["neurotrack", "list"]
        from neurotrack.cli import entry
        entry()
    """)
    res = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=120, cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert (res.returncode, res.stderr.strip(), res.stdout) == (130, "interrupted", "")


@pytest.mark.parametrize("where", ["the import", "the command line's set-up"])
def test_a_ctrl_c_put_off_until_it_is_safe_ends_before_the_command_starts(tmp_path, where):
    """Where every redelivery of the signal lands in another unsafe frame (typer evaluates string
    annotations while it builds the command line; JAX's import is long), the interrupt is still only put
    off: the command line ends at its next safe point, before the command prints anything. Redelivery is
    switched off here, so that the safe point is all there is (with it, the test would race the timer)."""
    hook = "host.import_jax" if where == "the import" else "host.configure"
    program = textwrap.dedent(f"""
        import os, sys
        import neurotrack.infra.host as host
        import neurotrack.infra.interrupts as interrupts
        import neurotrack.cli as cli
        interrupts.redeliver = lambda delay_s=0.02: None
        real = {hook}
        def hooked(*args, **kwargs):
            real(*args, **kwargs)
            safe = interrupts.unsafe_to_raise
            interrupts.unsafe_to_raise = lambda frame: True  # the handler only marks it, as in an import
            os.kill(os.getpid(), 2)
            for _ in range(10**5):
                pass  # the handler runs in here
            interrupts.unsafe_to_raise = safe
        {hook} = hooked
        sys.argv = ["neurotrack", "list"]
        cli.entry()
    """)
    res = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert (res.returncode, res.stderr.strip(), res.stdout) == (130, "interrupted", "")
