"""Friction models the controllers must not know: viscous plus smoothed Coulomb."""

from __future__ import annotations

import jax
import jax.numpy as jnp

Array = jax.Array


def viscous_coulomb(rate: Array, viscous: Array, coulomb: Array, eps: Array) -> Array:
    """b_v·ṡ + b_c·tanh(ṡ/ε): Coulomb smoothed over ε so RK4 sees a Lipschitz right-hand side."""
    return viscous * rate + coulomb * jnp.tanh(rate / eps)
