"""The Gaussian RBF layer and the sign of its weight law (001 eq. 20–22)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.networks.rbf import gaussian_rbf, rbf_output, rbf_weight_rate, ring_centres

RNG = np.random.default_rng(2)


def test_gaussian_nodes():
    c = jnp.array([[0.5, 0.5], [-0.5, -0.5]])
    lam = jnp.array([1.0, 2.0])
    phi = gaussian_rbf(jnp.array([0.5, 0.5]), c, lam)
    np.testing.assert_allclose(phi, [1.0, np.exp(-2.0 / 4.0)], rtol=1e-15)
    assert np.all(np.asarray(gaussian_rbf(jnp.array([30.0, -30.0]), c, lam)) < 1e-100)


def test_weight_law_cancels_the_cross_term_of_v():
    """d/dt ½tr(W̃ᵀΓ_w⁻¹W̃) under Ŵ' = Γ_w φ eᵀ equals eᵀW̃ᵀφ: what cancels −eᵀW̃ᵀφ in M ė."""
    for _ in range(10):
        W, W_star = RNG.normal(size=(3, 2)), RNG.normal(size=(3, 2))
        phi, e, gw = RNG.uniform(0, 1, 3), RNG.normal(size=2), 7.0

        def vw(W, W_star=W_star, gw=gw):
            return 0.5 * jnp.sum((W - W_star) ** 2) / gw

        rate = jax.jvp(vw, (W,), (rbf_weight_rate(phi, e, gw),))[1]
        np.testing.assert_allclose(rate, e @ rbf_output(W - W_star, phi), rtol=1e-12)


def test_ring_centres():
    np.testing.assert_allclose(ring_centres(1, 0.5), [[0.0, 0.0]])
    c = np.asarray(ring_centres(4, 2.0))
    np.testing.assert_allclose(np.hypot(c[:, 0], c[:, 1]), 2.0)
    np.testing.assert_allclose(c[0], [np.sqrt(2), np.sqrt(2)])
