"""A step in a plant's disturbance: d_s(t) = a ⊙ H(t − t_s), H the unit step, on the plant's force coordinates.

It is added to the plant's own sinusoidal disturbance, with that disturbance's sign, and is unknown to every
controller: a constant load that arrives at t_s (a payload picked up, a slope, a wind gust that stays) and that
only an integrator or an estimate of the disturbance removes. ``neurotrack league``'s ``disturbance`` condition
sets a to 20 % of the plant's nominal peak force (role ``step``). The default a = 0 adds exact zeros, so a plant
without a step runs as before, bit for bit.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from neurotrack.description import param

Array = jax.Array


def step_param(n: int, unit: str) -> Any:
    """The ``disturbance_step`` field: a, one entry per force coordinate, in ``unit``."""
    return param((0.0,) * n, shape=(n,), doc=f"a of the step disturbance a ⊙ H(t − t_s), {unit}")


def step_time_param() -> Any:
    """The ``disturbance_step_time`` field: t_s, after every bundled scenario's start and before its steady window."""
    return param(5.0, check="nonneg", doc="t_s of the step disturbance, s")


def step(amplitude: Any, t_step: Any, t: Array) -> Array:
    """a ⊙ H(t − t_s): zeros before t_s, a from t_s on."""
    a = jnp.asarray(amplitude, float)
    return jnp.where(t >= t_step, a, jnp.zeros_like(a))
