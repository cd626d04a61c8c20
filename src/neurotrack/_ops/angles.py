"""Angles: wrapping a heading difference to (−π, π]."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

Array = jax.Array


def wrap_angle(a: Array) -> Array:
    """a wrapped to (−π, π] by whole turns; derivative 1 away from the cut.

    Whole turns rather than atan2(sin a, cos a): on the CPU those are three scalar library calls per
    element (≈ 33 ns), and wrapping the heading error was a tenth of a batched robot-step.
    """
    return a + (2.0 * np.pi) * jnp.floor((np.pi - a) / (2.0 * np.pi))
