"""Computed torque + nonlinear disturbance observer: the estimate is a first-order filter of the disturbance at
the bandwidth ℓ (eq. 4 of the module), the observer makes nominal computed torque track better, and a wrong
observer law (flipped, frozen, or ℓ → −ℓ) fails."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from mutation import mutant_records
from unlimited import UNLIMITED

from neurotrack.infra.errors import ConfigError
from neurotrack.scenarios import load_scenario
from neurotrack.sim.simulate import simulate

LAW_MUTATIONS = (("computed-torque-dob", "z"),)

EXACT_ARM = [("controller.model.friction_viscous", [0.1, 0.1]), ("controller.model.friction_coulomb", [0.1, 0.1]),
             *UNLIMITED]


def steady_rms(rec: dict[str, np.ndarray]) -> float:
    """RMS of both joints' angle errors over the last third of the run (NaN past a divergence: inf)."""
    n = len(rec["q1"])
    err = np.stack([rec["q1_r"] - rec["q1"], rec["q2_r"] - rec["q2"]])[:, 2 * n // 3:]
    rms = float(np.sqrt(np.mean(err**2)))
    return rms if math.isfinite(rms) else math.inf


def first_order(rec: dict[str, np.ndarray], ell: float, d: np.ndarray, names: tuple[str, ...]) -> float:
    """max over the run of |d̂ − d(1 − e^{−ℓt})|: how far the estimate is from eq. (4) with d constant."""
    t = rec["t"]
    return max(float(np.max(np.abs(rec[f"d_hat_{n}"] - d[i] * (1.0 - np.exp(-ell * t)))))
               for i, n in enumerate(names))


@pytest.mark.parametrize("ell", [5.0, 50.0])
def test_the_estimate_follows_a_constant_disturbance_as_a_first_order_filter_at_ell(ell: float) -> None:
    """Exact model (friction included) and τ_d = (0, 2) N m from t = 0 (``disturbance_freq = 0``: amp ⊙ (sin 0,
    cos 0)) while the arm tracks its sinusoids: d̂(t) = τ_d(1 − e^{−ℓt}), 95 % of it by 3/ℓ."""
    a = 2.0
    sc = load_scenario("arm-dob", [*EXACT_ARM, ("plant.disturbance_amp", [0.0, a]), ("plant.disturbance_freq", 0.0),
                                   ("controller.gains.L_obs", ell), ("sim.t_final", 1.0), ("sim.record_dt", 0.005)])
    rec = simulate(sc.loop).records
    assert first_order(rec, ell, np.array([0.0, a]), ("dq1", "dq2")) < 1e-5 * a   # ≤ 7e-8 N m measured (ℓ = 50)
    late = rec["t"] >= 3.0 / ell
    assert np.all(np.abs(rec["d_hat_dq2"][late] - a) <= 0.05 * a)
    assert np.all(np.abs(rec["d_hat_dq1"]) < 1e-6)


def test_on_a_pendulum_whose_inertia_moves_with_q_and_whose_disturbance_enters_with_the_other_sign() -> None:
    """The double pendulum's M(q) depends on q1 − q2 (the Ṁ̂ν term of eq. 3 is needed) and its d(t) = a sin(ωt + φ)
    is added to the input: in ``Mechanical``'s sign τ_d = −a, which is what d̂ must converge to."""
    a, ell = np.array([0.5, -0.3]), 20.0
    sc = load_scenario("pendulum-rnn-pi", [*UNLIMITED, ("controller.kind", "computed-torque-dob"), ("sim.t_final", 1.0),
                                           ("sim.record_dt", 0.005), ("plant.disturbance_amp", list(a)),
                                           ("plant.disturbance_freq", [0.0, 0.0]),
                                           ("plant.disturbance_phase", [math.pi / 2, math.pi / 2]),
                                           ("controller.gains.L_obs", ell)])
    rec = simulate(sc.loop).records
    assert float(np.max(np.abs(rec["dq1"]))) > 0.5   # the pendulum moves: Ṁ̂ν is not negligible
    assert first_order(rec, ell, -a, ("dq1", "dq2")) < 1e-5


def test_a_negative_bandwidth_is_refused_in_a_line_naming_the_key() -> None:
    with pytest.raises(ConfigError, match=r"controller\.gains\.L_obs"):
        load_scenario("arm-dob", [("controller.gains.L_obs", -20.0)])


@pytest.fixture(scope="module")
def arm_runs() -> dict[str, float]:
    """Steady RMS on arm-dob (the model without friction, τ_d = (sin t, 0.5 cos t)): the observer on and off,
    its z law correct, flipped and frozen (one program), and ℓ → −ℓ."""
    loop = load_scenario("arm-dob", [("sim.record_dt", 0.05)]).loop
    out = {mutant: steady_rms(rec) for (_, mutant), rec in
           mutant_records("z", loop.plant, loop.controller, loop.reference, loop.sim).items()}
    for label, ctrl in (("observer-off", dataclasses.replace(loop.controller, observer=False)),
                        ("negative-ell", dataclasses.replace(loop.controller, L_obs=-loop.controller.L_obs))):
        out[label] = steady_rms(simulate(dataclasses.replace(loop, controller=ctrl)).records)
    return out


@pytest.mark.slow
def test_the_observer_makes_nominal_computed_torque_track_better(arm_runs: dict[str, float]) -> None:
    assert arm_runs["correct"] < 1e-3                           # 5.4e-4 rad measured
    assert arm_runs["observer-off"] > 10 * arm_runs["correct"]  # 1.4e-2 rad: plain computed torque


@pytest.mark.slow
@pytest.mark.parametrize("mutant", ["flipped", "frozen", "negative-ell"])
def test_a_wrong_observer_law_tracks_worse(arm_runs: dict[str, float], mutant: str) -> None:
    assert arm_runs[mutant] > 10 * arm_runs["correct"]
