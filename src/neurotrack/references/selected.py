"""One of two references, picked by a number: what lets runs on different references be one compiled program.

``Selected(first, second, pick)`` is ``first`` where ``pick`` is 0 and ``second`` where it is 1, a ``lax.cond``
on the pick, so the description's structure, and so its program, is the pair's, whichever is picked. Where the
pick is one number for a block of runs (a shared parameter: the engine gives it to the block's program unbatched,
``neurotrack.description.shared_leaves``) only the picked reference is evaluated; where it is a batch's (runs of
both picks vmapped together), both are, and the picked one's sample, record and state rate kept (a select,
exact). The reference state is both states, stacked.
The two must give the same samples and records (keys and shapes) and declare the same signals; ``selectable``
says whether they do. Not a kind a scenario names: the engine's callers build it (the league's cells, whose
paper's reference and shipped forms are then one program each, see ``neurotrack.workflows.league.run``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp

from neurotrack.description import param, system
from neurotrack.references.base import Reference
from neurotrack.signals import Signal

Array = jax.Array


@system
class Selected(Reference):
    """``first`` (``pick`` = 0) or ``second`` (``pick`` = 1)."""

    first: Reference = dataclasses.field()
    second: Reference = dataclasses.field()
    pick: Array = param(0.0, shared=True, doc="0: first, 1: second")

    @property
    def sample_keys(self) -> tuple[str, ...]:  # type: ignore[override]
        return self.first.sample_keys

    def _split(self, z: Array) -> tuple[Array, Array]:
        n = jnp.shape(self.first.initial_state())[0]
        return z[:n], z[n:]

    def _either(self, first: Callable[[], Any], second: Callable[[], Any]) -> Any:
        return jax.lax.cond(jnp.asarray(self.pick) > 0.5, second, first)

    def initial_state(self) -> Array:
        return jnp.concatenate([jnp.asarray(self.first.initial_state(), float),
                                jnp.asarray(self.second.initial_state(), float)])

    def derivative(self, z: Array, t: Array) -> Array:
        # the reference not picked stays at its initial state: finite, so it never reads as a diverged run
        za, zb = self._split(z)
        return self._either(lambda: jnp.concatenate([self.first.derivative(za, t), jnp.zeros_like(zb)]),
                            lambda: jnp.concatenate([jnp.zeros_like(za), self.second.derivative(zb, t)]))

    def sample(self, z: Array, t: Array) -> dict[str, Array]:
        za, zb = self._split(z)
        return self._either(lambda: self.first.sample(za, t), lambda: self.second.sample(zb, t))

    def record(self, sample: dict[str, Array]) -> dict[str, Array]:
        return self._either(lambda: self.first.record(sample), lambda: self.second.record(sample))

    def declared_signals(self) -> tuple[Signal, ...]:
        return self.first.declared_signals()


def selectable(a: Reference, b: Reference) -> bool:
    """Whether ``Selected(a, b)`` is one reference: the same samples and records (keys, shapes, types) and
    the same declared signals."""
    if a.declared_signals() != b.declared_signals() or tuple(a.sample_keys) != tuple(b.sample_keys):
        return False

    def shapes(r: Reference) -> Any:
        def both(z: Array) -> Any:
            sample = r.sample(z, jnp.zeros(()))
            return sample, r.record(sample)

        out = jax.eval_shape(both, r.initial_state())
        return jax.tree_util.tree_structure(out), [(x.shape, x.dtype) for x in jax.tree_util.tree_leaves(out)]

    return shapes(a) == shapes(b)
