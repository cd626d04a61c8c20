"""The reference as a controller sees it at one instant, handed in from outside: its sample and the sample's
time derivatives (a truncated Taylor jet), so that an exported controller holds no reference generator.

A controller reads its reference through ``RefView``: ``sample()``, and exact time derivatives of functions of
the sample by forward mode (``rate``: a jvp along the reference's own state rate; ``tlnac`` nests two for ξ̈_d).
``JetReference`` is a reference whose state *is* the jet ``z = {key: (S, Ṡ, S̈, ...)}``, whose derivative
shifts it (``ż = {key: (Ṡ, S̈, ..., 0)}``) and whose sample is ``{key: S}``: every such jvp then returns the
handed-in derivatives, exactly up to the jet's order, with the same arithmetic on the controller's side.
``reference_jet`` computes the jet of a real reference at (z, t) by nested jvps, as ``RefView.rate`` does.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import jax
import jax.numpy as jnp

from neurotrack.references.base import Reference

Array = jax.Array
Jet = dict[str, tuple[Array, ...]]  # sample key -> (value, 1st derivative, ..., order-th derivative)


class JetReference(Reference):
    """A reference whose state is a jet of sample values at one instant (see the module docstring)."""

    kind = "jet"

    def __init__(self, keys: tuple[str, ...]) -> None:
        self.sample_keys = keys

    def derivative(self, z: Mapping[str, tuple[Array, ...]], t: Array) -> Jet:
        return {k: (*z[k][1:], jnp.zeros_like(z[k][-1])) for k in self.sample_keys}

    def sample(self, z: Mapping[str, tuple[Array, ...]], t: Array) -> dict[str, Array]:
        return {k: z[k][0] for k in self.sample_keys}


def reference_jet(reference: Reference, z: Array, t: Any, keys: tuple[str, ...], order: int) -> Jet:
    """``{key: (S, dS/dt, ..., d^order S/dt^order)}`` of ``reference.sample(z, t)`` moving along the reference's
    own state rate (nested forward mode: the derivatives a controller's ``RefView.rate`` takes)."""
    t = jnp.asarray(t, dtype=jnp.result_type(float))

    def sample(zz: Any, tt: Array) -> dict[str, Array]:
        s = reference.sample(zz, tt)
        return {k: s[k] for k in keys}

    def rates(fn: Any, n: int) -> Any:
        """(zz, tt) -> [fn, d fn/dt, ..., d^n fn/dt^n], each a jvp of the one before along (ż, 1)."""
        if n == 0:
            return lambda zz, tt: [fn(zz, tt)]

        def both(zz: Any, tt: Array) -> list[Any]:
            inner = rates(fn, n - 1)
            primal, tangent = jax.jvp(inner, (zz, tt), (reference.derivative(zz, tt), jnp.ones_like(tt)))
            return [*primal, tangent[-1]]

        return both

    series = rates(sample, order)(z, t)
    return {k: tuple(s[k] for s in series) for k in keys}
