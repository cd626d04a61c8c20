"""Differential-drive robot in reduced form (003, Fierro & Lewis 1998), centre of mass on the axle.

    q̇ = S(q) ν,                 S(q) = [[cos θ, 0], [sin θ, 0], [0, 1]]                 # eq. (4)
    M̄ ν̇ + F̄(ν) + τ̄_d = B̄ τ,    M̄ = diag(m, I), V̄ = 0, B̄ = (1/r)[[1, 1], [L, −L]]        # eq. (6)

State (x, y, θ, v, ω); inputs τ = (τ_right, τ_left). Friction F̄ and the disturbance τ̄_d are unknown
to every controller; the geometry (r, L) is treated as known (``known``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack._ops.angles import wrap_angle
from neurotrack._ops.sincos import cos_sin
from neurotrack.description import param, system
from neurotrack.kinematic.unicycle import pose_rate
from neurotrack.plants.base import Plant
from neurotrack.plants.friction import viscous_coulomb
from neurotrack.registry import register

Array = jax.Array


def wheel_torques(tau_bar: Array, wheel_radius: Array, half_axle: Array) -> Array:
    """τ = B̄⁻¹ τ̄ written out: (r/2)(F + M/L, F − M/L)."""
    return 0.5 * wheel_radius * jnp.stack([tau_bar[0] + tau_bar[1] / half_axle, tau_bar[0] - tau_bar[1] / half_axle])


def generalized_force(tau: Array, wheel_radius: Array, half_axle: Array) -> Array:
    """τ̄ = B̄ τ written out: ((τ_r + τ_l)/r, L(τ_r − τ_l)/r)."""
    return jnp.stack([tau[0] + tau[1], half_axle * (tau[0] - tau[1])]) / wheel_radius


def input_matrix(wheel_radius: Array, half_axle: Array) -> Array:
    """B̄ = (1/r)[[1, 1], [L, −L]]: wheel torques (right, left) to (force, moment)."""
    return jnp.array([[1.0, 1.0], [half_axle, -half_axle]]) / wheel_radius


def input_matrix_inv(wheel_radius: Array, half_axle: Array) -> Array:
    """B̄⁻¹ = (r/2)[[1, 1/L], [1, −1/L]]."""
    return 0.5 * wheel_radius * jnp.array([[1.0, 1.0 / half_axle], [1.0, -1.0 / half_axle]])


@register("plant", "diffdrive")
@system
class DiffDrive(Plant):
    """Reduced dynamics of a differential-drive robot with friction and a bounded disturbance."""

    mass: float = param(10.0, check="positive", doc="m, kg (Fierro & Lewis' robot)")
    inertia: float = param(5.0, check="positive", doc="I about the vertical axis, kg m^2")
    half_axle: float = param(0.5, check="positive", doc="L, half the axle length, m")
    wheel_radius: float = param(0.05, check="positive", doc="r, m")
    friction_viscous: Array = param((1.0, 0.5), shape=(2,), check="nonneg", doc="on (v, ω): N s/m, N m s")
    friction_coulomb: Array = param((0.5, 0.2), shape=(2,), check="nonneg", doc="on (v, ω): N, N m")
    coulomb_eps: float = param(0.01, check="positive", doc="tanh smoothing of Coulomb friction")
    disturbance_amp: Array = param((0.2, 0.1), shape=(2,), doc="τ̄_d amplitude on (force, moment)")
    disturbance_freq: float = param(0.5, check="nonneg", doc="rad/s")
    pose0: Array = param((5.0, -1.5, 0.0), shape=(3,), doc="initial pose (x, y, θ)")
    nu0: Array = param((0.0, 0.0), shape=(2,), doc="initial body velocities (v, ω)")

    state_names = ("x", "y", "theta", "v", "omega")
    input_names = ("tau_r", "tau_l")
    tracked_names = ("x", "y", "theta")
    reference_keys = ("pose",)

    def initial_state(self) -> Array:
        return jnp.concatenate([jnp.asarray(self.pose0, float), jnp.asarray(self.nu0, float)])

    def mass_matrix(self) -> Array:
        return jnp.diag(jnp.stack([jnp.asarray(self.mass, float), jnp.asarray(self.inertia, float)]))

    def friction(self, nu: Array) -> Array:
        return viscous_coulomb(nu, jnp.asarray(self.friction_viscous), jnp.asarray(self.friction_coulomb),
                               self.coulomb_eps)

    def disturbance(self, t: Array) -> Array:
        c, s = cos_sin(self.disturbance_freq * t)
        return jnp.asarray(self.disturbance_amp) * jnp.stack([s, c])

    def dynamics(self, x: Array, u: Array, t: Array) -> Array:
        nu = x[3:5]
        qdot = pose_rate(x[2], nu)
        force = generalized_force(u, self.wheel_radius, self.half_axle) - self.friction(nu) - self.disturbance(t)
        nudot = force / jnp.stack([jnp.asarray(self.mass, float), jnp.asarray(self.inertia, float)])
        return jnp.concatenate([qdot, nudot])

    def measure(self, x: Array) -> dict[str, Array]:
        return {"q": x[:3], "nu": x[3:5]}

    def tracking_errors(self, x: Array, ref: dict[str, Array]) -> dict[str, Array]:
        e = ref["pose"] - x[:3]
        return {"x": e[0], "y": e[1], "theta": wrap_angle(e[2])}
