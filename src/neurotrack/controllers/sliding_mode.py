"""Sliding mode control with a boundary layer: computed torque with the controller's model plus a robust term
sized by a stated bound on what that model gets wrong.

    ν_r, ν̇_r = task(q, ν, reference)                      (``TaskLoop``: Kanayama, or q̇_d + Λe)
    s = ν_r − ν                                            (on a fully actuated plant s = ė + Λe: Slotine & Li
                                                            1991, *Applied Nonlinear Control*, §7.1, n = 2)
    τ = M̂ν̇_r + Ĉν_r + ĝ + F̂ + K_D s + K ⊙ sat(s/φ)          (the sliding condition, eq. 7.5, made continuous by
                                                            the boundary layer of §7.2, eq. 7.19; in the
                                                            manipulator form of ch. 9, V = ½ sᵀMs)
    K_i = η + K⁰_i + ρ Σ_j |Y_ij(q, ν, ν_r, ν̇_r) θ̂_j| + d_i,  u = B̂(q)⁻¹ τ

The nominal part is ``computed-torque`` (its feed-forward and its linear term K_D s with K_D = M̂(q) K_v:
inertia-scaled, so that one default K_v fits every plant). sat(x) = clip(x, −1, 1) per velocity; φ is the
layer's width in ν's units (rad/s, m/s), a scalar or one per velocity.

*The bound.* With the true plant M ν̇ + Cν + g + F + τ_d = τ, s obeys

    M ṡ + C s = Δ + τ_d − K_D s − K ⊙ sat(s/φ),    Δ = (M ν̇_r + Cν_r + g + F) − (M̂ν̇_r + Ĉν_r + ĝ + F̂) = Y θ̃

(Y the reference regressor, θ̃ = θ − θ̂: the force is linear in the base parameters). K covers |Δ_i + τ_d,i|
by three stated parts: ``gains.K`` (K⁰, a bound given directly: scalar or per velocity, force units),
``robust.model_error`` (ρ: a relative error of every base parameter, |θ̃_j| ≤ ρ|θ̂_j|, which gives
|Δ_i| ≤ ρ Σ_j |Y_ij θ̂_j| exactly; that sum is ≥ |τ̂_i|, equal when the terms share a sign) and
``robust.disturbance_bound`` (d ≥ |τ_d,i| plus what ρ cannot cover: a parameter the model sets to zero,
such as a friction it does not know, has θ̂_j = 0 and must be bounded here). η > 0 is the reaching margin.

*What the bound guarantees, and the assumption it needs.* With Ṁ − 2C skew (the Christoffel C of the
plant's ``coriolis_bilinear``; Slotine & Li ch. 9), V = ½ sᵀ M s has

    V̇ = sᵀ(Δ + τ_d) − sᵀK_D s − Σ_i K_i s_i sat(s_i/φ_i)
       ≤ −η Σ_{|s_i| ≥ φ_i} |s_i| + Σ_{|s_i| < φ_i} |s_i| (|Δ_i + τ_d,i| − K_i |s_i|/φ_i) − sᵀK_D s

when every |Δ_i + τ_d,i| ≤ K_i − η: the multi-input sliding condition in the metric M, so V decreases
whenever s is outside the layer in every velocity, and s is ultimately bounded in that metric. The
*componentwise* condition s_i ṡ_i ≤ −η|s_i| of eq. 7.5 (each |s_i| reaches φ_i and stays within it) is on
ṡ = M⁻¹(Δ + τ_d − Cs − K_D s − K ⊙ sat(s/φ)), which couples the velocities through M⁻¹ and C s: the bound
gives it when the dynamics decouple (M diagonal, C s = 0), or with K enlarged by what M⁻¹'s off-diagonal
part and C s can add (or the robust term scaled by M̂, K in acceleration units); neither is done here, so for
a general plant the box |s_i| ≤ φ_i is not proved. The tests measure it on the arm instead (|s_i| ≤ φ_i
after the reaching phase). Inside the layer the law is a loop of gain K_D + K/φ (K state-dependent), and on
a fully actuated plant |s_i| ≤ φ_i gives |e_i| ≤ φ_i/Λ once the transient has passed (Slotine & Li §7.2:
the guaranteed precision φ/λ^{n−1}). The bound covers the force, not the input map: B̂ is taken to be B (an
input-gain error needs the gain-margin treatment of Slotine & Li ch. 7).

*Chattering.* A thinner layer (smaller φ) raises the gain K/φ inside it: a smaller error, and an effort
that switches faster — measured as the total variation of the recorded effort per second.

*Defaults.* ρ = 0.2, η = 0.1, φ = 0.05, K_v = 2 and no disturbance bound (d = 0: none is stated). Where a
disturbance dominates the model's forces, K does not cover it and s leaves the layer (diffdrive-wheels' wheel
disturbance): state ``robust.disturbance_bound`` there (docs/baselines.md has the numbers).

``robust.enabled = false`` (the ``robust-off`` ablation) sets K = 0: exactly ``computed-torque`` with the
same K_v and model. No learned state.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.controllers.base import norm
from neurotrack.controllers.computed_torque import ComputedTorque
from neurotrack.controllers.declared import forces, norm_of, per_velocity, scalar
from neurotrack.description import param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.plants.capabilities import Mechanical
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal, force_along
from neurotrack.tasks.demands import error_signals

Array = jax.Array


@register("controller", "sliding-mode")
@system
class SlidingMode(ComputedTorque):
    """Computed torque + K ⊙ sat(s/φ), K from a stated model-error bound (Slotine & Li 1991, §7.1–7.2, ch. 9)."""

    Kv: float = param(2.0, key="gains.Kv", check="nonneg",
                      doc="K_v of the linear term K_D s, K_D = M̂(q)K_v, 1/s (the robust term does the rest)")
    eta: Array = param(0.1, key="gains.eta", check="nonneg",
                       doc="η, the reaching margin of K (force units), scalar or per velocity")
    phi: Array = param(0.05, key="gains.phi", check="positive",
                       doc="φ, the boundary layer's width in ν's units, scalar or per velocity")
    K0: Array = param(0.0, key="gains.K", check="nonneg",
                      doc="a bound on |Δ + τ_d| given directly (force units), scalar or per velocity")
    model_error: float = param(0.2, key="robust.model_error", check="nonneg",
                               doc="ρ: every base parameter within ρ|θ̂_j| of the model's, K ∋ ρ Σ_j |Y_ij θ̂_j|")
    disturbance_bound: Array = param(0.0, key="robust.disturbance_bound", check="nonneg",
                                     doc="d ≥ |τ_d| and the unmodelled forces (force units), scalar or per velocity")
    robust: bool = param(True, key="robust.enabled",
                         doc="the robust term K ⊙ sat(s/φ) on or off; traced (a factor on K: the tests flip it)")

    ablations = {"robust-off": ("controller.robust.enabled=false",)}

    def check_model(self, where: str) -> None:
        n = self.model.n_velocities
        for key, value in (("gains.eta", self.eta), ("gains.phi", self.phi), ("gains.K", self.K0),
                           ("robust.disturbance_bound", self.disturbance_bound)):
            shape = np.shape(value)  # numpy: a shape check dispatches no JAX program
            if shape not in ((), (n,)):
                raise ConfigError(f"{where}.{key}: needs a scalar or {n} values (one per velocity "
                                  f"{', '.join(self.model.velocity_names)}), got shape {shape}")

    def gain(self, q: Array, nu: Array, nu_r: Array, nu_r_dot: Array) -> Array:
        """K = η + K⁰ + ρ Σ_j |Y_ij θ̂_j| + d, one per velocity (force units)."""
        model: Mechanical = self.model
        Y = model.reference_regressor(q, nu, nu_r, nu_r_dot)
        theta = jnp.asarray(model.base_parameters(), float)
        parametric = jnp.sum(jnp.abs(Y * theta[None, :]), axis=1)   # Σ_j |Y_ij θ̂_j| ≥ |τ̂_i|
        n = model.n_velocities
        return jnp.broadcast_to(self.eta + self.K0 + self.disturbance_bound, (n,)) + self.model_error * parametric

    def sliding_force(self, q: Array, nu: Array, nu_r: Array, nu_r_dot: Array
                      ) -> tuple[Array, Array, Array, Array]:
        """(τ, s, K, sat(s/φ)): the nominal computed torque plus the robust term."""
        tau, s = self.force(q, nu, nu_r, nu_r_dot)
        k = jnp.asarray(self.robust, float) * self.gain(q, nu, nu_r, nu_r_dot)
        sat = jnp.clip(s / self.phi, -1.0, 1.0)
        return tau + k * sat, s, k, sat

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        q, nu, d = self.demands(y, ref)
        tau, s, k, _ = self.sliding_force(q, nu, d.nu_r, d.nu_r_dot)
        names = self.model.velocity_names
        layer = jnp.max(jnp.abs(s) / jnp.broadcast_to(self.phi, s.shape))  # ≤ 1: s inside the boundary layer
        signals = {**{f"nu_r_{n}": d.nu_r[i] for i, n in enumerate(names)},
                   **{f"s_{n}": s[i] for i, n in enumerate(names)},
                   **{f"k_{n}": k[i] for i, n in enumerate(names)},
                   **{f"e{i + 1}": d.error[i] for i in range(d.error.shape[0])},
                   **{n: tau[i] for i, n in enumerate(self.model.force_names)},
                   "norm_s": norm(s), "s_over_phi": layer}
        return self.model.input_for(q, tau), {}, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        model, s = self.model, per_velocity(self.model, "s_")
        return (*per_velocity(model, "nu_r_", "command"), *s, *per_velocity(model, "k_", unit=force_along),
                *error_signals(model), *forces(model), norm_of("norm_s", s), scalar("s_over_phi"))
