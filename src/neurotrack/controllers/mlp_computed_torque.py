"""Kinematic controller + MLP computed-torque controller with online tuning (de Oliveira, De Pieri & Lages 2000,
after Fierro & Lewis 1998; docs/papers.md).

    v_c = task(q, ν, reference)        Kanayama(e_p; K1, K2, K3) on a unicycle           # eq. (15)
    e_c = v_c − ν                                                                         # eq. (16)
    x   = [v_c, v̇_c, ν]                                          # eq. (19), v̇_c exact (forward mode)
    τ̄   = K4 e_c + Ŵᵀσ(V̂ᵀx) − γ,   γ = −K_z (‖Ẑ‖_F + Z_B) e_c       # eq. (20), F&L's robust term
    τ   = B̂⁻¹ τ̄                        (the model's input map: B̄⁻¹ of the differential drive)
    Ŵ', V̂' by Lewis' augmented laws with e-modification          # eq. (11)–(12)

*On any plant.* The law is Lewis' neural computed torque on the velocities ν of a mechanical plant
whose inputs reach every velocity; the task comes with the plant (``tasks.demands``): Kanayama's law
mapped into ν on a unicycle (the paper's robot, or the wheel-space differential drive), and on a fully
actuated plant the reference velocity v_c = q̇_d + Λe (``gains.Lambda``), so e_c = ė + Λe is Lewis'
filtered error r and the law is the book's controller τ = K_v r + Ŵᵀσ(V̂ᵀx) − v (Lewis, Jagannathan &
Yeşildirek 1999, ch. 4) with x = [q̇_d + Λe, q̈_d + Λė, q̇] in place of the book's [e, ė, q_d, q̇_d, q̈_d].

Lyapunov candidate (Appendix A, in Fierro & Lewis' form):
V = ½(e1² + e2²) + (1 − cos e3)/K2 + ½ e_cᵀ M̄ e_c [+ ½tr(W̃ᵀW̃)/F + ½tr(ṼᵀṼ)/G when ideal weights are
given]. M̄ is the true inertia: a diagnostic, never used by the law. The law's model of the robot is its
geometry (r, L) alone; mass, inertia, friction and the disturbance are what the network learns.
``lyapunov_terms = "velocity"`` keeps only the velocity-loop part V1 (F&L's eq. for the e_c dynamics).

``network.enabled = false`` removes the network's output term f̂ from τ̄ (and stops its learning): a traced
switch, so the law with and without its network share one compiled (vmappable) program. The laws' own
e-modification κ is the paper's leakage (no ``leakage.*`` table here).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.controllers.base import Controller, ideal_weight_term, norm
from neurotrack.controllers.declared import per_name, per_velocity, scalar
from neurotrack.controllers.requirements import Requires
from neurotrack.controllers.task_loop import TaskLoop
from neurotrack.description import option, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.networks.mlp import lewis_rates, mlp_forward
from neurotrack.plants.capabilities import Mechanical
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal, force_along
from neurotrack.tasks.demands import error_signals

Array = jax.Array


@register("controller", "mlp-computed-torque")
@system
class MLPComputedTorque(TaskLoop, Controller):
    """The plant's task, (3m)-n-m sigmoid MLP computed torque with Lewis' tuning laws (de Oliveira et al. 2000;
    m = dim ν)."""

    K4: float = param(0.5, key="gains.K4", check="nonneg", doc="velocity-loop gain (K4·I)")
    F: float = param(1e-3, key="gains.F", check="nonneg", doc="output-layer learning rate (F·I)")
    G: float = param(5e-3, key="gains.G", check="nonneg", doc="hidden-layer learning rate (G·I)")
    kappa: float = param(1e-2, key="gains.kappa", check="nonneg", doc="e-modification κ")
    Kz: float = param(0.0, key="gains.Kz", check="nonneg", doc="robust term gain (paper gives none)")
    ZB: float = param(0.0, key="gains.ZB", check="nonneg", doc="bound on the ideal weights' norm")
    slope: float = param(1.0, key="network.slope", check="positive", doc="sigmoid slope a")
    enabled: bool = param(True, key="network.enabled",
                          doc="f̂ in τ̄ on or off (off: PD + kinematic law); traced, so on and off batch together")
    init_scale: float = param(0.5, key="network.init_scale", check="nonneg",
                              doc="V̂(0) ~ U(−s, s), Ŵ(0) = 0")
    seed: int = param(0, key="network.seed", doc="seed of V̂(0)")
    W0: Array = param((), key="network.W0", doc="initial Ŵ (n_hidden x m); empty: zeros")
    V0: Array = param((), key="network.V0", doc="initial V̂ (3m x n_hidden); empty: seeded uniform")
    n_hidden: int = option(8, key="network.n_hidden", check="positive", doc="hidden units (paper: 8)")
    augmented: bool = option(True, key="network.augmented", doc="Lewis' σ̂'V̂ᵀx correction term")
    ideal_W: Array = param((), key="lyapunov.ideal_W", doc="ideal output weights, if known (tests)")
    ideal_V: Array = param((), key="lyapunov.ideal_V", doc="ideal hidden weights, if known (tests)")
    lyapunov_terms: str = option("full", key="lyapunov.terms", choices=("full", "velocity"))

    requires = Requires(mechanical=True, velocity_actuated=True, task=True)
    learned = ("W", "V")
    ablations = {
        "learning-off": ("controller.gains.F=0.0", "controller.gains.G=0.0"),
        "network-removed": ("controller.network.enabled=false",),
        "robust-off": ("controller.gains.Kz=0.0",),
        "baseline": ("controller.gains.F=0.0", "controller.gains.G=0.0", "controller.network.enabled=false"),
    }

    @property
    def n_out(self) -> int:
        """m = dim ν of the model: the network's outputs (2 on the paper's robot)."""
        return self.model.n_velocities

    @property
    def n_in(self) -> int:
        return 3 * self.n_out

    def validate(self, where: str) -> None:
        if self.n_hidden < 1:
            raise ConfigError(f"{where}.network.n_hidden: must be >= 1, got {self.n_hidden}")

    def check_model(self, where: str) -> None:
        m = self.n_out
        for name, key, shape in (("W0", "network.W0", (self.n_hidden, m)),
                                 ("V0", "network.V0", (self.n_in, self.n_hidden)),
                                 ("ideal_W", "lyapunov.ideal_W", (self.n_hidden, m)),
                                 ("ideal_V", "lyapunov.ideal_V", (self.n_in, self.n_hidden))):
            value = np.asarray(getattr(self, name))  # numpy: a shape check dispatches no JAX program
            if value.size and value.shape != shape:
                raise ConfigError(f"{where}.{key}: expected shape {shape[0]}x{shape[1]}, got "
                                  f"{'x'.join(map(str, value.shape))}")

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        if jnp.size(self.V0):
            V0 = jnp.asarray(self.V0, float)
        else:
            key = jax.random.PRNGKey(self.seed)
            V0 = self.init_scale * jax.random.uniform(key, (self.n_in, self.n_hidden), minval=-1.0, maxval=1.0)
        W0 = jnp.asarray(self.W0, float) if jnp.size(self.W0) else jnp.zeros((self.n_hidden, self.n_out))
        return {"W": W0, "V": V0}

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        q, nu, d = self.demands(y, ref)
        v_c, v_c_dot, e_p = d.nu_r, d.nu_r_dot, d.error
        e_c = v_c - nu
        x = jnp.concatenate([v_c, v_c_dot, nu])
        W, V = c["W"], c["V"]
        f_hat, s, ds = mlp_forward(W, V, x, self.slope)
        Wdot, Vdot = lewis_rates(W, V, x, e_c, s, ds, self.F, self.G, self.kappa, self.augmented)
        on = jnp.asarray(self.enabled, float)   # a leaf, not a Python branch: one program for both runs
        f_hat = on * f_hat
        Wdot, Vdot = on * self.law_rate("W", Wdot), on * self.law_rate("V", Vdot)
        z_norm = jnp.sqrt(jnp.sum(W**2) + jnp.sum(V**2))  # ‖Ẑ‖_F of blockdiag(Ŵ, V̂)
        gamma = -self.Kz * (z_norm + self.ZB) * e_c
        tau_bar = self.K4 * e_c + f_hat - gamma
        tau = self.model.input_for(q, tau_bar)
        names = self.model.velocity_names
        signals = {
            **{f"{n}_c": v_c[i] for i, n in enumerate(names)}, **{f"ec_{n}": e_c[i] for i, n in enumerate(names)},
            **{f"e{i + 1}": e_p[i] for i in range(e_p.shape[0])},
            **{f"f_hat_{n}": f_hat[i] for i, n in enumerate(names)},
            "norm_W": norm(W), "norm_V": norm(V),
        }
        return tau, {"W": Wdot, "V": Vdot}, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        model = self.model
        return (*per_name(model, model.velocity_names, lambda n: f"{n}_c", "command"),
                *per_velocity(model, "ec_"), *error_signals(model), *per_velocity(model, "f_hat_", unit=force_along),
                scalar("norm_W"), scalar("norm_V"))

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: Mechanical) -> Array:
        q, nu, d = self.demands(y, ref)
        V = plant.kinetic_metric(q, d.nu_r - nu)   # ½ e_cᵀ M e_c with the true M: a diagnostic
        if self.lyapunov_terms == "full":
            V = V + d.lyapunov
        return V + ideal_weight_term(self.ideal_W, c["W"], self.F) + ideal_weight_term(self.ideal_V, c["V"], self.G)
