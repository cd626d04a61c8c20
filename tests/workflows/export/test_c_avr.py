"""``neurotrack export mecanum-tlnac-wheels --format c --target avr`` on the ATmega328p: the firmware (main.c and the
controller, avr-gcc -Os) fits the chip, a step takes well under its 0.1 s period at 16 MHz in simavr, and the
robot's log replayed through the simulated chip gives the runtime's PWM.

Measured (avr-gcc 5.4, avr-libc 2.0, simavr 1.6): firmware 10.5 KB flash, 144 B static RAM + 84-88 B (main) +
582 B (nt_step) of stack frames; 130,000-143,000 cycles a step (8.9 ms at 16 MHz, 9 % of the period). Over the
log's 400 periods the chip's u equals the host build's and the float32 runtime's to the bit (0 ulps: the law
truncates to whole counts before the volts are formed), and its PWM counts equal ``explog.replay_controller``'s
(float64) at every period.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from c_loop import closed_loop
from typer.testing import CliRunner

from neurotrack import cli
from neurotrack.runtime import ControllerRuntime
from neurotrack.scenarios import load_scenario
from neurotrack.workflows import explog
from neurotrack.workflows.export.c_build import CHIPS, HostController, build_host, missing_tools
from neurotrack.workflows.export.chip import TOOLS, counts, log_rows, replay_log_on_chip, run_rows

NAME = "mecanum-tlnac-wheels"
PERIOD_CYCLES = 0.1 * 16e6
STATE_RTOL = 1e-5

pytestmark = pytest.mark.skipif(bool(missing_tools(*TOOLS, "gcc")),
                                reason=f"needs {', '.join(missing_tools(*TOOLS, 'gcc'))} (apt-get install gcc-avr "
                                       "avr-libc simavr; CI installs them)")


@pytest.fixture(scope="module")
def chip(tmp_path_factory):
    sc = load_scenario(NAME)
    log = explog.load_log(volts_per_count=float(sc.loop.plant.supply) / explog.PWM_RANGE[1])
    d = tmp_path_factory.mktemp("avr")
    return sc, log, d, replay_log_on_chip(sc, log, d)


def test_the_firmware_fits_the_atmega328p_and_a_step_takes_well_under_its_period(chip):
    _, log, d, ran = chip
    fw = ran["firmware"]
    flash, ram = CHIPS["atmega328p"]
    assert fw["flash"] < flash and fw["ram"] < ram and fw["fits"], fw
    assert fw["data"] == 0  # every constant in flash (PROGMEM)
    assert (ran["rc"] == 0).all() and len(ran["cycles"]) == len(log.t)
    assert ran["cycles"].max() < 0.25 * PERIOD_CYCLES, ran["cycles"].max()
    assert ran["cycles"].min() > 1000  # the timer counted the step, not nothing
    assert sorted(json.loads((d / "export.json").read_text())["avr"]["files"]) == ["firmware.ino", "main.c"]


def test_the_log_through_the_chip_gives_the_runtimes_and_the_host_builds_pwm(chip):
    sc, log, d, ran = chip
    rows, times = log_rows(sc, log.speeds), np.asarray(log.t, np.float32)
    host = HostController(build_host(d), json.loads((d / "export.json").read_text()))
    u_host = np.array([host.step(y, t)[1] for y, t in zip(rows, times, strict=True)])
    rt = ControllerRuntime(load_scenario(NAME, ["sim.precision=float32"]))
    u_rt = np.array([rt.step(y, t) for y, t in zip(rows, times, strict=True)]).astype(np.float32)
    np.testing.assert_array_equal(ran["u"], u_host)  # to the bit
    np.testing.assert_array_equal(ran["u"], u_rt)
    np.testing.assert_array_equal(ran["pwm"], counts(u_rt, sc))
    np.testing.assert_array_equal(ran["pwm"], explog.replay_controller(sc.loop, log))


def test_the_chip_steps_as_the_host_build_on_the_simulated_robots_measurements(chip):
    """The law's PWM saturates at most periods (on the log and in the simulated run), so the chip's final state is
    compared too: the weights and integrators after 100 periods of the simulated robot's measurements."""
    sc, _, d, _ = chip
    info = json.loads((d / "export.json").read_text())
    host = HostController(build_host(d), info)
    loop = closed_loop(NAME, host, steps=100)
    ys, times = loop["y"][:100], np.float32(0.1) * np.arange(100, dtype=np.float32)
    ran = run_rows(info, d, ys, times)
    np.testing.assert_array_equal(ran["u"], loop["u_c"][:100])  # to the bit, from the same state
    host.reset()
    for y, t in zip(ys, times, strict=True):
        host.step(y, t)
    diff = np.abs(ran["state_words"].view(np.float32).astype(np.float64) - host.state_words.view(np.float32))
    scale = np.maximum(1.0, np.abs(host.state_words.view(np.float32)))
    assert np.max(diff / scale) <= STATE_RTOL, np.max(diff / scale)  # weights, integrators after 100 periods


def test_replay_log_shows_the_chips_pwm_beside_the_logged(tmp_path):
    result = CliRunner().invoke(cli.app, ["replay-log", "--chip", "--no-plots", "--out", str(tmp_path / "r")],
                                env={"COLUMNS": "220"})
    assert result.exit_code == 0, result.output
    assert "PWM rms chip−log" in result.output and "on the atmega328p" in result.output
    data = json.loads((tmp_path / "r" / "replay.json").read_text())
    assert all(w["pwm_chip_replay_max_diff"] == 0.0 for w in data["wheels"])
    assert all(abs(w["pwm_chip_rms_diff"] - w["pwm_replay_rms_diff"]) < 1e-9 for w in data["wheels"])
