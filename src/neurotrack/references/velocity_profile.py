"""``velocity_profile``: a unicycle driven by piecewise v_r(t), ω_r(t), its pose integrated with the run.

Each row of ``segments`` is ``[duration, v0, v1, w0, w1, turn, k0, k1]``: over the segment v, ω and
the curvature κ blend from their start to end values by a half cosine, a raised-cosine bump adds
``turn`` radians to the heading, and ω gains κ·v (an arc of radius 1/κ whatever the speed). After the
last segment the final values hold. Blends keep v_r and ω_r continuous, so the exact derivatives a
computed-torque law takes of them carry no hidden impulses.

Hoang 2013 by default: a cosine start to 0.5 m/s, a straight run, a U-turn on an arc of radius
1.5 m (the paper's ω_r = v_r/1.5) entered and left through 1 s curvature blends, the return run, a
cosine stop at 50 s. It turns exactly π and spans x ∈ [0, ≈12.75], y ∈ [0, ≈3] as the paper's plot.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack._ops.sincos import cos_sin
from neurotrack.description import param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.references.base import POSE_REFERENCE_SIGNALS, Reference
from neurotrack.registry import register
from neurotrack.signals import Signal

Array = jax.Array

_K = 1.0 / 1.5             # curvature of the U-turn
_ARC = 3.0 * math.pi - 1.0  # with the two 1 s blends (each half a second of full curvature): turns π
_HOANG = (
    (5.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0),
    (19.5, 0.5, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0),   # the turn's blend starts half a second early
    (1.0, 0.5, 0.5, 0.0, 0.0, 0.0, 0.0, _K),
    (_ARC, 0.5, 0.5, 0.0, 0.0, 0.0, _K, _K),
    (1.0, 0.5, 0.5, 0.0, 0.0, 0.0, _K, 0.0),
    (18.5 - _ARC, 0.5, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0),
    (5.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
)


@register("reference", "velocity_profile")
@system
class VelocityProfile(Reference):
    """Unicycle reference q̇_r = S(θ_r)(v_r(t), ω_r(t)) from ``pose0``."""

    sample_keys = ("pose", "vel", "pose_rate", "heading_cs")

    segments: Array = param(_HOANG, shape=(-1, 8), doc="rows [duration, v0, v1, w0, w1, turn, k0, k1]")
    pose0: Array = param((0.0, 0.0, 0.0), shape=(3,), doc="initial reference pose (x, y, θ)")

    def validate(self, where: str) -> None:
        seg = np.asarray(self.segments)  # numpy: a check dispatches no JAX program
        if seg.shape[0] == 0 or bool(np.any(seg[:, 0] <= 0)):
            raise ConfigError(f"{where}.segments: needs at least one row and every duration > 0")

    def velocity(self, t: Array) -> Array:
        seg = jnp.asarray(self.segments)
        dur = seg[:, 0]
        starts = jnp.concatenate([jnp.zeros(1), jnp.cumsum(dur)[:-1]])
        # the segment t is in: how many start at or before it (a compare and a sum, where searchsorted is a loop),
        # its row read once (one gather, not one an entry)
        i = jnp.clip(jnp.sum(starts <= t) - 1, 0, seg.shape[0] - 1)
        d, v0, v1, w0, w1, turn, k0, k1 = seg[i]
        tau = jnp.clip(t - starts[i], 0.0, d)
        blend = 0.5 * (1.0 - cos_sin(jnp.pi * tau / d)[0])
        bump = (turn / d) * (1.0 - cos_sin(2.0 * jnp.pi * tau / d)[0])
        v = v0 + (v1 - v0) * blend
        return jnp.stack([v, w0 + (w1 - w0) * blend + bump + (k0 + (k1 - k0) * blend) * v])

    def initial_state(self) -> Array:
        return jnp.asarray(self.pose0, dtype=float)

    def derivative(self, z: Array, t: Array) -> Array:
        v, w = self.velocity(t)
        c, s = cos_sin(z[2])
        return jnp.stack([v * c, v * s, w])

    def sample(self, z: Array, t: Array) -> dict[str, Array]:
        # the unit heading as the planar paths give it: a law reads the same sample of either
        return {"pose": z, "vel": self.velocity(t), "pose_rate": self.derivative(z, t),
                "heading_cs": jnp.stack(cos_sin(z[2]))}

    def record(self, sample: dict[str, Array]) -> dict[str, Array]:
        pose, vel = sample["pose"], sample["vel"]
        return {"x_r": pose[0], "y_r": pose[1], "theta_r": pose[2], "v_r": vel[0], "omega_r": vel[1]}

    def declared_signals(self) -> tuple[Signal, ...]:
        return POSE_REFERENCE_SIGNALS
