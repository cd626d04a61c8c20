"""What a controller is: an output law and the derivative of its own state (weights, estimates, ∫e).

``step`` returns the plant input u, the time derivative of the controller's state pytree and named
scalar signals to record. In continuous mode the engine integrates that derivative with the plant;
in sampled mode ``update`` advances it once per sample period (forward Euler by default, as firmware).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from neurotrack.plants.base import Plant
from neurotrack.references.base import RefView

Array = jax.Array
State = Any  # a pytree of arrays


class Controller:
    """Base class. Subclasses are ``@system`` dataclasses registered as ``controller`` kinds.

    Control laws may read only what the plant's ``measure`` returns and the geometry the controller
    is said to know; ``plant`` is passed so that diagnostics (the Lyapunov candidate) can use true
    parameters.
    """

    kind: str = ""
    plant_kinds: tuple[str, ...] = ()  # plants whose measurements and inputs this controller fits
    reference_keys: tuple[str, ...] = ()  # what it reads of the reference's sample

    def initial_state(self, plant: Plant) -> State:
        raise NotImplementedError

    def step(self, c: State, y: dict[str, Array], ref: RefView, plant: Plant
             ) -> tuple[Array, State, dict[str, Array]]:
        raise NotImplementedError

    def update(self, c: State, cdot: State, sample_time: float) -> State:
        """Discrete update of the controller state over one sample period."""
        return jax.tree_util.tree_map(lambda a, b: a + sample_time * b, c, cdot)

    def lyapunov(self, c: State, y: dict[str, Array], ref: RefView, plant: Plant) -> Array:
        """The Lyapunov candidate of the closed loop (0 where the controller states none)."""
        return jax.numpy.zeros(())

    def validate(self, where: str) -> None:  # noqa: B027 - optional hook
        pass


def weighted_sq(err: Array, gain: Array) -> Array:
    """Σ err²/gain over the entries with gain > 0: the weight-error term of a Lyapunov candidate (a zero
    gain freezes that estimate: no term, rather than a division by zero)."""
    gain = jnp.broadcast_to(gain, err.shape)
    safe = jnp.where(gain > 0, gain, 1.0)
    return jnp.sum(jnp.where(gain > 0, err**2 / safe, 0.0))
