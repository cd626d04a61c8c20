"""Slotine–Li adaptive control behind the plant's task: computed torque whose parameters are estimated online.

    ν_r, ν̇_r = task(q, ν, reference)                  (``TaskLoop``: Kanayama, or q̇_d + Λe)
    s  = ν_r − ν                                      (the sign of ``computed-torque``'s r; the book's s = ν − ν_r)
    τ  = Y(q, ν, ν_r, ν̇_r) θ̂ + K_D s                 (Slotine & Li 1991, *Applied Nonlinear Control*, eq. 9.43)
    θ̂' = Γ Yᵀ s                                       (eq. 9.45; the book's −ΓYᵀs with its s = ν − ν_r)
    u  = B̂(q)⁻¹ τ

(Slotine & Li 1987, "On the adaptive control of robot manipulators", IJRR 6(3); the book's §9.2.)
Y θ = M ν̇_r + C(q, ν)ν_r + g + F(ν) is linear in the plant's base parameters θ, and Y is the model's
``Mechanical.reference_regressor``: the jacobian of the plant's own equations in θ, so no plant's regressor is
written here. θ̂(0) is ``adaptation.theta0_scale`` times the θ of the controller's model (``controller.model.*``),
or ``adaptation.theta0`` given outright.

*Why it works.* With s = ν_r − ν the plant gives M ṡ + C s = Y θ − τ, so the law leaves
M ṡ + (C + K_D) s = Y θ̃ with θ̃ = θ − θ̂. For V = ½ sᵀ M s + ½ θ̃ᵀ Γ⁻¹ θ̃ (eq. 9.44) and Ṁ − 2C skew,
V̇ = −sᵀ K_D s + θ̃ᵀ(Yᵀ s − Γ⁻¹ θ̂') = −sᵀ K_D s ≤ 0: the adaptation law is the one that cancels the cross
term. So s → 0 (Barbalat), e → 0 at the task's rate on a fully actuated plant, and θ̂ → θ where the reference
excites the plant persistently (on the parameters Y sees: θ̂ only learns what the motion reveals).

*K_D.* ``gains.KD_form = "inertia"`` (the default) makes K_D(q) = KD · M̂(q), M̂ the model's inertia at the
model's own θ (not θ̂, which may wander out of the physical set): KD is then a rate in 1/s whatever the
plant's scale (a 0.4 kg m² wheel or a 10 kg m² arm), and at θ̂ = θ̂(0) the law *is* ``computed-torque`` with
K_v = KD. The proof only asks K_D(q) symmetric positive definite and bounded, which M̂(q) is.
``"identity"`` is the book's constant K_D = KD·I in force units.

*Γ.* ``gains.Gamma`` is diag(Γ): a scalar or one value per base parameter (``base_parameter_names``), in
θ²/(force·velocity·s); 0 freezes an estimate (its V term is dropped: ``weighted_sq``), so ``adaptation-off``
(Γ = 0) is computed torque with the model's θ. Γ has the units of θ², so no one value suits every plant;
the default 0.1 is one that stays bounded on every bundled plant (1 drives the Mecanum robot's reflected
inertia, θ = 0.0027 kg m² behind a regressor column of ≈ 4/r² = 1600, to 100 within 20 s and its voltages
into saturation, where no adaptive law's proof holds; with 0.1 it settles near 0.8 in 120 s, taking up the
per-wheel friction that no θ of the model describes: bounded, not identified); a scenario sets its own
(arm-slotine-li: 10).

*Projection.* ``projection.enabled`` keeps θ̂ in the box [θ_min, θ_max] (``projection.theta_min`` /
``theta_max``, one bound per parameter, empty for no bound on that side; inf for no upper bound on one entry,
a large negative number for no lower bound, as a setting may not be −inf): on a face the rate pointing out
is removed (``networks.projection.project_box_rate``, the gradient projection of Ioannou & Sun 1996, *Robust
Adaptive Control*). With θ in the box this only adds θ̃ᵢ·(removed)ᵢ/Γᵢ ≤ 0 to V̇, so the proof stands.
RK4 overshoots the exact switch by ≈ dt·|θ̂'| in the step that reaches a face (0.03 on the arm's friction
estimates); ``projection.barrier_rate`` = k makes the faces attractive instead (θ̂ nears a bound at most at
rate k, and a crossed one pulls back), which keeps it inside for k·dt ≤ 1 and keeps the proof while θ lies
farther from the face than θ̂.

Lyapunov candidate (``lyapunov``): V above with the *true* M and θ (the truth the loop hands the diagnostic),
non-increasing with no disturbance in continuous time (exactly: V̇ = −sᵀK_D s). On a unicycle it is the
velocity loop's V: the kinematic task's own term is not part of it.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack._ops.smallmat import mm
from neurotrack.controllers.base import Controller, norm, weighted_sq
from neurotrack.controllers.declared import forces, norm_of, per_velocity
from neurotrack.controllers.requirements import Requires
from neurotrack.controllers.task_loop import TaskLoop
from neurotrack.description import option, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.networks.projection import project_box_rate
from neurotrack.plants.capabilities import Mechanical
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal
from neurotrack.tasks.demands import error_signals

Array = jax.Array


@register("controller", "slotine-li")
@system
class SlotineLi(TaskLoop, Controller):
    """The plant's task + Slotine–Li adaptive computed torque, θ̂' = ΓYᵀs (Slotine & Li 1991, eq. 9.43–9.45)."""

    KD: float = param(10.0, key="gains.KD", check="nonneg",
                      doc="K_D: 1/s with KD_form = inertia (K_D = KD·M̂(q)); force/velocity with identity")
    KD_form: str = option("inertia", key="gains.KD_form", choices=("inertia", "identity"),
                          doc="inertia: K_D(q) = KD·M̂(q) at the model's θ (plant-scale free); identity: KD·I")
    Gamma: Array = param(0.1, key="gains.Gamma", check="nonneg",
                         doc="Γ = diag(Gamma): scalar or one per base parameter; 0 freezes that estimate")
    theta0_scale: float = param(1.0, key="adaptation.theta0_scale", check="nonneg",
                                doc="θ̂(0) = scale · θ of the controller's model (1: start at the model's belief)")
    theta0: Array = param((), key="adaptation.theta0", doc="θ̂(0) outright, one per base parameter; empty: scaled")
    projection: bool = param(False, key="projection.enabled",
                             doc="keep θ̂ in [theta_min, theta_max] (the outward rate removed on a face); traced")
    theta_min: Array = param((), key="projection.theta_min",
                             doc="lower bound per base parameter (a large negative number: none); empty: none at all")
    theta_max: Array = param((), key="projection.theta_max", doc="upper bound per base parameter (inf: none); "
                             "empty: no upper bounds", allow_inf=True)
    barrier_rate: float = param(np.inf, key="projection.barrier_rate", check="positive", allow_inf=True,
                                doc="inf: the exact projection; k (1/s): faces attractive at rate k (k·dt ≤ 1)")

    requires = Requires(mechanical=True, velocity_actuated=True, task=True)
    reads_model_dynamics = True  # Y reads the model's geometry, θ̂(0) and M̂ its θ
    classical = True
    learned = ("theta_hat",)
    ablations = {"adaptation-off": ("controller.gains.Gamma=0.0",)}

    @property
    def n_theta(self) -> int:
        return len(self.model.base_parameter_names)

    def check_model(self, where: str) -> None:
        p, kind = self.n_theta, self.model.kind
        listed = ", ".join(self.model.base_parameter_names)
        # numpy: checking a table is no work for JAX (each eager jnp call dispatches a compiled program)
        for key, value, scalar_ok in (("gains.Gamma", self.Gamma, True), ("adaptation.theta0", self.theta0, False),
                                      ("projection.theta_min", self.theta_min, False),
                                      ("projection.theta_max", self.theta_max, False)):
            v = np.asarray(value)
            if (v.ndim or not scalar_ok) and v.size and v.shape != (p,):
                raise ConfigError(f"{where}.{key}: {'a scalar or ' if scalar_ok else ''}{p} values, one per base "
                                  f"parameter of '{kind}' ({listed}), got {v.size}")
        lo, hi = self.bounds(np)
        names = self.model.base_parameter_names
        if np.any(lo > hi):
            above = ", ".join(n for n, b in zip(names, lo > hi, strict=True) if b)
            raise ConfigError(f"{where}.projection.theta_min: above projection.theta_max for {above}")
        if bool(self.projection):
            theta0 = np.asarray(self.initial_theta())
            outside = [n for n, t, a, b in zip(names, theta0, lo, hi, strict=True) if not a <= t <= b]
            if outside:
                raise ConfigError(f"{where}.projection.enabled: θ̂(0) lies outside [theta_min, theta_max] for "
                                  f"{', '.join(outside)}")

    def bounds(self, xp: Any = jnp) -> tuple[Array, Array]:
        """(θ_min, θ_max) as full vectors (±inf where not bounded), in numpy or jax.numpy (``xp``)."""
        p = self.n_theta
        lo, hi = xp.asarray(self.theta_min, float), xp.asarray(self.theta_max, float)
        return (lo if lo.size else xp.full(p, -xp.inf)), (hi if hi.size else xp.full(p, xp.inf))

    def initial_theta(self) -> Array:
        """θ̂(0): ``adaptation.theta0`` if given, else theta0_scale · θ of the model (its belief)."""
        if np.size(self.theta0):
            return jnp.asarray(self.theta0, float)
        return self.theta0_scale * jnp.asarray(self.model.base_parameters(), float)

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        return {"theta_hat": self.initial_theta()}

    def damping(self, q: Array, s: Array) -> Array:
        """K_D s: KD·M̂(q)s (the model's θ) or KD·s."""
        if self.KD_form == "inertia":
            return self.KD * mm(self.model.inertia_matrix(q), s)
        return self.KD * s

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        model: Mechanical = self.model
        q, nu, d = self.demands(y, ref)
        s = d.nu_r - nu
        theta_hat = c["theta_hat"]
        Y = model.reference_regressor(q, nu, d.nu_r, d.nu_r_dot)  # ∂/∂θ of M ν̇_r + C ν_r + g + F: autodiff
        tau = mm(Y, theta_hat) + self.damping(q, s)                                        # eq. 9.43
        rate = self.law_rate("theta_hat", jnp.asarray(self.Gamma, float) * mm(s, Y))      # eq. 9.45: Γ Yᵀ s
        lo, hi = self.bounds()
        on = jnp.asarray(self.projection, float)  # a leaf, not a Python branch: with and without batch together
        rate = on * project_box_rate(theta_hat, rate, lo, hi, self.barrier_rate) + (1.0 - on) * rate
        names = model.velocity_names
        signals = {**{f"nu_r_{n}": d.nu_r[i] for i, n in enumerate(names)},
                   **{f"s_{n}": s[i] for i, n in enumerate(names)},
                   **{f"e{i + 1}": d.error[i] for i in range(d.error.shape[0])},
                   **{n: tau[i] for i, n in enumerate(model.force_names)}, "norm_s": norm(s),
                   **{f"theta_hat_{n}": theta_hat[i] for i, n in enumerate(model.base_parameter_names)}}
        return model.input_for(q, tau), {"theta_hat": rate}, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        model, s = self.model, per_velocity(self.model, "s_")
        units = model.base_parameter_units
        return (*per_velocity(model, "nu_r_", "command"), *s, *error_signals(model), *forces(model),
                norm_of("norm_s", s),
                *(Signal(f"theta_hat_{n}", units.get(n, ""), "controller") for n in model.base_parameter_names))

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: Mechanical) -> Array:
        """½ sᵀ M s + ½ θ̃ᵀ Γ⁻¹ θ̃ with the true M and θ (eq. 9.44; a diagnostic, never the law's)."""
        q, nu, d = self.demands(y, ref)
        theta_err = jnp.asarray(plant.base_parameters(), float) - c["theta_hat"]
        return plant.kinetic_metric(q, d.nu_r - nu) + 0.5 * weighted_sq(theta_err, jnp.asarray(self.Gamma, float))
