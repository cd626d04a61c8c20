"""Differential-drive plant: the nonholonomic constraint, and friction/disturbance as modelled."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.plants.diffdrive import DiffDrive, input_matrix, input_matrix_inv


def test_no_lateral_slip_anywhere():
    plant = DiffDrive()
    key = jax.random.PRNGKey(0)
    for k in jax.random.split(key, 20):
        x = jax.random.normal(k, (5,)) * jnp.array([3.0, 3.0, 3.0, 1.0, 1.0])
        u = jax.random.normal(jax.random.fold_in(k, 1), (2,))
        xd = plant.dynamics(x, u, 1.7)
        # ẋ sin θ − ẏ cos θ = 0: the wheels never slide sideways
        assert abs(float(xd[0] * jnp.sin(x[2]) - xd[1] * jnp.cos(x[2]))) < 1e-12


def test_constraint_holds_along_a_closed_loop_run(paper1_runs):
    res, _ = paper1_runs
    t, x, y, th = res.t, res["x"], res["y"], res["theta"]
    xd, yd = np.gradient(x, t), np.gradient(y, t)
    lateral = xd * np.sin(th) - yd * np.cos(th)
    assert np.max(np.abs(lateral[5:-5])) < 2e-3 * max(1.0, np.max(np.abs(res["v"])))
    np.testing.assert_allclose(np.hypot(xd, yd)[5:-5], np.abs(res["v"])[5:-5], atol=5e-3)


def test_input_map_inverse_and_force_balance():
    plant = DiffDrive(disturbance_amp=np.zeros(2), friction_viscous=np.zeros(2), friction_coulomb=np.zeros(2))
    B, Binv = input_matrix(0.05, 0.5), input_matrix_inv(0.05, 0.5)
    np.testing.assert_allclose(B @ Binv, np.eye(2), atol=1e-14)
    tau_bar = jnp.array([2.0, 0.5])
    xd = plant.dynamics(jnp.zeros(5), Binv @ tau_bar, 0.0)
    np.testing.assert_allclose(xd[3:], [2.0 / 10.0, 0.5 / 5.0], rtol=1e-12)   # M̄ ν̇ = τ̄


def test_friction_opposes_motion():
    plant = DiffDrive(disturbance_amp=np.zeros(2))
    x = jnp.array([0.0, 0.0, 0.0, 0.4, -0.3])
    nudot = plant.dynamics(x, jnp.zeros(2), 0.0)[3:]
    assert float(nudot[0]) < 0 and float(nudot[1]) > 0
