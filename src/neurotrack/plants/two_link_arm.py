"""Two-link planar arm with point masses at the link tips: the plant of Lewis-style neural control.

Lewis, Jagannathan & Yeşildirek, *Neural Network Control of Robot Manipulators and Nonlinear Systems*
(Taylor & Francis 1999, the two-link arm of its simulation examples), and Lewis, Dawson & Abdallah,
*Robot Manipulator Control* (2004, the two-link planar RR arm of ch. 3.2). q1 is link 1's angle from the
horizontal, q2 link 2's relative to link 1, gravity along −y; masses m1, m2 at the tips, lengths a1, a2:

    M(q) q̈ + V(q, q̇) + G(q) + F(q̇) + τ_d(t) = τ                                           (1)
    M(q) = [[(m1+m2)a1² + m2a2² + 2m2a1a2 cos q2,  m2a2² + m2a1a2 cos q2],
            [m2a2² + m2a1a2 cos q2,                m2a2²]]                                   (2)
    V(q, q̇) = [−m2a1a2(2q̇1q̇2 + q̇2²) sin q2,  m2a1a2 q̇1² sin q2]                          (3)
    G(q) = [(m1+m2) g a1 cos q1 + m2 g a2 cos(q1+q2),  m2 g a2 cos(q1+q2)]                   (4)

from the Lagrangian with P = (m1+m2) g a1 sin q1 + m2 g a2 sin(q1+q2) (the book's P2 = m2 g y2 with
y2 = a1 sin q1 + a2 sin(q1+q2)). F(q̇) = b ⊙ q̇ + c ⊙ tanh(q̇/ε) is viscous plus smoothed Coulomb friction,
τ_d(t) = amp ⊙ (sin ωt, cos ωt) a bounded disturbance no controller knows (zero by default).
A point-mass ``payload`` at the tip of link 2 adds to m2 in every term: the effective tip mass is
m2' = m2 + payload.

τ is linear in the base parameters (Slotine & Li 1987)

    θ = ((m1+m2')a1², m2'a2², m2'a1a2, (m1+m2') g a1, m2' g a2, b1, b2, c1, c2)              (5)

so M11 = θ1 + θ2 + 2θ3 cos q2, M12 = θ2 + θ3 cos q2, M22 = θ2, V = θ3 sin q2 (−2q̇1q̇2 − q̇2², q̇1²),
G = (θ4 cos q1 + θ5 cos(q1+q2), θ5 cos(q1+q2)); ε is a known fixed smoothing, not in θ.

What was checked (public sources found by search): Selmic & Lewis's simulation code for the neural
deadzone compensator on this arm (Lewis's group, 1997) writes m1 = 0.8, m2 = 2.3, a1 = a2 = 1, g = 9.8 and
exactly eqs. (2)–(4), with q̈ by Cramer's rule; Lewis, Dawson & Abdallah (2004) p. 116 gives the
potential energy P2 = m2 g [a1 sin θ1 + a2 sin(θ1+θ2)], i.e. angles from the horizontal and gravity −y.
The pages of the 1999 book itself were not available; the defaults below are those values. Friction,
disturbance and payload enter as eq. (1) says; their default coefficients are chosen here, not checked
against the book.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack._ops.sincos import cos_sin
from neurotrack._ops.smallmat import solve2
from neurotrack.description import param, system
from neurotrack.plants.base import Plant
from neurotrack.plants.capabilities import Mechanical
from neurotrack.plants.drawing import HORIZONTAL, Linkage
from neurotrack.plants.friction import viscous_coulomb
from neurotrack.plants.message_layout import BOTH, MessageLayout
from neurotrack.plants.step_disturbance import step, step_param, step_time_param
from neurotrack.plants.torque_limits import TorqueLimited, torque_limit_param
from neurotrack.registry import register

Array = jax.Array


def _mass_matrix(theta: Array, q: Array) -> Array:
    """M(q) of eq. (2) in θ of eq. (5)."""
    c2 = cos_sin(q[1])[0]
    m12 = theta[1] + theta[2] * c2
    return jnp.stack([jnp.stack([theta[0] + theta[1] + 2.0 * theta[2] * c2, m12]),
                      jnp.stack([m12, theta[1]])])


@register("plant", "two-link-arm")
@system
class TwoLinkArm(TorqueLimited, Mechanical, Plant):
    """Lewis's two-link planar arm (point masses at the tips) with joint torques, friction, disturbance."""

    m1: float = param(0.8, check="positive", doc="mass at the tip of link 1, kg (Lewis et al.)")
    m2: float = param(2.3, check="positive", doc="mass at the tip of link 2, kg (Lewis et al.)")
    a1: float = param(1.0, check="positive", doc="length of link 1, m")
    a2: float = param(1.0, check="positive", doc="length of link 2, m")
    g: float = param(9.8, check="nonneg", doc="gravity along −y, m/s^2")
    payload: float = param(0.0, check="nonneg",
                           doc="point mass at the tip of link 2, kg: the effective tip mass is m2 + payload")
    friction_viscous: Array = param((0.1, 0.1), shape=(2,), check="nonneg", doc="b1, b2: viscous, N m s/rad")
    friction_coulomb: Array = param((0.1, 0.1), shape=(2,), check="nonneg", doc="c1, c2: Coulomb, N m")
    coulomb_eps: float = param(0.01, check="positive", doc="ε of c tanh(q̇/ε), rad/s")
    disturbance_amp: Array = param((0.0, 0.0), shape=(2,), doc="amp of τ_d = amp ⊙ (sin ωt, cos ωt), N m")
    disturbance_freq: float = param(1.0, check="nonneg", doc="ω of τ_d, rad/s")
    disturbance_step: Array = step_param(2, "N m")
    disturbance_step_time: float = step_time_param()
    torque_limit: Array = torque_limit_param(2, "N m")
    q0: Array = param((0.5, 0.0), shape=(2,), doc="initial angles (q1 from the horizontal, q2 relative), rad")
    dq0: Array = param((0.0, 0.0), shape=(2,), doc="initial rates, rad/s")

    state_names = ("q1", "q2", "dq1", "dq2")
    input_names = ("tau1", "tau2")
    units = {"q1": "rad", "q2": "rad", "dq1": "rad/s", "dq2": "rad/s", "tau1": "N m", "tau2": "N m"}

    uncertain_keys = {
        "mass": ("m1", "m2"), "gravity": ("g",), "viscous": ("friction_viscous",),
        "coulomb": ("friction_coulomb",), "disturbance": ("disturbance_amp",),
        "step": ("disturbance_step",), "limit": ("torque_limit",),
        "initial": ("q0",)}  # point masses: the inertia moves with the masses

    tracked_names = ("q1", "q2", "dq1", "dq2")
    reference_keys = ("q", "dq")
    coordinate_names = ("q1", "q2")
    velocity_names = ("dq1", "dq2")
    base_parameter_names = ("inertia_1", "inertia_2", "inertia_12", "gravity_1", "gravity_2",
                            "viscous_1", "viscous_2", "coulomb_1", "coulomb_2")
    base_parameter_units = {"inertia_1": "kg m^2", "inertia_2": "kg m^2", "inertia_12": "kg m^2", "gravity_1": "N m",
                            "gravity_2": "N m", "viscous_1": "N m s", "viscous_2": "N m s", "coulomb_1": "N m",
                            "coulomb_2": "N m"}
    theta_keys = ("m1", "m2", "a1", "a2", "g", "payload", "friction_viscous", "friction_coulomb",
                  "coulomb_eps")  # the fields θ is made of
    # dnn-identifier (rnn form on (q, q̇), Pérez et al. 2013): λ = 60, η = 20 instead of the generic 20 / 50;
    # torques 1 N m on each joint, 0.05–2 Hz (larger ones add to what the network's unit input gain Ω = [0; I]
    # cannot represent, M⁻¹(q) ≠ I, and drive the elbow chaotic). Measured (60 s from q0 = (0.5, 0), excitation
    # seeds 0/1/2): ‖e_id‖ RMS first quarter 3.4/3.1/4.6 → last quarter 0.33/0.35/0.63 (W frozen at 0: 6.2 →
    # 2.0); held-out error over the untrained network's q1 0.26/0.44/0.27, dq1 0.55/0.55/0.51, dq2 0.73/0.83/0.76
    # (generic settings: q1 0.31/0.79/0.82, dq1 0.64/0.65/0.99, dq2 0.75/1.14/0.83). The arm falls and swings
    # q1 from 0.5 to −3.7 rad and back: four tanh features fit it only so far, and q2's held-out error follows
    # the elbow's chaos (tests/controllers/test_dnn_identifier.py: e_id falls tenfold, a flipped or frozen W not).
    identifier_defaults = {"network": {"lam": 60.0}, "gains": {"eta": 20.0},
                           "excitation": {"amplitude": [1.0, 1.0], "f_min": 0.05, "f_max": 2.0}}
    # JointState: joint1, joint2 with positions q and velocities q̇ (the measurement's "q" and "nu")
    message_layout = MessageLayout(joint_key="q", joint_velocity_key="nu", joint_names=("joint1", "joint2"),
                                   joint_fields=BOTH)

    def drawing(self) -> Linkage:
        """Links a1, a2 with the tip masses m1, m2' = m2 + payload; q1 from the horizontal, q2 from link 1."""
        return Linkage((float(self.a1), float(self.a2)), (float(self.m1), float(self.tip_mass())),
                       zero_angle=HORIZONTAL, relative=True)

    # --- eqs. (1)–(5) ----------------------------------------------------------------------------------
    def tip_mass(self) -> Array:
        """m2' = m2 + payload."""
        return self.m2 + self.payload

    def base_parameters(self) -> Array:
        """θ of eq. (5) from the plant's own fields."""
        m2, m12 = self.tip_mass(), self.m1 + self.tip_mass()
        rigid = jnp.stack([m12 * self.a1**2, m2 * self.a2**2, m2 * self.a1 * self.a2,
                           m12 * self.g * self.a1, m2 * self.g * self.a2])
        friction = jnp.concatenate([jnp.asarray(self.friction_viscous, float),
                                    jnp.asarray(self.friction_coulomb, float)])
        return jnp.concatenate([rigid, friction])

    def inertia_matrix(self, q: Array, theta: Array | None = None) -> Array:
        """M(q) of eq. (2), closed form in θ."""
        return _mass_matrix(self.parameters_or_own(theta), q)

    def rigid_body_force(self, q: Array, nu: Array, nudot: Array, theta: Array) -> Array:
        """M(q)q̈ + V(q, q̇) + G(q) of eqs. (2)–(4), in θ."""
        M = _mass_matrix(theta, q)
        c1, c12 = cos_sin(jnp.stack([q[0], q[0] + q[1]]))[0]
        s2 = cos_sin(q[1])[1]
        inertial = jnp.stack([M[0, 0] * nudot[0] + M[0, 1] * nudot[1], M[1, 0] * nudot[0] + M[1, 1] * nudot[1]])
        coriolis = theta[2] * s2 * jnp.stack([-(2.0 * nu[0] * nu[1] + nu[1] ** 2), nu[0] ** 2])
        gravity = jnp.stack([theta[3] * c1 + theta[4] * c12, theta[4] * c12])
        return inertial + coriolis + gravity

    def friction_force(self, nu: Array, theta: Array) -> Array:
        """F(q̇) = b ⊙ q̇ + c ⊙ tanh(q̇/ε) with b = (θ6, θ7), c = (θ8, θ9) of eq. (5)."""
        return viscous_coulomb(nu, theta[5:7], theta[7:9], self.coulomb_eps)

    def input_matrix(self, q: Array) -> Array:
        """B = I: the inputs are the joint torques."""
        return jnp.eye(2)

    def input_for(self, q: Array, force: Array) -> Array:
        """u = B⁻¹ force = force."""
        return force

    def disturbance(self, t: Array) -> Array:
        """τ_d(t) = amp ⊙ (sin ωt, cos ωt) + a ⊙ H(t − t_s) (``plants.step_disturbance``)."""
        c, s = cos_sin(self.disturbance_freq * t)
        return (jnp.asarray(self.disturbance_amp) * jnp.stack([s, c])
                + step(self.disturbance_step, self.disturbance_step_time, t))

    # --- plant interface -----------------------------------------------------------------------------
    def initial_state(self) -> Array:
        return jnp.concatenate([jnp.asarray(self.q0, float), jnp.asarray(self.dq0, float)])

    def coordinates(self, x: Array) -> tuple[Array, Array]:
        return x[:2], x[2:]

    def measure(self, x: Array) -> dict[str, Array]:
        return {"q": x[:2], "nu": x[2:]}

    def measured(self, y: dict[str, Array]) -> tuple[Array, Array]:
        return y["q"], y["nu"]

    def dynamics(self, x: Array, u: Array, t: Array) -> Array:
        """(q̇, q̈) with q̈ = M⁻¹(τ − V − G − F − τ_d) from eq. (1)."""
        q, dq = x[:2], x[2:]
        theta = self.base_parameters()
        force = u - self.disturbance(t) - self.inverse_dynamics(q, dq, jnp.zeros(2), theta)
        return jnp.concatenate([dq, solve2(_mass_matrix(theta, q), force)])

    def tracking_errors(self, x: Array, ref: dict[str, Array]) -> dict[str, Array]:
        e = jnp.concatenate([ref["q"], ref["dq"]]) - x
        return dict(zip(self.tracked_names, e, strict=True))

    def energy(self, x: Array) -> Array:
        """½ q̇ᵀM(q)q̇ + (m1+m2')g a1 sin q1 + m2' g a2 sin(q1+q2): conserved when τ = F = τ_d = 0."""
        q, dq = x[:2], x[2:]
        theta = self.base_parameters()
        M = _mass_matrix(theta, q)
        kinetic = 0.5 * (M[0, 0] * dq[0] ** 2 + 2.0 * M[0, 1] * dq[0] * dq[1] + M[1, 1] * dq[1] ** 2)
        s1, s12 = cos_sin(jnp.stack([q[0], q[0] + q[1]]))[1]
        return kinetic + theta[3] * s1 + theta[4] * s12
