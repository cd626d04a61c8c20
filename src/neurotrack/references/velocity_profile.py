"""``velocity_profile``: a unicycle driven by piecewise v_r(t), ω_r(t), its pose integrated with the run.

Each row of ``segments`` is ``[duration, v0, v1, w0, w1, turn]``: over the segment v and ω blend from
their start to end values by a half cosine, and a raised-cosine bump adds ``turn`` radians to the
heading. After the last segment the final values hold. Hoang 2013 (001): straight run, U-turn of
radius 1.5 m, return.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack.description import param, system
from neurotrack.errors import ConfigError
from neurotrack.references.base import Reference
from neurotrack.registry import register

Array = jax.Array

_HOANG = (
    (5.0, 0.0, 0.5, 0.0, 0.0, 0.0),
    (20.0, 0.5, 0.5, 0.0, 0.0, 0.0),
    (10.0, 0.5, 0.5, 0.0, 0.0, 3.141592653589793),
    (10.0, 0.5, 0.5, 0.0, 0.0, 0.0),
    (5.0, 0.5, 0.0, 0.0, 0.0, 0.0),
)


@register("reference", "velocity_profile")
@system
class VelocityProfile(Reference):
    """Unicycle reference q̇_r = S(θ_r)(v_r(t), ω_r(t)) from ``pose0``."""

    segments: Array = param(_HOANG, shape=(-1, 6), doc="rows [duration, v0, v1, w0, w1, turn]")
    pose0: Array = param((0.0, 0.0, 0.0), shape=(3,), doc="initial reference pose (x, y, θ)")

    def validate(self, where: str) -> None:
        seg = jnp.asarray(self.segments)
        if seg.shape[0] == 0 or bool(jnp.any(seg[:, 0] <= 0)):
            raise ConfigError(f"{where}.segments: needs at least one row and every duration > 0")

    def velocity(self, t: Array) -> Array:
        seg = jnp.asarray(self.segments)
        dur = seg[:, 0]
        starts = jnp.concatenate([jnp.zeros(1), jnp.cumsum(dur)[:-1]])
        i = jnp.clip(jnp.searchsorted(starts, t, side="right") - 1, 0, seg.shape[0] - 1)
        d, v0, v1, w0, w1, turn = (seg[i, k] for k in range(6))
        tau = jnp.clip(t - starts[i], 0.0, d)
        blend = 0.5 * (1.0 - jnp.cos(jnp.pi * tau / d))
        bump = (turn / d) * (1.0 - jnp.cos(2.0 * jnp.pi * tau / d))
        return jnp.stack([v0 + (v1 - v0) * blend, w0 + (w1 - w0) * blend + bump])

    def initial_state(self) -> Array:
        return jnp.asarray(self.pose0, dtype=float)

    def derivative(self, z: Array, t: Array) -> Array:
        v, w = self.velocity(t)
        return jnp.stack([v * jnp.cos(z[2]), v * jnp.sin(z[2]), w])

    def sample(self, z: Array, t: Array) -> dict[str, Array]:
        return {"pose": z, "vel": self.velocity(t)}

    def record(self, sample: dict[str, Array]) -> dict[str, Array]:
        pose, vel = sample["pose"], sample["vel"]
        return {"x_r": pose[0], "y_r": pose[1], "theta_r": pose[2], "v_r": vel[0], "omega_r": vel[1]}
