"""One controller period as the sampled engine computes it, without the plant.

``sim/simulate.py``'s ``_sampled_step``: measure → ``controller.step(c, y, RefView(reference, z, t))`` →
``plant.saturate`` (the loop's ``control``), the controller's own state advanced by ``controller.update``
over ``sample_time`` (forward Euler by default) and the reference's state ``z`` moved over the period by
``sample_time/dt`` RK4 substeps, as ``hold_period`` moves it together with the plant. The reference's
derivative never reads the plant, so its part of ``hold_period``'s RK4 is the same arithmetic on its own.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from neurotrack.references.base import RefView
from neurotrack.sim.closed_loop import ClosedLoop
from neurotrack.sim.integrate import rk4_step

Array = jax.Array


def advance_reference(loop: ClosedLoop, z: Array, t: Array) -> Array:
    """The reference state over one period from ``t``: ``hold_period``'s substeps on ``z`` alone."""
    sim = loop.sim
    if not jnp.size(z):  # a closed-form path carries no state
        return z

    def sub(i: Array, x: Array) -> Array:
        return rk4_step(loop.reference.derivative, x, t + i * sim.dt, sim.dt)

    return jax.lax.fori_loop(0, sim.substeps, sub, z)


def control_period(loop: ClosedLoop, state: dict[str, Any], y: dict[str, Array], t: Array
                   ) -> tuple[Array, dict[str, Any], dict[str, Array]]:
    """(u saturated, the state one period later, the controller's signals) from ``state = {"ctrl", "ref"}``,
    the measurement dict ``y`` and the time ``t`` of the sample."""
    rv = RefView(loop.reference, state["ref"], t)
    u, cdot, signals = loop.controller.step(state["ctrl"], y, rv)
    u = loop.plant.saturate(u)
    ctrl = loop.controller.update(state["ctrl"], cdot, loop.sim.sample_time)
    return u, {"ctrl": ctrl, "ref": advance_reference(loop, state["ref"], t)}, signals
