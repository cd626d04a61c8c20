"""pendulum-rnn-pi (Pérez et al. 2013): both links
track the Duffing reference with matrix gains, not with scalar ones."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mutation import CORRECT, MUTANTS, factors

from neurotrack.controllers.base import with_law_factors
from neurotrack.controllers.rnn_pi import pd_gains
from neurotrack.infra.errors import ConfigError
from neurotrack.results.runner import run_scenario
from neurotrack.scenarios.loader import load_scenario


@pytest.fixture(scope="module")
def matrix_run():
    return run_scenario("pendulum-rnn-pi")


@pytest.fixture(scope="module")
def scalar_run():
    return run_scenario("pendulum-rnn-pi-scalar-gains")


def test_both_links_track_the_duffing_reference(matrix_run) -> None:
    assert not matrix_run.diverged and matrix_run.t_final == 200.0
    tr = matrix_run.metrics()["tracking"]
    for q in ("q1", "q2"):
        assert tr[q]["rms_steady"] < 0.05, q
        assert tr[q]["max_abs"] > 0.5, q             # it started well off the reference
    for dq in ("dq1", "dq2"):
        assert tr[dq]["rms_steady"] < 0.05, dq
    assert np.ptp(matrix_run["q1_r"]) > 2.0          # the reference visits both wells


def test_weights_stay_bounded(matrix_run) -> None:
    assert matrix_run["norm_W"].max() < 5.0


def test_scalar_gains_do_not_track_positions(scalar_run) -> None:
    tr = scalar_run.metrics()["tracking"]
    assert tr["q1"]["rms_steady"] > 0.3 and tr["q2"]["rms_steady"] > 0.3
    assert tr["dq1"]["rms_steady"] < 0.05 and tr["dq2"]["rms_steady"] < 0.05   # velocities do
    W = scalar_run["norm_W"]
    assert W[-1] > 10.0 and W[-1] > 1.5 * W[len(W) // 2]   # Ŵ keeps growing (7.3 at 15 s, 13.3 at 30 s)


def test_the_models_fixed_dynamics_do_the_work_the_learning_does_not() -> None:
    """The lag-compensator ablation (docs/ablations.md): the law reading the plant's x_p in place of the model's x
    (model-state-off) tracks 6.6×, 4.5× worse (q1, q2); freezing eq. (24) costs 1 %, and 14×, 16× without both."""
    from neurotrack.results.runner import run_batch

    sets = {"full": [], "learning-off": ["controller.gains.eta=0.0"],
            "model-state-off": ["controller.network.model_state=false"],
            "both": ["controller.network.model_state=false", "controller.gains.eta=0.0"]}
    res = dict(zip(sets, run_batch([load_scenario("pendulum-rnn-pi", s) for s in sets.values()]), strict=True))
    rms = {k: np.array([r.metrics()["tracking"][q]["rms_steady"] for q in ("q1", "q2")]) for k, r in res.items()}
    np.testing.assert_allclose(rms["full"], [0.02069, 0.01682], rtol=2e-3)
    np.testing.assert_allclose(rms["model-state-off"] / rms["full"], [6.56, 4.54], rtol=1e-2)
    np.testing.assert_allclose(rms["both"] / rms["full"], [14.1, 16.4], rtol=1e-2)
    assert np.all(rms["learning-off"] / rms["full"] < 1.02)
    assert "model-state-off" in load_scenario("pendulum-rnn-pi").loop.controller.ablations


def test_pd_gains_act_on_positions_in_the_actuated_rows() -> None:
    Kp, Ki = pd_gains(25.0, 10.0, 5.0)
    np.testing.assert_allclose(Kp[2:], jnp.hstack([-25.0 * jnp.eye(2), -10.0 * jnp.eye(2)]))
    np.testing.assert_allclose(Ki[2:], jnp.hstack([-5.0 * jnp.eye(2), jnp.zeros((2, 2))]))
    assert not np.any(Kp[:2]) and not np.any(Ki[:2])


def test_matrix_form_needs_matrices() -> None:
    with pytest.raises(ConfigError, match="gains.Kp"):
        load_scenario("pendulum-rnn-pi", ["controller.gains.form=matrix", "controller.gains.Kp=3.0"])


# ------------------------------------------------------------------ eq. (24) against its mutants
LAW_MUTATIONS = (("rnn-pi", "W"),)


@jax.jit
def _learning_effect(loop, s, t):
    """d/dt of V̇ through Ŵ alone: ⟨∂V̇/∂Ŵ, Ŵ'⟩ at state s, V̇ the candidate's exact rate along the loop."""
    def vdot(W):
        s_w = {**s, "ctrl": {**s["ctrl"], "W": W}}
        return jax.jvp(loop.lyapunov, (s_w, t), (loop.derivative(s_w, t)[0], jnp.ones_like(t)))[1]

    W_rate = loop.derivative(s, t)[0]["ctrl"]["W"]
    return jax.jvp(vdot, (s["ctrl"]["W"],), (W_rate,))[1]


@pytest.fixture(scope="module")
def learning_effects():
    """At 64 states of the real pendulum near its reference, as learning starts (the model on the plant, Ŵ = 0,
    ∫e = 0): eq. (24) enters u only through −Ŵσ(x_r) there (Υ‖Ŵ‖² and Ŵ(σ(x) − σ(x_p)) have no first-order
    part), so its effect on V̇ is exactly −η σ(x)ᵀσ(x_r) e_vᵀM(q)⁻¹e_v (e = x_p − x_r, e_v its rates): < 0 near
    the reference, the law descends V̇. Flipped it climbs; frozen it does nothing."""
    loop = load_scenario("pendulum-rnn-pi").loop
    rng = np.random.default_rng(4)
    cases, expected = [], []
    for _ in range(64):
        z = np.array([rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0)])
        ref = loop.reference.sample(jnp.asarray(z), jnp.zeros(()))
        x_r = np.concatenate([ref["q"], ref["dq"]])
        x_p = x_r + 0.2 * rng.normal(size=4)
        cases.append({"plant": jnp.asarray(x_p), "ref": jnp.asarray(z),
                      "ctrl": {"x": jnp.asarray(x_p), "W": jnp.zeros((4, 4)), "ie": jnp.zeros(4)}})
        e_v = (x_p - x_r)[2:]
        M = np.asarray(loop.plant.mass_matrix(jnp.asarray(x_p[:2])))
        expected.append(-float(loop.controller.eta) * np.tanh(x_p) @ np.tanh(x_r) * e_v @ np.linalg.solve(M, e_v))
    out = {"expected": np.array(expected)}
    for mutant in (CORRECT, *MUTANTS):
        mutated = dataclasses.replace(loop, controller=with_law_factors(loop.controller, factors("W", mutant)))
        out[mutant] = np.array([float(_learning_effect(mutated, s, jnp.asarray(1.0))) for s in cases])
    return out


def descends(effect: np.ndarray) -> bool:
    """The convergence test of a learning law: it makes V̇ more negative at every sampled state."""
    return bool(np.all(effect < 0.0))


def test_the_learning_law_descends(learning_effects):
    assert descends(learning_effects[CORRECT])
    np.testing.assert_allclose(learning_effects[CORRECT], learning_effects["expected"], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("mutant", sorted(MUTANTS))
def test_a_flipped_or_frozen_law_fails_the_descent_test(learning_effects, mutant):
    assert not descends(learning_effects[mutant])
