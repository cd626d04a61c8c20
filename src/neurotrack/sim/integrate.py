"""Fixed-step classical RK4 on pytrees."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax

Tree = Any


def axpy(a: float, x: Tree, y: Tree) -> Tree:
    """y + a·x, leaf by leaf."""
    return jax.tree_util.tree_map(lambda xi, yi: yi + a * xi, x, y)


def rk4_combine(s: Tree, h: float, k1: Tree, k2: Tree, k3: Tree, k4: Tree) -> Tree:
    return jax.tree_util.tree_map(lambda s, a, b, c, d: s + (h / 6.0) * (a + 2.0 * b + 2.0 * c + d),
                                  s, k1, k2, k3, k4)


def rk4_step(f: Callable[[Tree, Any], Tree], s: Tree, t: Any, h: float, k1: Tree | None = None) -> Tree:
    """One RK4 step of ṡ = f(s, t); ``k1`` may be passed when the caller already evaluated f(s, t)."""
    k1 = f(s, t) if k1 is None else k1
    k2 = f(axpy(0.5 * h, k1, s), t + 0.5 * h)
    k3 = f(axpy(0.5 * h, k2, s), t + 0.5 * h)
    k4 = f(axpy(h, k3, s), t + h)
    return rk4_combine(s, h, k1, k2, k3, k4)
