"""Differential-drive robot in reduced form (de Oliveira et al. 2000; Fierro & Lewis 1998), centre of mass on the axle.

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
from neurotrack.plants.base import Plant
from neurotrack.plants.capabilities import Mechanical, Unicycle
from neurotrack.plants.drawing import MobileBody
from neurotrack.plants.friction import viscous_coulomb
from neurotrack.plants.message_layout import MessageLayout
from neurotrack.plants.step_disturbance import step, step_param, step_time_param
from neurotrack.plants.torque_limits import TorqueLimited, torque_limit_param
from neurotrack.registry import register
from neurotrack.tasks.unicycle import pose_rate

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
class DiffDrive(TorqueLimited, Mechanical, Unicycle, Plant):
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
    disturbance_step: Array = step_param(2, "on (force, moment): N, N m")
    disturbance_step_time: float = step_time_param()
    pose0: Array = param((5.0, -1.5, 0.0), shape=(3,), doc="initial pose (x, y, θ)")
    nu0: Array = param((0.0, 0.0), shape=(2,), doc="initial body velocities (v, ω)")
    torque_limit: Array = torque_limit_param(2, "N m")

    state_names = ("x", "y", "theta", "v", "omega")
    input_names = ("tau_r", "tau_l")
    units = {"x": "m", "y": "m", "theta": "rad", "v": "m/s", "omega": "rad/s", "tau_r": "N m", "tau_l": "N m"}
    tracked_names = ("x", "y", "theta")
    reference_keys = ("pose",)
    coordinate_names = ("x", "y", "theta")
    velocity_names = ("v", "omega")
    base_parameter_names = ("mass", "inertia", "viscous_v", "viscous_omega", "coulomb_v", "coulomb_omega")
    base_parameter_units = {"mass": "kg", "inertia": "kg m^2", "viscous_v": "N s/m", "viscous_omega": "N m s",
                            "coulomb_v": "N", "coulomb_omega": "N m"}
    full_input_rank = True  # B̄ is invertible: computed torque on ν = (v, ω)
    input_model_keys = ("wheel_radius", "half_axle")  # what B̄⁻¹ reads: a law's model of the robot
    uncertain_keys = {
        "mass": ("mass",), "inertia": ("inertia",), "viscous": ("friction_viscous",),
        "coulomb": ("friction_coulomb",), "disturbance": ("disturbance_amp",),
        "step": ("disturbance_step",), "limit": ("torque_limit",),
        "initial": ("pose0",)}
    theta_keys = ("mass", "inertia", "friction_viscous", "friction_coulomb", "coulomb_eps")  # what θ, F̄ read
    identifier_defaults = {"network": {"lam": [0.5, 1.0]}, "gains": {"alpha1": 4.0, "alpha2": 3.0},  # dnn-identifier
                           "excitation": {"amplitude": [8.0, 3.0], "f_min": 0.2, "f_max": 2.0}}
    message_layout = MessageLayout(pose_key="q", twist_key="nu")  # Odometry: pose q, twist ν = (v, ω)

    def drawing(self) -> MobileBody:
        """Two wheels on the axle, the centre of mass on it."""
        return MobileBody(float(self.half_axle), float(self.wheel_radius))

    def initial_state(self) -> Array:
        return jnp.concatenate([jnp.asarray(self.pose0, float), jnp.asarray(self.nu0, float)])

    def mass_matrix(self) -> Array:
        return jnp.diag(jnp.stack([jnp.asarray(self.mass, float), jnp.asarray(self.inertia, float)]))

    def friction(self, nu: Array) -> Array:
        return viscous_coulomb(nu, jnp.asarray(self.friction_viscous), jnp.asarray(self.friction_coulomb),
                               self.coulomb_eps)

    def disturbance(self, t: Array) -> Array:
        c, s = cos_sin(self.disturbance_freq * t)
        return (jnp.asarray(self.disturbance_amp) * jnp.stack([s, c])
                + step(self.disturbance_step, self.disturbance_step_time, t))

    def dynamics(self, x: Array, u: Array, t: Array) -> Array:
        nu = x[3:5]
        qdot = pose_rate(x[2], nu)
        force = generalized_force(u, self.wheel_radius, self.half_axle) - self.friction(nu) - self.disturbance(t)
        nudot = force / jnp.stack([jnp.asarray(self.mass, float), jnp.asarray(self.inertia, float)])
        return jnp.concatenate([qdot, nudot])

    def measure(self, x: Array) -> dict[str, Array]:
        return {"q": x[:3], "nu": x[3:5]}

    # --- Mechanical (eq. 6, the reduced form): M̄ ν̇ + F̄(ν) = B̄ τ, linear in θ --------------------------
    def base_parameters(self) -> Array:
        """θ = (m, I, f_v on v, f_v on ω, f_c on v, f_c on ω): M̄ = diag(θ1, θ2), F̄ = viscous_coulomb(ν, θ3:5, θ5:7)."""
        return jnp.concatenate([jnp.stack([jnp.asarray(self.mass, float), jnp.asarray(self.inertia, float)]),
                                jnp.asarray(self.friction_viscous, float), jnp.asarray(self.friction_coulomb, float)])

    def rigid_body_force(self, q: Array, nu: Array, nudot: Array, theta: Array) -> Array:
        """M̄ ν̇ (V̄ = 0, no gravity in the plane)."""
        return theta[:2] * nudot

    def friction_force(self, nu: Array, theta: Array) -> Array:
        """F̄(ν), the plant's ``friction`` in θ."""
        return viscous_coulomb(nu, theta[2:4], theta[4:6], self.coulomb_eps)

    def input_matrix(self, q: Array) -> Array:
        """B̄ = (1/r)[[1, 1], [L, −L]]."""
        return input_matrix(self.wheel_radius, self.half_axle)

    def input_for(self, q: Array, force: Array) -> Array:
        """τ = B̄⁻¹ τ̄ in closed form (``wheel_torques``)."""
        return wheel_torques(force, self.wheel_radius, self.half_axle)

    @property
    def force_names(self) -> tuple[str, ...]:  # type: ignore[override]
        """τ̄ = (force along the heading, moment about the vertical)."""
        return ("force", "moment")

    def coordinates(self, x: Array) -> tuple[Array, Array]:
        return x[:3], x[3:5]

    def measured(self, y: dict[str, Array]) -> tuple[Array, Array]:
        return y["q"], y["nu"]

    # --- Unicycle: ν is the body twist ---------------------------------------------------------------
    def body_twist(self, nu: Array) -> Array:
        return nu

    def velocity_from_twist(self, twist: Array) -> Array:
        return twist

    def tracking_errors(self, x: Array, ref: dict[str, Array]) -> dict[str, Array]:
        e = ref["pose"] - x[:3]
        return {"x": e[0], "y": e[1], "theta": wrap_angle(e[2])}
