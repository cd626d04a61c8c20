"""``rnn-pi``: recurrent neural model + PI control law for the chaotic double pendulum (Pérez et al. 2013).

The neural model runs beside the plant (its state x lives in the controller state):

    ẋ = A x + Ŵ σ(x) + Ω u,   A = −λ I,  σ = tanh,  Ω = [0; I₂]                       (section 4)
    Ŵ' = η e σ(x)ᵀ,   e = x_p − x_r                                                   # eq. (24)
    u = Ω⁺ [ −Ŵ(σ(x) − σ(x_p)) − (A + I)(x − x_p) + K_p e + K_i ∫e
             − Υ(½ + ½‖Ŵ‖² L_φ²) e + f_r(x_r) − A x_r − Ŵ σ(x_r) − x_r + x_p ]        # eq. (29)

x_p = (q1, q2, dq1, dq2) is the plant, x_r = (q_r, dq_r) and f_r = ẋ_r = (dq_r, ddq_r) come from the
reference (a Duffing oscillator in the paper), ∫e is a controller state.

*On any plant.* Nothing in the law is the pendulum's: on any fully actuated mechanical plant with m
velocities, x_p = (q, ν) (N = 2m states), Ω = [0; I_m], and u is the generalised force mapped to the
inputs by the model's B̂⁻¹ (the identity on a plant driven by joint torques).

*Gains.* Ω⁺ = Ωᵀ keeps only the velocity rows of the bracket. With scalar K_p, K_i (the paper's
analysis, ``gains.form = "scalar"``) no position error reaches u except through the velocity rows of
∫e, i.e. ∫(q̇ − q̇_r) = (q − q_r) − (q − q_r)(0): the positions settle at an offset. ``"pd"`` (default)
uses matrices whose actuated rows act on the positions too: rows 3–4 of K_p = [−k_p I, −k_d I], of
K_i = [−k_i I, 0] (rows 1–2 zero: Ω⁺ discards them anyway). ``"matrix"`` takes K_p, K_i (4 × 4) as
given. ‖Ŵ‖ is the Frobenius norm; L_φ = 1 for tanh.

The law reads no parameter of the pendulum: the recurrent network is its only model
(``model_keys`` is empty).

*Lyapunov candidate* (eq. 21): V = ½‖e‖² + ½‖w‖² with w = K_i ∫e, plus ½‖W̃‖²/η when the ideal W* is
given. The paper's proof assumes that the plant *is* the network up to an error decaying as
ẇ_per = −w_per (its Hypothesis 1) and drops the cross term (1 + K_i) eᵀw of eq. (25), which vanishes
only for K_i = −1: on the real pendulum V is recorded, not guaranteed to decrease.

*The model's own dynamics.* With Ŵ ≈ 0 the bracket's −(A + I)(x − x_p) = (λ − 1)(x − x_p) is what the recurrent
model adds to the PI law: in the actuated rows x_v' = −λ x_v + u is a first-order filter of the law's own output,
so the term acts as a fixed lag compensator, learned or not. ``network.model_state = false`` (the
``model-state-off`` ablation) hands the law and eq. (24) the plant's x_p in place of x, which removes it.

``leakage.*`` (networks/leakage.py) adds σ-, e-modification (‖e‖ as the error) or projection to eq. (24),
which has none in the paper.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack.controllers.base import Controller, ideal_weight_term, norm
from neurotrack.controllers.declared import norm_of, per_name, scalar
from neurotrack.controllers.requirements import Requires
from neurotrack.description import option, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.networks.dynamic import actuated_rows, rnn_learning, rnn_rate
from neurotrack.networks.leakage import LeakageFields
from neurotrack.plants.capabilities import Mechanical
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal, times_second
from neurotrack.tasks.desired import desired_motion, motion_keys

Array = jax.Array

def pd_gains(kp: Array, kd: Array, ki: Array, M: int = 2) -> tuple[Array, Array]:
    """K_p, K_i (2M × 2M) whose actuated rows are [−k_p I, −k_d I] and [−k_i I, 0]."""
    eye, zero = jnp.eye(M), jnp.zeros((M, M))
    Kp = jnp.block([[zero, zero], [-kp * eye, -kd * eye]])
    Ki = jnp.block([[zero, zero], [-ki * eye, zero]])
    return Kp, Ki


@register("controller", "rnn-pi")
@system
class RNNPI(LeakageFields, Controller):
    """Recurrent neural model + PI law (29) of Pérez et al. 2013."""

    lam: float = param(20.0, key="network.lam", check="positive", doc="λ, A = −λ I (paper: 20)")
    W0: Array = param(0.0, key="network.W0", doc="Ŵ(0): scalar (every entry) or N × N (N = 2 dim ν)")
    eta: float = param(1.0, key="gains.eta", check="nonneg", doc="learning rate of eq. (24) (paper: 1)")
    form: str = option("pd", key="gains.form", choices=("pd", "scalar", "matrix"),
                       doc="pd: actuated rows act on positions; scalar: the paper's K_p I, K_i I")
    kp: float = param(25.0, key="gains.kp", doc="position gain of the pd form")
    kd: float = param(10.0, key="gains.kd", doc="velocity gain of the pd form")
    ki: float = param(5.0, key="gains.ki", doc="integral gain of the pd form")
    Kp: Array = param(0.0, key="gains.Kp", doc="scalar (form scalar) or N × N (form matrix)")
    Ki: Array = param(0.0, key="gains.Ki", doc="scalar (form scalar) or N × N (form matrix)")
    upsilon: float = param(2.0, key="gains.upsilon", check="nonneg", doc="Υ (> 1 in the paper's proof)")
    L_phi: float = param(1.0, key="gains.L_phi", check="nonneg", doc="Lipschitz constant of φ (tanh: 1)")
    ideal_W: Array = param((), key="lyapunov.ideal_W", doc="W* if known: adds ½‖W* − Ŵ‖²/η to V")
    model_state: bool = param(True, key="network.model_state",
                              doc="true: the law reads the recurrent model's state x (the paper); false: the "
                                  "plant's x_p in its place (the model's fixed dynamics removed, an ablation)")

    requires = Requires(mechanical=True, fully_actuated=True)
    learned = ("W",)
    ablations = {
        "learning-off": ("controller.gains.eta=0.0",),
        "network-removed": ("controller.gains.eta=0.0", "controller.network.W0=0.0"),
        "robust-off": ("controller.gains.upsilon=0.0",),
        "baseline": ("controller.gains.eta=0.0", "controller.network.W0=0.0"),
        "model-state-off": ("controller.network.model_state=false",),   # x := x_p: no lag compensator
    }

    @property
    def reference_keys(self) -> tuple[str, ...]:  # type: ignore[override]
        return ("q", "dq", "ddq") if self.model is None else motion_keys(self.model)

    @property
    def sizes(self) -> tuple[int, int]:
        """(N, M): the network's states 2 dim ν and the model's velocities dim ν (4, 2 on the pendulum)."""
        m = self.model.n_velocities
        return 2 * m, m

    def validate(self, where: str) -> None:
        self.check_leakage(where)
        if self.form == "scalar":
            for key in ("Kp", "Ki"):
                if jnp.shape(getattr(self, key)) != ():
                    raise ConfigError(f"{where}.gains.{key}: form 'scalar' needs a scalar")

    def check_model(self, where: str) -> None:
        N = self.sizes[0]
        for key, value in (("gains.Kp", self.Kp), ("gains.Ki", self.Ki), ("network.W0", self.W0)):
            if (key == "network.W0" or self.form == "matrix") and jnp.ndim(value) and jnp.shape(value) != (N, N):
                raise ConfigError(f"{where}.{key}: needs a scalar or a {N} x {N} matrix "
                                  f"(2 × the {N // 2} velocities of plant '{self.model.kind}')")
        if self.form == "matrix" and jnp.ndim(self.Kp) != 2:
            raise ConfigError(f"{where}.gains.Kp: form 'matrix' needs a {N} x {N} matrix")
        if self.form == "matrix" and jnp.ndim(self.Ki) != 2:
            raise ConfigError(f"{where}.gains.Ki: form 'matrix' needs a {N} x {N} matrix")

    def gains(self) -> tuple[Array, Array]:
        N, M = self.sizes
        if self.form == "pd":
            return pd_gains(self.kp, self.kd, self.ki, M)
        if self.form == "scalar":
            return self.Kp * jnp.eye(N), self.Ki * jnp.eye(N)
        return jnp.asarray(self.Kp, float), jnp.asarray(self.Ki, float)

    def plant_state(self, y: dict[str, Array]) -> Array:
        """x_p = (q, ν) as measured."""
        return jnp.concatenate(self.model.measured(y))

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        # The neural model starts on the first measurement (w_per(0) = 0), Ŵ(0) as given, ∫e(0) = 0.
        N = self.sizes[0]
        return {"x": jnp.asarray(self.plant_state(y0), float),
                "W": jnp.broadcast_to(jnp.asarray(self.W0, float), (N, N)), "ie": jnp.zeros(N)}

    @staticmethod
    def reference(ref: RefView) -> tuple[Array, Array]:
        q, dq, ddq = desired_motion(ref)
        return jnp.concatenate([q, dq]), jnp.concatenate([dq, ddq])

    def model_x(self, c: dict[str, Array], x_p: Array) -> Array:
        """The state x the law and eq. (24) read: the recurrent model's, or x_p (``network.model_state``)."""
        on = jnp.asarray(self.model_state, float)   # a leaf, not a Python branch: both batch in one program
        return on * c["x"] + (1.0 - on) * x_p

    def law(self, c: dict[str, Array], x_p: Array, x_r: Array, f_r: Array) -> Array:
        """u of eq. (29)."""
        x, W, ie = self.model_x(c, x_p), c["W"], c["ie"]
        Kp, Ki = self.gains()
        e = x_p - x_r
        a = -self.lam
        robust = self.upsilon * (0.5 + 0.5 * jnp.sum(W**2) * self.L_phi**2)
        bracket = (-W @ (jnp.tanh(x) - jnp.tanh(x_p)) - (a + 1.0) * (x - x_p) + Kp @ e + Ki @ ie - robust * e
                   + f_r - a * x_r - W @ jnp.tanh(x_r) - x_r + x_p)
        return actuated_rows(*self.sizes).T @ bracket  # Ω⁺ = Ωᵀ for Ω = [0; I]

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        x_p = self.plant_state(y)
        x_r, f_r = self.reference(ref)
        u = self.law(c, x_p, x_r, f_r)
        e = x_p - x_r
        x = c["x"]
        cdot = {"x": rnn_rate(x, x, u, self.lam, c["W"], actuated_rows(*self.sizes)),
                "W": self.leaked(self.law_rate("W", rnn_learning(e, self.model_x(c, x_p), self.eta)), c["W"], self.eta,
                                 norm(e)),
                "ie": e}
        w_per = x - x_p
        names = (*self.model.coordinate_names, *self.model.velocity_names)
        signals = {f"xnn_{n}": x[i] for i, n in enumerate(names)}
        signals.update({f"ie_{n}": c["ie"][i] for i, n in enumerate(names)})
        signals.update({"norm_W": norm(c["W"]), "norm_e": norm(e), "norm_wper": norm(w_per)})
        return self.model.input_for(x_p[: self.sizes[1]], u), cdot, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        model = self.model
        names = (*model.coordinate_names, *model.velocity_names)
        state = per_name(model, names, lambda n: f"xnn_{n}")     # x, e and w_per are in the units of (q, ν)
        return (*state, *per_name(model, names, lambda n: f"ie_{n}", unit=times_second), scalar("norm_W"),
                norm_of("norm_e", state), norm_of("norm_wper", state))

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: Mechanical) -> Array:
        x_r, _ = self.reference(ref)
        e = self.plant_state(y) - x_r
        _, Ki = self.gains()
        w = Ki @ c["ie"]
        return 0.5 * jnp.sum(e**2) + 0.5 * jnp.sum(w**2) + ideal_weight_term(self.ideal_W, c["W"], self.eta)
