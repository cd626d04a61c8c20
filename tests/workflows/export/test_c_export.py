"""``neurotrack export --format c``: the header's contract (names, sizes, tables matching export.json), a
warning-free C99 build, nt_init as the runtime's initial state (or a saved one), nt_step refusing a non-finite
result with the state kept, and one-line errors with exit 2."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.infra.errors import ConfigError
from neurotrack.runtime import ControllerRuntime
from neurotrack.runtime.state_file import named_leaves
from neurotrack.scenarios import load_scenario
from neurotrack.workflows.export.c_build import HOST_FLAGS, HostController, build_host, missing_tools
from neurotrack.workflows.export.to_c import emit_c, period_program

NAME = "mecanum-tlnac-wheels"
needs_gcc = pytest.mark.skipif(bool(missing_tools("gcc")), reason="no gcc on this machine")


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "neurotrack.cli", "export", *args], capture_output=True, text=True,
                          timeout=300)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("c") / "out"
    out = cli(NAME, "--format", "c", "--target", "avr", "--out", str(d))
    assert out.returncode == 0, out.stderr
    return d, json.loads((d / "export.json").read_text())


def _table(source: str, name: str) -> list[str]:
    body = re.search(rf"const char \*const nt_{name}\[\w+\] = \{{(.*?)\}};", source).group(1)
    return re.findall(r'"((?:[^"\\]|\\.)*)"', body)


def test_the_header_declares_the_contract_and_the_tables_match_the_sidecar(exported):
    d, info = exported
    assert sorted(p.name for p in d.iterdir()) == ["export.json", "firmware.ino", "main.c", "nt_controller.c",
                                                   "nt_controller.h"]
    h, c = (d / "nt_controller.h").read_text(), (d / "nt_controller.c").read_text()
    rt = ControllerRuntime.from_scenario(NAME)
    for decl in ("typedef struct nt_state nt_state;", "size_t nt_state_size(void);", "void nt_init(nt_state *s);",
                 "int nt_step(nt_state *s, const float y[NT_NY], float t, float u[NT_NU]);",
                 "#define NT_NY 10", "#define NT_NU 4", "#define NT_SAMPLE_TIME 0.1f"):
        assert decl in h, decl
    assert info["measurement"]["names"] == list(rt.measurement_names) == _table(c, "measurement_names")
    assert info["measurement"]["units"] == list(rt.measurement_units) == _table(c, "measurement_units")
    assert info["input"]["names"] == list(rt.input_names) == _table(c, "input_names")
    assert info["input"]["units"] == list(rt.input_units) == ["V"] * 4 == _table(c, "input_units")
    for i, n in enumerate(rt.measurement_names):  # and as comments
        assert f"y[{i:2d}] {n} (" in h
    assert [s["name"] for s in info["state"]] == list(named_leaves(rt.state))
    includes = set(re.findall(r"#include <([^>]+)>", h + c.split("#if defined(__AVR__)")[0]))
    assert includes <= {"math.h", "stdint.h", "stddef.h"}, includes
    assert "malloc" not in c and not re.search(r"^static (?!const)[^(]*[;=]", c, re.MULTILINE)  # heap, mutable globals


@needs_gcc
def test_it_builds_warning_free_and_starts_from_the_runtimes_state(exported, tmp_path):
    d, info = exported
    lib = build_host(d, tmp_path / "lib.so")  # HOST_FLAGS: -Werror
    assert "-Werror" in HOST_FLAGS and "-std=c99" in HOST_FLAGS
    c = HostController(lib, info)
    assert c.state_size == 4 * sum(int(np.prod(s["shape"])) for s in info["state"])
    rt = ControllerRuntime.from_scenario(NAME, ["sim.precision=float32"])
    for k, v in named_leaves(rt.state).items():
        np.testing.assert_array_equal(c.state[k], v)
    y = rt.layout.flatten(rt.loop.plant.measure(rt.loop.plant.initial_state())).astype(np.float32)
    for k in range(5):  # from a state learned on the runtime: --state FILE
        rt.step(y + k, 0.1 * k)
    rt.save_state(tmp_path / "learned.npz")
    out = cli(NAME, "--format", "c", "--state", str(tmp_path / "learned.npz"), "--prefix", "wheel_",
              "--out", str(tmp_path / "s"))
    assert out.returncode == 0, out.stderr
    info2 = json.loads((tmp_path / "s" / "export.json").read_text())
    assert info2["prefix"] == "wheel_" and "int wheel_step(wheel_state *s" in (tmp_path / "s" /
                                                                            "wheel_controller.h").read_text()
    c2 = HostController(build_host(tmp_path / "s"), info2)
    for k, v in named_leaves(rt.state).items():
        np.testing.assert_array_equal(c2.state[k], v)
    np.testing.assert_array_equal(c2.step(y, 0.5)[1], rt.step(y, 0.5).astype(np.float32))


@needs_gcc
def test_a_non_finite_result_is_refused_and_the_state_kept(exported, tmp_path):
    d, info = exported
    c = HostController(build_host(d, tmp_path / "lib.so"), info)
    y = np.zeros(10, np.float32)
    assert c.step(y, 0.0)[0] == 0
    before = c.state
    y[6] = np.inf  # a wheel speed
    rc, _ = c.step(y, 0.1)
    assert rc != 0
    for k, v in c.state.items():
        np.testing.assert_array_equal(v, before[k])


@pytest.mark.parametrize(("args", "message"), [
    (["--format", "c", "--prefix", "9x"], "--prefix"),
    (["--format", "c", "--target", "esp32"], "--target"),
    (["--format", "onnx", "--prefix", "a_"], "only with --format c"),
])
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, args, message):
    out = cli(NAME, *args, "--out", str(tmp_path / "o"))
    assert out.returncode == 2 and message in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert not (tmp_path / "o").exists()


def test_avr_target_of_a_law_that_is_not_per_wheel_firmware_is_one_line(tmp_path):
    out = cli("arm-pid", "--format", "c", "--target", "avr", "--out", str(tmp_path / "o"))
    assert out.returncode == 2 and "not a per-wheel firmware law" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_an_operation_without_c_names_it_and_the_law():
    prog = period_program(load_scenario("arm-pid"))
    specs = [jax.ShapeDtypeStruct(v.aval.shape, v.aval.dtype) for v in prog.closed.jaxpr.invars]

    def sorted_step(*args):  # the law's step with an operation the emitter has no C for
        return (jnp.sort(args[-2])[:2], *args[:-2])

    with jax.enable_x64(False):
        closed = jax.make_jaxpr(sorted_step)(*specs)
    with pytest.raises(ConfigError, match=r"arm-pid \(pid\): no C for the operation 'sort'") as info:
        emit_c(dataclasses.replace(prog, closed=closed))
    assert "\n" not in str(info.value)
