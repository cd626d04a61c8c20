"""Computed torque with the controller's model plus a nonlinear disturbance observer that cancels what the model
leaves out (Chen, Ballance, Gawthrop & O'Reilly 2000, *A nonlinear disturbance observer for robotic
manipulators*, IEEE TIE 47(4):932–938; the paper's pages were not available here, so its structure is cited,
not its equation numbers), in the generalised-momentum form of De Luca & Mattone (ICRA 2003).

*The plant and what is estimated.* In the sign of ``Mechanical`` the plant is M ν̇ + Cν + g + F + τ_d = B u.
Written with the controller's model M̂, ĥ = Ĉν + ĝ + F̂ (``bias_force``) and the applied force τ = B̂ u,

    M̂(q) ν̇ + ĥ(q, ν) + d = τ,      d = τ_d + (M − M̂)ν̇ + (h − ĥ)                          (1)

d is the lumped disturbance: τ_d, plus whatever the model gets wrong. With the exact model d = τ_d.

*Chen's observer.* The basic observer ḋ̂ = L(d − d̂) = L(τ − M̂ν̇ − ĥ − d̂) needs ν̇. Chen et al. remove it with
an auxiliary state z = d̂ − p(q, ν) whose p has ṗ = −L M̂ ν̇ along the motion (their sign of d is ours negated:
τ_d on the input side, so their p and z are ours negated too); then

    d̂ = z + p(q, ν),      ż = −L z + L(τ − ĥ − p) − (∂p/∂q) q̇                                  (2)

holds no ν̇ (Chen et al. take p a function of q̇ alone, so the ∂p/∂q term does not arise there). Their
general gain is L = X⁻¹M̂⁻¹(q) with p = −X⁻¹ν for a constant X: then L M̂ = X⁻¹ is constant, ṗ = −X⁻¹ν̇ holds for any M̂(q)
and the error dynamics are ė = ḋ − X⁻¹M̂⁻¹(q) e (e = d − d̂), convergent for constant d with X = (1/ℓ)I
(V = ½eᵀe, V̇ = −ℓ eᵀM̂⁻¹e). But that ℓ is in units of inertia per second and its rate ℓ/λ(M̂) differs
by the plant, the channel and the pose (the arm's M̂ has eigenvalues from 0.15 to 12 kg m² as q2 moves, the
Mecanum platform's mass and yaw inertia differ sixteen-fold), so no one default suits every plant, and it
needs M̂⁻¹ in the loop.

*The choice here: p = −ℓ M̂(q)ν* (ℓ > 0 a bandwidth in 1/s). Then L = ℓI, ∂p/∂ν = −ℓM̂ gives ṗ = −ℓM̂ν̇ −
ℓṀ̂ν, the ∂p/∂q q̇ = −ℓṀ̂ν term stays in the z law, and (2) becomes

    d̂ = z − ℓ M̂(q) ν,      ż = ℓ(τ − ĥ(q, ν) + Ṁ̂(q, q̇)ν − d̂)                                   (3)

Check: ḋ̂ = ż − ℓ(M̂ν̇ + Ṁ̂ν) = ℓ(τ − ĥ − M̂ν̇ − d̂) = ℓ(d − d̂) by (1), so

    ė = ḋ − ℓ e                                                                                (4)

on every plant and in every channel, whatever the controller does: d̂ converges to a constant d as
1 − e^{−ℓt} (95 % in 3/ℓ) and follows a varying one with the lag of a first-order filter at ℓ. M̂ν is the
model's generalised momentum, and (3) is De Luca & Mattone's momentum residual (ICRA 2003) read as Chen's
observer; on a plant with constant M̂ (the unicycles, the Mecanum platform) it *is* Chen's L = X⁻¹M̂⁻¹ with
X = (ℓM̂)⁻¹. No inverse of M̂ appears: Ṁ̂ν is the forward-mode derivative of M̂(q)ν along q̇, with q̇ = ν on a
fully actuated plant and q̇ = S(q)ν on a nonholonomic one. d̂(0) = 0: z(0) = ℓ M̂(q₀)ν₀.

*The control law.* Computed torque on the task's ν_r (``ComputedTorque.force``, Slotine & Li 1991 eq. 9.46)
plus the estimate, which cancels d in (1):

    τ = M̂(ν̇_r + K_v r) + Ĉν_r + ĝ + F̂ + d̂,     u = B̂⁻¹ τ                                      (5)

With the exact model, M ṙ + (C + M K_v) r = e: the computed-torque loop driven by the observer's error (4),
a cascade that converges to r = 0 for constant d (for a varying d, r stays within a multiple of sup‖ḋ‖/ℓ).
With a wrong M̂, d also holds (M − M̂)ν̇, and ν̇ depends on τ and so on d̂: the loop through d̂ is
ḋ̂ = −ℓ M̂M⁻¹ d̂ + ℓ(the rest of d), which settles at the rates ℓ·eig(M̂M⁻¹) rather than ℓ (positive for any
positive definite M̂ and M: M̂M⁻¹ is similar to M^{−½}M̂M^{−½}).

*The force the observer is told.* τ in (3) is the force the law commands, before the plant's actuator limits:
the controller does not know the true limits, and in continuous mode it is the same τ the plant receives at
every RK4 stage (in sampled mode, the τ of the period's sample, held). Where the plant saturates the
command, the difference is attributed to d and fed back (wind-up): keep ℓ modest on a plant that saturates.

``observer.enabled = false`` (ablation ``observer-off``) drops d̂ from (5) while the observer keeps running (its
d̂ is still recorded): plain computed torque with the same model, the baseline the observer is measured
against. The z law is a ``learned`` rate (through ``law_rate``), so the suite's mutation hook flips it
(the observer then diverges) or freezes it (d̂ = z₀ − ℓM̂ν is a damping term, not an estimate).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack._ops.smallmat import mm
from neurotrack.controllers.base import norm
from neurotrack.controllers.computed_torque import ComputedTorque
from neurotrack.controllers.declared import forces, norm_of, per_velocity
from neurotrack.description import param, system
from neurotrack.plants.capabilities import Mechanical, Nonholonomic, Unicycle
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal, force_along
from neurotrack.tasks.demands import error_signals
from neurotrack.tasks.unicycle import pose_rate

Array = jax.Array


def coordinate_rate(model: Mechanical, q: Array, nu: Array) -> Array:
    """q̇ from the measured ν: S(q)ν on a nonholonomic plant (the unicycle's written out), ν otherwise."""
    if isinstance(model, Unicycle):
        return pose_rate(q[2], model.body_twist(nu))
    if isinstance(model, Nonholonomic):
        return mm(model.kinematics_matrix(q), nu)
    return nu


def momentum(model: Mechanical, q: Array, nu: Array) -> tuple[Array, Array]:
    """(M̂(q)ν, Ṁ̂(q, q̇)ν): the model's generalised momentum and the rate of its inertia along the motion."""
    return jax.jvp(lambda qq: mm(model.inertia_matrix(qq), nu), (q,), (coordinate_rate(model, q, nu),))


@register("controller", "computed-torque-dob")
@system
class ComputedTorqueDOB(ComputedTorque):
    """Computed torque with the controller's model + a nonlinear disturbance observer (Chen et al. 2000)."""

    L_obs: float = param(20.0, key="gains.L_obs", check="nonneg",
                         doc="observer bandwidth ℓ, 1/s: ḋ̂ = ℓ(d − d̂) on every plant (0: no observer)")
    observer: bool = param(True, key="observer.enabled",
                           doc="d̂ in the control law on or off (off: the observer still runs); traced")

    learned = ("z",)
    ablations = {**ComputedTorque.ablations, "observer-off": ("controller.observer.enabled=false",)}

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        """z(0) = ℓ M̂(q₀)ν₀: the estimate starts at d̂(0) = 0."""
        q, nu = self.model.measured(y0)
        return {"z": self.L_obs * momentum(self.model, q, nu)[0]}

    def estimate(self, z: Array, q: Array, nu: Array) -> tuple[Array, Array]:
        """(d̂, Ṁ̂ν): d̂ = z − ℓM̂ν of eq. (3)."""
        p, mdot_nu = momentum(self.model, q, nu)
        return z - self.L_obs * p, mdot_nu

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        model: Mechanical = self.model
        q, nu, d = self.demands(y, ref)
        d_hat, mdot_nu = self.estimate(c["z"], q, nu)
        tau_ct, r = self.force(q, nu, d.nu_r, d.nu_r_dot)
        tau = tau_ct + jnp.asarray(self.observer, float) * d_hat              # eq. (5)
        z_dot = self.L_obs * (tau - model.bias_force(q, nu) + mdot_nu - d_hat)  # eq. (3)
        names = model.velocity_names
        signals = {**{f"nu_r_{n}": d.nu_r[i] for i, n in enumerate(names)},
                   **{f"r_{n}": r[i] for i, n in enumerate(names)},
                   **{f"e{i + 1}": d.error[i] for i in range(d.error.shape[0])},
                   **{n: tau[i] for i, n in enumerate(model.force_names)},
                   **{f"d_hat_{n}": d_hat[i] for i, n in enumerate(names)}, "norm_r": norm(r)}
        return model.input_for(q, tau), {"z": self.law_rate("z", z_dot)}, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        model, r = self.model, per_velocity(self.model, "r_")
        return (*per_velocity(model, "nu_r_", "command"), *r, *error_signals(model), *forces(model),
                *per_velocity(model, "d_hat_", unit=force_along), norm_of("norm_r", r))
