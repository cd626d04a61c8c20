"""Kinematic controller + MLP computed-torque controller with online tuning (003; Fierro & Lewis 1998).

    v_c = Kanayama(e_p; K1, K2, K3)                              # eq. (15)
    e_c = v_c − ν                                                # eq. (16)
    x   = [v_c, v̇_c, ν]                                          # eq. (19), v̇_c exact (forward mode)
    τ̄   = K4 e_c + Ŵᵀσ(V̂ᵀx) − γ,   γ = −K_z (‖Ẑ‖_F + Z_B) e_c       # eq. (20), F&L's robust term
    τ   = B̄⁻¹ τ̄
    Ŵ', V̂' by Lewis' augmented laws with e-modification          # eq. (11)–(12)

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
from neurotrack.controllers.kanayama_outer import KanayamaOuterLoop
from neurotrack.description import option, param, system
from neurotrack.errors import ConfigError
from neurotrack.networks.mlp import lewis_rates, mlp_forward
from neurotrack.plants.diffdrive import DiffDrive, wheel_torques
from neurotrack.references.base import RefView
from neurotrack.registry import register

Array = jax.Array


@register("controller", "mlp-computed-torque")
@system
class MLPComputedTorque(KanayamaOuterLoop, Controller):
    """Kanayama outer loop, 6-n-2 sigmoid MLP computed torque with Lewis' tuning laws (003)."""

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
    W0: Array = param((), key="network.W0", doc="initial Ŵ (n_hidden x 2); empty: zeros")
    V0: Array = param((), key="network.V0", doc="initial V̂ (6 x n_hidden); empty: seeded uniform")
    n_hidden: int = option(8, key="network.n_hidden", check="positive", doc="hidden units (paper: 8)")
    augmented: bool = option(True, key="network.augmented", doc="Lewis' σ̂'V̂ᵀx correction term")
    ideal_W: Array = param((), key="lyapunov.ideal_W", doc="ideal output weights, if known (tests)")
    ideal_V: Array = param((), key="lyapunov.ideal_V", doc="ideal hidden weights, if known (tests)")
    lyapunov_terms: str = option("full", key="lyapunov.terms", choices=("full", "velocity"))

    plant_kinds = ("diffdrive",)
    reference_keys = ("pose", "vel")
    model_keys = ("wheel_radius", "half_axle")
    n_in = 6
    learned = ("W", "V")
    ablations = {
        "learning-off": ("controller.gains.F=0.0", "controller.gains.G=0.0"),
        "network-removed": ("controller.network.enabled=false",),
        "robust-off": ("controller.gains.Kz=0.0",),
        "baseline": ("controller.gains.F=0.0", "controller.gains.G=0.0", "controller.network.enabled=false"),
    }

    def validate(self, where: str) -> None:
        if self.n_hidden < 1:
            raise ConfigError(f"{where}.network.n_hidden: must be >= 1, got {self.n_hidden}")
        for name, key, shape in (("W0", "network.W0", (self.n_hidden, 2)),
                                 ("V0", "network.V0", (self.n_in, self.n_hidden)),
                                 ("ideal_W", "lyapunov.ideal_W", (self.n_hidden, 2)),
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
        W0 = jnp.asarray(self.W0, float) if jnp.size(self.W0) else jnp.zeros((self.n_hidden, 2))
        return {"W": W0, "V": V0}

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        q, nu = y["q"], y["nu"]
        v_c, v_c_dot, e_p = self.commanded(q, nu, ref)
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
        tau = wheel_torques(tau_bar, self.model.wheel_radius, self.model.half_axle)
        signals = {
            "v_c": v_c[0], "omega_c": v_c[1], "ec_v": e_c[0], "ec_omega": e_c[1],
            "e1": e_p[0], "e2": e_p[1], "e3": e_p[2],
            "f_hat_v": f_hat[0], "f_hat_omega": f_hat[1],
            "norm_W": norm(W), "norm_V": norm(V),
        }
        return tau, {"W": Wdot, "V": Vdot}, signals

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: DiffDrive) -> Array:
        q, nu = y["q"], y["nu"]
        v_c, _, e_p = self.commanded(q, nu, ref)
        e_c = v_c - nu
        V = 0.5 * (plant.mass * e_c[0] ** 2 + plant.inertia * e_c[1] ** 2)
        if self.lyapunov_terms == "full":
            V = V + self.kinematic_lyapunov(e_p)
        return V + ideal_weight_term(self.ideal_W, c["W"], self.F) + ideal_weight_term(self.ideal_V, c["V"], self.G)
