"""The run as a differentiable function of the tuned values, and the objective computed inside JAX.

``diff_run(loop, cut_every, remat)`` is ``sim.simulate.run_loop`` (the same steps, records, divergence
freeze, and output dict) with its two options for a gradient:

* ``cut_every`` (truncated windows): the state's derivative is cut (``stop_gradient``) at every
  ``cut_every``-th recorded instant. Where the closed loop is chaotic, the derivative of the state after a
  long run with respect to a gain grows exponentially and says nothing about the gain's effect on the
  tracking error; cut into windows, the gradient is the sum of each window's error derivative from the
  state it started at: bounded, and descending it still lowers the error (truncated backpropagation
  through time). (The bundled pendulum's reference is chaotic but its tracking loop contracts: its full
  200 s gradient is as tame as the windowed one.)
* ``remat`` (reverse mode): each recorded interval is recomputed in the backward pass
  (``jax.checkpoint``), so the memory is one state per recorded instant instead of per RK4 step.

``smooth_score`` is a run's score as ``objective.Objective.score`` gives it from ``metrics.py`` — the
trapezoid-rule RMS over the steady window (the records at t ≥ t_final·(1 − steady_fraction)) or over the
whole run, ``position.rms_steady`` as hypot of the x and y ones, plus the weighted effort (RMS, or the peak
max |u|: not smooth, its gradient is the largest instant's, as the ``max`` risk's is the worst sample's) — but on the
recorded arrays in JAX, so it can be differentiated; +inf when the run diverged. It equals the metric of
the same run to rounding (``tests/workflows/tune/test_grad.py``).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from neurotrack.results.result_set import POSITION
from neurotrack.sim.closed_loop import ClosedLoop
from neurotrack.sim.simulate import run_loop
from neurotrack.workflows.tune.objective import Objective

Array = jax.Array


def diff_run(loop: ClosedLoop, cut_every: int | None = None, remat: bool = False) -> dict[str, Any]:
    """``run_loop``'s output (records, final, diverged, diverged_record), differentiable as described above."""
    return run_loop(loop, stage_loop=True, cut_every=cut_every, remat=remat)


def _mean_square(t: Array, e2: Array, weight: Array) -> Array:
    """(1/ΔT) ∫ e² dt by the trapezoid rule over the segments whose left end has ``weight`` 1."""
    dt = jnp.diff(t) * weight[:-1]
    return jnp.sum(0.5 * (e2[1:] + e2[:-1]) * dt) / jnp.sum(dt)


def smooth_score(records: dict[str, Array], diverged: Array, loop: ClosedLoop, objective: Objective) -> Array:
    """A run's score from its records (see the module docstring)."""
    t = records["t"]
    sim = loop.sim
    steady = (t >= sim.t_final * (1.0 - sim.steady_fraction)).astype(t.dtype)
    whole = jnp.ones_like(t)
    if objective.metric == POSITION:
        value = jnp.sqrt(_mean_square(t, records["e_x"] ** 2, steady) + _mean_square(t, records["e_y"] ** 2, steady))
    else:
        name = objective.signal if objective.signal in objective.inputs else f"e_{objective.signal}"
        weight = steady if objective.kind == "rms_steady" else whole
        value = jnp.sqrt(_mean_square(t, records[name] ** 2, weight))
    if objective.effort_weight and objective.effort == "peak":
        # max |u| over the records, as metrics.py takes it: a subgradient (the argmax instant's), as the max risk's
        peak = jnp.max(jnp.stack([jnp.max(jnp.abs(records[u])) for u in objective.inputs]))
        value = value + objective.effort_weight * peak
    elif objective.effort_weight:
        effort = sum(_mean_square(t, records[u] ** 2, whole) for u in objective.inputs)
        value = value + objective.effort_weight * jnp.sqrt(effort)
    return jnp.where(diverged | ~jnp.isfinite(value), jnp.inf, value)
