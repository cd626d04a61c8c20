"""Computed torque with the controller's model, and the oracle handed the truth.

The theory (Slotine & Li 1991, §9.2): with the exact model and no disturbance the closed loop is
M ṙ + (C + M K_v) r = 0, so the error decays to what the integrator leaves (set by dt, not by the gains), and
½ rᵀ M r never rises; a wrong model leaves a residual error the oracle does not have."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from neurotrack.infra.errors import ConfigError
from neurotrack.metrics import lyapunov_metrics
from neurotrack.results.runner import run_scenario
from neurotrack.scenarios.loader import load_scenario

ORACLE = ("controller.kind", "computed-torque-oracle")
ARM_CALM = [("plant.disturbance_amp", [0.0, 0.0]), ("sim.t_final", 8.0), ("sim.record_dt", 0.02)]


def final_error(overrides: list, scenario: str = "arm-computed-torque") -> float:
    m = run_scenario(scenario, overrides).metrics()["tracking"]
    return max(m["q1"]["final_abs"], m["q2"]["final_abs"])


PENDULUM_CALM = [("plant.disturbance_amp", [0.0, 0.0]), ("plant.q0", [0.3, -0.2]), ("sim.t_final", 20.0),
                 ("sim.record_dt", 0.02)]
CASES = [("arm-computed-torque", ARM_CALM), ("pendulum-rnn-pi", PENDULUM_CALM)]


@pytest.mark.parametrize(("scenario", "calm"), CASES, ids=["arm", "pendulum"])
def test_the_oracle_tracks_to_rounding_whatever_its_gains(scenario: str, calm: list) -> None:
    floor = {kv: final_error([ORACLE, *calm, ("controller.gains.Kv", kv)], scenario) for kv in (5.0, 40.0)}
    assert max(floor.values()) < 1e-9, floor                    # ~1e-13 measured: nothing but rounding is left


@pytest.mark.parametrize(("scenario", "calm"), CASES, ids=["arm", "pendulum"])
def test_the_oracles_error_is_set_by_the_step(scenario: str, calm: list) -> None:
    """The error transient converges in dt at RK4's order: halving dt shrinks its deviation ~16×."""
    def errors(dt: float) -> np.ndarray:
        sig = run_scenario(scenario, [ORACLE, *calm, ("sim.t_final", 2.0), ("sim.dt", dt)]).signals
        return np.stack([sig["e_q1"], sig["e_q2"]])

    fine = errors(5e-4)
    dev = [float(np.max(np.abs(errors(dt) - fine))) for dt in (4e-3, 2e-3)]
    assert dev[1] > 0 and dev[0] / dev[1] > 8, dev


def test_a_30_percent_wrong_model_tracks_measurably_worse_than_the_oracle() -> None:
    wrong = [("controller.model.m1", 0.8 * 1.3), ("controller.model.m2", 2.3 * 1.3),
             ("controller.model.friction_viscous", [0.1, 0.1]), ("controller.model.friction_coulomb", [0.1, 0.1])]
    m_wrong = run_scenario("arm-computed-torque", [*ARM_CALM, *wrong]).metrics()["tracking"]
    m_oracle = run_scenario("arm-computed-torque", [ORACLE, *ARM_CALM]).metrics()["tracking"]
    for q in ("q1", "q2"):
        assert m_wrong[q]["rms_steady"] > 1e3 * m_oracle[q]["rms_steady"]
        assert m_wrong[q]["rms_steady"] < 0.05                   # worse, and still tracking


def test_the_nominal_model_leaves_an_error_the_feedforward_removes() -> None:
    full = run_scenario("arm-computed-torque", ARM_CALM).metrics()["tracking"]
    pd = run_scenario("arm-computed-torque", [*ARM_CALM, ("controller.feedforward.enabled", False)]).metrics()
    for q in ("q1", "q2"):
        assert pd["tracking"][q]["rms_steady"] > 5 * full[q]["rms_steady"]


def test_v_never_rises_with_the_exact_model() -> None:
    res = run_scenario("arm-computed-torque", [ORACLE, *ARM_CALM])
    lyap = lyapunov_metrics(res.signals["lyapunov"])
    assert lyap["initial"] > 1.0 and lyap["final"] < 1e-12
    assert lyap["rise_fraction"] < 1e-9


def test_zeroed_feedback_leaves_the_initial_error() -> None:
    """K_v = Λ = 0: the feed-forward alone replays q̈_d from the wrong start and never corrects the offset."""
    m = run_scenario("arm-computed-torque", [ORACLE, *ARM_CALM, ("controller.gains.Kv", 0.0),
                                             ("controller.gains.Lambda", 0.0)])
    assert m.diverged or m.metrics()["tracking"]["q1"]["final_abs"] > 0.1


def test_the_oracle_follows_the_perturbed_plant_and_refuses_a_model() -> None:
    sc = load_scenario("arm-computed-torque", [ORACLE, ("plant.m2", 3.0)])
    assert float(sc.loop.controller.model.m2) == 3.0 and float(sc.loop.plant.m2) == 3.0
    assert float(load_scenario("arm-computed-torque", [("plant.m2", 3.0)]).loop.controller.model.m2) == 2.3
    with pytest.raises(ConfigError, match=r"controller\.model: computed-torque-oracle is handed the true plant"):
        load_scenario("arm-computed-torque", [ORACLE, ("controller.model.m2", 3.0)])
    import tomllib

    from neurotrack.scenarios.loader import build_scenario

    again = build_scenario(tomllib.loads(sc.to_toml()))  # its resolved TOML (show, scenario.toml) loads again
    assert float(again.loop.controller.model.m2) == 3.0 and not sc.table["controller"]["model"]


def test_the_oracle_is_not_deployable(tmp_path) -> None:
    from neurotrack.runtime.controller_runtime import ControllerRuntime

    with pytest.raises(ConfigError, match="computed-torque-oracle is an oracle"):
        ControllerRuntime(load_scenario("arm-computed-torque", [ORACLE]))
    out = subprocess.run([sys.executable, "-m", "neurotrack.cli", "export", "arm-computed-torque", "--set",
                          "controller.kind=computed-torque-oracle", "--format", "onnx", "--out", str(tmp_path / "x")],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 2 and "is an oracle (it is handed the true plant), not deployable" in out.stderr
    assert not (tmp_path / "x").exists()


def test_the_law_acts_through_the_plants_input_map_on_every_kind_of_plant() -> None:
    """On the differential drive (reduced dynamics, Kanayama's task) and the Mecanum robot (voltages)."""
    for scenario in ("wmr-mlp-computed-torque", "mecanum-tlnac"):
        res = run_scenario(scenario, [ORACLE, ("sim.t_final", 10.0)])
        assert not res.diverged, scenario
        assert np.all(np.isfinite(res.signals["lyapunov"]))


def test_the_oracle_is_labelled_in_its_results_and_on_the_console(tmp_path) -> None:
    import json

    from typer.testing import CliRunner

    from neurotrack.cli import app

    out = CliRunner().invoke(app, ["run", "arm-computed-torque", "--set", "controller.kind=computed-torque-oracle",
                                   "--set", "sim.t_final=0.5", "--no-plots", "--out", str(tmp_path / "o")])
    assert out.exit_code == 0 and "ORACLE: the controller was handed the true plant" in out.output
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["oracle"] is True
    assert run_scenario("arm-computed-torque", [("sim.t_final", 0.5)]).metrics()["oracle"] is False


def test_the_oracle_runs_as_computed_torque_in_one_program_and_keeps_its_label() -> None:
    """Its step is computed torque's (``runs_as``): the engine runs it as that class, so the two laws on one robot
    are one compiled program; the scenario, and so its results, stay the oracle's."""
    import dataclasses

    from neurotrack.controllers.computed_torque import ComputedTorque, ComputedTorqueOracle
    from neurotrack.description import system
    from neurotrack.results.runner import run_batch
    from neurotrack.sim.structure import program_signature

    law, oracle = (load_scenario("arm-computed-torque", [*extra, *ARM_CALM]) for extra in ([], [ORACLE]))
    ran = oracle.loop.controller.as_run()
    assert type(ran) is ComputedTorque and type(oracle.loop.controller) is ComputedTorqueOracle
    assert program_signature(oracle.loop.as_run()) == program_signature(law.loop.as_run())
    assert float(ran.model.m2) == float(oracle.loop.plant.m2)  # still handed the truth
    both = run_batch([law, oracle])  # one batch: one program
    alone = run_batch([oracle])[0]
    assert both[1].oracle and not both[0].oracle
    np.testing.assert_allclose(both[1]["q1"], alone["q1"], rtol=1e-12, atol=1e-14)

    @system
    class Flipped(ComputedTorqueOracle):  # a test's changed law: its own program, not computed torque's
        pass

    ct = oracle.loop.controller
    flipped = Flipped(**{f.name: getattr(ct, f.name) for f in dataclasses.fields(ct)})
    assert type(flipped.as_run()) is Flipped

    @system
    class Wider(ComputedTorque):
        extra: float = 1.0
        runs_as = ComputedTorque

    with pytest.raises(TypeError, match="must be a base class with the same fields"):
        Wider().as_run()
