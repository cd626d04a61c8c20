"""Point-mass double pendulum (Pérez et al. 2013, section 4; its Refs. 20–21) with joint torques, friction, disturbance.

The paper's equations (link i's equation divided by l_i), with the inputs added:

    (m1+m2) l1 θ̈1 + m2 l2 θ̈2 cos(θ1−θ2) + m2 l2 θ̇2² sin(θ1−θ2) + (m1+m2) g sin θ1 = (τ1 − b1 θ̇1 + d1)/l1
    m2 l1 θ̈1 cos(θ1−θ2) + m2 l2 θ̈2 − m2 l1 θ̇1² sin(θ1−θ2) + m2 g sin θ2 = (τ2 − b2 θ̇2 + d2)/l2

i.e. the Lagrangian form M(q) q̈ + c(q, q̇) + G(q) = τ − B q̇ + d(t) with the symmetric mass matrix
M = [[(m1+m2) l1², m2 l1 l2 cos(θ1−θ2)], [m2 l1 l2 cos(θ1−θ2), m2 l2²]] (multiply row i by l_i).
τ are joint torques (N m); with l1 = l2 = 1 m (the default) they are the paper's u1, u2 exactly.
The disturbance d(t) = a ⊙ sin(ω t + φ) is bounded and unknown to every controller.

State (q1, q2, dq1, dq2) = (θ1, θ2, θ̇1, θ̇2), angles from the downward vertical.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack._ops.sincos import cos_sin
from neurotrack._ops.smallmat import solve2
from neurotrack.description import param, system
from neurotrack.plants.base import Plant
from neurotrack.plants.capabilities import Mechanical
from neurotrack.plants.drawing import DOWN, Linkage
from neurotrack.plants.message_layout import BOTH, MessageLayout
from neurotrack.plants.step_disturbance import step, step_param, step_time_param
from neurotrack.plants.torque_limits import TorqueLimited, torque_limit_param
from neurotrack.registry import register

Array = jax.Array


@register("plant", "double-pendulum")
@system
class DoublePendulum(TorqueLimited, Mechanical, Plant):
    """The chaotic double pendulum of Pérez et al. 2013 with torques on both joints."""

    m1: float = param(1.0, check="positive", doc="kg (not given in the paper)")
    m2: float = param(1.0, check="positive", doc="kg (not given in the paper)")
    l1: float = param(1.0, check="positive", doc="m (not given in the paper)")
    l2: float = param(1.0, check="positive", doc="m (not given in the paper)")
    g: float = param(9.81, check="nonneg", doc="m/s^2")
    friction: Array = param((0.1, 0.1), shape=(2,), check="nonneg", doc="b1, b2: viscous, N m s/rad")
    disturbance_amp: Array = param((0.0, 0.0), shape=(2,), doc="a of d(t) = a sin(ω t + φ), N m")
    disturbance_freq: Array = param((0.7, 1.3), shape=(2,), check="nonneg", doc="ω, rad/s")
    disturbance_phase: Array = param((0.0, 1.0), shape=(2,), doc="φ, rad")
    disturbance_step: Array = step_param(2, "N m")
    disturbance_step_time: float = step_time_param()
    q0: Array = param((0.0, 0.0), shape=(2,), doc="initial angles, rad")
    dq0: Array = param((0.0, 0.0), shape=(2,), doc="initial rates, rad/s")
    torque_limit: Array = torque_limit_param(2, "N m")

    state_names = ("q1", "q2", "dq1", "dq2")
    input_names = ("tau1", "tau2")
    units = {"q1": "rad", "q2": "rad", "dq1": "rad/s", "dq2": "rad/s", "tau1": "N m", "tau2": "N m"}
    tracked_names = ("q1", "q2", "dq1", "dq2")
    reference_keys = ("q", "dq")
    coordinate_names = ("q1", "q2")
    velocity_names = ("dq1", "dq2")
    base_parameter_names = ("inertia_1", "inertia_12", "inertia_2", "gravity_1", "gravity_2",
                            "viscous_1", "viscous_2")
    base_parameter_units = {"inertia_1": "kg m^2", "inertia_12": "kg m^2", "inertia_2": "kg m^2", "gravity_1": "N m",
                            "gravity_2": "N m", "viscous_1": "N m s", "viscous_2": "N m s"}
    uncertain_keys = {
        "mass": ("m1", "m2"), "gravity": ("g",), "viscous": ("friction",), "disturbance": ("disturbance_amp",),
        "step": ("disturbance_step",), "limit": ("torque_limit",),
        "initial": ("q0",)}  # point masses; no Coulomb friction in the model
    theta_keys = ("m1", "m2", "l1", "l2", "g", "friction")  # the fields θ is made of
    identifier_defaults = {"network": {"lam": 20.0}, "gains": {"eta": 50.0},  # dnn-identifier
                           "excitation": {"amplitude": [2.0, 1.0], "f_min": 0.05, "f_max": 2.0}}
    # JointState: the state x = (θ1, θ2, θ̇1, θ̇2) as positions and velocities of joint1, joint2
    message_layout = MessageLayout(joint_key="x", joint_names=("joint1", "joint2"), joint_fields=BOTH)

    def drawing(self) -> Linkage:
        """The links l1, l2 with the point masses; θ1 and θ2 both from the downward vertical."""
        return Linkage((float(self.l1), float(self.l2)), (float(self.m1), float(self.m2)), zero_angle=DOWN,
                       relative=False)

    def initial_state(self) -> Array:
        return jnp.concatenate([jnp.asarray(self.q0, float), jnp.asarray(self.dq0, float)])

    def mass_matrix(self, q: Array) -> Array:
        """M(q), symmetric positive definite."""
        c = cos_sin(q[0] - q[1])[0]
        m12 = self.m2 * self.l1 * self.l2 * c
        return jnp.array([[(self.m1 + self.m2) * self.l1**2, m12], [m12, self.m2 * self.l2**2]])

    def bias_forces(self, q: Array, dq: Array) -> Array:
        """c(q, q̇) + G(q): the centripetal and gravity terms of the equations above (times l_i)."""
        s = cos_sin(q[0] - q[1])[1]
        s12 = cos_sin(q)[1]
        l12 = self.m2 * self.l1 * self.l2
        centripetal = jnp.stack([l12 * dq[1] ** 2 * s, -l12 * dq[0] ** 2 * s])
        gravity = self.g * jnp.stack([(self.m1 + self.m2) * self.l1 * s12[0], self.m2 * self.l2 * s12[1]])
        return centripetal + gravity

    def disturbance(self, t: Array) -> Array:
        return (jnp.asarray(self.disturbance_amp) * cos_sin(
            jnp.asarray(self.disturbance_freq) * t + jnp.asarray(self.disturbance_phase))[1]
                + step(self.disturbance_step, self.disturbance_step_time, t))

    def dynamics(self, x: Array, u: Array, t: Array) -> Array:
        q, dq = x[:2], x[2:]
        force = u - jnp.asarray(self.friction) * dq + self.disturbance(t) - self.bias_forces(q, dq)
        ddq = solve2(self.mass_matrix(q), force)
        return jnp.concatenate([dq, ddq])

    # --- Mechanical: M(q)q̈ + c(q, q̇) + G(q) + b ⊙ q̇ = τ, linear in θ ------------------------------------
    def base_parameters(self) -> Array:
        """θ = ((m1+m2) l1², m2 l1 l2, m2 l2², (m1+m2) g l1, m2 g l2, b1, b2): M = [[θ1, θ2 cos], [θ2 cos, θ3]],
        c = θ2 sin(θ1−θ2) (θ̇2², −θ̇1²), G = (θ4 sin θ1, θ5 sin θ2), F = (θ6, θ7) ⊙ q̇."""
        m12 = self.m1 + self.m2
        rigid = jnp.stack([m12 * self.l1**2, self.m2 * self.l1 * self.l2, self.m2 * self.l2**2,
                           m12 * self.g * self.l1, self.m2 * self.g * self.l2])
        return jnp.concatenate([rigid, jnp.asarray(self.friction, float)])

    def rigid_body_force(self, q: Array, nu: Array, nudot: Array, theta: Array) -> Array:
        """M(q)q̈ + c(q, q̇) + G(q) of the equations above (times l_i), in θ."""
        c, s = cos_sin(q[0] - q[1])
        s12 = cos_sin(q)[1]
        m12 = theta[1] * c
        inertial = jnp.stack([theta[0] * nudot[0] + m12 * nudot[1], m12 * nudot[0] + theta[2] * nudot[1]])
        centripetal = theta[1] * s * jnp.stack([nu[1] ** 2, -nu[0] ** 2])
        gravity = jnp.stack([theta[3] * s12[0], theta[4] * s12[1]])
        return inertial + centripetal + gravity

    def friction_force(self, nu: Array, theta: Array) -> Array:
        """F(q̇) = b ⊙ q̇ (the −b q̇ on the right of the equations above)."""
        return theta[5:7] * nu

    def input_matrix(self, q: Array) -> Array:
        """B = I: the inputs are the joint torques."""
        return jnp.eye(2)

    def input_for(self, q: Array, force: Array) -> Array:
        """u = B⁻¹ force = force."""
        return force

    def coordinates(self, x: Array) -> tuple[Array, Array]:
        return x[:2], x[2:]

    def measured(self, y: dict[str, Array]) -> tuple[Array, Array]:
        return y["x"][:2], y["x"][2:]

    def energy(self, x: Array) -> Array:
        """½ q̇ᵀ M(q) q̇ − (m1+m2) g l1 cos θ1 − m2 g l2 cos θ2: conserved when τ = b = d = 0."""
        q, dq = x[:2], x[2:]
        kinetic = 0.5 * dq @ (self.mass_matrix(q) @ dq)
        c12 = cos_sin(q)[0]
        potential = -self.g * ((self.m1 + self.m2) * self.l1 * c12[0] + self.m2 * self.l2 * c12[1])
        return kinetic + potential

    def tracking_errors(self, x: Array, ref: dict[str, Array]) -> dict[str, Array]:
        e = jnp.concatenate([ref["q"], ref["dq"]]) - x
        return dict(zip(self.tracked_names, e, strict=True))
