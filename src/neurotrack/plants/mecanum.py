"""Four-Mecanum-wheel robot driven by DC motors in voltage mode (López & Llama, eq. 1–3; Nexus 4-WOMR).

    M ξ̈ + C(θ̇) ξ̇ + D ξ̇ + δ = τ,      τ = (K_a r_e / R_a) R(θ) Eᵀ u                    # eq. (3)
    M = M_R + (J2 + J_m r_e²) EᵀE,     M_R = diag(m1 + 4m2, m1 + 4m2, 4m2(l1² + l2²) + J1 + 4J3)
    C(θ̇) = (4/r²)(J2 + J_m r_e²) θ̇ B,  B = [[0, 1, 0], [−1, 0, 0], [0, 0, 0]]   (skew: does no work)
    D = r_e² (K_a K_b / R_a + k_v) EᵀE                 (back-EMF and motor viscous friction)

State ξ = (x, y, θ) and ξ̇ in the world frame; inputs u1..u4 are armature voltages, limited at the supply
(±12 V). θ is **not wrapped**: the experiment's reference spins continuously (θ_d = −ωt), and the error
θ_d − θ must stay continuous through many turns.

δ (unknown to every controller) collects what eq. (3) leaves out:
    δ = R(θ) Eᵀ F_w(φ̇) + R(θ) B_b Rᵀ(θ) ξ̇ + δ_ext(t)
F_w is per-wheel viscous + Coulomb friction at the wheel shaft, different on each wheel (the paper's
"different friction coefficients of each wheel"), B_b an optional floor/roller scrub on the body-frame
velocities (0 by default) and δ_ext a bounded sinusoid (0 by default).

``drive`` says how a voltage command reaches the armature. ``linear`` (default) is the paper's eq. (2):
the armature sees u, so i = (u − K_b r_e φ̇)/R_a and eq. (3) holds as written. ``fast-decay`` is a
hypothesis for the robot's log: a PWM H-bridge whose off-time leaves the motor to freewheel through
the diodes into the supply (duty |u|/supply at ``pwm_frequency``, armature inductance ``L_a``). At light
load the current then stops within each period (discontinuous conduction), and a motor that the body
drives faster than its duty "wants" neither brakes nor drives: the back-EMF damping D largely vanishes.
The current is the exact period average of the piecewise-exponential armature current in periodic
steady state; τ = K_a r_e R Eᵀ i(u, φ̇) − R Eᵀ(r_e² k_v φ̇) replaces (K_a r_e/R_a) R Eᵀ u − D ξ̇.

``identified`` puts the per-wheel motors identified from the robot's log (``scripts/identify_motors.py``,
``workflows.motor_fit``) in place of eq. (2): wheel i is a first-order speed servo of gain K_i (rad/s per V above
a dead zone u0_i), time constant T_i and Coulomb friction C_i (rad/s), realised as a shaft torque on the rigid
body so that the wheels stay coupled through it,

    τ_w,i = d_i (K_i dz(u_i) − φ̇_i − C_i tanh(φ̇_i/ε)),   d_i = J_i/T_i,   dz(u) = sign(u)·max(|u| − u0_i, 0),

J_i = 1/(E M⁻¹ Eᵀ)_ii the inertia wheel i's torque sees with the other wheels free (body, wheels and rotors).
A wheel driven alone then obeys T_i φ̈_i = K_i dz(u_i) − φ̇_i − C_i sign φ̇_i: the fitted model. The fit holds the
wheel's whole friction, so the identified variant sets friction_viscous and friction_coulomb to 0; with
K_i = (K_a r_e/R_a)/d, T_i = J_i/d, d = r_e²(K_a K_b/R_a + k_v), u0 = C = 0 it is the linear drive (the defaults,
rounded). τ = R Eᵀ τ_w replaces (K_a r_e/R_a) R Eᵀ u − D ξ̇; the controllers' model keeps eq. (3).

Masses and inertias of the Nexus are not published; the defaults are assumptions:
m1 = 2.5 kg, m2 = 0.3 kg, J1 = 0.04 kg m², J2 = ½ m2 r², J3 = ¼ m2 r² + m2 (0.04 m)²/12. Geometry
(r, l1, l2) is the firmware's; the motor is the Faulhaber 2342-012CR with a 64:1 gearbox.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack._ops.sincos import cos_sin
from neurotrack._ops.smallmat import mm, solve3
from neurotrack.description import option, param, system
from neurotrack.plants.base import Plant
from neurotrack.plants.capabilities import Mechanical, MotorDriven, Nonholonomic
from neurotrack.plants.drawing import MecanumBody
from neurotrack.plants.friction import viscous_coulomb
from neurotrack.plants.message_layout import WORLD, MessageLayout
from neurotrack.plants.step_disturbance import step, step_param, step_time_param
from neurotrack.registry import register
from neurotrack.tasks.mecanum_ik import inverse_kinematics, jacobian, rotation, transpose_pinv

Array = jax.Array

B_SKEW = ((0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 0.0))
POSE_NAMES = ("x", "y", "theta")
WHEEL_NAMES = ("w1", "w2", "w3", "w4")


def fast_decay_current(u: Array, emf: Array, supply: Array, R: Array, L: Array, period: Array) -> Array:
    """Period-average armature current of a PWM bridge with fast-decay (diode) freewheeling.

    Duty D = |u|/supply. On: L i' = V_s − R i − E; off: L i' = −V_s − R i − E while i > 0, then i = 0
    (discontinuous conduction). Periodic steady state, solved exactly; direction by the sign of u."""
    sgn = jnp.where(u < 0.0, -1.0, 1.0)
    D = jnp.clip(jnp.abs(u) / supply, 0.0, 1.0)
    E = jnp.maximum(sgn * emf, -0.999 * supply)  # back-EMF in the driven direction (> −V_s: off-current < 0)
    tau = L / R
    t_on, t_off = D * period, (1.0 - D) * period
    a_on, a_off = jnp.exp(-t_on / tau), jnp.exp(-t_off / tau)
    i_on, i_off = (supply - E) / R, (-supply - E) / R   # asymptotes of the two phases (i_off < 0)
    den = jnp.maximum(1.0 - a_on * a_off, 1e-300)
    i0 = (i_off * (1.0 - a_off) + i_on * (1.0 - a_on) * a_off) / den  # CCM start-of-period current

    def seg(i_ss: Array, i_start: Array, s: Array) -> Array:  # ∫ of i_ss + (i_start − i_ss) e^{−t/τ}
        return i_ss * s + (i_start - i_ss) * tau * (1.0 - jnp.exp(-s / tau))

    i1_ccm = i_on + (i0 - i_on) * a_on
    q_ccm = seg(i_on, i0, t_on) + seg(i_off, i1_ccm, t_off)
    i1 = jnp.maximum(i_on * (1.0 - a_on), 0.0)                        # DCM: start at 0
    t_zero = jnp.minimum(tau * jnp.log((i1 - i_off) / (-i_off)), t_off)
    q_dcm = seg(i_on, 0.0, t_on) + seg(i_off, i1, t_zero)
    return sgn * jnp.where(i0 >= 0.0, q_ccm, q_dcm) / period


@register("plant", "mecanum")
@system
class Mecanum(Mechanical, Nonholonomic, MotorDriven, Plant):
    """Nexus 4-WOMR: rigid body on four Mecanum wheels, four DC motors, per-wheel friction, 12 V supply."""

    wheel_radius: float = param(0.05, check="positive", doc="r, m")
    l1: float = param(0.1524, check="positive", doc="half wheelbase along R1, m (firmware)")
    l2: float = param(0.1505, check="positive", doc="half track along R2, m (firmware)")
    gear_ratio: float = param(64.0, check="positive", doc="r_e, motor turns per wheel turn")
    K_a: float = param(0.0134, check="positive", doc="motor torque constant, N m/A (Faulhaber 2342-012CR)")
    K_b: float = param(0.0134, check="positive", doc="back-EMF constant, V s/rad")
    R_a: float = param(1.9, check="positive", doc="armature resistance, ohm")
    J_m: float = param(5.7e-7, check="nonneg", doc="rotor inertia, kg m^2")
    k_v: float = param(1e-5, check="nonneg", doc="motor viscous friction at the rotor, N m s/rad")
    m1: float = param(2.5, check="positive", doc="body mass, kg (assumed)")
    m2: float = param(0.3, check="positive", doc="mass of each wheel, kg (assumed)")
    J1: float = param(0.04, check="positive", doc="body yaw inertia, kg m^2 (assumed)")
    J2: float = param(3.75e-4, check="nonneg", doc="wheel inertia about its shaft, ½ m2 r² (assumed)")
    J3: float = param(2.275e-4, check="nonneg", doc="wheel inertia about a vertical axis, ¼m2r² + m2(0.04)²/12")
    supply: float = param(12.0, check="positive", doc="armature voltage limit ±supply, V")
    friction_viscous: Array = param((0.004, 0.010, 0.007, 0.002), shape=(4,), check="nonneg",
                                    doc="per-wheel viscous friction at the wheel shaft, N m s/rad")
    friction_coulomb: Array = param((0.04, 0.10, 0.07, 0.02), shape=(4,), check="nonneg",
                                    doc="per-wheel Coulomb friction at the wheel shaft, N m")
    coulomb_eps: float = param(0.1, check="positive", doc="tanh smoothing of Coulomb friction, rad/s")
    body_viscous: Array = param((0.0, 0.0, 0.0), shape=(3,), check="nonneg",
                                doc="floor/roller scrub on body-frame (v_x, v_y, θ̇): N s/m, N s/m, N m s")
    disturbance_amp: Array = param((0.0, 0.0, 0.0), shape=(3,), doc="δ_ext amplitude on (x, y, θ): N, N, N m")
    disturbance_freq: float = param(0.5, check="nonneg", doc="δ_ext = amp ⊙ (sin ωt, cos ωt, sin ωt), rad/s")
    disturbance_step: Array = step_param(3, "on (x, y, θ): N, N, N m")
    disturbance_step_time: float = step_time_param()
    drive: str = option("linear", choices=("linear", "fast-decay", "identified"),
                        doc="armature voltage = u (eq. 2), a fast-decay PWM bridge (log hypothesis), or the "
                            "per-wheel motors identified from the log (motor_* keys)")
    motor_gain: Array = param((1.0545, 1.0545, 1.0545, 1.0545), shape=(4,), check="positive",
                              doc="identified drive: K_i, steady wheel speed per volt above the dead zone, rad/s/V")
    motor_time_constant: Array = param((0.0134, 0.0134, 0.0134, 0.0134), shape=(4,), check="positive",
                                       doc="identified drive: T_i, a wheel's time constant driven alone, s")
    motor_dead_zone: Array = param((0.0, 0.0, 0.0, 0.0), shape=(4,), check="nonneg",
                                   doc="identified drive: u0_i, voltage dead zone, V")
    motor_coulomb: Array = param((0.0, 0.0, 0.0, 0.0), shape=(4,), check="nonneg",
                                 doc="identified drive: C_i, Coulomb friction as the steady speed it costs, rad/s")
    L_a: float = param(65e-6, check="positive", doc="armature inductance, H (fast-decay drive only)")
    pwm_frequency: float = param(31250.0, check="positive", doc="PWM frequency, Hz (firmware: 31.25 kHz)")
    pose0: Array = param((0.0, 1.0, 0.0), shape=(3,), doc="ξ(0) = (x, y, θ): m, m, rad")
    rate0: Array = param((0.0, 0.0, 0.0), shape=(3,), doc="ξ̇(0), world frame")
    wheel_errors: bool = option(True, doc="also track wheel speeds w1..w4 (needs a reference with pose_rate)")

    state_names = ("x", "y", "theta", "xdot", "ydot", "thetadot")
    input_names = ("u1", "u2", "u3", "u4")
    units = {"x": "m", "y": "m", "theta": "rad", "xdot": "m/s", "ydot": "m/s", "thetadot": "rad/s",
             **{n: "rad/s" for n in WHEEL_NAMES}, **{f"u{i}": "V" for i in range(1, 5)}}

    limit_keys = ("supply",)
    uncertain_keys = {
        "mass": ("m1", "m2"), "inertia": ("J1", "J2", "J3"), "viscous": ("friction_viscous", "k_v"),
        "coulomb": ("friction_coulomb",), "disturbance": ("disturbance_amp",), "step": ("disturbance_step",),
        "limit": ("supply",),
        "initial": ("pose0",)}

    def input_limits(self) -> dict[str, tuple[float, float]]:
        return {n: (-float(self.supply), float(self.supply)) for n in self.input_names}

    coordinate_names = POSE_NAMES
    velocity_names = ("xdot", "ydot", "thetadot")
    base_parameter_names = ("mass", "yaw_inertia", "reflected_inertia", "damping")
    base_parameter_units = {"mass": "kg", "yaw_inertia": "kg m^2", "reflected_inertia": "kg m^2",
                            "damping": "N m s"}   # the last two per wheel rate (times EᵀE)
    full_input_rank = True  # B = (K_a r_e/R_a) R Eᵀ has rank 3: fully actuated, holonomic
    command_unit = "V"
    actuator_names = WHEEL_NAMES  # an encoder a wheel: the per-wheel firmware's speed loops
    actuator_model_keys = ("wheel_radius", "l1", "l2")  # what φ̇ = E R(θ)ᵀ ξ̇ reads
    input_model_keys = ("wheel_radius", "l1", "l2", "K_a", "gear_ratio", "R_a")  # what the voltage map reads
    theta_keys = ("wheel_radius", "l1", "l2", "m1", "m2", "J1", "J2", "J3", "J_m", "gear_ratio", "K_a", "K_b", "R_a",
                  "k_v")  # what θ and E read
    # Odometry: pose ξ, twist ξ̇ (world frame, sent in the body's); JointState: the wheel rates (velocity)
    message_layout = MessageLayout(pose_key="xi", twist_key="xi_dot", twist_frame=WORLD, joint_key="wheel_rates",
                                   joint_names=("wheel1", "wheel2", "wheel3", "wheel4"))
    log_replay = True  # the Nexus robot's experiment log (López & Llama) is this plant's: replay-log compares the two

    def drawing(self) -> MecanumBody:
        """The body on its four wheels at (±l1, ±l2)."""
        return MecanumBody(float(self.l1), float(self.l2), float(self.wheel_radius))

    @property
    def tracked_names(self) -> tuple[str, ...]:  # type: ignore[override]
        return POSE_NAMES + (WHEEL_NAMES if self.wheel_errors else ())

    @property
    def reference_keys(self) -> tuple[str, ...]:  # type: ignore[override]
        return ("pose", "pose_rate") if self.wheel_errors else ("pose",)  # wheel-rate errors need ξ̇_r

    # --- the matrices of eq. (3) -------------------------------------------------------------------
    def jacobian(self) -> Array:
        return jacobian(self.wheel_radius, self.l1, self.l2)

    def reflected_inertia(self) -> Array:
        """J2 + J_m r_e²: wheel plus rotor inertia seen at the wheel shaft."""
        return self.J2 + self.J_m * self.gear_ratio**2

    def mass_matrix(self) -> Array:
        """M = M_R + (J2 + J_m r_e²) EᵀE (constant, diagonal)."""
        m = self.m1 + 4.0 * self.m2
        jz = 4.0 * self.m2 * (self.l1**2 + self.l2**2) + self.J1 + 4.0 * self.J3
        E = self.jacobian()
        return jnp.diag(jnp.stack([m, m, jz])) + self.reflected_inertia() * mm(E.T, E)

    def coriolis(self, theta_dot: Array) -> Array:
        """C(θ̇) = (4/r²)(J2 + J_m r_e²) θ̇ B."""
        return (4.0 / self.wheel_radius**2) * self.reflected_inertia() * theta_dot * jnp.asarray(B_SKEW)

    def damping(self) -> Array:
        """D = r_e² (K_a K_b / R_a + k_v) EᵀE."""
        E = self.jacobian()
        return self.gear_ratio**2 * (self.K_a * self.K_b / self.R_a + self.k_v) * mm(E.T, E)

    def voltage_gain(self) -> Array:
        """K_a r_e / R_a: stall torque per volt at the wheel shaft, N m/V."""
        return self.K_a * self.gear_ratio / self.R_a

    def generalized_force(self, theta: Array, u: Array) -> Array:
        """τ = (K_a r_e / R_a) R(θ) Eᵀ u."""
        return self.voltage_gain() * mm(rotation(theta), mm(self.jacobian().T, u))

    # --- what eq. (3) leaves out: δ ---------------------------------------------------------------
    def wheel_rates(self, x: Array) -> Array:
        """φ̇ = E R(θ)ᵀ ξ̇ (what the encoders measure)."""
        return mm(self.jacobian(), mm(rotation(x[2]).T, x[3:6]))

    def wheel_friction(self, phi_dot: Array) -> Array:
        return viscous_coulomb(phi_dot, jnp.asarray(self.friction_viscous), jnp.asarray(self.friction_coulomb),
                               self.coulomb_eps)

    def disturbance(self, x: Array, t: Array) -> Array:
        """δ = R Eᵀ F_w(φ̇) + R B_b Rᵀ ξ̇ + δ_ext(t): unknown to the controllers."""
        R = rotation(x[2])
        wheels = mm(R, mm(self.jacobian().T, self.wheel_friction(self.wheel_rates(x))))
        body = mm(R, jnp.asarray(self.body_viscous) * mm(R.T, x[3:6]))
        c, s = cos_sin(self.disturbance_freq * t)
        ext = (jnp.asarray(self.disturbance_amp) * jnp.stack([s, c, s])
               + step(self.disturbance_step, self.disturbance_step_time, t))
        return wheels + body + ext

    def armature_current(self, u: Array, phi_dot: Array) -> Array:
        """Mean armature currents (A) under voltage commands u at wheel rates φ̇, for ``drive``."""
        emf = self.K_b * self.gear_ratio * phi_dot
        if self.drive == "linear":
            return (u - emf) / self.R_a
        return fast_decay_current(u, emf, self.supply, self.R_a, self.L_a, 1.0 / self.pwm_frequency)

    def wheel_inertia(self) -> Array:
        """J_i = 1/(E M⁻¹ Eᵀ)_ii: the inertia a torque on wheel i alone sees (the others free), kg m²."""
        E = self.jacobian()
        return 1.0 / jnp.sum(E * solve3(self.mass_matrix(), E.T).T, axis=1)

    def identified_torque(self, u: Array, phi_dot: Array) -> Array:
        """τ_w = d (K dz(u) − φ̇ − C tanh(φ̇/ε)), d = J/T: the identified first-order wheels (drive = identified)."""
        u0 = jnp.asarray(self.motor_dead_zone)
        dz = jnp.sign(u) * jnp.maximum(jnp.abs(u) - u0, 0.0)
        d = self.wheel_inertia() / jnp.asarray(self.motor_time_constant)
        coulomb = jnp.asarray(self.motor_coulomb) * jnp.tanh(phi_dot / self.coulomb_eps)
        return d * (jnp.asarray(self.motor_gain) * dz - phi_dot - coulomb)

    def drive_force(self, x: Array, u: Array) -> Array:
        """τ − D ξ̇ of eq. (3): what the motors put on the body, back-EMF and rotor friction included."""
        phi_dot = self.wheel_rates(x)
        if self.drive == "linear":  # eq. (3) as written
            return self.generalized_force(x[2], u) - mm(self.damping(), x[3:6])
        if self.drive == "identified":
            return mm(rotation(x[2]), mm(self.jacobian().T, self.identified_torque(u, phi_dot)))
        shaft = (self.K_a * self.gear_ratio * self.armature_current(u, phi_dot)
                 - self.gear_ratio**2 * self.k_v * phi_dot)
        return mm(rotation(x[2]), mm(self.jacobian().T, shaft))

    def dynamics(self, x: Array, u: Array, t: Array) -> Array:
        xi_dot = x[3:6]
        force = self.drive_force(x, u) - mm(self.coriolis(x[5]), xi_dot) - self.disturbance(x, t)
        return jnp.concatenate([xi_dot, solve3(self.mass_matrix(), force)])  # eq. (3)

    # --- energy bookkeeping (tests, diagnostics) ----------------------------------------------------
    def kinetic_energy(self, x: Array) -> Array:
        """½ ξ̇ᵀ M ξ̇ (body, wheels and rotors)."""
        return 0.5 * mm(x[3:6], mm(self.mass_matrix(), x[3:6]))

    def power_in(self, x: Array, u: Array) -> Array:
        """ξ̇ᵀτ = (K_a r_e/R_a) φ̇ᵀu: the power the voltages put into eq. (3)."""
        return mm(x[3:6], self.generalized_force(x[2], u))

    def power_out(self, x: Array, t: Array) -> Array:
        """ξ̇ᵀ(D ξ̇ + δ): power leaving through back-EMF damping, friction and δ_ext (C does no work;
        linear drive)."""
        return mm(x[3:6], mm(self.damping(), x[3:6]) + self.disturbance(x, t))

    # --- Mechanical: eq. (3) with the linear drive, without δ (unknown to the controllers) --------------
    # M ξ̈ + C(θ̇) ξ̇ + D ξ̇ = B(θ) u, linear in θ = (m1 + 4m2, Jz, J2 + J_m r_e², r_e²(K_a K_b/R_a + k_v)):
    # M = diag(θ1, θ1, θ2) + θ3 EᵀE, C = (4/r²) θ3 θ̇ B_skew, D = θ4 EᵀE (the geometry r, l1, l2 is known).
    def base_parameters(self) -> Array:
        """θ = (m1 + 4m2, 4m2(l1² + l2²) + J1 + 4J3, J2 + J_m r_e², r_e²(K_a K_b/R_a + k_v))."""
        return jnp.stack([jnp.asarray(self.m1 + 4.0 * self.m2, float),
                          jnp.asarray(4.0 * self.m2 * (self.l1**2 + self.l2**2) + self.J1 + 4.0 * self.J3, float),
                          jnp.asarray(self.reflected_inertia(), float),
                          jnp.asarray(self.gear_ratio**2 * (self.K_a * self.K_b / self.R_a + self.k_v), float)])

    def rigid_body_force(self, q: Array, nu: Array, nudot: Array, theta: Array) -> Array:
        """M ξ̈ + C(θ̇) ξ̇ in θ."""
        E = self.jacobian()
        body = jnp.stack([theta[0], theta[0], theta[1]]) * nudot
        wheels = theta[2] * (mm(mm(E.T, E), nudot) + (4.0 / self.wheel_radius**2) * nu[2] * mm(jnp.asarray(B_SKEW), nu))
        return body + wheels

    def inertia_matrix(self, q: Array, theta: Array | None = None) -> Array:
        """M = diag(θ1, θ1, θ2) + θ3 EᵀE, constant (``mass_matrix`` at the plant's own θ)."""
        if theta is None:
            return self.mass_matrix()
        E = self.jacobian()
        return jnp.diag(jnp.stack([theta[0], theta[0], theta[1]])) + theta[2] * mm(E.T, E)

    def kinetic_metric(self, q: Array, v: Array) -> Array:
        """½ vᵀMv with the closed-form M (eq. 12's ½ rᵀMr)."""
        return 0.5 * mm(v, mm(self.mass_matrix(), v))

    def coriolis_bilinear(self, q: Array, a: Array, b: Array, theta: Array | None = None) -> Array:
        """C(θ̇_a) b with the platform's own skew C (eq. 3; not a Lagrangian's: the wheels roll without slip)."""
        th = self.parameters_or_own(theta)
        return th[2] * (4.0 / self.wheel_radius**2) * a[2] * mm(jnp.asarray(B_SKEW), b)

    def friction_force(self, nu: Array, theta: Array) -> Array:
        """D ξ̇ = θ4 EᵀE ξ̇: back-EMF and rotor viscous friction."""
        E = self.jacobian()
        return theta[3] * mm(mm(E.T, E), nu)

    def input_matrix(self, q: Array) -> Array:
        """B(θ) = (K_a r_e/R_a) R(θ) Eᵀ (3×4)."""
        return self.voltage_gain() * mm(rotation(q[2]), self.jacobian().T)

    def input_for(self, q: Array, force: Array) -> Array:
        """The least-norm voltages u = (R_a/(K_a r_e)) (Eᵀ)⁺ R(θ)ᵀ τ (as the TLNAC law maps τ to u)."""
        return mm(transpose_pinv(self.jacobian()), mm(rotation(q[2]).T, force)) / self.voltage_gain()

    # --- MotorDriven: the wheels' rates, for the per-wheel speed loops ----------------------------------
    def actuator_rates(self, q: Array, nu: Array) -> Array:
        """φ̇ = E R(θ)ᵀ ξ̇, the inverse kinematics (sec. II): Bᵀξ̇ = (K_a r_e/R_a) φ̇, by virtual work."""
        return inverse_kinematics(q[2], nu, self.wheel_radius, self.l1, self.l2)

    def measured_actuator_rates(self, y: dict[str, Array]) -> Array:
        """The wheel encoders' φ̇."""
        return y["wheel_rates"]

    def with_measured_actuator_rates(self, y: dict[str, Array], rates: Array) -> dict[str, Array]:
        return {**y, "wheel_rates": rates}

    def coordinates(self, x: Array) -> tuple[Array, Array]:
        return x[:3], x[3:6]

    def measured(self, y: dict[str, Array]) -> tuple[Array, Array]:
        return y["xi"], y["xi_dot"]

    def kinematics_matrix(self, q: Array) -> Array:
        """S = I: ν = ξ̇ is the world-frame rate of ξ."""
        return jnp.eye(3)

    # --- plant interface ---------------------------------------------------------------------------
    def initial_state(self) -> Array:
        return jnp.concatenate([jnp.asarray(self.pose0, float), jnp.asarray(self.rate0, float)])

    def measure(self, x: Array) -> dict[str, Array]:
        return {"xi": x[:3], "xi_dot": x[3:6], "wheel_rates": self.wheel_rates(x)}

    def saturate(self, u: Array) -> Array:
        return jnp.clip(u, -self.supply, self.supply)

    def tracking_errors(self, x: Array, ref: dict[str, Array]) -> dict[str, Array]:
        e = ref["pose"] - x[:3]  # θ unwrapped on purpose: the reference spins
        out = {n: e[i] for i, n in enumerate(POSE_NAMES)}
        if self.wheel_errors:  # a reference without pose_rate is refused when the scenario is built
            e_w = mm(self.jacobian(), mm(rotation(ref["pose"][2]).T, ref["pose_rate"])) - self.wheel_rates(x)
            out.update({n: e_w[i] for i, n in enumerate(WHEEL_NAMES)})
        return out

    def record(self, x: Array) -> dict[str, Array]:
        rec = super().record(x)
        w = self.wheel_rates(x)
        rec.update({n: w[i] for i, n in enumerate(WHEEL_NAMES)})
        return rec
