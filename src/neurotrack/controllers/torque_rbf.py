"""Torque method + parameter adaptation + Gaussian RBF compensator (001, Hoang et al. 2013).

    outer:  e_p = T(θ)(q_r − q),  (v_c, ω_c) = eq. (8),  w_c = eq. (5)
    inner:  e_c = w − w_c                                                      # eq. (15)
            Y_c p = M ẇ_c + C(θ̇) w_c,  ẇ_c exact along the motion (forward mode)  # eq. (17)
            τ    = −K_D e_c + Y_c p̂ + τ_NN                                      # eq. (18), (22)
            τ_NN = −Ŵᵀφ(e_c) − δ e_c/(‖e_c‖ + ε)      (ε = 0: the paper's e_c/‖e_c‖)   # eq. (21)
            p̂'   = −Γ Y_cᵀ e_c,     Ŵ' = Γ_w φ(e_c) e_cᵀ

With d = W*ᵀφ + ε_d these give, for V = ½e_cᵀMe_c + ½p̃ᵀΓ⁻¹p̃ + ½tr(W̃ᵀΓ_w⁻¹W̃) (p̃ = p̂ − p, W̃ = Ŵ − W*),
V̇ = −e_cᵀK_De_c − δ‖e_c‖²/(‖e_c‖ + ε) + e_cᵀε_d: the signs the garbled text loses, fixed by this
Lyapunov argument (NOTES.md §2). The paper's τ_NN = (η+1)Ŵσ with ẇ_i = −η e_c σ_i is this law with
Γ_w = η. ``network.enabled = false`` removes τ_NN as a whole (the RBF and the δ term), the paper's
"without τ_NN" run (figs. 7–8); it is a traced leaf, so both runs share one compiled (vmappable)
program. The controller's model is its geometry (r, b) and the nominal p that p̂(0) is a fraction of
(``controller.model.*``: the masses and inertias it believes); the true M and C reach it only through
p̂'s adaptation.

``leakage.*`` (networks/leakage.py) adds σ-, e-modification (‖e_c‖ as the error) or projection to the Ŵ law,
which has none in the paper; p̂'s law is left as it is.

Lyapunov candidate: the velocity part above (the W̃ term only when ``lyapunov.ideal_W`` is given),
plus V_p = ½‖e_p‖² of eq. (10) when ``lyapunov.terms = "full"``. V_p's rate has the cross terms
−e1 Δv − e3 Δω of the wheel error, so only the velocity part is monotone in general.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.controllers.base import Controller, ideal_weight_term, norm, unit_direction, weighted_sq
from neurotrack.description import option, param, system
from neurotrack.errors import ConfigError
from neurotrack.kinematic.lyapunov_sinc import pose_error, pose_lyapunov, sinc_law, wheel_speeds
from neurotrack.kinematic.unicycle import pose_rate
from neurotrack.networks.leakage import LeakageFields
from neurotrack.networks.rbf import gaussian_rbf, rbf_output, rbf_weight_rate, ring_centres
from neurotrack.plants.diffdrive_wheels import DiffDriveWheels, body_velocity, regressor, yaw_rate
from neurotrack.references.base import RefView
from neurotrack.registry import register

Array = jax.Array


@register("controller", "torque-rbf")
@system
class TorqueRBF(LeakageFields, Controller):
    """Sinc kinematic law, computed torque with p̂ adaptation, Gaussian RBF + robust term (001)."""

    KD: Array = param((5.0, 5.0), key="gains.KD", shape=(2,), check="positive", doc="K_D = diag(KD), N m s")
    k1: float = param(2.0, key="gains.k1", check="positive", doc="outer loop, 1/s")
    k3: float = param(2.0, key="gains.k3", check="positive", doc="outer loop, 1/s")
    delta: float = param(10.0, key="gains.delta", check="nonneg", doc="robust term δ, N m")
    Gamma: Array = param((1.0, 1.0, 1.0), key="gains.Gamma", shape=(3,), check="nonneg",
                         doc="p̂ adaptation Γ = diag(Gamma) (not in the paper: chosen)")
    Gamma_w: float = param(50.0, key="gains.Gamma_w", check="nonneg",
                           doc="RBF weight rate Γ_w (the paper's η, not given: chosen)")
    eps: float = param(0.05, key="robust.eps", check="nonneg",
                       doc="boundary layer of e_c/(‖e_c‖+ε), rad/s; ignored when robust.mode = sign")
    robust_mode: str = option("boundary", key="robust.mode", choices=("boundary", "sign"),
                              doc="boundary: e_c/(‖e_c‖+ε); sign: the paper's e_c/‖e_c‖ (chatters)")
    p0_fraction: float = param(0.6, key="adaptation.p0_fraction", check="nonneg",
                               doc="p̂(0) = fraction · p (paper: 0.6)")
    enabled: bool = param(True, key="network.enabled",
                          doc="τ_NN (RBF and δ term) on or off; traced, so on and off batch together")
    n_nodes: int = option(2, key="network.n_nodes", check="positive", doc="RBF nodes (paper: 2)")
    centres: Array = param((), key="network.centres",
                           doc="n_nodes×2 centres in e_c space, rad/s; [] = a ring of radius spread")
    widths: Array = param((), key="network.widths", doc="n_nodes widths λ_j, rad/s; [] = all width")
    spread: float = param(0.7071067811865476, key="network.spread", check="positive",
                          doc="radius of the default ring of centres (√½: two nodes at ±(0.5, 0.5))")
    width: float = param(1.0, key="network.width", check="positive", doc="default λ_j")
    ideal_W: Array = param((), key="lyapunov.ideal_W", doc="ideal weights W* (n_nodes×2), if known (tests)")
    lyapunov_terms: str = option("full", key="lyapunov.terms", choices=("full", "velocity"))

    plant_kinds = ("diffdrive-wheels",)
    reference_keys = ("pose", "vel")
    model_keys = ("wheel_radius", "half_axle", "com_offset", "mass_platform", "mass_wheel", "inertia_platform",
                  "inertia_wheel", "inertia_motor")
    learned = ("p_hat", "W")
    ablations = {
        "learning-off": ("controller.gains.Gamma_w=0.0",),
        "network-removed": ("controller.gains.Gamma_w=0.0",),   # Ŵ(0) = 0: the RBF term is 0 while Ŵ is
        "robust-off": ("controller.gains.delta=0.0",),
        "adaptation-off": ("controller.gains.Gamma=[0.0, 0.0, 0.0]",),
        "tau-nn-off": ("controller.network.enabled=false",),    # the paper's "without τ_NN": RBF and δ term
        "baseline": ("controller.network.enabled=false", "controller.gains.Gamma=[0.0, 0.0, 0.0]"),
    }

    def validate(self, where: str) -> None:
        self.check_leakage(where)
        n = self.n_nodes
        if n < 1:
            raise ConfigError(f"{where}.network.n_nodes: must be >= 1, got {n}")
        # numpy: checking a table is no work for JAX (each eager jnp call dispatches a compiled program)
        c, lam = np.asarray(self.centres), np.asarray(self.widths)
        if c.size and c.shape != (n, 2):
            raise ConfigError(f"{where}.network.centres: expected {n}x2 (n_nodes rows), got "
                              f"{'x'.join(map(str, c.shape))}")
        if lam.size and (lam.shape != (n,) or not bool(np.all(lam > 0))):
            raise ConfigError(f"{where}.network.widths: expected {n} positive widths, got {lam.tolist()}")
        W = np.asarray(self.ideal_W)
        if W.size and W.size != 2 * n:
            raise ConfigError(f"{where}.lyapunov.ideal_W: expected {n}x2 weights, got {W.size} numbers")

    # -- network geometry ------------------------------------------------------------------------
    def rbf_centres(self) -> Array:
        c = jnp.asarray(self.centres, float)
        return c if c.size else ring_centres(self.n_nodes, self.spread)

    def rbf_widths(self) -> Array:
        lam = jnp.asarray(self.widths, float)
        return lam if lam.size else jnp.full((self.n_nodes,), self.width)

    def features(self, e_c: Array) -> Array:
        return gaussian_rbf(e_c, self.rbf_centres(), self.rbf_widths())

    # -- laws ------------------------------------------------------------------------------------
    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        """p̂(0) = fraction · p of the model (the paper's 0.6 p), Ŵ(0) = 0."""
        return {"p_hat": self.p0_fraction * self.model.parameters(), "W": jnp.zeros((self.n_nodes, 2))}

    def outer(self, q: Array, sample: dict[str, Array]) -> tuple[Array, tuple[Array, Array]]:
        """w_c and (e_p, ν_c) of the outer loop, eq. (5), (7), (8)."""
        e_p = pose_error(q, sample["pose"])
        nu_c = sinc_law(e_p, sample["vel"], self.k1, self.k3)
        return wheel_speeds(nu_c, self.model.wheel_radius, self.model.half_axle), (e_p, nu_c)

    def commanded(self, q: Array, w: Array, ref: RefView) -> tuple[Array, Array, Array, Array]:
        """(w_c, ẇ_c, e_p, ν_c): ẇ_c exact along q̇ = S(q)ν(w) and the reference's own motion."""
        qdot = pose_rate(q[2], body_velocity(w, self.model.wheel_radius, self.model.half_axle))
        (w_c, (e_p, nu_c)), (w_c_dot, _) = ref.rate(self.outer, (q,), (qdot,))
        return w_c, w_c_dot, e_p, nu_c

    def robust(self, e_c: Array) -> Array:
        eps = 0.0 if self.robust_mode == "sign" else self.eps
        return self.delta * unit_direction(e_c, eps)

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        q, w = y["q"], y["w"]
        w_c, w_c_dot, e_p, nu_c = self.commanded(q, w, ref)
        e_c = w - w_c
        Y_c = regressor(w_c_dot, w_c, yaw_rate(w, self.model.wheel_radius, self.model.half_axle))
        p_hat, W = c["p_hat"], c["W"]
        phi = self.features(e_c)
        on = jnp.asarray(self.enabled, float)   # a leaf, not a Python branch: one program for both runs
        tau_nn = on * (-rbf_output(W, phi) - self.robust(e_c))
        W_dot = on * self.leaked(self.law_rate("W", rbf_weight_rate(phi, e_c, self.Gamma_w)), W, self.Gamma_w,
                                 norm(e_c))
        tau = -jnp.asarray(self.KD) * e_c + Y_c @ p_hat + tau_nn
        p_dot = self.law_rate("p_hat", -jnp.asarray(self.Gamma) * (Y_c.T @ e_c))
        signals = {
            "v_c": nu_c[0], "omega_c": nu_c[1], "w_c_right": w_c[0], "w_c_left": w_c[1],
            "ec_right": e_c[0], "ec_left": e_c[1], "norm_ec": norm(e_c),
            "e1": e_p[0], "e2": e_p[1], "e3": e_p[2],
            "tau_nn_r": tau_nn[0], "tau_nn_l": tau_nn[1],
            "p_hat1": p_hat[0], "p_hat2": p_hat[1], "p_hat3": p_hat[2],
            "norm_p_hat": norm(p_hat), "norm_W": norm(W),
            **self.weight_signals(W),
        }
        return tau, {"p_hat": p_dot, "W": W_dot}, signals

    def weight_signals(self, W: Array) -> dict[str, Array]:
        """w11 … w_n2: node j, output k (the paper's fig. 6 shows w11, w12, w21, w22)."""
        sep = "" if self.n_nodes < 10 else "_"
        return {f"w{j + 1}{sep}{k + 1}": W[j, k] for j in range(self.n_nodes) for k in range(2)}

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: DiffDriveWheels) -> Array:
        w_c, (e_p, _) = self.outer(y["q"], ref.sample())   # no ẇ_c needed: a plain evaluation
        e_c = y["w"] - w_c
        V = 0.5 * e_c @ (plant.mass_matrix() @ e_c)          # the true M and p: a diagnostic
        V = V + 0.5 * weighted_sq(c["p_hat"] - plant.parameters(), jnp.asarray(self.Gamma))
        V = V + ideal_weight_term(self.ideal_W, c["W"], self.Gamma_w)
        if self.lyapunov_terms == "full":
            V = V + pose_lyapunov(e_p)
        return V
