"""What a plant *is*, as a controller may rely on it: capabilities a plant class declares by inheriting them.

A law meets a plant through these, never through its name (Drake's ``InverseDynamicsController`` is handed
a model and refuses one that is not fully actuated; pinocchio's Model offers ``rnea`` and the regressor of
τ = Y(q, v, a)θ). Each capability is a mixin of abstract methods that the plant class fills in from its own
equations, plus what follows from them generically.

*Mechanical* — Euler–Lagrange in generalised velocities ν (Siciliano et al., *Robotics*, eq. 7.82; the
reduced form of a nonholonomic robot, Fierro & Lewis 1998 eq. 6):

    M(q) ν̇ + C(q, ν) ν + g(q) + F(ν) + τ_d = B(q) u

``inverse_dynamics(q, ν, ν̇, θ) = M ν̇ + Cν + g + F`` is linear in the plant's base parameters θ
(Slotine & Li 1987; Khalil & Dombre ch. 14), so the regressor Y(q, ν, ν̇) = ∂τ/∂θ is ``jax.jacfwd`` of it
and Y θ = τ exactly. M(q) is ∂τ/∂ν̇ (exact: τ is linear in ν̇), g(q) = τ(q, 0, 0) (friction vanishes at
rest), and C(q, ν)ν + F(ν) = τ(q, ν, 0) − g(q). τ_d (disturbances) is never part of the model.

*Nonholonomic* — q̇ = S(q) ν with dim ν < dim q (a differential drive) or S of full rank (a Mecanum
platform's world-to-body rotation). *Unicycle* — the pose (x, y, θ) moves as a unicycle whose body twist
(v, ω) is a fixed linear map of ν, the property Kanayama's and the Lyapunov-sinc kinematic laws rely on.

*MotorDriven* — u are actuator commands (armature voltage, PWM counts), not torques: the actuator model
of the plant turns them into generalised force. A plant that also measures each motor's speed (an encoder a
motor) offers the actuator-space task a per-actuator speed loop runs behind (``tasks.actuator_space``): the
actuator rates ω = Jₐ(q)ν, the rates conjugate to the motor torques τ_m under the transmission τ = Jₐ(q)ᵀτ_m
(virtual work: τ_mᵀω = τᵀν). With B(q) = Jₐ(q)ᵀK, K the diagonal gain from command to motor torque,
ω = K⁻¹B(q)ᵀν: the power uᵀBᵀν the commands put in is Σ k_i u_i ω_i.

Actuation: ``fully_actuated`` is Drake's test — as many independent inputs as velocities and as many
velocities as coordinates (rank B = dim ν = dim q). ``velocity_actuated`` only asks rank B = dim ν: the
velocity dynamics can be inverted (computed torque on ν), as on a differential drive.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack._ops.smallmat import mm

Array = jax.Array


class Mechanical:
    """M(q)ν̇ + C(q, ν)ν + g(q) + F(ν) + τ_d = B(q)u, with τ linear in the base parameters θ.

    A plant fills in ``coordinates``, ``measured``, ``rigid_body_force``, ``friction_force``,
    ``base_parameters``, ``input_matrix``; the rest follows. ``base_parameter_names`` name θ's entries
    and ``coordinate_names``/``velocity_names`` name q and ν (the signals table reads them).
    """

    coordinate_names: ClassVar[tuple[str, ...]] = ()
    velocity_names: ClassVar[tuple[str, ...]] = ()
    base_parameter_names: ClassVar[tuple[str, ...]] = ()
    base_parameter_units: ClassVar[dict[str, str]] = {}  # the SI unit of each entry of θ (what a law records)
    input_model_keys: ClassVar[tuple[str, ...]] = ()  # parameters that ``input_for`` reads (a law's model)
    theta_keys: ClassVar[tuple[str, ...]] = ()  # parameters θ (and the model's F) are made of
    full_input_rank: ClassVar[bool] = True  # rank B = dim ν everywhere: declared, and checked by the tests

    @classmethod
    def check_declaration(cls, kind: str) -> None:
        """What the class declares is consistent (checked when it is registered): q and ν named, every key a
        law's model may read one of its fields, every abstract method of its capabilities written."""
        if not cls.velocity_names or not cls.coordinate_names:
            raise TypeError(f"plant '{kind}': a Mechanical plant names its coordinates and velocities")
        fields = {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
        for attr in ("input_model_keys", "theta_keys", "twist_keys", "limit_keys", "actuator_model_keys"):
            unknown = [k for k in getattr(cls, attr, ()) if k not in fields]
            if unknown:
                raise TypeError(f"plant '{kind}': {attr} names {', '.join(unknown)}, not fields of the plant")
        missing = [m for m in ABSTRACT if getattr(cls, m) is getattr(Mechanical, m)]
        missing += [m for m in ("body_twist", "velocity_from_twist")
                    if issubclass(cls, Unicycle) and getattr(cls, m) is getattr(Unicycle, m)]
        if issubclass(cls, MotorDriven):
            written = ("drive_force", *(("actuator_rates", "measured_actuator_rates") if cls.actuator_names else ()))
            missing += [m for m in written if getattr(cls, m) is getattr(MotorDriven, m)]
        if missing:
            raise TypeError(f"plant '{kind}': declares capabilities without writing {', '.join(missing)}")

    # --- what a plant writes ---------------------------------------------------------------------------
    def coordinates(self, x: Array) -> tuple[Array, Array]:
        """(q, ν) of the plant's state vector."""
        raise NotImplementedError

    def measured(self, y: dict[str, Array]) -> tuple[Array, Array]:
        """(q, ν) as the measurement carries them: all a law may read of the plant's motion."""
        raise NotImplementedError

    def base_parameters(self) -> Array:
        """θ, the plant's parameters in which τ is linear (from its own fields: the truth or a belief)."""
        raise NotImplementedError

    def rigid_body_force(self, q: Array, nu: Array, nudot: Array, theta: Array) -> Array:
        """M(q)ν̇ + C(q, ν)ν + g(q), written in θ (linear in it)."""
        raise NotImplementedError

    def friction_force(self, nu: Array, theta: Array) -> Array:
        """F(ν), written in θ (linear in it); zero by default."""
        return jnp.zeros(len(self.velocity_names))

    def input_matrix(self, q: Array) -> Array:
        """B(q), dim ν × dim u: what the inputs put on the generalised forces."""
        raise NotImplementedError

    # --- what follows --------------------------------------------------------------------------------
    @property
    def force_names(self) -> tuple[str, ...]:
        """Names of the generalised forces, one a velocity (``f_`` + its name unless a plant names them)."""
        return tuple(f"f_{n}" for n in self.velocity_names)

    @property
    def n_velocities(self) -> int:
        return len(self.velocity_names)

    @property
    def n_coordinates(self) -> int:
        return len(self.coordinate_names)

    def parameters_or_own(self, theta: Array | None) -> Array:
        return self.base_parameters() if theta is None else theta

    def inverse_dynamics(self, q: Array, nu: Array, nudot: Array, theta: Array | None = None) -> Array:
        """τ = M(q)ν̇ + C(q, ν)ν + g(q) + F(ν) at θ (the plant's own θ by default)."""
        theta = self.parameters_or_own(theta)
        return self.rigid_body_force(q, nu, nudot, theta) + self.friction_force(nu, theta)

    def regressor(self, q: Array, nu: Array, nudot: Array) -> Array:
        """Y(q, ν, ν̇) = ∂τ/∂θ, so that Y θ = τ (exact: τ is linear in θ)."""
        theta = self.base_parameters()
        return jax.jacfwd(lambda th: self.inverse_dynamics(q, nu, nudot, th))(jnp.asarray(theta, float))

    def inertia_matrix(self, q: Array, theta: Array | None = None) -> Array:
        """M(q) = ∂τ/∂ν̇ (exact: τ is linear in ν̇)."""
        zero = jnp.zeros(self.n_velocities)
        return jax.jacfwd(lambda a: self.rigid_body_force(q, zero, a, self.parameters_or_own(theta)))(zero)

    def gravity_force(self, q: Array, theta: Array | None = None) -> Array:
        """g(q) = τ(q, 0, 0)."""
        zero = jnp.zeros(self.n_velocities)
        return self.rigid_body_force(q, zero, zero, self.parameters_or_own(theta))

    def bias_force(self, q: Array, nu: Array, theta: Array | None = None) -> Array:
        """C(q, ν)ν + g(q) + F(ν) = τ(q, ν, 0)."""
        return self.inverse_dynamics(q, nu, jnp.zeros(self.n_velocities), theta)

    def coriolis_bilinear(self, q: Array, a: Array, b: Array, theta: Array | None = None) -> Array:
        """C(q, a) b for the Christoffel C (the one with Ṁ − 2C skew): the polarisation ¼[h(a + b) − h(a − b)]
        of the quadratic h(ν) = C(q, ν)ν (g(q) cancels in the difference). A plant whose C is not a
        Lagrangian's (a nonholonomic platform's skew C(θ̇)) overrides it with its own."""
        th, zero = self.parameters_or_own(theta), jnp.zeros(self.n_velocities)
        return 0.25 * (self.rigid_body_force(q, a + b, zero, th) - self.rigid_body_force(q, a - b, zero, th))

    def reference_force(self, q: Array, nu: Array, nu_r: Array, nu_r_dot: Array, theta: Array | None = None
                        ) -> Array:
        """M(q)ν̇_r + C(q, ν)ν_r + g(q) + F(ν): what a computed torque on the reference velocity ν_r needs
        (Slotine & Li 1987), linear in θ."""
        th, zero = self.parameters_or_own(theta), jnp.zeros(self.n_velocities)
        return (self.rigid_body_force(q, zero, nu_r_dot, th) + self.coriolis_bilinear(q, nu, nu_r, th)
                + self.friction_force(nu, th))

    def reference_regressor(self, q: Array, nu: Array, nu_r: Array, nu_r_dot: Array) -> Array:
        """Y(q, ν, ν_r, ν̇_r) = ∂/∂θ of ``reference_force``: Slotine & Li's regressor, Y θ = M ν̇_r + C ν_r + g + F."""
        theta = jnp.asarray(self.base_parameters(), float)
        return jax.jacfwd(lambda th: self.reference_force(q, nu, nu_r, nu_r_dot, th))(theta)

    def kinetic_metric(self, q: Array, v: Array) -> Array:
        """½ vᵀM(q)v: the kinetic-energy term of a velocity error in the Lyapunov candidates."""
        return 0.5 * mm(v, mm(self.inertia_matrix(q), v))

    def forward_acceleration(self, q: Array, nu: Array, force: Array, theta: Array | None = None) -> Array:
        """ν̇ = M⁻¹(force − C ν − g − F): the model's forward dynamics under a generalised force."""
        # a model query for tests and diagnostics, never inside a law's loop: LAPACK is fine here
        return jnp.linalg.solve(self.inertia_matrix(q, theta), force - self.bias_force(q, nu, theta))  # noqa: TID251

    def input_for(self, q: Array, force: Array) -> Array:
        """u with B(q)u = force: B⁻¹ for a square B, the least-norm B⁺ for more inputs than velocities. A
        plant overrides it with its closed form."""
        return mm(jnp.linalg.pinv(self.input_matrix(q)), force)  # noqa: TID251 - plants override it in the loop

    def input_rank(self) -> int:
        """rank B(q) at the plant's initial configuration (numpy: for tests and checks, not the loop)."""
        q = self.coordinates(self.initial_state())[0]  # type: ignore[attr-defined]
        return int(np.linalg.matrix_rank(np.asarray(self.input_matrix(q))))

    @property
    def velocity_actuated(self) -> bool:
        """rank B = dim ν, as the class declares it (``input_rank`` checks the declaration in the tests)."""
        return self.full_input_rank

    @property
    def fully_actuated(self) -> bool:
        """Drake's test: rank B = dim ν = dim q."""
        return self.n_coordinates == self.n_velocities and self.velocity_actuated

    def actuation_summary(self) -> str:
        """One phrase: 'fully actuated with 2 inputs for 2 coordinates', or why not."""
        n_u, n_q, n_v = len(self.input_names), self.n_coordinates, self.n_velocities  # type: ignore[attr-defined]
        if self.fully_actuated:
            return f"fully actuated with {n_u} inputs for {n_q} coordinates"
        if n_v < n_q:
            return f"nonholonomic with {n_u} inputs for {n_q} coordinates"
        return f"under-actuated with {n_u} inputs for {n_v} velocities"


class Nonholonomic:
    """q̇ = S(q) ν: velocities ν that the configuration q follows through S."""

    def kinematics_matrix(self, q: Array) -> Array:
        """S(q), dim q × dim ν."""
        raise NotImplementedError


class Unicycle(Nonholonomic):
    """The pose (x, y, θ) = q moves as a unicycle: body twist (v, ω) = T ν for a fixed invertible T."""

    twist_keys: ClassVar[tuple[str, ...]] = ()  # parameters T reads (the wheel geometry), part of a task's model

    def body_twist(self, nu: Array) -> Array:
        """(v, ω) of the platform from ν."""
        raise NotImplementedError

    def velocity_from_twist(self, twist: Array) -> Array:
        """ν giving the body twist (v, ω): the inverse of ``body_twist``."""
        raise NotImplementedError

    def kinematics_matrix(self, q: Array) -> Array:
        c, s = jnp.cos(q[2]), jnp.sin(q[2])  # noqa: TID251 - a model query, not in the loop
        unicycle = jnp.array([[c, 0.0], [s, 0.0], [0.0, 1.0]])
        T = jax.jacfwd(self.body_twist)(jnp.zeros(2))
        return mm(unicycle, T)


class MotorDriven:
    """u are actuator commands (``command_unit``: 'V' for armature voltage, 'count' for PWM), turned into
    generalised force by the plant's motor model ``drive_force(x, u)``.

    A plant whose motors each carry an encoder names them in ``actuator_names`` (one a motor, in the order of
    its inputs) and writes ``actuator_rates`` (ω = Jₐ(q)ν, from its kinematics) and ``measured_actuator_rates``
    (ω as the measurement carries it); ``actuator_model_keys`` are the parameters ``actuator_rates`` reads,
    part of the model of a law behind the actuator-space task (as ``Unicycle.twist_keys`` for Kanayama's)."""

    command_unit: ClassVar[str] = "V"
    actuator_names: ClassVar[tuple[str, ...]] = ()       # one a motor whose speed is measured; empty: none is
    actuator_model_keys: ClassVar[tuple[str, ...]] = ()  # the parameters ``actuator_rates`` reads

    def drive_force(self, x: Array, u: Array) -> Array:
        """The generalised force the actuators put on the plant under commands u in state x."""
        raise NotImplementedError

    def actuator_rates(self, q: Array, nu: Array) -> Array:
        """ω = Jₐ(q)ν: the motors' rates (at the output of their gears) when the plant moves at ν in
        configuration q (= K⁻¹B(q)ᵀν, module docstring)."""
        raise NotImplementedError

    def measured_actuator_rates(self, y: dict[str, Array]) -> Array:
        """ω as the measurement ``y`` carries it (the encoders): all a per-actuator speed loop reads of the
        plant's motion."""
        raise NotImplementedError

    def with_measured_actuator_rates(self, y: dict[str, Array], rates: Array) -> dict[str, Array]:
        """The measurement ``y`` with the encoders reading ``rates`` (the inverse of ``measured_actuator_rates``:
        what a replay of a logged run hands a per-actuator law)."""
        raise NotImplementedError

    @property
    def n_actuators(self) -> int:
        """The number of motors whose speed is measured (0: none)."""
        return len(self.actuator_names)


ABSTRACT = ("coordinates", "measured", "base_parameters", "rigid_body_force", "input_matrix")


def capabilities(plant: object) -> tuple[str, ...]:
    """The names of the capabilities ``plant`` declares, in a fixed order."""
    table = (("mechanical", Mechanical), ("nonholonomic", Nonholonomic), ("unicycle", Unicycle),
             ("motor-driven", MotorDriven))
    return tuple(name for name, cap in table if isinstance(plant, cap))
