"""One controller period of the sampled loop, in one place: the engine's sampled run, the controller runtime,
the environments, the ROS 2 plant and the exported step are made of these pieces.

Period ``k`` starts at t = k·``sample_time``:

* ``period_keys``: its measurement-noise and latency-jitter keys (seeded by ``sim.noise_seed``), and
  ``period_draws`` the numbers drawn from them;
* ``control``: ``controller.step`` on the measurement and the reference's view → ``plant.saturate`` (after an
  optional residual added to the controller's input), and the controller's own state advanced by its discrete
  ``update`` over ``sample_time`` (forward Euler by default);
* ``hold_period``: plant and reference moved over the period by ``sample_time/dt`` RK4 substeps with the input
  on zero-order hold (for a latency the last period's input holds); ``reference_period`` is its
  reference part alone (the runtime has no plant: the reference's derivative never reads it, so it is the same
  arithmetic on its own);
* ``diverged``: the criterion that freezes a run (a non-finite state, or |plant state| > ``divergence_limit``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp

from neurotrack.references.base import RefView
from neurotrack.sim.closed_loop import ClosedLoop, State
from neurotrack.sim.integrate import rk4_step

Array = jax.Array


def period_keys(loop: ClosedLoop, k: Array) -> tuple[Array, Array]:
    """The measurement-noise and latency-jitter keys of controller period ``k`` (seeded by ``sim.noise_seed``)."""
    key = jax.random.fold_in(jax.random.PRNGKey(loop.sim.noise_seed), k)
    noise_key, jitter_key = jax.random.split(key)
    return noise_key, jitter_key


def period_draws(loop: ClosedLoop, k: Array, y: Any) -> tuple[Any, Array]:
    """The random numbers of period ``k`` from its ``period_keys``: standard normal measurement noise shaped as
    measurement ``y`` (``ClosedLoop.measurement_noise``) and the latency jitter's U(0, 1) draw. The engine makes
    every period's ahead of its loop, vectorized (drawn in the loop, they made a sampled batch's program far
    longer to compile: docs/benchmarks.md); the numbers are those each period draws from its keys."""
    noise_key, jitter_key = period_keys(loop, k)
    return loop.measurement_noise(noise_key, y), jax.random.uniform(jitter_key)


def control(loop: ClosedLoop, c: Any, y: Any, rv: RefView, residual: Array | None = None
            ) -> tuple[Array, Any, dict[str, Array]]:
    """(u, the controller's state one period later, its signals) from controller state ``c``, measurement ``y``
    and reference view ``rv``: u = saturate(the controller's input [+ ``residual``])."""
    u, cdot, signals = loop.controller.step(c, y, rv)
    u = loop.plant.saturate(u if residual is None else u + residual)
    return u, loop.controller.update(c, cdot, loop.sim.sample_time), signals


def _substeps(loop: ClosedLoop, field: Callable[[Array], Callable[[Any, Array], Any]], x: Any, t: Array,
              stage_loop: bool = False) -> Any:
    """``x`` moved over one period from ``t``: ``sample_time/dt`` RK4 steps of ẋ = ``field(i)``(x, t) in substep i."""
    dt = loop.sim.dt
    return jax.lax.fori_loop(
        0, loop.sim.substeps, lambda i, xx: rk4_step(field(i), xx, t + i * dt, dt, stage_loop=stage_loop), x)


def hold_period(loop: ClosedLoop, s: State, u: Array, k: Array, stage_loop: bool = False,
                jitter: Array | None = None) -> State:
    """Plant and reference of ``s`` moved over controller period ``k`` with ``u`` on zero-order hold: the new input
    takes over after a latency (``sim.latency`` plus a random part from ``period_keys``' jitter key, in whole
    substeps, at most the period), before that the last period's (``s["hold"]``) holds. Returns
    ``{"plant", "ref", "hold": u}``; ``stage_loop``: see ``rk4_step``; ``jitter``: the period's U(0, 1) draw when made
    ahead (``period_draws``)."""
    sim = loop.sim
    draw = jax.random.uniform(period_keys(loop, k)[1]) if jitter is None else jitter
    late = sim.latency + draw * sim.jitter
    delay = jnp.floor(jnp.minimum(late, 1.0) * sim.substeps)

    def field(i: Array) -> Callable[[State, Array], State]:
        v = jnp.where(i < delay, s["hold"], u)
        return lambda x, tt: {"plant": loop.plant.dynamics(x["plant"], v, tt),
                              "ref": loop.reference.derivative(x["ref"], tt)}

    moved = _substeps(loop, field, {"plant": s["plant"], "ref": s["ref"]}, k * sim.sample_time, stage_loop)
    return {"plant": moved["plant"], "ref": moved["ref"], "hold": u}


def reference_period(loop: ClosedLoop, z: Array, t: Array) -> Array:
    """The reference state ``z`` over one period from ``t``: ``hold_period``'s substeps on ``z`` alone."""
    if not jnp.size(z):  # a closed-form path carries no state
        return z
    return _substeps(loop, lambda i: loop.reference.derivative, z, t)


def _finite(tree: Any) -> Array:
    leaves = [jnp.all(jnp.isfinite(x)) for x in jax.tree_util.tree_leaves(tree)]
    return jnp.all(jnp.stack(leaves)) if leaves else jnp.asarray(True)


def diverged(loop: ClosedLoop, s: State) -> Array:
    """The divergence criterion: a non-finite leaf of the loop state, or |plant state| > ``divergence_limit``."""
    return ~_finite(s) | (jnp.max(jnp.abs(s["plant"])) > loop.sim.divergence_limit)
