"""Torque method + parameter adaptation + Gaussian RBF compensator (Hoang et al. 2013; docs/papers.md).

    outer:  e_p = T(θ)(q_r − q),  (v_c, ω_c) = eq. (8),  w_c = eq. (5)
    inner:  e_c = w − w_c                                                      # eq. (15)
            Y_c p = M ẇ_c + C(θ̇) w_c,  ẇ_c exact along the motion (forward mode)  # eq. (17)
            τ    = −K_D e_c + Y_c p̂ + τ_NN                                      # eq. (18), (22)
            τ_NN = −Ŵᵀφ(e_c) − δ e_c/(‖e_c‖ + ε)      (ε = 0: the paper's e_c/‖e_c‖)   # eq. (21)
            p̂'   = −Γ Y_cᵀ e_c,     Ŵ' = Γ_w φ(e_c) e_cᵀ

With d = W*ᵀφ + ε_d these give, for V = ½e_cᵀMe_c + ½p̃ᵀΓ⁻¹p̃ + ½tr(W̃ᵀΓ_w⁻¹W̃) (p̃ = p̂ − p, W̃ = Ŵ − W*),
V̇ = −e_cᵀK_De_c − δ‖e_c‖²/(‖e_c‖ + ε) + e_cᵀε_d: the signs the garbled text loses, fixed by this
Lyapunov argument. The paper's τ_NN = (η+1)Wσ − δ e_c/‖e_c‖ with ẇ_i = −η e_c σ_i (eq. 22, w_i node i's
weights) is this law with the output's weights Ŵ = −(η+1)Wᵀ, whose rate is then η(η+1) φ e_cᵀ: Γ_w = η(η+1),
not η (the paper gives no η; Γ_w = 50 is η ≈ 6.6, and the paper's plotted weights are −Ŵ/(η+1)).
``network.enabled = false`` removes τ_NN as a whole (the RBF and the δ term), the paper's "without τ_NN" run
(figs. 7–8); it is a traced leaf, so both runs share one compiled (vmappable) program.
The controller's model is its geometry (r, b) and the nominal p that p̂(0) is a fraction of
(``controller.model.*``: the masses and inertias it believes); the true M and C reach it only through p̂'s
adaptation.

``leakage.*`` (networks/leakage.py) adds σ-, e-modification (‖e_c‖ as the error) or projection to the Ŵ law,
which has none in the paper; p̂'s law is left as it is.

*On any plant.* Nothing above is the wheel-space robot's own but its regressor: on a mechanical plant whose
inputs reach every velocity ν, Y_c is the model's Slotine–Li regressor Y(q, ν, ν_c, ν̇_c) with
Y θ = M ν̇_c + C(q, ν)ν_c + g + F (``Mechanical.reference_regressor``: Fukao's eq. (3) on this robot), p̂
estimates the model's base parameters θ, and the outer loop is the plant's: the sinc law mapped into ν on a
unicycle, q̇_d + Λe (``gains.Lambda``) on a fully actuated plant. K_D, Γ take a scalar or one value per
velocity / parameter; the RBF's centres lie in e_c's space (a ring in its first two coordinates).

Lyapunov candidate: the velocity part above (the W̃ term only when ``lyapunov.ideal_W`` is given),
plus V_p = ½‖e_p‖² of eq. (10) when ``lyapunov.terms = "full"``. V_p's rate has the cross terms
−e1 Δv − e3 Δω of the wheel error, so only the velocity part is monotone in general.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.controllers.base import Controller, ideal_weight_term, norm, unit_direction, weighted_sq
from neurotrack.controllers.declared import forces, norm_of, per_name, scalar
from neurotrack.controllers.requirements import Requires
from neurotrack.description import option, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.networks.leakage import LeakageFields
from neurotrack.networks.rbf import gaussian_rbf, rbf_output, rbf_weight_rate, ring_centres
from neurotrack.plants.capabilities import Mechanical, Unicycle
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal
from neurotrack.tasks.demands import Demands, error_signals, sinc_demands, task_name
from neurotrack.tasks.desired import motion_keys

Array = jax.Array


@register("controller", "torque-rbf")
@system
class TorqueRBF(LeakageFields, Controller):
    """Sinc kinematic law, computed torque with p̂ adaptation, Gaussian RBF + robust term (Hoang et al. 2013)."""

    KD: Array = param(5.0, key="gains.KD", check="positive", doc="K_D = diag(KD): scalar or per velocity, N m s")
    k1: float = param(2.0, key="gains.k1", check="positive", doc="outer loop, 1/s")
    k3: float = param(2.0, key="gains.k3", check="positive", doc="outer loop, 1/s")
    Lam: float = param(2.0, key="gains.Lambda", check="nonneg",
                       doc="Λ of the joint-space task q̇_d + Λe, 1/s (fully actuated plants)")
    delta: float = param(10.0, key="gains.delta", check="nonneg", doc="robust term δ, N m")
    Gamma: Array = param(1.0, key="gains.Gamma", check="nonneg",
                         doc="p̂ adaptation Γ = diag(Gamma): scalar or per parameter (not in the paper: chosen)")
    Gamma_w: float = param(50.0, key="gains.Gamma_w", check="nonneg",
                           doc="RBF weight rate Γ_w (= η(η+1) of the paper's eq. 22, η not given: chosen)")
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
                           doc="n_nodes × dim ν centres in e_c space, rad/s; [] = a ring of radius spread")
    widths: Array = param((), key="network.widths", doc="n_nodes widths λ_j, rad/s; [] = all width")
    spread: float = param(0.7071067811865476, key="network.spread", check="positive",
                          doc="radius of the default ring of centres (√½: two nodes at ±(0.5, 0.5))")
    width: float = param(1.0, key="network.width", check="positive", doc="default λ_j")
    ideal_W: Array = param((), key="lyapunov.ideal_W", doc="ideal weights W* (n_nodes × dim ν), if known (tests)")
    lyapunov_terms: str = option("full", key="lyapunov.terms", choices=("full", "velocity"))

    requires = Requires(mechanical=True, velocity_actuated=True, task=True)
    reads_model_dynamics = True  # p̂(0) is a fraction of the model's θ, Y_c reads its geometry
    learned = ("p_hat", "W")
    ablations = {
        "learning-off": ("controller.gains.Gamma_w=0.0",),
        "network-removed": ("controller.gains.Gamma_w=0.0",),   # Ŵ(0) = 0: the RBF term is 0 while Ŵ is
        "robust-off": ("controller.gains.delta=0.0",),
        "adaptation-off": ("controller.gains.Gamma=[0.0, 0.0, 0.0]",),
        "tau-nn-off": ("controller.network.enabled=false",),    # the paper's "without τ_NN": RBF and δ term
        "baseline": ("controller.network.enabled=false", "controller.gains.Gamma=[0.0, 0.0, 0.0]"),
    }

    @property
    def reference_keys(self) -> tuple[str, ...]:  # type: ignore[override]
        if self.model is None or task_name(self.model) == "kanayama":
            return ("pose", "vel")
        return motion_keys(self.model)

    @property
    def m(self) -> int:
        return self.model.n_velocities

    def validate(self, where: str) -> None:
        self.check_leakage(where)
        if self.n_nodes < 1:
            raise ConfigError(f"{where}.network.n_nodes: must be >= 1, got {self.n_nodes}")
        lam = np.asarray(self.widths)
        if lam.size and (lam.shape != (self.n_nodes,) or not bool(np.all(lam > 0))):
            raise ConfigError(f"{where}.network.widths: expected {self.n_nodes} positive widths, got {lam.tolist()}")

    def check_model(self, where: str) -> None:
        n, m, p = self.n_nodes, self.m, len(self.model.base_parameter_names)
        # numpy: checking a table is no work for JAX (each eager jnp call dispatches a compiled program)
        c = np.asarray(self.centres)
        if c.size and c.shape != (n, m):
            raise ConfigError(f"{where}.network.centres: expected {n}x{m} (n_nodes rows, one column a velocity), "
                              f"got {'x'.join(map(str, c.shape))}")
        W = np.asarray(self.ideal_W)
        if W.size and W.size != m * n:
            raise ConfigError(f"{where}.lyapunov.ideal_W: expected {n}x{m} weights, got {W.size} numbers")
        for key, value, size in (("gains.KD", self.KD, m), ("gains.Gamma", self.Gamma, p)):
            if np.ndim(value) and np.shape(value) != (size,):
                raise ConfigError(f"{where}.{key}: a scalar or {size} values (plant '{self.model.kind}'), "
                                  f"got {np.size(value)}")

    # -- network geometry ------------------------------------------------------------------------
    def rbf_centres(self) -> Array:
        c = jnp.asarray(self.centres, float)
        if c.size:
            return c
        ring = ring_centres(self.n_nodes, self.spread)
        if self.m == 2:
            return ring
        k = min(self.m, 2)   # the ring's plane in the first two velocities; on one velocity, its first axis
        return jnp.zeros((self.n_nodes, self.m)).at[:, :k].set(ring[:, :k])

    def rbf_widths(self) -> Array:
        lam = jnp.asarray(self.widths, float)
        return lam if lam.size else jnp.full((self.n_nodes,), self.width)

    def features(self, e_c: Array) -> Array:
        return gaussian_rbf(e_c, self.rbf_centres(), self.rbf_widths())

    # -- laws ------------------------------------------------------------------------------------
    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        """p̂(0) = fraction · θ of the model (the paper's 0.6 p), Ŵ(0) = 0."""
        return {"p_hat": self.p0_fraction * self.model.base_parameters(), "W": jnp.zeros((self.n_nodes, self.m))}

    def demands(self, y: dict[str, Array], ref: RefView, rate: bool = True) -> tuple[Array, Array, Demands]:
        """(q, ν) measured and the outer loop's w_c, ẇ_c on them (eq. 5, 7, 8 on a unicycle)."""
        q, nu = self.model.measured(y)
        return q, nu, sinc_demands(self.model, q, nu, ref, self.k1, self.k3, self.Lam, rate)

    def commanded(self, q: Array, w: Array, ref: RefView) -> tuple[Array, Array, Array, Array | None]:
        """(w_c, ẇ_c, e_p, ν_c) at pose q and velocities w: ẇ_c exact along q̇ = S(q)ν and the reference."""
        d = sinc_demands(self.model, q, w, ref, self.k1, self.k3, self.Lam)
        return d.nu_r, d.nu_r_dot, d.error, d.twist

    def robust(self, e_c: Array) -> Array:
        eps = 0.0 if self.robust_mode == "sign" else self.eps
        return self.delta * unit_direction(e_c, eps)

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        q, w, d = self.demands(y, ref)
        w_c, w_c_dot, e_p = d.nu_r, d.nu_r_dot, d.error
        e_c = w - w_c
        Y_c = self.model.reference_regressor(q, w, w_c, w_c_dot)
        p_hat, W = c["p_hat"], c["W"]
        phi = self.features(e_c)
        on = jnp.asarray(self.enabled, float)   # a leaf, not a Python branch: one program for both runs
        tau_nn = on * (-rbf_output(W, phi) - self.robust(e_c))
        W_dot = on * self.leaked(self.law_rate("W", rbf_weight_rate(phi, e_c, self.Gamma_w)), W, self.Gamma_w,
                                 norm(e_c))
        tau = -jnp.asarray(self.KD) * e_c + Y_c @ p_hat + tau_nn
        p_dot = self.law_rate("p_hat", -jnp.asarray(self.Gamma) * (Y_c.T @ e_c))
        return self.model.input_for(q, tau), {"p_hat": p_dot, "W": W_dot}, {
            **self.demand_signals(d, e_c), "norm_ec": norm(e_c),
            **{f"e{i + 1}": e_p[i] for i in range(e_p.shape[0])},
            **{f"tau_nn_{s[0] if wheel else s}": tau_nn[i] for i, (s, wheel) in enumerate(self.sides(True))},
            **{f"p_hat{i + 1}": p_hat[i] for i in range(p_hat.shape[0])},
            "norm_p_hat": norm(p_hat), "norm_W": norm(W),
            **self.weight_signals(W),
        }

    def declared_signals(self) -> tuple[Signal, ...]:
        model = self.model
        sides = dict(zip(model.velocity_names, self.sides(), strict=True))
        twist = (Signal("v_c", "m/s", "command"), Signal("omega_c", "rad/s", "command")) \
            if isinstance(model, Unicycle) else ()   # the outer loop's body twist (``Demands.twist``)
        ec = per_name(model, sides, lambda n: f"ec_{sides[n]}")
        units = model.base_parameter_units
        p_hat = tuple(Signal(f"p_hat{i + 1}", units.get(n, ""), "controller")
                      for i, n in enumerate(model.base_parameter_names))
        sep = "" if self.n_nodes < 10 else "_"
        tau_nn = tuple(f"tau_nn_{s[0] if wheel else s}" for s, wheel in self.sides(True))
        return (*twist, *per_name(model, sides, lambda n: f"w_c_{sides[n]}", "command"), *ec, norm_of("norm_ec", ec),
                *error_signals(model), *forces(model, tau_nn), *p_hat,
                norm_of("norm_p_hat", p_hat), scalar("norm_W"),
                *(scalar(f"w{j + 1}{sep}{k + 1}") for j in range(self.n_nodes) for k in range(self.m)))

    def sides(self, flagged: bool = False) -> tuple:
        """Short names of the velocities in signal names: the part after ``w_`` of a wheel rate (right,
        left: the paper's names), the velocity's own name otherwise; ``flagged``: (name, is a wheel) pairs."""
        out = tuple((n.split("_", 1)[1], True) if n.startswith("w_") else (n, False)
                    for n in self.model.velocity_names)
        return out if flagged else tuple(s for s, _ in out)

    def demand_signals(self, d: Demands, e_c: Array) -> dict[str, Array]:
        twist = {} if d.twist is None else {"v_c": d.twist[0], "omega_c": d.twist[1]}
        return {**twist, **{f"w_c_{s}": d.nu_r[i] for i, s in enumerate(self.sides())},
                **{f"ec_{s}": e_c[i] for i, s in enumerate(self.sides())}}

    def weight_signals(self, W: Array) -> dict[str, Array]:
        """w11 … w_n2: node j, output k (the paper's fig. 6 shows w11, w12, w21, w22)."""
        sep = "" if self.n_nodes < 10 else "_"
        return {f"w{j + 1}{sep}{k + 1}": W[j, k] for j in range(self.n_nodes) for k in range(self.m)}

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: Mechanical) -> Array:
        q, w, d = self.demands(y, ref, rate=False)   # no ẇ_c needed: a plain evaluation
        e_c = w - d.nu_r
        V = plant.kinetic_metric(q, e_c)                      # the true M and θ: a diagnostic
        V = V + 0.5 * weighted_sq(c["p_hat"] - plant.base_parameters(), jnp.asarray(self.Gamma))
        V = V + ideal_weight_term(self.ideal_W, c["W"], self.Gamma_w)
        if self.lyapunov_terms == "full":
            V = V + d.lyapunov
        return V
