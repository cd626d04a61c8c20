"""Slotine–Li adaptive control: θ̂ identifies the arm's base parameters under persistent excitation, V̇ = −sᵀK_D s
exactly, a flipped or frozen θ̂ law fails, the projection keeps θ̂ in its box, bad config is one line."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mutation import lyapunov_holds, mutant_records
from unlimited import UNLIMITED

from neurotrack.infra.errors import ConfigError
from neurotrack.metrics import lyapunov_metrics
from neurotrack.networks.projection import project_box_rate
from neurotrack.references.base import RefView
from neurotrack.scenarios import load_scenario
from neurotrack.sim import simulate_batch

LAW_MUTATIONS = (("slotine-li", "theta_hat"),)

KD = 10.0
# arm-slotine-li (masses 30 % off, no friction in the model) with the disturbance off and a persistently exciting
# reference: two sinusoids per joint at four distinct frequencies; Γ larger on the friction parameters, whose
# regressor columns (q̇, tanh(q̇/ε)) are nearly collinear and so slow to separate.
PE = [("plant.disturbance_amp", [0.0, 0.0]),
      ("reference.amplitude", [[0.8, 0.6], [0.4, 0.5]]), ("reference.omega", [[1.0, 1.3], [2.3, 3.1]]),
      ("reference.phase", [[0.0, 1.57], [0.5, 0.0]]),
      ("controller.gains.Gamma", [10.0] * 5 + [100.0] * 4), ("controller.gains.KD", KD),
      ("sim.t_final", 60.0), ("sim.record_dt", 0.05), ("sim.lyapunov_rate", True), *UNLIMITED]
RIGID = ("inertia_1", "inertia_2", "inertia_12", "gravity_1", "gravity_2")
FRICTION = ("viscous_1", "viscous_2", "coulomb_1", "coulomb_2")


def steady_rms(rec: dict[str, np.ndarray]) -> float:
    """RMS of both joints' angle errors over the last third of the run (inf for a run that is not finite)."""
    n = len(rec["q1"])
    err = np.stack([rec["q1_r"] - rec["q1"], rec["q2_r"] - rec["q2"]])[:, 2 * n // 3:]
    value = float(np.sqrt(np.mean(err**2)))
    return value if np.isfinite(value) else float("inf")


@pytest.fixture(scope="module")
def pe():
    sc = load_scenario("arm-slotine-li", PE)
    loop = sc.loop
    recs = mutant_records("theta_hat", loop.plant, loop.controller, loop.reference, loop.sim)
    return loop, {mutant: rec for (_, mutant), rec in recs.items()}


def estimates(rec: dict[str, np.ndarray], names: tuple[str, ...]) -> np.ndarray:
    return np.array([rec[f"theta_hat_{n}"][-1] for n in names])


@pytest.mark.slow
def test_persistent_excitation_identifies_every_base_parameter(pe) -> None:
    loop, runs = pe
    names = loop.plant.base_parameter_names
    assert set(names) == {*RIGID, *FRICTION}
    truth = dict(zip(names, np.asarray(loop.plant.base_parameters()), strict=True))
    start = dict(zip(names, np.asarray(loop.controller.initial_theta()), strict=True))
    final = dict(zip(names, estimates(runs["correct"], names), strict=True))
    for n in RIGID:   # θ̂(0) 14.5–30 % off; after 60 s within 1 % (measured ≤ 0.12 %)
        assert abs(start[n] - truth[n]) > 0.14 * truth[n], n
        assert abs(final[n] - truth[n]) < 0.01 * truth[n], (n, final[n], truth[n])
    for n in FRICTION:  # θ̂(0) = 0 (no friction in the model); within 25 % after 60 s (measured ≤ 17 %)
        assert start[n] == 0.0
        assert abs(final[n] - truth[n]) < 0.25 * truth[n], (n, final[n], truth[n])
    assert steady_rms(runs["correct"]) < 1e-3                    # 0.27 mrad measured


@pytest.mark.slow
def test_lyapunov_rate_is_minus_s_kd_s_exactly(pe) -> None:
    """V = ½sᵀMs + ½θ̃ᵀΓ⁻¹θ̃ with the true M, θ: the law cancels the cross term, V̇ = −KD·sᵀM̂(q)s ≤ 0."""
    loop, runs = pe
    rec = runs["correct"]
    V, Vdot = rec["lyapunov"], rec["lyapunov_dot"]
    q = jnp.stack([rec["q1"], rec["q2"]], axis=1)
    s = np.stack([rec["s_dq1"], rec["s_dq2"]], axis=1)
    M_hat = np.asarray(jax.vmap(loop.controller.model.inertia_matrix)(q))   # K_D = KD·M̂(q), the model's θ
    expected = -KD * np.einsum("ti,tij,tj->t", s, M_hat, s)
    np.testing.assert_allclose(Vdot, expected, rtol=1e-6, atol=1e-9 * float(np.max(np.abs(expected))))
    assert float(np.max(Vdot)) <= 0.0
    assert lyapunov_metrics(V)["rise_fraction"] < 1e-9 and V[-1] < 1e-3 * V[0]
    assert lyapunov_holds(rec)


@pytest.mark.slow
def test_a_flipped_or_frozen_parameter_law_fails(pe) -> None:
    loop, runs = pe
    correct, flipped, frozen = runs["correct"], runs["flipped"], runs["frozen"]
    names = loop.plant.base_parameter_names
    # frozen: θ̂ stays at the wrong model, V rises and the arm tracks ~300× worse (80 mrad against 0.27)
    np.testing.assert_array_equal(estimates(frozen, names), np.asarray(loop.controller.initial_theta()))
    assert not lyapunov_holds(frozen)
    assert steady_rms(frozen) > 30 * steady_rms(correct)
    # flipped: θ̂' = −ΓYᵀs feeds the error back positively, the loop diverges within 25 ms and V climbs
    assert not lyapunov_holds(flipped)
    assert float(np.max(flipped["lyapunov"])) > 2 * float(flipped["lyapunov"][0])
    assert steady_rms(flipped) > 30 * steady_rms(correct)


def test_without_adaptation_it_is_computed_torque_with_the_same_model() -> None:
    """Γ = 0: τ = Yθ̂(0) + KD·M̂ s is the model's M̂(ν̇_r + KD s) + Ĉν_r + ĝ + F̂ (computed-torque, K_v = KD)."""
    sl = load_scenario("arm-slotine-li", ["controller.gains.Gamma=0.0"]).loop
    model = ["controller.model.m1=1.04", "controller.model.m2=1.61", "controller.model.friction_viscous=[0, 0]",
             "controller.model.friction_coulomb=[0, 0]"]     # a kind switch starts the controller's table afresh
    ct = load_scenario("arm-slotine-li", ["controller.kind=computed-torque", "controller.gains.Kv=20.0",
                                          "controller.gains.Lambda=5.0", *model]).loop
    np.testing.assert_array_equal(ct.controller.model.base_parameters(), sl.controller.model.base_parameters())
    s = sl.initial_state()
    s["plant"] = s["plant"] * 1.1 + 0.3     # off the start, where s ≠ 0
    t = jnp.asarray(0.7)
    y = sl.plant.measure(s["plant"])
    u, rate, signals = sl.controller.step(s["ctrl"], y, RefView(sl.reference, s["ref"], t))
    u_ct = ct.controller.step(ct.controller.initial_state(y), y, RefView(ct.reference, s["ref"], t))[0]
    np.testing.assert_allclose(u, u_ct, rtol=1e-12)
    np.testing.assert_array_equal(rate["theta_hat"], np.zeros(9))
    assert float(signals["norm_s"]) > 0.1
    for n in sl.plant.base_parameter_names:
        assert f"theta_hat_{n}" in signals


def test_the_rate_is_gamma_y_transpose_s() -> None:
    loop = load_scenario("arm-slotine-li", ["controller.gains.Gamma=[1, 2, 3, 4, 5, 6, 7, 8, 9]"]).loop
    ctrl = loop.controller
    s = loop.initial_state()
    s["plant"] = s["plant"] * 0.9 + 0.2
    t = jnp.asarray(0.4)
    ref = RefView(loop.reference, s["ref"], t)
    y = loop.plant.measure(s["plant"])
    _, rate, _ = ctrl.step(s["ctrl"], y, ref)
    q, nu, d = ctrl.demands(y, ref)
    Y = np.asarray(ctrl.model.reference_regressor(q, nu, d.nu_r, d.nu_r_dot))
    np.testing.assert_allclose(rate["theta_hat"], np.arange(1.0, 10.0) * (Y.T @ np.asarray(d.nu_r - nu)),
                               rtol=1e-12)


def test_projection_keeps_the_estimates_in_their_box() -> None:
    """With the disturbance on, a friction estimate goes negative to absorb it; bounded below by 0 it does not."""
    base = ["sim.t_final=6", "sim.record_dt=0.01", "controller.projection.theta_min=[0, 0, 0, 0, 0, 0, 0, 0, 0]"]
    loops = [load_scenario("arm-slotine-li", [*base, *extra]).loop for extra in (
        [], ["controller.projection.enabled=true"],
        ["controller.projection.enabled=true", "controller.projection.barrier_rate=200"])]
    raw = simulate_batch(loops)     # the switch and the barrier rate are traced: one program for all three
    names = loops[0].plant.base_parameter_names
    low = [min(float(np.min(raw.records[f"theta_hat_{n}"][i])) for n in names) for i in range(3)]
    assert low[0] < -0.5           # free: −1.34 (the viscous estimates take up the disturbance)
    assert -0.05 < low[1] < 0.0    # exact: RK4 overshoots a face by ≈ dt·|θ̂'| in the step that meets it (−0.034)
    assert low[2] >= 0.0           # barrier, k·dt = 0.2: never below


def test_box_projection_removes_only_the_outward_rate() -> None:
    w = jnp.array([0.0, 1.0, 2.0, 0.5])
    r = jnp.array([-1.0, -1.0, 1.0, 3.0])
    out = project_box_rate(w, r, jnp.array([0.0, 0.0, 0.0, -jnp.inf]), jnp.array([1.0, 1.0, 2.0, jnp.inf]))
    np.testing.assert_array_equal(out, [0.0, -1.0, 0.0, 3.0])   # on the lower face going down, upper going up
    w = jnp.array([0.01, -0.01, 0.5, 0.99])                      # barrier k = 10: −k(w − lo) ≤ r ≤ k(hi − w)
    out = project_box_rate(w, jnp.array([-1.0, -1.0, -1.0, 1.0]), 0.0, 1.0, 10.0)
    np.testing.assert_allclose(out, [-0.1, 0.1, -1.0, 0.1])

@pytest.mark.parametrize(("override", "message"), [
    ("controller.gains.Gamma=[1, 2]", r"controller\.gains\.Gamma: a scalar or 9 values, one per base parameter"),
    ("controller.adaptation.theta0=[1, 2, 3]", r"controller\.adaptation\.theta0: 9 values"),
    ("controller.projection.theta_max=[1, 1]", r"controller\.projection\.theta_max: 9 values"),
    ("controller.gains.KD=-1", r"controller\.gains\.KD: must be"),
])
def test_bad_config_is_one_line_naming_the_key(override: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_scenario("arm-slotine-li", [override])


def test_a_box_that_excludes_the_initial_estimate_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"projection\.enabled: θ̂\(0\) lies outside .* for inertia_1"):
        load_scenario("arm-slotine-li", ["controller.projection.enabled=true",
                                         "controller.projection.theta_min=[5, 0, 0, 0, 0, 0, 0, 0, 0]"])
    with pytest.raises(ConfigError, match=r"projection\.theta_min: above projection\.theta_max for gravity_1"):
        load_scenario("arm-slotine-li", ["controller.projection.theta_min=[0, 0, 0, 9, 0, 0, 0, 0, 0]",
                                         "controller.projection.theta_max=[9, 9, 9, 1, 99, 9, 9, 9, 9]"])


def test_theta0_is_a_fraction_of_the_models_belief() -> None:
    loop = load_scenario("arm-slotine-li", ["controller.adaptation.theta0_scale=0.5"]).loop
    np.testing.assert_allclose(loop.controller.initial_state({})["theta_hat"],
                               0.5 * np.asarray(loop.controller.model.base_parameters()))
    given = load_scenario("arm-slotine-li", ["controller.adaptation.theta0=[1, 2, 3, 4, 5, 6, 7, 8, 9]"]).loop
    np.testing.assert_array_equal(given.controller.initial_state({})["theta_hat"], np.arange(1.0, 10.0))
    assert dataclasses.replace(given.controller, theta0=np.zeros(0)).initial_theta().shape == (9,)
