"""Computed torque with the controller's model, and the same law handed the truth (a labelled oracle).

    ν_r, ν̇_r = task(q, ν, reference)                      (``TaskLoop``: Kanayama, or q̇_d + Λe)
    r = ν_r − ν
    τ = M̂(q)(ν̇_r + K_v r) + Ĉ(q, ν)ν_r + ĝ(q) + F̂(ν)      (Slotine & Li 1991, *Applied Nonlinear Control*,
                                                           eq. 9.46 with the reference velocity of eq. 9.40)
    u = B̂(q)⁻¹ τ

M̂, Ĉ, ĝ, F̂ and B̂ are the controller's model (``controller.model.*``) through the plant's ``Mechanical``
capability (``reference_force`` at the model's θ̂), as Drake's ``InverseDynamicsController`` is handed "the
model of the plant for control". On a nonholonomic robot ν are its reduced velocities (Fierro & Lewis 1998
eq. 6) and the task is Kanayama's, so the law is the reduced-dynamics computed torque of their eq. 17.

With the exact model and no disturbance the closed loop is M ṙ + (C + M K_v) r = 0: with Ṁ − 2C skew,
V = ½ rᵀ M r has V̇ = −rᵀ M K_v r ≤ 0 (Slotine & Li 1991, §9.2), and on a fully actuated plant r → 0
gives e → 0 at the rate Λ. A wrong model leaves M ṙ + (C + M K_v) r = Δτ(q, ν, ν_r, ν̇_r) + τ_d: a bounded
residual error, which the adaptive and neural laws set out to remove.

``computed-torque-oracle`` is the same law whose model *is* the simulated plant, rebuilt with every
perturbation of ``plant.*``: a non-deployable reference of what perfect knowledge of M, C, g, F buys (the
disturbance τ_d stays unknown). It is the one controller allowed to read the truth (``reads_truth``). Its step
is computed torque's, so the engine runs it as that class (``Controller.as_run``): the two laws on one robot are
one compiled program.

``feedforward.enabled = false`` keeps only M̂ K_v r (a PD loop on r through the model's inertia): the
ablation that shows what the model's feed-forward is worth.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack._ops.smallmat import mm
from neurotrack.controllers.base import Controller, norm
from neurotrack.controllers.declared import forces, norm_of, per_velocity
from neurotrack.controllers.requirements import Requires
from neurotrack.controllers.task_loop import TaskLoop
from neurotrack.description import param, system
from neurotrack.plants.capabilities import Mechanical
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal
from neurotrack.tasks.demands import error_signals

Array = jax.Array


@register("controller", "computed-torque")
@system
class ComputedTorque(TaskLoop, Controller):
    """The plant's task + computed torque on ν_r with the controller's model (Slotine & Li 1991, eq. 9.46)."""

    Kv: float = param(10.0, key="gains.Kv", check="nonneg", doc="velocity-error gain K_v (K_v·I), 1/s")
    feedforward: bool = param(True, key="feedforward.enabled",
                              doc="M̂ν̇_r + Ĉν_r + ĝ + F̂ on or off (off: M̂K_v r alone); traced")

    requires = Requires(mechanical=True, velocity_actuated=True, task=True)
    reads_model_dynamics = True
    classical = True
    ablations = {"feedforward-off": ("controller.feedforward.enabled=false",)}

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        return {}

    def force(self, q: Array, nu: Array, nu_r: Array, nu_r_dot: Array) -> tuple[Array, Array]:
        """(τ, r): the computed torque of the model and the velocity error it acts on."""
        model: Mechanical = self.model
        r = nu_r - nu
        on = jnp.asarray(self.feedforward, float)  # a leaf, not a Python branch: one program for both
        feedback = mm(model.inertia_matrix(q), self.Kv * r)
        return on * model.reference_force(q, nu, nu_r, nu_r_dot) + feedback, r

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        q, nu, d = self.demands(y, ref)
        tau, r = self.force(q, nu, d.nu_r, d.nu_r_dot)
        names = self.model.velocity_names
        signals = {**{f"nu_r_{n}": d.nu_r[i] for i, n in enumerate(names)},
                   **{f"r_{n}": r[i] for i, n in enumerate(names)},
                   **{f"e{i + 1}": d.error[i] for i in range(d.error.shape[0])},
                   **{n: tau[i] for i, n in enumerate(self.model.force_names)}, "norm_r": norm(r)}
        return self.model.input_for(q, tau), {}, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        model, r = self.model, per_velocity(self.model, "r_")
        return (*per_velocity(model, "nu_r_", "command"), *r, *error_signals(model), *forces(model),
                norm_of("norm_r", r))

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: Mechanical) -> Array:
        """½ rᵀ M r with the true M (a diagnostic): non-increasing with the exact model and no disturbance."""
        q, nu, d = self.demands(y, ref)
        return plant.kinetic_metric(q, d.nu_r - nu)


@register("controller", "computed-torque-oracle")
@system
class ComputedTorqueOracle(ComputedTorque):
    """ORACLE, not deployable: computed torque whose model is the true simulated plant (``reads_truth``)."""

    reads_truth = True
    runs_as = ComputedTorque  # the same step on another model: one compiled program with computed torque's
