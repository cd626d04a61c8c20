"""Per-wheel TLNAC as run on the Nexus robot (López & Llama, sec. IV; the authors' firmware
control_TLNAC_2.ino; docs/papers.md).

For each wheel i, with desired speeds from the plant's actuator-space task (``tasks.actuator_space``:
ω_d = Jₐ(q_d)q̇_d; on the Mecanum robot the inverse kinematics of the reference, φ̇_d = E R(θ_d)ᵀ ξ̇_d):

    φ̃_i = φ_di − φ_i            (controller state: the integral of the speed error)
    r_i  = φ̃'_i + Λ φ̃_i,        Λ = K_p/K_v  (firmware: r = e + ki·∫e/kp)
    x_i  = [φ̃_i, φ̃'_i, 1]
    u_i  = Ŵ_iᵀ tanh(V̂_iᵀ x_i) + K_v r_i + E·sign(r_i)            in PWM counts, clipped to 0…254
    Ŵ_i' = Γ_W (Φ̂_i − Φ̂_i' V̂_iᵀ x_i) r_i                           (sec. IV, = eq. 7b per wheel)
    V̂_i' = Γ_V r_i x_i Ŵ_iᵀ Φ̂_i'                                    (eq. 7c; commented out in the firmware)

The E·sign(r_i) term is the firmware's (the paper's per-wheel law has none, and the paper gives no E): at the
firmware's E = 0.001 counts it moves the output by less than the integer truncation removes, so with
``firmware.quantize`` it is inert (a run with E = 0 is the same run, to the last bit) and the controller
declares no ``robust-off`` ablation.

PWM counts become volts as counts·12/254 (254 ≈ the 12 V supply). The firmware's V̂ is fixed at
[[0.0975, 0.5469, 0.9649], [0.2785, 0.9575, 0.1576]] (rows = the 2 hidden units), the same for all
wheels; ``network.learn_V = true`` is the paper's version with eq. (7c) learning from that V̂(0).

Discrete update, as in the firmware (``firmware.order = "update-first"``): every 0.1 s it first
integrates ∫e += 0.1·e and Ŵ += 0.1·Ŵ' (V̂ += 0.1·V̂' before Ŵ when learning), then computes the output
with the new values, truncates it to an integer (int16) and clips it. ``output-first`` computes the
output from the state before the update (the continuous-time reading). The firmware's period 0.1 is
hard-coded in its updates (``firmware.dt``), independent of the actual sample time.

Reads only the encoder speeds φ̇ (``MotorDriven.measured_actuator_rates``) and the reference; it needs a
motor-driven plant that measures each motor's speed (``Requires(actuator_speeds=True)``), one loop a motor,
and its model (``controller.model.*``) is what the plant's ``actuator_rates`` reads (``actuator_model_keys``:
the geometry r, l1, l2 of the Mecanum robot's inverse kinematics). ``leakage.*`` (networks/leakage.py) adds
σ-, e-modification (|r_i| as the error) or projection (‖Ŵ_i‖ ≤ W_max per wheel) to the laws; the firmware has
none.

Lyapunov candidate (per wheel, summed; a diagnostic): V = ½ m Σ r_i² + ½‖W̃‖²/Γ_W [+ ½‖Ṽ‖²/Γ_V while V̂ learns]
with the ideal weights when given (``lyapunov.ideal_W/V``). m (``lyapunov.mass``) is the wheel's inertia over
the torque per count (J/k: the loop is J ṙ_i = −k (u_i − f_i)); on the Mecanum robot the wheels are coupled
through the body and no such candidate is exact: V is recorded, not guaranteed.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack.controllers.base import Controller, ideal_weight_term, norm
from neurotrack.controllers.requirements import Requires
from neurotrack.controllers.tlnac import tanh_forward, tlnac_rates
from neurotrack.description import option, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.networks.leakage import LeakageFields
from neurotrack.plants.base import Plant
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import COUNT, Signal
from neurotrack.tasks.actuator_space import actuator_errors
from neurotrack.tasks.desired import motion_keys

Array = jax.Array

FIRMWARE_V = ((0.0975, 0.2785), (0.5469, 0.9575), (0.9649, 0.1576))  # inputs × hidden (transposed .ino v)


@register("controller", "tlnac-wheels")
@system
class TLNACWheels(LeakageFields, Controller):
    """Four independent wheel-speed TLNAC loops in PWM counts (López & Llama, sec. IV, firmware)."""

    Kv: float = param(25.0, key="gains.Kv", check="nonneg", doc="K_v: firmware kp, counts per rad/s")
    Kp: float = param(150.0, key="gains.Kp", check="nonneg", doc="K_p: firmware ki, counts per rad; Λ = K_p/K_v")
    Gamma_W: float = param(1500.0, key="gains.Gamma_W", check="nonneg", doc="Γ_W (firmware G)")
    Gamma_V: float = param(1500.0, key="gains.Gamma_V", check="nonneg", doc="Γ_V (used with learn_V)")
    E: float = param(0.001, key="gains.E", check="nonneg",
                     doc="E·sign(r_i), counts (firmware: 0.001, below one count: inert)")
    enabled: bool = option(True, key="network.enabled", doc="false: no network (PI + E·sign)")
    learn_V: bool = option(False, key="network.learn_V", doc="true: eq. (7c) learns V̂ (commented out on the robot)")
    n_hidden: int = option(2, key="network.n_hidden", check="positive", doc="tanh hidden units per wheel")
    V0: Array = param(FIRMWARE_V, key="network.V0", shape=(3, -1), doc="V̂(0) (3 × hidden), same for every wheel")
    W0: Array = param((), key="network.W0", doc="Ŵ(0) (wheels × hidden, one row a wheel); empty: zeros (firmware)")
    pwm_min: float = param(0.0, key="firmware.pwm_min", doc="lower PWM clip (firmware: 0, no reverse)")
    pwm_max: float = param(254.0, key="firmware.pwm_max", check="positive", doc="upper PWM clip, counts")
    volts_at_max: float = param(12.0, key="firmware.volts_at_max", check="positive", doc="volts at pwm_max")
    quantize: bool = option(True, key="firmware.quantize", doc="truncate the output to an integer (int16 tao)")
    order: str = option("update-first", key="firmware.order", choices=("update-first", "output-first"),
                        doc="integrate ∫e and Ŵ before the output (firmware) or after")
    dt: float = param(0.1, key="firmware.dt", check="positive", doc="period hard-coded in the firmware's updates, s")
    lyap_mass: float = param(1.0, key="lyapunov.mass", check="nonneg", doc="m of ½ m Σ r_i²: J/k per wheel")
    ideal_W: Array = param((), key="lyapunov.ideal_W", doc="ideal Ŵ (wheels × hidden), if known (tests)")
    ideal_V: Array = param((), key="lyapunov.ideal_V", doc="ideal V̂ (3 × hidden, or wheels × 3 × hidden), if known")

    requires = Requires(motor_driven=True, actuator_speeds=True)
    learned = ("W", "V")
    firmware_replay = True  # reads nothing but the wheel encoders: replayable on the Nexus robot's log
    ablations = {
        "learning-off": ("controller.gains.Gamma_W=0.0", "controller.gains.Gamma_V=0.0"),
        "network-removed": ("controller.network.enabled=false",),
        # no robust-off: E·sign(r_i) = 0.001 counts is erased by the truncation to an integer (module docstring)
        "baseline": ("controller.network.enabled=false",),
    }

    @property
    def reference_keys(self) -> tuple[str, ...]:  # type: ignore[override]
        """What the actuator-space task reads of the reference: the desired motion (a pose on the robot)."""
        return ("pose",) if self.model is None else motion_keys(self.model)

    @property
    def n(self) -> int:
        """Wheels (motors with an encoder): one loop each."""
        return self.model.n_actuators  # type: ignore[union-attr]

    def validate(self, where: str) -> None:
        self.check_leakage(where)
        if self.V0.shape[1] != self.n_hidden:
            raise ConfigError(f"{where}.network.V0: has {self.V0.shape[1]} hidden columns, "
                              f"network.n_hidden is {self.n_hidden}")
        if not float(self.pwm_min) < float(self.pwm_max):
            raise ConfigError(f"{where}.firmware.pwm_min: must be below pwm_max ({float(self.pwm_max)})")

    def check_model(self, where: str) -> None:
        n, h = self.n, self.n_hidden
        for key, value, sizes in (("lyapunov.ideal_W", self.ideal_W, (n * h,)), ("network.W0", self.W0, (n * h,)),
                                  ("lyapunov.ideal_V", self.ideal_V, (3 * h, 3 * n * h))):
            if jnp.size(value) and jnp.size(value) not in sizes:
                raise ConfigError(f"{where}.{key}: expected {' or '.join(map(str, sizes))} numbers, "
                                  f"got {jnp.size(value)}")

    @property
    def Lam(self) -> Array:
        return self.Kp / jnp.where(self.Kv > 0, self.Kv, 1.0)

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        V0 = jnp.asarray(self.V0, float)
        n = self.n
        W0 = jnp.reshape(jnp.asarray(self.W0, float), (n, self.n_hidden)) if jnp.size(self.W0) else None
        return {"phi_err": jnp.zeros(n), "W": jnp.zeros((n, self.n_hidden)) if W0 is None else W0,
                "V": jnp.broadcast_to(V0, (n, *V0.shape))}

    def rates(self, W: Array, V: Array, X: Array, r: Array) -> tuple[Array, Array, Array]:
        """(Φ̂, Ŵ', V̂') for all wheels at once: the task-space law's eq. (7b)–(7c) (``tlnac.tlnac_rates``)
        applied to each wheel's one-output network; X is n × 3 (one x_i per row)."""

        def wheel(W_i: Array, V_i: Array, x_i: Array, r_i: Array) -> tuple[Array, Array, Array]:
            phi = tanh_forward(W_i[:, None], V_i, x_i)[1]
            Wdot, Vdot = tlnac_rates(W_i[:, None], V_i, x_i, r_i[None], self.Gamma_W, self.Gamma_V, self.learn_V)
            Wdot, Vdot = self.law_rate("W", Wdot[:, 0]), self.law_rate("V", Vdot)
            if self.leakage != "none":
                Wdot = self.leaked(Wdot, W_i, self.Gamma_W, jnp.abs(r_i))
                Vdot = self.leaked(Vdot, V_i, self.Gamma_V, jnp.abs(r_i), hidden=True) if self.learn_V else Vdot
            return phi, Wdot, Vdot

        phi, Wdot, Vdot = jax.vmap(wheel)(W, V, X, r)
        if not self.enabled:
            Wdot, Vdot = jnp.zeros_like(W), jnp.zeros_like(V)
        return phi, Wdot, Vdot

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        wd, e = actuator_errors(self.model, y, ref)                 # φ̇_d and φ̃'_i, the speed error
        first = self.order == "update-first"
        phi_err = c["phi_err"] + self.dt * e if first else c["phi_err"]
        r = e + self.Lam * phi_err
        X = jnp.stack([phi_err, e, jnp.ones(self.n)], axis=1)       # x_i = [φ̃_i, φ̃'_i, 1]
        phi, Wdot, Vdot = self.rates(c["W"], c["V"], X, r)
        W = c["W"] + self.dt * Wdot if first else c["W"]
        f = jnp.sum(phi * W, axis=1) if self.enabled else jnp.zeros(self.n)
        counts = f + self.Kv * r + self.E * jnp.sign(r)
        if self.quantize:
            counts = jnp.trunc(jnp.clip(counts, -32768.0, 32767.0))   # int16 tao = float (C truncation)
        pwm = jnp.clip(counts, self.pwm_min, self.pwm_max)
        u = pwm * self.volts_at_max / self.pwm_max
        signals = {f"pwm{i + 1}": pwm[i] for i in range(4)}
        signals.update({f"wd{i + 1}": wd[i] for i in range(4)})
        signals.update({f"r{i + 1}": r[i] for i in range(4)})
        signals.update({f"f{i + 1}": f[i] for i in range(4)})
        signals["norm_W"] = norm(c["W"])
        signals["norm_V"] = norm(c["V"])
        return u, {"phi_err": e, "W": Wdot, "V": Vdot}, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        """PWM counts and the wheel-rate demands (commands), r = φ̃' + Λφ̃ (rad/s), the network's output f in
        counts (it adds to them), the weight norms."""
        wheels = list(enumerate(self.model.actuator_names, 1))   # the motors whose speeds the plant measures
        return (*(Signal(f"pwm{i}", COUNT, "command") for i, _ in wheels),
                *(Signal(f"wd{i}", "rad/s", "command", of=w) for i, w in wheels),
                *(Signal(f"r{i}", "rad/s", "controller", of=w) for i, w in wheels),
                *(Signal(f"f{i}", COUNT, "controller") for i, _ in wheels),
                Signal("norm_W", "1", "controller"), Signal("norm_V", "1", "controller"))

    def update(self, c: dict[str, Array], cdot: dict[str, Array], sample_time: float) -> dict[str, Array]:
        """Forward Euler with the firmware's hard-coded period (``firmware.dt``), as ``inte += 0.1*error``."""
        h = self.dt if self.order == "update-first" else sample_time
        return jax.tree_util.tree_map(lambda a, b: a + h * b, c, cdot)

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: Plant) -> Array:
        e = actuator_errors(self.model, y, ref)[1]
        r = e + self.Lam * c["phi_err"]
        V = 0.5 * self.lyap_mass * jnp.sum(r * r) + ideal_weight_term(self.ideal_W, c["W"], self.Gamma_W)
        if self.learn_V and jnp.size(self.ideal_V):
            ideal_V = jnp.broadcast_to(jnp.reshape(jnp.asarray(self.ideal_V, float), (-1, 3, self.n_hidden)),
                                       (self.n, 3, self.n_hidden))
            V = V + ideal_weight_term(ideal_V, c["V"], self.Gamma_V)
        return V
