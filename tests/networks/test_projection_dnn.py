"""The W_g rate projection (000, eq. 25–27): faces of 𝒲 = {s_i w_i ≥ w_min, ‖w‖ ≤ w_max} hold."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.networks.projection import in_set, project_gain_rate
from neurotrack.sim.integrate import rk4_step

W_MIN, W_MAX = 0.05, 2.0


def test_rate_pushing_below_bound_is_zeroed() -> None:
    r = project_gain_rate(jnp.array([W_MIN, 1.0]), jnp.array([-3.0, 0.7]), 1.0, W_MIN, W_MAX)
    np.testing.assert_allclose(r, [0.0, 0.7])


def test_rate_pushing_away_from_bound_is_kept() -> None:
    r = project_gain_rate(jnp.array([W_MIN, 1.0]), jnp.array([3.0, 0.7]), 1.0, W_MIN, W_MAX)
    np.testing.assert_allclose(r, [3.0, 0.7])


def test_negative_gains_keep_their_sign() -> None:
    r = project_gain_rate(jnp.array([-W_MIN, -1.0]), jnp.array([3.0, 0.7]), -1.0, W_MIN, W_MAX)
    np.testing.assert_allclose(r, [0.0, 0.7])


def test_outward_rate_on_sphere_becomes_tangent() -> None:
    w = jnp.array([1.2, 1.6])  # ‖w‖ = 2 = w_max
    r = project_gain_rate(w, jnp.array([1.0, 1.0]), 1.0, W_MIN, W_MAX)
    assert abs(float(w @ r)) < 1e-12
    np.testing.assert_allclose(r, jnp.array([1.0, 1.0]) - (w @ jnp.array([1.0, 1.0])) / (w @ w) * w)


def test_both_faces_active() -> None:
    w = jnp.array([W_MIN, np.sqrt(W_MAX**2 - W_MIN**2)])
    r = project_gain_rate(w, jnp.array([-1.0, 1.0]), 1.0, W_MIN, W_MAX)
    assert float(r[0]) >= 0.0 and float(w @ r) <= 1e-12


@pytest.mark.parametrize("barrier", [jnp.inf, 100.0])
def test_integrated_flow_stays_above_bound_under_downward_push(barrier: float) -> None:
    # A learning rate that always pushes w_1 toward 0 (and w_2 outward), integrated by the engine's RK4.
    h, raw = 1e-3, jnp.array([-5.0, 3.0])

    def f(w: jax.Array, t: jax.Array) -> jax.Array:
        return project_gain_rate(w, raw, 1.0, W_MIN, W_MAX, barrier)

    def step(w: jax.Array, k: jax.Array) -> tuple[jax.Array, jax.Array]:
        w = rk4_step(f, w, k * h, h)
        return w, w

    _, ws = jax.lax.scan(step, jnp.array([0.5, 0.5]), jnp.arange(3000))
    ws = np.asarray(ws)
    # exact projection: the switching step overshoots by at most h·|r|/2; the barrier: not at all
    tol = 0.5 * h * 5.0 if np.isinf(barrier) else 1e-12
    assert ws[:, 0].min() >= W_MIN - tol
    assert np.linalg.norm(ws, axis=1).max() <= W_MAX + 1e-3
    assert ws[-1, 0] == pytest.approx(W_MIN, abs=tol + 1e-3)   # it did reach the face
    assert bool(in_set(jnp.asarray(ws[-1]), 1.0, W_MIN, W_MAX, tol=tol + 1e-3))


def test_unprojected_flow_would_cross_zero() -> None:
    # The same push without projection: w_1 = 0.5 − 5t crosses zero at t = 0.1 s (the check can fail).
    w = jnp.array([0.5, 0.5]) + 3.0 * jnp.array([-5.0, 3.0])
    assert float(w[0]) < 0.0
    assert not bool(in_set(w, 1.0, W_MIN, W_MAX))
