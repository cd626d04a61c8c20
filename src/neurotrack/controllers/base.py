"""What a controller is: an output law and the derivative of its own state (weights, estimates, ∫e).

A controller is handed *its model* of the plant (``model``), never the simulated truth, as Drake's
``InverseDynamicsController`` is handed "the model of the plant for control". The model is an
instance of the plant's own class, filled from the scenario's nominal plant when the scenario is built
(``controller.model.*`` sets it apart from the truth, ``plant.*``), and a law reads of it only the
parameters its class declares in ``model_keys``. The laws see the plant only through ``measure``.

``step`` returns the plant input u, the time derivative of the controller's state pytree and named
scalar signals to record. In continuous mode the engine integrates that derivative with the plant;
in sampled mode ``update`` advances it once per sample period (forward Euler by default, as firmware).
``lyapunov`` is a diagnostic: the loop hands it the true plant, which the candidate may read.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import jax
import jax.numpy as jnp

from neurotrack.plants.base import Plant
from neurotrack.references.base import RefView

Array = jax.Array
State = Any  # a pytree of arrays


def model_field() -> Any:
    """The controller's model of the plant: a pytree child set by the scenario builder, not a config key."""
    return dataclasses.field(default=None, metadata={"static": False, "model": True})


@dataclasses.dataclass(frozen=True, eq=False)
class Controller:
    """Base class. Subclasses are ``@system`` dataclasses registered as ``controller`` kinds."""

    model: Plant | None = model_field()

    kind: ClassVar[str] = ""
    plant_kinds: ClassVar[tuple[str, ...]] = ()  # plants whose measurements and inputs this controller fits
    reference_keys: ClassVar[tuple[str, ...]] = ()  # what it reads of the reference's sample
    model_keys: ClassVar[tuple[str, ...]] = ()  # what the law reads of its model (``controller.model.*``)

    def model_keys_for(self, plant_kind: str) -> tuple[str, ...]:
        """The model parameters the law reads on a plant of ``plant_kind`` (``model_keys`` by default)."""
        return self.model_keys

    def with_model(self, model: Plant) -> Controller:
        """This controller holding ``model`` as its belief of the plant."""
        return dataclasses.replace(self, model=model)

    def check_model(self, where: str) -> None:  # noqa: B027 - optional hook
        """Checks of the settings against the model (sizes, channels), once the scenario has set it."""

    def initial_state(self, y0: dict[str, Array]) -> State:
        """The controller's state at t = 0, from its settings, its model and the first measurement ``y0``."""
        raise NotImplementedError

    def step(self, c: State, y: dict[str, Array], ref: RefView) -> tuple[Array, State, dict[str, Array]]:
        raise NotImplementedError

    def update(self, c: State, cdot: State, sample_time: float) -> State:
        """Discrete update of the controller state over one sample period."""
        return jax.tree_util.tree_map(lambda a, b: a + sample_time * b, c, cdot)

    def lyapunov(self, c: State, y: dict[str, Array], ref: RefView, plant: Plant) -> Array:
        """The Lyapunov candidate of the closed loop (0 where the controller states none); ``plant`` is the
        truth, which a diagnostic may read and a law may not."""
        return jax.numpy.zeros(())

    def validate(self, where: str) -> None:  # noqa: B027 - optional hook
        pass


def weighted_sq(err: Array, gain: Array) -> Array:
    """Σ err²/gain over the entries with gain > 0: the weight-error term of a Lyapunov candidate (a zero
    gain freezes that estimate: no term, rather than a division by zero)."""
    gain = jnp.broadcast_to(gain, err.shape)
    safe = jnp.where(gain > 0, gain, 1.0)
    return jnp.sum(jnp.where(gain > 0, err**2 / safe, 0.0))


def ideal_weight_term(ideal: Array, estimate: Array, gain: Array) -> Array:
    """½ Σ (W* − Ŵ)²/Γ when the ideal weights W* are given (an empty ``ideal``: 0), the weight part of every
    candidate here; W* is reshaped to Ŵ's shape."""
    if not jnp.size(ideal):
        return jnp.zeros(())
    return 0.5 * weighted_sq(jnp.reshape(jnp.asarray(ideal, float), jnp.shape(estimate)) - estimate,
                             jnp.asarray(gain))


def norm(a: Array) -> Array:
    """‖a‖ (Frobenius for matrices), the weight and error norms every controller records."""
    return jnp.sqrt(jnp.sum(a**2))


def unit_direction(e: Array, eps: Array = 0.0) -> Array:
    """e/(‖e‖ + ε): the boundary-layer sign of a robust term (001 eq. 21); with ε = 0 the exact e/‖e‖, 0 at
    e = 0 (002's α(r), eq. 8). Its value and derivatives stay finite at e = 0 (no NaN in a jvp or a grad)."""
    sq = jnp.sum(e**2)
    n = jnp.where(sq > 0, jnp.sqrt(jnp.where(sq > 0, sq, 1.0)), 0.0)  # ‖e‖ with a finite derivative at 0
    denom = n + eps
    safe = jnp.where(denom > 0, denom, 1.0)  # keeps 0/0 out of the value and its derivative
    return jnp.where(denom > 0, e / safe, jnp.zeros_like(e))
