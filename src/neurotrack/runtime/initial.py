"""A controller's state at t = 0, made as the engine makes it (float64, whatever the run's precision)."""

from __future__ import annotations

from typing import Any

import jax
import numpy as np

from neurotrack.sim.closed_loop import ClosedLoop
from neurotrack.sim.simulate import to_precision


def _initial(loop: ClosedLoop) -> dict[str, Any]:
    s = loop.initial_state()  # the engine's own initial state: the controller started on the plant's x0
    return {"ctrl": s["ctrl"], "ref": s["ref"]}


def _initial_from(loop: ClosedLoop, y0: dict[str, Any]) -> dict[str, Any]:
    return {"ctrl": loop.controller.initial_state(y0), "ref": loop.reference.initial_state()}


_initial_jit = jax.jit(_initial)
_initial_from_jit = jax.jit(_initial_from)


def initial_state(loop: ClosedLoop, precision: str, y0: dict[str, Any] | None = None) -> dict[str, Any]:
    """``{"ctrl", "ref"}`` at t = 0 with numpy leaves in ``precision``: the controller started on the scenario's
    initial plant state, or on the measurement dict ``y0`` (a robot's first measurement) when given."""
    with jax.enable_x64(True):
        s = _initial_jit(loop) if y0 is None else _initial_from_jit(loop, y0)
        s = jax.tree_util.tree_map(np.asarray, s)
    return to_precision(s, precision)
