"""Fixed-step classical RK4 on pytrees."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp

Tree = Any


def axpy(a: Any, x: Tree, y: Tree) -> Tree:
    """y + a·x, leaf by leaf."""
    return jax.tree_util.tree_map(lambda xi, yi: yi + a * xi, x, y)


def where(pred: Any, x: Tree, y: Tree) -> Tree:
    """x where ``pred``, else y, leaf by leaf (exact: a select, no arithmetic)."""
    return jax.tree_util.tree_map(lambda xi, yi: jnp.where(pred, xi, yi), x, y)


def zeros_shaped(f: Callable[..., Any], *args: Any) -> Any:
    """Zeros shaped as ``f(*args)``'s output, ``f`` traced but not evaluated: a loop's first-kept carry."""
    return jax.tree_util.tree_map(lambda a: jnp.zeros(a.shape, a.dtype), jax.eval_shape(f, *args))


def rk4_step(f: Callable[[Tree, Any], Tree], s: Tree, t: Any, h: float, k1: Tree | None = None,
             stage_loop: bool = False) -> Tree:
    """One RK4 step of ṡ = f(s, t); ``k1`` may be passed when the caller already evaluated f(s, t).

    Same operations in the same order either way: s + h/6·(((k1 + 2k2) + 2k3) + k4). With ``stage_loop`` the
    stages are one loop over a single copy of f (``rk4_stages``; stages 2–4 when ``k1`` is given): a batch
    compiles much faster at about the same speed; unrolled, a single run is ≈ 20 % faster.
    """
    if stage_loop and k1 is None:
        return rk4_stages(lambda x, tt: (f(x, tt), None), s, t, h, stage_loop=True)[0]
    k1 = f(s, t) if k1 is None else k1

    def stage(i: Any, carry: tuple[Tree, Tree]) -> tuple[Tree, Tree]:
        k, acc = carry
        a = jnp.where(i == 2, 1.0, 0.5)  # stage time, a fraction of h (weakly typed: keeps float32 float32)
        k = f(axpy(a * h, k, s), t + a * h)
        return k, axpy(jnp.where(i == 2, 1.0, 2.0), k, acc)

    _, acc = jax.lax.fori_loop(0, 3, stage, (k1, k1), unroll=not stage_loop)
    return axpy(h / 6.0, acc, s)


def rk4_stages(f: Callable[[Tree, Any], tuple[Tree, Any]], s: Tree, t: Any, h: float, stage_loop: bool = False
               ) -> tuple[Tree, Any]:
    """One RK4 step of ṡ = f(s, t)[0], all four stages one loop over a single evaluation of ``f`` (unrolled
    unless ``stage_loop``), and ``f(s, t)[1]``: what the first stage computed beside the rate (a closed loop's
    input and signals at the step's start, for its record). The arithmetic is ``rk4_step``'s, in its order.
    A program holding f once compiles faster than one with k1 apart; the stage points are selected, which costs
    a batch a few per cent of its run (docs/benchmarks.md, the league's programs)."""
    rate0, aux0 = zeros_shaped(f, s, t)

    def stage(i: Any, carry: tuple[Tree, Tree, Any]) -> tuple[Tree, Tree, Any]:
        k, acc, first = carry
        a = jnp.where(i == 3, 1.0, 0.5)  # stage time, a fraction of h (weakly typed: keeps float32 float32)
        k, aux = f(where(i == 0, s, axpy(a * h, k, s)), jnp.where(i == 0, t, t + a * h))
        acc = where(i == 0, k, axpy(jnp.where(i == 3, 1.0, 2.0), k, acc))
        return k, acc, where(i == 0, aux, first)

    _, acc, first = jax.lax.fori_loop(0, 4, stage, (rate0, rate0, aux0), unroll=not stage_loop)
    return axpy(h / 6.0, acc, s), first
