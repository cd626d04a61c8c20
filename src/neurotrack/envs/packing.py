"""A pytree as one vector per dtype, and back: the gymnasium step's arguments and results in a few buffers.

A compiled call pays per argument and per result buffer (the closed loop's description is ≈ 50 arrays) and a
description's own pytree nodes flatten in Python; one vector per dtype makes a step's call a handful of
buffers. The layout is static (hashable), so a jitted function takes it as a static argument.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np


@dataclass(frozen=True)
class Packing:
    """Where each leaf of a tree of ``treedef`` sits: its dtype group, offset and shape."""

    treedef: Any
    leaves: tuple[tuple[int, int, tuple[int, ...]], ...]  # (group, offset, shape) per leaf
    dtypes: tuple[str, ...]                               # one per group
    sizes: tuple[int, ...]                                # elements per group

    @classmethod
    def of(cls, tree: Any) -> Packing:
        """The packing of ``tree`` (arrays, numpy values or shape structs)."""
        leaves, treedef = jax.tree_util.tree_flatten(tree)
        dtypes: list[str] = []
        sizes: list[int] = []
        where = []
        for leaf in leaves:
            dt, shape = np.dtype(jnp.result_type(leaf)).str, tuple(np.shape(leaf))
            if dt not in dtypes:
                dtypes.append(dt)
                sizes.append(0)
            g = dtypes.index(dt)
            where.append((g, sizes[g], shape))
            sizes[g] += int(np.prod(shape, dtype=int))
        return cls(treedef=treedef, leaves=tuple(where), dtypes=tuple(dtypes), sizes=tuple(sizes))

    def pack(self, tree: Any) -> tuple[Any, ...]:
        """One flat vector per dtype group (jnp inside a trace, and outside it)."""
        leaves = jax.tree_util.tree_leaves(tree)
        parts: list[list[Any]] = [[] for _ in self.dtypes]
        for (g, _, _), leaf in zip(self.leaves, leaves, strict=True):
            parts[g].append(jnp.ravel(jnp.asarray(leaf, dtype=self.dtypes[g])))
        return tuple(jnp.concatenate(p) if p else jnp.zeros(0, dtype=d)
                     for p, d in zip(parts, self.dtypes, strict=True))

    def pack_host(self, tree: Any) -> tuple[np.ndarray, ...]:
        """``pack`` in NumPy, for a tree of host values (no device work per leaf)."""
        parts: list[list[np.ndarray]] = [[] for _ in self.dtypes]
        for (g, _, _), leaf in zip(self.leaves, jax.tree_util.tree_leaves(tree), strict=True):
            parts[g].append(np.ravel(np.asarray(leaf, dtype=self.dtypes[g])))
        return tuple(np.concatenate(p) if p else np.zeros(0, dtype=d) for p, d in zip(parts, self.dtypes, strict=True))

    def unpack(self, vectors: tuple[Any, ...]) -> Any:
        """The tree back from ``pack``'s vectors."""
        leaves = [vectors[g][off:off + int(np.prod(shape, dtype=int))].reshape(shape)
                  for g, off, shape in self.leaves]
        return jax.tree_util.tree_unflatten(self.treedef, leaves)
