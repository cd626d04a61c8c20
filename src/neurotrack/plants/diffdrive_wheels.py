"""Differential-drive robot in wheel space (Hoang et al. 2013, after Fukao et al. 2000), CoM off the axle.

    M ẇ + C(θ̇) w = τ + d(t),                  w = (ω_R, ω_L) wheel rates          # eq. (1)
    m = m_c + 2 m_w,   I = m_c d² + 2 m_w b² + I_c + 2 I_m
    M = [[p1, p2], [p2, p1]],   C = [[0, p3 θ̇], [−p3 θ̇, 0]],   θ̇ = r(ω_R − ω_L)/(2b)
    M ẇ + C w = Y(ẇ, w) p,     Y = [[ẇ_R, ẇ_L, θ̇ ω_L], [ẇ_L, ẇ_R, −θ̇ ω_R]]          # eq. (2)–(3)
    p = [r²(m b² + I)/(4b²) + I_w,  r²(m b² − I)/(4b²),  r² m_c d/(2b)]             # eq. (4)

State (x, y, θ, ω_R, ω_L): the pose follows v = r(ω_R + ω_L)/2, ω = r(ω_R − ω_L)/(2b). Inputs
τ = (τ_R, τ_L). ``b`` is half the axle (the paper's R), ``d`` the CoM's distance ahead of the axle.
The disturbance d(t) = (a_R sin ft, a_L cos ft) N·m acts on the wheels; no controller may read it.
C is skew-symmetric, so eᵀ C e = 0 for every e: the property the computed-torque proof uses.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack._ops.angles import wrap_angle
from neurotrack._ops.sincos import cos_sin
from neurotrack._ops.smallmat import mm
from neurotrack.description import param, system
from neurotrack.plants.base import Plant
from neurotrack.plants.capabilities import Mechanical, Unicycle
from neurotrack.plants.drawing import MobileBody
from neurotrack.plants.message_layout import MessageLayout
from neurotrack.plants.step_disturbance import step, step_param, step_time_param
from neurotrack.plants.torque_limits import TorqueLimited, torque_limit_param
from neurotrack.registry import register
from neurotrack.tasks.lyapunov_sinc import wheel_speeds
from neurotrack.tasks.unicycle import pose_rate

Array = jax.Array


def parameter_vector(r: Array, b: Array, d: Array, m_c: Array, m_w: Array, I_c: Array, I_w: Array,
                     I_m: Array) -> Array:
    """p of eq. (4) from the robot's geometry and inertias (m = m_c + 2m_w, I = m_c d² + 2m_w b² + I_c + 2I_m)."""
    m = m_c + 2.0 * m_w
    inertia = m_c * d**2 + 2.0 * m_w * b**2 + I_c + 2.0 * I_m
    k = r**2 / (4.0 * b**2)
    return jnp.stack([k * (m * b**2 + inertia) + I_w, k * (m * b**2 - inertia), r**2 * m_c * d / (2.0 * b)])


def yaw_rate(w: Array, r: Array, b: Array) -> Array:
    """θ̇ = r(ω_R − ω_L)/(2b)."""
    return r * (w[0] - w[1]) / (2.0 * b)


def body_velocity(w: Array, r: Array, b: Array) -> Array:
    """(v, ω) of the platform from the wheel rates: v = r(ω_R + ω_L)/2, ω = θ̇."""
    return jnp.stack([0.5 * r * (w[0] + w[1]), yaw_rate(w, r, b)])


def mass_matrix(p: Array) -> Array:
    """M = [[p1, p2], [p2, p1]] (symmetric, positive definite for physical p)."""
    return jnp.array([[p[0], p[1]], [p[1], p[0]]])


def coriolis_matrix(p: Array, theta_dot: Array) -> Array:
    """C(θ̇) = [[0, p3 θ̇], [−p3 θ̇, 0]]: skew-symmetric."""
    c = p[2] * theta_dot
    return jnp.array([[0.0, c], [-c, 0.0]])


def regressor(wdot: Array, w: Array, theta_dot: Array) -> Array:
    """Y(ẇ, w) of eq. (3) such that Y p = M ẇ + C(θ̇) w; θ̇ is the robot's yaw rate."""
    return jnp.array([[wdot[0], wdot[1], theta_dot * w[1]], [wdot[1], wdot[0], -theta_dot * w[0]]])


@register("plant", "diffdrive-wheels")
@system
class DiffDriveWheels(TorqueLimited, Mechanical, Unicycle, Plant):
    """Fukao's wheel-space dynamics with the CoM a distance d ahead of the axle, plus d(t) on the wheels."""

    wheel_radius: float = param(0.15, check="positive", doc="r, m")
    half_axle: float = param(0.75, check="positive", doc="b, half the axle length (the paper's R), m")
    com_offset: float = param(0.2, doc="d, CoM ahead of the axle midpoint, m (Fukao: 0.3)")
    mass_platform: float = param(30.0, check="positive", doc="m_c, kg")
    mass_wheel: float = param(1.0, check="nonneg", doc="m_w, one wheel with its actuator, kg")
    inertia_platform: float = param(15.625, check="nonneg", doc="I_c about the vertical axis, kg m^2")
    inertia_wheel: float = param(0.005, check="nonneg", doc="I_w of a wheel about its axle, kg m^2")
    inertia_motor: float = param(0.0025, check="nonneg", doc="I_m of a wheel about a diameter, kg m^2")
    disturbance_amp: Array = param((1.0, 1.0), shape=(2,), doc="d(t) amplitude on (right, left), N m")
    disturbance_freq: float = param(0.25, check="nonneg", doc="d(t) = (a_R sin ft, a_L cos ft), rad/s")
    disturbance_step: Array = step_param(2, "on (right, left): N m")
    disturbance_step_time: float = step_time_param()
    pose0: Array = param((0.0, 0.5, 0.0), shape=(3,), doc="initial pose (x, y, θ)")
    w0: Array = param((0.0, 0.0), shape=(2,), doc="initial wheel rates (ω_R, ω_L), rad/s")
    torque_limit: Array = torque_limit_param(2, "N m")

    state_names = ("x", "y", "theta", "w_right", "w_left")
    input_names = ("tau_r", "tau_l")
    units = {"x": "m", "y": "m", "theta": "rad", "w_right": "rad/s", "w_left": "rad/s", "v": "m/s",
             "omega": "rad/s", "tau_r": "N m", "tau_l": "N m"}
    tracked_names = ("x", "y", "theta")
    reference_keys = ("pose",)
    coordinate_names = ("x", "y", "theta")
    velocity_names = ("w_right", "w_left")
    base_parameter_names = ("p1", "p2", "p3")
    base_parameter_units = {"p1": "kg m^2", "p2": "kg m^2", "p3": "kg m^2"}  # M and C of eq. (4) on wheel rates
    full_input_rank = True  # B = I on the wheel rates
    uncertain_keys = {
        "mass": ("mass_platform", "mass_wheel"), "inertia": ("inertia_platform", "inertia_wheel", "inertia_motor"),
        "disturbance": ("disturbance_amp",), "step": ("disturbance_step",), "limit": ("torque_limit",),
        "initial": ("pose0",)}  # no friction in Fukao's model
    theta_keys = ("wheel_radius", "half_axle", "com_offset", "mass_platform", "mass_wheel", "inertia_platform",
                  "inertia_wheel", "inertia_motor")  # what p of eq. (4) and θ̇ read
    twist_keys = ("wheel_radius", "half_axle")  # what (v, ω) ↔ (ω_R, ω_L) reads
    # Odometry: pose q, twist (v, ω) of the wheels (for viewers); JointState: the wheel speeds w (velocity)
    message_layout = MessageLayout(pose_key="q", wheel_twist=True, joint_key="w",
                                   joint_names=("wheel_right", "wheel_left"))

    def drawing(self) -> MobileBody:
        """Two wheels on the axle, the centre of mass d ahead of it."""
        return MobileBody(float(self.half_axle), float(self.wheel_radius), float(self.com_offset))

    def parameters(self) -> Array:
        """The true p of eq. (4): a diagnostic, and the truth p̂(0) is a fraction of."""
        return parameter_vector(self.wheel_radius, self.half_axle, self.com_offset, self.mass_platform,
                                self.mass_wheel, self.inertia_platform, self.inertia_wheel, self.inertia_motor)

    def mass_matrix(self) -> Array:
        return mass_matrix(self.parameters())

    def initial_state(self) -> Array:
        return jnp.concatenate([jnp.asarray(self.pose0, float), jnp.asarray(self.w0, float)])

    def disturbance(self, t: Array) -> Array:
        c, s = cos_sin(self.disturbance_freq * t)
        return (jnp.asarray(self.disturbance_amp) * jnp.stack([s, c])
                + step(self.disturbance_step, self.disturbance_step_time, t))

    def wheel_acceleration(self, w: Array, tau: Array, t: Array) -> Array:
        """ẇ = M⁻¹(τ + d(t) − C(θ̇) w), with the 2×2 inverse in closed form."""
        p = self.parameters()
        rhs = tau + self.disturbance(t) - coriolis_matrix(p, yaw_rate(w, self.wheel_radius, self.half_axle)) @ w
        a, c = p[0], p[1]
        return jnp.stack([a * rhs[0] - c * rhs[1], a * rhs[1] - c * rhs[0]]) / (a * a - c * c)

    def dynamics(self, x: Array, u: Array, t: Array) -> Array:
        w = x[3:5]
        qdot = pose_rate(x[2], body_velocity(w, self.wheel_radius, self.half_axle))
        return jnp.concatenate([qdot, self.wheel_acceleration(w, u, t)])

    def measure(self, x: Array) -> dict[str, Array]:
        return {"q": x[:3], "w": x[3:5]}

    def tracking_errors(self, x: Array, ref: dict[str, Array]) -> dict[str, Array]:
        e = ref["pose"] - x[:3]
        return {"x": e[0], "y": e[1], "theta": wrap_angle(e[2])}

    # --- Mechanical (eq. 1–4): M ẇ + C(θ̇) w = Y(ẇ, w) p = τ, θ = p; no friction in the model -------------
    def base_parameters(self) -> Array:
        """θ = p of eq. (4)."""
        return self.parameters()

    def rigid_body_force(self, q: Array, nu: Array, nudot: Array, theta: Array) -> Array:
        """Y(ẇ, w) θ of eq. (3): M ẇ + C(θ̇) w."""
        return mm(regressor(nudot, nu, yaw_rate(nu, self.wheel_radius, self.half_axle)), theta)

    def input_matrix(self, q: Array) -> Array:
        """B = I: the inputs are the wheel torques."""
        return jnp.eye(2)

    def input_for(self, q: Array, force: Array) -> Array:
        """u = B⁻¹ force = force."""
        return force

    def coordinates(self, x: Array) -> tuple[Array, Array]:
        return x[:3], x[3:5]

    def measured(self, y: dict[str, Array]) -> tuple[Array, Array]:
        return y["q"], y["w"]

    # --- Unicycle: (v, ω) from the wheel rates ---------------------------------------------------------
    def body_twist(self, nu: Array) -> Array:
        """(v, ω) = (r(ω_R + ω_L)/2, r(ω_R − ω_L)/(2b))."""
        return body_velocity(nu, self.wheel_radius, self.half_axle)

    def velocity_from_twist(self, twist: Array) -> Array:
        """(ω_R, ω_L) = ((v + bω)/r, (v − bω)/r): the inverse of ``body_twist`` (eq. 5)."""
        return wheel_speeds(twist, self.wheel_radius, self.half_axle)

    def reference_regressor(self, q: Array, nu: Array, nu_r: Array, nu_r_dot: Array) -> Array:
        """Y_c of eq. (17): Y_c p = M ẇ_c + C(θ̇) w_c with the robot's own yaw rate θ̇ (C(θ̇) is skew: the
        computed-torque proof needs no Christoffel form)."""
        return regressor(nu_r_dot, nu_r, yaw_rate(nu, self.wheel_radius, self.half_axle))

    def record(self, x: Array) -> dict[str, Array]:
        v, omega = body_velocity(x[3:5], self.wheel_radius, self.half_axle)
        return {**super().record(x), "v": v, "omega": omega}
