"""Symmetric actuator limits on a plant's inputs, |u_i| ≤ torque_limit_i (inf: no limit).

A plant that mixes in ``TorqueLimited`` declares the field with ``torque_limit_param`` (so ``plant.torque_limit``
and ``controller.model.torque_limit`` are scenario keys, ``"none"`` or ``inf`` meaning no limit) and gets the
``saturate`` the loop applies, the ``input_limits`` the metrics and figures read, and the "limit" role of the
league's conditions. ``jnp.clip`` at ±inf returns its input bit for bit, so an unlimited plant runs as before.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import jax
import jax.numpy as jnp

from neurotrack.description import param

Array = jax.Array


def torque_limit_param(n: int, unit: str) -> Any:
    """The ``torque_limit`` field of a plant with ``n`` limited inputs in ``unit``."""
    return param((math.inf,) * n, shape=(n,), check="positive", allow_inf=True,
                 doc=f"|u_i| ≤ limit_i, {unit} (inf or \"none\": no limit)")


class TorqueLimited:
    """Mixin: the plant's inputs clipped at ±``torque_limit`` (a field of the plant's dataclass)."""

    torque_limit: Any
    input_names: tuple[str, ...]
    limit_keys: ClassVar[tuple[str, ...]] = ("torque_limit",)

    def input_limits(self) -> dict[str, tuple[float, float]]:
        """The inputs with a finite limit (an input at inf is not limited: it is left out)."""
        limit = [float(v) for v in self.torque_limit]
        return {n: (-limit[i], limit[i]) for i, n in enumerate(self.input_names) if math.isfinite(limit[i])}

    def saturate(self, u: Array) -> Array:
        limit = jnp.asarray(self.torque_limit)
        return jnp.clip(u, -limit, limit)
