"""What makes two closed loops one compiled program: the same pytree (classes and static options) and the
same leaf shapes and dtypes. Only traced numbers may differ between the runs of a batch."""

from __future__ import annotations

from collections.abc import Hashable, Iterable
from typing import Any

import jax
import numpy as np


def program_signature(tree: Any) -> Hashable:
    """The treedef with every leaf's shape and dtype: equal signatures compile to one program."""
    leaves, treedef = jax.tree_util.tree_flatten(tree)
    return treedef, tuple((np.shape(x), np.asarray(x).dtype.str) for x in leaves)


def same_program(trees: Iterable[Any]) -> bool:
    """Whether every tree has the first one's signature (and so they batch into one vmapped program)."""
    sigs = [program_signature(t) for t in trees]
    return all(s == sigs[0] for s in sigs[1:])
