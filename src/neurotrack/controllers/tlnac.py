"""Two-layer neuro-adaptive compensation control in task space (López & Llama, eq. 4, 7a–8, 12;
docs/papers.md).

    ξ̃ = ξ_d − ξ,   r = ξ̃' + Λ ξ̃,   Λ = K_v⁻¹ K_p                                      # eq. (4)
    τ  = Ŵᵀ Φ(V̂ᵀ x) + K_v r + v                                                       # eq. (7a)
    Ŵ' = Γ_W (Φ̂ − Φ̂' V̂ᵀ x) rᵀ                                                         # eq. (7b)
    V̂' = Γ_V x rᵀ Ŵᵀ Φ̂'                                                                # eq. (7c)
    v  = K_x α(r) + (‖Ẑ‖_F + Z_B)(K_y α(r) + K_z r),   α(r) = r/‖r‖, α(0) = 0            # eq. (8)
    u  = B(q)⁺ τ = (R_a/(K_a r_e)) (Eᵀ)⁺ R(θ)ᵀ τ   (the model's input_for: the inverse of eq. (3)'s voltage map)

Φ = tanh, Φ̂' = diag(1 − Φ̂²), Ẑ = blockdiag(Ŵ, V̂). ξ̇_d and ξ̈_d are exact (forward mode through the
reference). The NN input is "selected heuristically" in the paper; the choice here (``network.inputs``):

    rate        x = [ξ̃, ξ̃', ξ̇_d, 1]      (default: the target f of eq. (6) is dominated by D ξ̇)
    accel       x = [ξ̃, ξ̃', ξ̈_d, 1]
    rate-accel  x = [ξ̃, ξ̃', ξ̇_d, ξ̈_d, 1]

The controller's model (``controller.model.*``) is the geometry (r, l1, l2) and the motor constants of
the voltage map (K_a, r_e, R_a); it knows nothing of masses, inertias, friction or δ. ``network.enabled = false`` keeps
τ = K_v r + v (PD + robust term).

Lyapunov candidate (eq. 12): U = ½ rᵀ M r + ξ̃ᵀ K_p ξ̃ + ½ tr(W̃ᵀW̃)/Γ_W + ½ tr(ṼᵀṼ)/Γ_V, with the true M
(a diagnostic) and the weight terms only where ideal weights are given (``lyapunov.ideal_W/V``, tests);
the Ṽ term is kept only while V̂ learns.

``leakage.*`` (networks/leakage.py) adds σ-, e-modification (‖r‖ as the error) or projection to both laws;
the paper's laws have none (``leakage.mode = "none"``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack._ops.smallmat import mm
from neurotrack.controllers.base import Controller, ideal_weight_term, norm
from neurotrack.controllers.declared import norm_of, per_name, scalar
from neurotrack.controllers.requirements import Requires
from neurotrack.description import option, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.networks.leakage import LeakageFields
from neurotrack.networks.mlp import lewis_rates
from neurotrack.plants.capabilities import Mechanical
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal, force_along, per_second
from neurotrack.tasks.desired import desired_motion, motion_keys

Array = jax.Array

NN_INPUTS = ("rate", "accel", "rate-accel")


def alpha(r: Array) -> Array:
    """α(r) = r/‖r‖, 0 at r = 0 (eq. 8); its jvp and grad are finite everywhere (no NaN at 0).

    ``controllers.base.unit_direction(r, 0)`` has the same value, but written as r/√‖r‖² XLA may rewrite
    this one to r·rsqrt(‖r‖²), which rounds differently: kept as it is, so the published runs keep their
    digits."""
    n2 = jnp.sum(r**2)
    nonzero = n2 > 0.0
    safe = jnp.where(nonzero, n2, 1.0)  # keeps the unused branch's derivative finite
    return jnp.where(nonzero, r / jnp.sqrt(safe), jnp.zeros_like(r))


def nn_input(e: Array, e_dot: Array, xi_d_dot: Array, xi_d_ddot: Array, choice: str) -> Array:
    """The network input x for ``network.inputs`` = choice (bias 1 last)."""
    one = jnp.ones(1)
    extra = {"rate": (xi_d_dot,), "accel": (xi_d_ddot,), "rate-accel": (xi_d_dot, xi_d_ddot)}[choice]
    return jnp.concatenate([e, e_dot, *extra, one])


def nn_size(choice: str, n: int = 3) -> int:
    """Inputs of the network for n task coordinates (10, 10, 13 on the Mecanum robot's n = 3)."""
    return {"rate": 3 * n + 1, "accel": 3 * n + 1, "rate-accel": 4 * n + 1}[choice]


def tanh_forward(W: Array, V: Array, x: Array) -> tuple[Array, Array, Array]:
    """f̂ = Ŵᵀ tanh(V̂ᵀx); returns (f̂, Φ̂, z = V̂ᵀx)."""
    z = mm(V.T, x)
    phi = jnp.tanh(z)
    return mm(W.T, phi), phi, z


def tlnac_rates(W: Array, V: Array, x: Array, r: Array, gamma_W: Array, gamma_V: Array,
                learn_V: bool = True) -> tuple[Array, Array]:
    """(Ŵ', V̂') of eq. (7b)–(7c): Lewis' augmented laws (``networks.mlp.lewis_rates``) with Φ = tanh and
    no e-modification; V̂' = 0 when V̂ is held fixed."""
    _, phi, _ = tanh_forward(W, V, x)
    Wdot, Vdot = lewis_rates(W, V, x, r, phi, 1.0 - phi**2, gamma_W, gamma_V, 0.0)
    return Wdot, Vdot if learn_V else jnp.zeros_like(V)


def robust_term(r: Array, z_norm: Array, Kx: Array, Ky: Array, Kz: Array, ZB: Array) -> Array:
    """v = K_x α(r) + (‖Ẑ‖_F + Z_B)(K_y α(r) + K_z r)   # eq. (8)"""
    a = alpha(r)
    return Kx * a + (z_norm + ZB) * (Ky * a + Kz * r)


@register("controller", "tlnac")
@system
class TLNAC(LeakageFields, Controller):
    """Task-space TLNAC (López & Llama, eq. 7a–8): PD on the filtered error + two-layer tanh net + robust term."""

    Kv: float = param(25.0, key="gains.Kv", check="positive", doc="K_v (×I), N s/m and N m s/rad")
    Kp: float = param(150.0, key="gains.Kp", check="positive", doc="K_p (×I); Λ = K_p/K_v = 6 1/s")
    Gamma_W: float = param(1500.0, key="gains.Gamma_W", check="nonneg", doc="Γ_W (×I)")
    Gamma_V: float = param(1500.0, key="gains.Gamma_V", check="nonneg", doc="Γ_V (×I)")
    Kx: float = param(0.001, key="robust.Kx", check="nonneg", doc="K_x of eq. (8) (paper gives none)")
    Ky: float = param(0.001, key="robust.Ky", check="nonneg", doc="K_y of eq. (8) (paper gives none)")
    Kz: float = param(0.001, key="robust.Kz", check="nonneg", doc="K_z of eq. (8) (paper gives none)")
    ZB: float = param(1.0, key="robust.ZB", check="nonneg", doc="Z_B ≥ ‖Z‖_F (paper gives none)")
    enabled: bool = option(True, key="network.enabled", doc="false: no network, τ = K_v r + v")
    learn_V: bool = option(True, key="network.learn_V", doc="false: V̂ held at V̂(0)")
    n_hidden: int = option(10, key="network.n_hidden", check="positive", doc="tanh hidden units")
    inputs: str = option("rate", key="network.inputs", choices=NN_INPUTS, doc="NN input x (see module doc)")
    init_scale: float = param(0.1, key="network.init_scale", check="nonneg", doc="V̂(0) ~ U(−s, s); Ŵ(0) = 0")
    seed: int = param(0, key="network.seed", doc="seed of V̂(0)")
    V0: Array = param((), key="network.V0", doc="explicit V̂(0) (inputs × hidden), overrides the random one")
    W0: Array = param((), key="network.W0", doc="explicit Ŵ(0) (hidden × 3); empty: zeros")
    ideal_W: Array = param((), key="lyapunov.ideal_W", doc="ideal W (hidden × 3), if known (tests)")
    ideal_V: Array = param((), key="lyapunov.ideal_V", doc="ideal V (inputs × hidden), if known (tests)")

    requires = Requires(mechanical=True, fully_actuated=True)
    learned = ("W", "V")
    ablations = {
        "learning-off": ("controller.gains.Gamma_W=0.0", "controller.gains.Gamma_V=0.0"),
        "network-removed": ("controller.network.enabled=false",),
        "robust-off": ("controller.robust.Kx=0.0", "controller.robust.Ky=0.0", "controller.robust.Kz=0.0"),
        "baseline": ("controller.network.enabled=false",),
    }

    @property
    def reference_keys(self) -> tuple[str, ...]:  # type: ignore[override]
        return ("pose",) if self.model is None else motion_keys(self.model)

    @property
    def n(self) -> int:
        """Task coordinates: dim q of the model (3 on the Mecanum robot)."""
        return self.model.n_velocities

    def validate(self, where: str) -> None:
        self.check_leakage(where)
        if self.n_hidden < 1:
            raise ConfigError(f"{where}.network.n_hidden: must be >= 1, got {self.n_hidden}")

    def check_model(self, where: str) -> None:
        shape, out = (nn_size(self.inputs, self.n), self.n_hidden), (self.n_hidden, self.n)
        for key, value, want in (("network.V0", self.V0, shape), ("lyapunov.ideal_V", self.ideal_V, shape),
                                 ("lyapunov.ideal_W", self.ideal_W, out), ("network.W0", self.W0, out)):
            if jnp.size(value) and tuple(jnp.shape(value)) != want:
                raise ConfigError(f"{where}.{key}: expected shape {want[0]}x{want[1]}, "
                                  f"got {'x'.join(map(str, jnp.shape(value)))}")

    @property
    def Lam(self) -> Array:
        return self.Kp / self.Kv

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        shape = (nn_size(self.inputs, self.n), self.n_hidden)
        if jnp.size(self.V0):
            V0 = jnp.reshape(jnp.asarray(self.V0, float), shape)
        else:
            key = jax.random.PRNGKey(self.seed)
            V0 = self.init_scale * jax.random.uniform(key, shape, minval=-1.0, maxval=1.0)
        W0 = jnp.reshape(jnp.asarray(self.W0, float), (self.n_hidden, self.n)) if jnp.size(self.W0) else None
        return {"W": jnp.zeros((self.n_hidden, self.n)) if W0 is None else W0, "V": V0}

    def errors(self, y: dict[str, Array], ref: RefView) -> tuple[Array, Array, Array, Array]:
        """(ξ̃, ξ̃', r, x): tracking errors, filtered error (eq. 4) and NN input."""
        xi_d, xi_d_dot, xi_d_ddot = desired_motion(ref)
        xi, xi_dot = self.model.measured(y)
        e = xi_d - xi                   # θ unwrapped, as in the plant
        ed = xi_d_dot - xi_dot
        r = ed + self.Lam * e                                                                   # eq. (4)
        return e, ed, r, nn_input(e, ed, xi_d_dot, xi_d_ddot, self.inputs)

    def weight_rates(self, W: Array, V: Array, x: Array, r: Array) -> tuple[Array, Array]:
        """(Ŵ', V̂'): eq. (7b)–(7c) with the leakage; zero when the network is off."""
        if not self.enabled:
            return jnp.zeros_like(W), jnp.zeros_like(V)
        Wdot, Vdot = tlnac_rates(W, V, x, r, self.Gamma_W, self.Gamma_V, self.learn_V)
        Wdot, Vdot = self.law_rate("W", Wdot), self.law_rate("V", Vdot)
        if self.leakage == "none":
            return Wdot, Vdot
        r_norm = norm(r)
        Vdot = self.leaked(Vdot, V, self.Gamma_V, r_norm, hidden=True) if self.learn_V else Vdot
        return self.leaked(Wdot, W, self.Gamma_W, r_norm), Vdot

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        e, ed, r, x = self.errors(y, ref)
        W, V = c["W"], c["V"]
        f_hat = tanh_forward(W, V, x)[0] if self.enabled else jnp.zeros(self.n)
        Wdot, Vdot = self.weight_rates(W, V, x, r)
        z_norm = jnp.sqrt(jnp.sum(W**2) + jnp.sum(V**2))
        v = robust_term(r, z_norm, self.Kx, self.Ky, self.Kz, self.ZB)
        tau = f_hat + self.Kv * r + v                                                          # eq. (7a)
        u = self.model.input_for(self.model.measured(y)[0], tau)
        names = self.model.coordinate_names
        signals = {
            **{f"r_{k}": r[i] for i, k in enumerate(names)}, **{f"tau_{k}": tau[i] for i, k in enumerate(names)},
            **{f"f_hat_{k}": f_hat[i] for i, k in enumerate(names)},
            "v_norm": norm(v), "norm_W": norm(W), "norm_V": norm(V),
        }
        return u, {"W": Wdot, "V": Vdot}, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        model, names = self.model, self.model.coordinate_names
        tau = per_name(model, names, lambda k: f"tau_{k}", unit=force_along)
        # v of eq. (8) is a force added to τ (eq. 7a): ‖v‖ in τ's units (N and N m: mixed on the Mecanum)
        return (*per_name(model, names, lambda k: f"r_{k}", unit=per_second), *tau,
                *per_name(model, names, lambda k: f"f_hat_{k}", unit=force_along), norm_of("v_norm", tau),
                scalar("norm_W"), scalar("norm_V"))

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: Mechanical) -> Array:
        e, _, r, _ = self.errors(y, ref)
        U = plant.kinetic_metric(plant.measured(y)[0], r) + self.Kp * jnp.sum(e * e)  # eq. (12), the true M
        U = U + ideal_weight_term(self.ideal_W, c["W"], self.Gamma_W)
        return U + ideal_weight_term(self.ideal_V, c["V"], self.Gamma_V) if self.learn_V else U
