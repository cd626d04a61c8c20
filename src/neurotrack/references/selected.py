"""One of two references, picked by a number: what lets runs on different references be one compiled program.

``Selected(first, second, pick)`` is ``first`` where ``pick`` is 0 and ``second`` where it is 1: both are
evaluated and the picked one's sample, record and state rate are kept (``jnp.where``, exact), so the description's
structure, and so its program, is the pair's, whichever is picked. The reference state is both states, stacked.
The two must give the same samples and records (keys and shapes) and declare the same signals; ``selectable``
says whether they do. Not a kind a scenario names: the engine's callers build it (the league's cells, whose
paper's reference and shipped forms are then one program each, see ``neurotrack.workflows.league.run``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp

from neurotrack.description import system
from neurotrack.references.base import Reference
from neurotrack.signals import Signal

Array = jax.Array


@system
class Selected(Reference):
    """``first`` (``pick`` = 0) or ``second`` (``pick`` = 1)."""

    first: Reference = dataclasses.field()
    second: Reference = dataclasses.field()
    pick: Array = dataclasses.field(default=0.0)

    @property
    def sample_keys(self) -> tuple[str, ...]:  # type: ignore[override]
        return self.first.sample_keys

    def _split(self, z: Array) -> tuple[Array, Array]:
        n = jnp.shape(self.first.initial_state())[0]
        return z[:n], z[n:]

    def _either(self, a: Any, b: Any) -> Any:
        second = jnp.asarray(self.pick) > 0.5
        return jax.tree_util.tree_map(lambda x, y: jnp.where(second, y, x), a, b)

    def initial_state(self) -> Array:
        return jnp.concatenate([jnp.asarray(self.first.initial_state(), float),
                                jnp.asarray(self.second.initial_state(), float)])

    def derivative(self, z: Array, t: Array) -> Array:
        # the reference not picked stays at its initial state: finite, so it never reads as a diverged run
        za, zb = self._split(z)
        da, db = self.first.derivative(za, t), self.second.derivative(zb, t)
        return jnp.concatenate(self._either((da, jnp.zeros_like(db)), (jnp.zeros_like(da), db)))

    def sample(self, z: Array, t: Array) -> dict[str, Array]:
        za, zb = self._split(z)
        return self._either(self.first.sample(za, t), self.second.sample(zb, t))

    def record(self, sample: dict[str, Array]) -> dict[str, Array]:
        return self._either(self.first.record(sample), self.second.record(sample))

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
