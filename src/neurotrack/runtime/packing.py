"""Many small arrays as one flat vector per dtype, and back: what keeps a compiled call's arguments few.

A call's cost on the host grows with its number of arguments (each is checked and handed to XLA on its own);
a controller's description has 40-70 leaves, its state a few more. Packed, a call takes a handful of
vectors; unpacking is static slices and reshapes in the program, which XLA folds into their uses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax.numpy as jnp
import numpy as np


@dataclass(frozen=True)
class Packing:
    """Where each leaf sits: its dtype's vector, offset and shape (hashable: part of a program's key)."""

    leaves: tuple[tuple[str, int, tuple[int, ...]], ...]  # (dtype, offset, shape) per leaf, in leaf order
    dtypes: tuple[str, ...]  # the vectors, in order

    @classmethod
    def of(cls, leaves: list[Any]) -> Packing:
        arrays = [np.asarray(x) for x in leaves]
        dtypes = tuple(sorted({a.dtype.str for a in arrays}))
        used = dict.fromkeys(dtypes, 0)
        spec = []
        for a in arrays:
            spec.append((a.dtype.str, used[a.dtype.str], a.shape))
            used[a.dtype.str] += a.size
        return cls(tuple(spec), dtypes)

    def pack(self, leaves: list[Any]) -> tuple[np.ndarray, ...]:
        """The leaves as one numpy vector per dtype."""
        parts: dict[str, list[np.ndarray]] = {d: [] for d in self.dtypes}
        for (dt, _, shape), x in zip(self.leaves, leaves, strict=True):
            parts[dt].append(np.ravel(np.asarray(x, dtype=np.dtype(dt)).reshape(shape)))
        return tuple(np.concatenate(parts[d]) if parts[d] else np.zeros(0, np.dtype(d)) for d in self.dtypes)

    def pack_traced(self, leaves: list[Any]) -> tuple[Any, ...]:
        """``pack`` inside a traced program."""
        parts: dict[str, list[Any]] = {d: [] for d in self.dtypes}
        for (dt, _, _), x in zip(self.leaves, leaves, strict=True):
            parts[dt].append(jnp.ravel(x).astype(np.dtype(dt)))
        return tuple(jnp.concatenate(parts[d]) if parts[d] else jnp.zeros(0, np.dtype(d)) for d in self.dtypes)

    def unpack(self, vectors: tuple[Any, ...], xp: Any = jnp) -> list[Any]:
        """The leaves of packed ``vectors`` (traceable with ``xp = jnp``; numpy copies with ``xp = np``)."""
        by = dict(zip(self.dtypes, vectors, strict=True))
        out = []
        for dt, off, shape in self.leaves:
            n = int(np.prod(shape, dtype=int))
            out.append(xp.reshape(by[dt][off:off + n], shape))
        return out
