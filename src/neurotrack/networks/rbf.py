"""Gaussian RBF layer and its Lyapunov weight law (Hoang et al. 2013, eq. 20–22).

    φ_j(s) = exp(−‖s − c_j‖² / λ_j²),   j = 1..n                # Gaussian hidden layer
    d̂ = Ŵᵀ φ(s),   Ŵ ∈ R^{n×m}                                  # linear output layer, eq. (20)
    Ŵ' = Γ_w φ(e) eᵀ                                             # weight law (Γ_w = η(η+1) in eq. 22's terms)

Sign: with the error dynamics M ė = … − W̃ᵀφ (the network output enters the torque as −Ŵᵀφ, W̃ = Ŵ − W*),
the term ½tr(W̃ᵀΓ_w⁻¹W̃) of V has rate tr(W̃ᵀφeᵀ) = eᵀW̃ᵀφ, which cancels the cross term exactly.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

Array = jax.Array


def gaussian_rbf(s: Array, centres: Array, widths: Array) -> Array:
    """φ(s) ∈ R^n for input s ∈ R^k, centres (n, k) and widths λ (n,)."""
    d2 = jnp.sum((s[None, :] - centres) ** 2, axis=1)
    return jnp.exp(-d2 / widths**2)


def rbf_output(W: Array, phi: Array) -> Array:
    """d̂ = Ŵᵀ φ."""
    return W.T @ phi


def rbf_weight_rate(phi: Array, e: Array, gamma_w: Array) -> Array:
    """Ŵ' = Γ_w φ eᵀ (Γ_w a scalar gain)."""
    return gamma_w * jnp.outer(phi, e)


def ring_centres(n: int, radius: float) -> Array:
    """n centres evenly on a circle of ``radius`` in the plane (the origin for n = 1), first at 45°."""
    if n == 1:
        return jnp.zeros((1, 2))
    a = jnp.pi / 4.0 + 2.0 * jnp.pi * jnp.arange(n) / n
    # loop-invariant geometry (XLA hoists it), and libm keeps the published centres' bits
    return radius * jnp.stack([jnp.cos(a), jnp.sin(a)], axis=1)  # noqa: TID251
