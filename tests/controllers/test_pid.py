"""The PID behind the joint-space task on the two-link arm (arm-pid): it tracks, its integrator removes a
constant disturbance that the PD part leaves, its back-calculation keeps the integrator from winding up at
the torque limits, and a negative integral gain destabilises it (the integrator is not a learned law, so a
wrong sign is a gain, not a law factor).

Measured (arm-pid, K_p = 40, K_i = 400, Λ = 10, 20 s): steady RMS 2.2 mrad (q1) and 5.1 mrad (q2); with
torque limits (60, 30) N m the same with anti-windup, 88 rad and 0.7 rad without (the integrator winds up
during the first second's saturation and the arm spins)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from unlimited import UNLIMITED, UNLIMITED_MODEL

from neurotrack.results.runner import run_scenario
from neurotrack.scenarios.loader import load_scenario

SHORT = [("sim.record_dt", 0.05)]
LIMIT = [60.0, 30.0]  # N m: above the steady torques (50, 25) the reference needs, below the start's (240, 184)


def steady_rms(res) -> float:
    m = res.metrics()["tracking"]
    return max(m["q1"]["rms_steady"], m["q2"]["rms_steady"])


def test_pid_tracks_the_arm() -> None:
    res = run_scenario("arm-pid", [*SHORT, *UNLIMITED, *UNLIMITED_MODEL])
    assert not res.diverged
    assert steady_rms(res) < 0.008                                     # 5.1 mrad measured (q2)
    s = res.signals
    assert np.all(np.asarray(s["windup"]) == 0.0)                      # no limits: the tracking term is idle
    limited = run_scenario("arm-pid", SHORT).signals   # the arm's own limits: it works in the first tenths of a second
    assert np.any(np.asarray(limited["windup"]) != 0.0)


def test_the_integrator_does_the_work_against_gravity() -> None:
    full = steady_rms(run_scenario("arm-pid", SHORT))
    no_integral = steady_rms(run_scenario("arm-pid", [*SHORT, ("controller.gains.Ki", 0.0)]))
    assert no_integral > 4 * full                                      # 32 mrad against 5.1 mrad


@pytest.mark.parametrize("ki", [400.0, 0.0])
def test_integral_action_removes_a_constant_disturbance(ki: float) -> None:
    """At rest on a constant set-point, without gravity, τ_d = (0, 5) N m (disturbance_freq = 0): the PD part
    alone settles where M̂(q)K_pΛ e = τ_d (M̂ exact here), the integrator drives e to zero."""
    tau_d = np.array([0.0, 5.0])
    over = [*SHORT, ("sim.t_final", 6.0), ("plant.g", 0.0), ("plant.disturbance_freq", 0.0),
            ("plant.disturbance_amp", tau_d.tolist()), ("reference.amplitude", [0.0, 0.0]),
            ("reference.offset", [0.5, 0.5]), ("controller.gains.Ki", ki)]
    sc = load_scenario("arm-pid", over)
    res = run_scenario(sc)
    e = np.array([res.signals["e_q1"][-1], res.signals["e_q2"][-1]])
    ctrl = sc.loop.controller
    if ki > 0:
        assert np.max(np.abs(e)) < 1e-5
    else:
        M = np.asarray(ctrl.model.inertia_matrix(np.array([0.5, 0.5]) - e))   # at the arm's q = q_d − e
        # e = q_d − q and τ = M K_p Λ e = τ_d at rest (the plant subtracts τ_d from the input)
        predicted = np.linalg.solve(M, tau_d) / (ctrl.Kp * ctrl.Lam)
        np.testing.assert_allclose(e, predicted, rtol=0.02, atol=1e-5)
        assert np.max(np.abs(e)) > 5e-3


@pytest.fixture(scope="module")
def limited() -> dict[str, float]:
    over = [*SHORT, ("plant.torque_limit", LIMIT), ("controller.model.torque_limit", LIMIT)]
    out = {}
    for label, off in (("on", []), ("off", [("controller.gains.Tt", float("inf"))])):
        res = run_scenario("arm-pid", [*over, *off])
        tau = np.abs(np.stack([res.signals["tau1"], res.signals["tau2"]]))
        assert np.all(tau.max(axis=1) == LIMIT), label                  # the start saturates both joints
        m = res.metrics()["tracking"]
        out[label] = steady_rms(res)
        out[f"{label}_max"] = max(m["q1"]["max_abs"], m["q2"]["max_abs"])
        out[f"{label}_windup"] = float(np.max(res.signals["windup"]))
    return out


def test_anti_windup_keeps_the_tracking_at_the_torque_limits(limited: dict[str, float]) -> None:
    assert limited["on"] < 0.008                        # as unlimited: 5.0 mrad
    assert limited["on_max"] <= 1.0 + 1e-9              # never past the initial 1 rad error
    assert limited["on_windup"] > 0.0                   # and the tracking term did act


def test_without_anti_windup_the_integrator_winds_up(limited: dict[str, float]) -> None:
    assert limited["off"] > 100 * limited["on"]         # 88 rad against 5 mrad: the arm spins
    assert limited["off_max"] > 10.0


def test_a_negative_integral_gain_destabilises_the_loop() -> None:
    """K_i < 0 puts a pole of s² + K_p s + K_i in the right half-plane (the config refuses it; built here)."""
    sc = load_scenario("arm-pid", [*SHORT, ("sim.t_final", 5.0)])
    flipped = dataclasses.replace(sc.loop.controller, Ki=-sc.loop.controller.Ki)
    res = run_scenario(dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, controller=flipped)))
    ok = run_scenario(sc)
    assert res.diverged or steady_rms(res) > 100 * steady_rms(ok)


def test_the_model_limits_are_part_of_the_belief() -> None:
    sc = load_scenario("arm-pid", [("controller.model.torque_limit", LIMIT)])
    assert "torque_limit" in sc.table["controller"]["model"]
    np.testing.assert_array_equal(sc.loop.controller.model.torque_limit, LIMIT)
    np.testing.assert_array_equal(sc.loop.plant.torque_limit, [265.0, 113.0])   # the truth keeps its own
