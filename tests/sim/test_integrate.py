"""Classical RK4 (``rk4_step``) and its one-evaluation loop (``rk4_stages``): the same step, fourth order."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.sim.integrate import rk4_stages, rk4_step


def _spring(x, t):
    """ẍ = −x + cos t: a forced oscillator, as a pytree with a time-dependent term."""
    return {"q": x["v"], "v": -x["q"] + jnp.cos(t)}


def _exact(t):
    """The solution from q = 1, v = 0: q = cos t + (t/2) sin t."""
    return np.cos(t) + 0.5 * t * np.sin(t)


def _run(step, h, n=None):
    n = n or round(4.0 / h)
    x = {"q": jnp.asarray(1.0), "v": jnp.asarray(0.0)}
    with jax.enable_x64(True):
        x = jax.jit(lambda x0: jax.lax.fori_loop(0, n, lambda k, x: step(x, k * h, h), x0))(x)
    return float(x["q"])


@pytest.mark.parametrize("stage_loop", [False, True])
def test_the_one_evaluation_loop_is_rk4s_step(stage_loop):
    a = _run(lambda x, t, h: rk4_step(_spring, x, t, h), 0.01)
    b = _run(lambda x, t, h: rk4_stages(lambda y, s: (_spring(y, s), None), x, t, h, stage_loop)[0], 0.01)
    assert abs(a - b) <= 1e-14 and abs(a - _exact(4.0)) < 1e-8


@pytest.mark.parametrize("stage_loop", [False, True])
def test_it_is_fourth_order(stage_loop):
    step = lambda x, t, h: rk4_stages(lambda y, s: (_spring(y, s), None), x, t, h, stage_loop)[0]  # noqa: E731
    e1, e2 = (abs(_run(step, h) - _exact(4.0)) for h in (0.1, 0.05))
    assert 13 < e1 / e2 < 19  # 2⁴ = 16


@pytest.mark.parametrize("stage_loop", [False, True])
def test_it_hands_back_what_the_first_stage_computed(stage_loop):
    """The second output is f(s, t)'s at the step's start (a closed loop's input and signals for its record),
    not a later stage's."""
    def f(x, t):
        return _spring(x, t), {"t": t, "q": x["q"]}

    x = {"q": jnp.asarray(0.3), "v": jnp.asarray(-0.2)}
    with jax.enable_x64(True):
        _, first = jax.jit(lambda x: rk4_stages(f, x, 0.7, 0.01, stage_loop))(x)
    assert float(first["t"]) == 0.7 and float(first["q"]) == 0.3


def test_a_wrong_stage_weight_is_first_order_at_best():
    """The check above fails a flipped weight: RK4 with (k1 + k2 + 2k3 + k4)/6 is not even consistent."""
    def bad(x, t, h):
        k1 = _spring(x, t)
        k2 = _spring(jax.tree_util.tree_map(lambda a, k: a + 0.5 * h * k, x, k1), t + 0.5 * h)
        k3 = _spring(jax.tree_util.tree_map(lambda a, k: a + 0.5 * h * k, x, k2), t + 0.5 * h)
        k4 = _spring(jax.tree_util.tree_map(lambda a, k: a + h * k, x, k3), t + h)
        return jax.tree_util.tree_map(lambda a, *k: a + h / 6 * (k[0] + k[1] + 2 * k[2] + k[3]), x, k1, k2, k3, k4)

    e1, e2 = (abs(_run(bad, h) - _exact(4.0)) for h in (0.1, 0.05))
    assert not 13 < e1 / e2 < 19
