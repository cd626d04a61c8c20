"""Closed-form planar paths: ``line``, ``circle``, ``lemniscate``, ``harmonic``, each with exact derivatives.

The sample is the pose q_r = (x_r, y_r, θ_r), the body velocities ν_r = (v_r, ω_r), the world-frame
pose rate ξ̇_r = (ẋ_r, ẏ_r, θ̇_r) (``pose_rate``) and the unit heading (cos θ_r, sin θ_r)
(``heading_cs``: for a tangent heading ṗ/|ṗ|, so a controller needs no trigonometry of θ_r). Position
derivatives come from forward-mode differentiation of p(t), so every kind is exact by construction.
Heading: ``tangent`` (unicycle-feasible, wrapped), ``unwrapped`` (the tangent made continuous: integrated from
its rate as the reference's state, for a robot that tracks θ itself), ``fixed`` (heading0) or ``spin``
(heading0 + heading_rate·t, continuous: what an omnidirectional robot tracks).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack._ops.sincos import cos_sin
from neurotrack.description import option, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.references.base import POSE_REFERENCE_SIGNALS, Reference
from neurotrack.registry import register
from neurotrack.signals import Signal

Array = jax.Array


class PlanarPath(Reference):
    """Shared pose/velocity logic; subclasses define ``position(t)`` and the heading fields."""

    sample_keys = ("pose", "vel", "pose_rate", "heading_cs")

    def position(self, t: Array) -> Array:
        raise NotImplementedError

    def _derivs(self, t: Array) -> tuple[Array, Array, Array]:
        def p_and_pdot(s: Array) -> tuple[Array, Array]:
            return jax.jvp(self.position, (s,), (jnp.ones_like(s),))

        (p, pd), (_, pdd) = jax.jvp(p_and_pdot, (t,), (jnp.ones_like(t),))
        return p, pd, pdd

    def _turn_rate(self, pd: Array, pdd: Array) -> Array:
        """The tangent's rate θ̇ = (ẋÿ − ẏẍ)/|ṗ|²."""
        return (pd[0] * pdd[1] - pd[1] * pdd[0]) / jnp.maximum(pd[0] ** 2 + pd[1] ** 2, 1e-12)

    def initial_state(self) -> Array:
        if self.heading != "unwrapped":
            return jnp.zeros(0)
        pd = self._derivs(jnp.asarray(0.0))[1]
        return jnp.atleast_1d(jnp.arctan2(pd[1], pd[0]))

    def derivative(self, z: Array, t: Array) -> Array:
        if self.heading != "unwrapped":
            return jnp.zeros_like(z)
        _, pd, pdd = self._derivs(jnp.asarray(t, dtype=float))
        return jnp.atleast_1d(self._turn_rate(pd, pdd))

    def sample(self, z: Array, t: Array) -> dict[str, Array]:
        t = jnp.asarray(t, dtype=float)
        p, pd, pdd = self._derivs(t)
        speed = jnp.sqrt(pd[0] ** 2 + pd[1] ** 2)
        if self.heading in ("tangent", "unwrapped"):
            # unwrapped: θ_r = θ_r(0) + ∫θ̇ dt, the reference's state, continuous (a fully actuated robot tracks θ
            # itself, so a wrapped tangent would be a 2π step a lap)
            theta = jnp.arctan2(pd[1], pd[0]) if self.heading == "tangent" else z[0]
            omega = self._turn_rate(pd, pdd)
            moving = speed > 1e-12  # at rest atan2 gives θ_r = 0: heading (1, 0)
            heading_cs = jnp.where(moving, pd / jnp.where(moving, speed, 1.0), jnp.asarray([1.0, 0.0]))
        else:
            rate = self.heading_rate if self.heading == "spin" else 0.0
            theta = self.heading0 + rate * t
            omega = jnp.asarray(rate, dtype=float) + 0.0 * t
            heading_cs = jnp.stack(cos_sin(theta))
        pose = jnp.stack([p[0], p[1], theta])
        # pose_rate: world-frame ξ̇_r = (ẋ_r, ẏ_r, θ̇_r), what omnidirectional plants need for wheel speeds
        return {"pose": pose, "vel": jnp.stack([speed, omega]), "pose_rate": jnp.stack([pd[0], pd[1], omega]),
                "heading_cs": heading_cs}

    def record(self, sample: dict[str, Array]) -> dict[str, Array]:
        pose, vel = sample["pose"], sample["vel"]
        return {"x_r": pose[0], "y_r": pose[1], "theta_r": pose[2], "v_r": vel[0], "omega_r": vel[1]}

    def declared_signals(self) -> tuple[Signal, ...]:
        return POSE_REFERENCE_SIGNALS


_HEADINGS = ("tangent", "fixed", "spin", "unwrapped")


@register("reference", "line")
@system
class Line(PlanarPath):
    """Straight line p(t) = start + velocity·t (de Oliveira et al. 2000: x_r = 0.2t + 2, y_r = 0.2t − 1)."""

    start: Array = param((2.0, -1.0), shape=(2,), doc="position at t = 0, m")
    velocity: Array = param((0.2, 0.2), shape=(2,), doc="constant world-frame velocity, m/s")
    heading: str = option("tangent", choices=_HEADINGS)
    heading0: float = param(0.0, doc="heading at t=0 when heading is fixed or spin, rad")
    heading_rate: float = param(0.0, doc="spin rate, rad/s")

    def position(self, t: Array) -> Array:
        return jnp.asarray(self.start) + jnp.asarray(self.velocity) * t

    def validate(self, where: str) -> None:
        if self.heading in ("tangent", "unwrapped") and not np.any(np.asarray(self.velocity)):
            raise ConfigError(f"{where}.velocity: a tangent heading needs a non-zero velocity")


@register("reference", "circle")
@system
class Circle(PlanarPath):
    """Circle of given radius and period about a centre; direction +1 counter-clockwise, -1 clockwise."""

    center: Array = param((0.0, 0.0), shape=(2,), doc="m")
    radius: float = param(1.0, check="positive", doc="m")
    period: float = param(15.0, check="positive", doc="s per lap")
    phase0: float = param(0.0, doc="polar angle of the point at t = 0, rad")
    direction: float = param(1.0, doc="+1 counter-clockwise, -1 clockwise")
    heading: str = option("tangent", choices=_HEADINGS)
    heading0: float = param(0.0)
    heading_rate: float = param(0.0)

    def position(self, t: Array) -> Array:
        phi = self.phase0 + self.direction * 2.0 * jnp.pi * t / self.period
        return jnp.asarray(self.center) + self.radius * jnp.stack(cos_sin(phi))

    def validate(self, where: str) -> None:
        if abs(float(self.direction)) != 1.0:
            raise ConfigError(f"{where}.direction: must be +1 or -1, got {float(self.direction)}")


@register("reference", "lemniscate")
@system
class Lemniscate(PlanarPath):
    """Figure-eight (lemniscate of Gerono): x = a sin φ, y = a sin φ cos φ, φ = 2πt/period."""

    center: Array = param((0.0, 0.0), shape=(2,))
    a: float = param(1.0, check="positive", doc="half-width, m")
    period: float = param(30.0, check="positive", doc="s per figure-eight")
    heading: str = option("tangent", choices=_HEADINGS)
    heading0: float = param(0.0)
    heading_rate: float = param(0.0)

    def position(self, t: Array) -> Array:
        phi = 2.0 * jnp.pi * t / self.period
        c, s = cos_sin(phi)
        return jnp.asarray(self.center) + self.a * jnp.stack([s, s * c])


@register("reference", "harmonic")
@system
class Harmonic(PlanarPath):
    """A drift plus a sum of harmonics, p(t) = center + drift·t + Σ_k (a_k cos ω_k t + b_k sin ω_k t), a_k, b_k ∈ ℝ².

    One class, one compiled program, for many paths of one size: a circle (one harmonic, a = (R, 0), b = (0, R)),
    a figure-eight of Gerono (b_1 = (a, 0) at ω, b_2 = (0, a/2) at 2ω), a straight line (no harmonic, or zero
    ones), a path whose speed changes all the time (a drift and harmonics at two frequencies). ``neurotrack
    league`` writes its path references this way so that a pair compiles them once."""

    center: Array = param((0.0, 0.0), shape=(2,), doc="position of the mean at t = 0, m")
    drift: Array = param((0.0, 0.0), shape=(2,), doc="constant world-frame velocity, m/s")
    cos_amp: Array = param(((1.0, 0.0),), shape=(-1, 2), doc="a_k, one row a harmonic, m")
    sin_amp: Array = param(((0.0, 1.0),), shape=(-1, 2), doc="b_k, one row a harmonic, m")
    omega: Array = param((0.3,), shape=(-1,), check="nonneg", doc="ω_k, rad/s")
    heading: str = option("tangent", choices=_HEADINGS)
    heading0: float = param(0.0)
    heading_rate: float = param(0.0)

    def position(self, t: Array) -> Array:
        c, s = cos_sin(jnp.asarray(self.omega) * t)
        return (jnp.asarray(self.center) + jnp.asarray(self.drift) * t
                + jnp.sum(c[:, None] * jnp.asarray(self.cos_amp) + s[:, None] * jnp.asarray(self.sin_amp), axis=0))

    def validate(self, where: str) -> None:
        n = {np.shape(self.cos_amp)[0], np.shape(self.sin_amp)[0], np.shape(self.omega)[0]}
        if len(n) != 1:
            raise ConfigError(f"{where}: cos_amp, sin_amp and omega need one row each per harmonic, got "
                              f"{np.shape(self.cos_amp)[0]}, {np.shape(self.sin_amp)[0]}, {np.shape(self.omega)[0]}")
