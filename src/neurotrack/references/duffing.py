"""``duffing``: the forced Duffing oscillator of Pérez et al. 2013 (eq. 30), integrated with the run, as a joint
reference.

    ẍ_D + δ ẋ_D − α x_D + β x_D³ = γ cos(ω t),   x_D(0) = 1, ẋ_D(0) = 0.114              # eq. (30)

with the paper's α = β = 1, δ = 0, γ = 0.114, ω = 1.1. Reference state z = (x_D, ẋ_D). Each link
tracks an affine image of it: q_r,i = scale_i x_D + offset_i (default both links = x_D), so
dq_r = scale ⊙ ẋ_D and ddq_r = scale ⊙ ẍ_D, ẍ_D taken from the ODE (exact, consistent with the
motion of z).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack._ops.sincos import cos_sin
from neurotrack.description import param, system
from neurotrack.references.base import Reference, joint_reference_signals
from neurotrack.registry import register
from neurotrack.signals import Signal

Array = jax.Array


@register("reference", "duffing")
@system
class Duffing(Reference):
    """Duffing oscillator mapped onto the joints of a two-link mechanism."""

    sample_keys = ("q", "dq", "ddq")

    alpha: float = param(1.0, doc="linear stiffness α (enters as −α x: a double well for α > 0)")
    beta: float = param(1.0, doc="cubic stiffness β")
    delta: float = param(0.0, check="nonneg", doc="damping δ (the paper: none)")
    gamma: float = param(0.114, doc="forcing amplitude γ")
    omega: float = param(1.1, check="nonneg", doc="forcing frequency ω, rad/s")
    x0: float = param(1.0, doc="x_D(0)")
    v0: float = param(0.114, doc="ẋ_D(0)")
    scale: Array = param((1.0, 1.0), shape=(2,), doc="q_r,i = scale_i x_D + offset_i")
    offset: Array = param((0.0, 0.0), shape=(2,), doc="rad")

    def initial_state(self) -> Array:
        return jnp.stack([jnp.asarray(self.x0, float), jnp.asarray(self.v0, float)])

    def acceleration(self, z: Array, t: Array) -> Array:
        """ẍ_D from the ODE."""
        x, v = z[0], z[1]
        return -self.delta * v + self.alpha * x - self.beta * x**3 + self.gamma * cos_sin(self.omega * t)[0]

    def derivative(self, z: Array, t: Array) -> Array:
        return jnp.stack([z[1], self.acceleration(z, t)])

    def sample(self, z: Array, t: Array) -> dict[str, Array]:
        scale = jnp.asarray(self.scale, float)
        return {"q": scale * z[0] + jnp.asarray(self.offset, float), "dq": scale * z[1],
                "ddq": scale * self.acceleration(z, t)}

    def record(self, sample: dict[str, Array]) -> dict[str, Array]:
        q, dq = sample["q"], sample["dq"]
        return {"q1_r": q[0], "q2_r": q[1], "dq1_r": dq[0], "dq2_r": dq[1]}

    def declared_signals(self) -> tuple[Signal, ...]:
        return joint_reference_signals(2)
