"""``rnn-pi``: recurrent neural model + PI control law for the chaotic double pendulum (004).

The neural model runs beside the plant (its state x lives in the controller state):

    ẋ = A x + Ŵ σ(x) + Ω u,   A = −λ I,  σ = tanh,  Ω = [0; I₂]                       (section 4)
    Ŵ' = η e σ(x)ᵀ,   e = x_p − x_r                                                   # eq. (24)
    u = Ω⁺ [ −Ŵ(σ(x) − σ(x_p)) − (A + I)(x − x_p) + K_p e + K_i ∫e
             − Υ(½ + ½‖Ŵ‖² L_φ²) e + f_r(x_r) − A x_r − Ŵ σ(x_r) − x_r + x_p ]        # eq. (29)

x_p = (q1, q2, dq1, dq2) is the plant, x_r = (q_r, dq_r) and f_r = ẋ_r = (dq_r, ddq_r) come from the
reference (a Duffing oscillator in the paper), ∫e is a controller state.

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

``leakage.*`` (networks/leakage.py) adds σ-, e-modification (‖e‖ as the error) or projection to eq. (24),
which has none in the paper.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack.controllers.base import Controller, ideal_weight_term, norm
from neurotrack.description import option, param, system
from neurotrack.errors import ConfigError
from neurotrack.networks.dynamic import actuated_rows, rnn_learning, rnn_rate
from neurotrack.networks.leakage import LeakageFields
from neurotrack.plants.double_pendulum import DoublePendulum
from neurotrack.references.base import RefView
from neurotrack.registry import register

Array = jax.Array

N, M = 4, 2  # states and inputs of the two-link mechanism


def pd_gains(kp: Array, kd: Array, ki: Array) -> tuple[Array, Array]:
    """K_p, K_i (4 × 4) whose actuated rows are [−k_p I, −k_d I] and [−k_i I, 0]."""
    eye, zero = jnp.eye(M), jnp.zeros((M, M))
    Kp = jnp.block([[zero, zero], [-kp * eye, -kd * eye]])
    Ki = jnp.block([[zero, zero], [-ki * eye, zero]])
    return Kp, Ki


@register("controller", "rnn-pi")
@system
class RNNPI(LeakageFields, Controller):
    """Recurrent neural model + PI law (29) of Pérez et al. 2013 (004)."""

    lam: float = param(20.0, key="network.lam", check="positive", doc="λ, A = −λ I (paper: 20)")
    W0: Array = param(0.0, key="network.W0", doc="Ŵ(0): scalar (every entry) or 4 × 4")
    eta: float = param(1.0, key="gains.eta", check="nonneg", doc="learning rate of eq. (24) (paper: 1)")
    form: str = option("pd", key="gains.form", choices=("pd", "scalar", "matrix"),
                       doc="pd: actuated rows act on positions; scalar: the paper's K_p I, K_i I")
    kp: float = param(25.0, key="gains.kp", doc="position gain of the pd form")
    kd: float = param(10.0, key="gains.kd", doc="velocity gain of the pd form")
    ki: float = param(5.0, key="gains.ki", doc="integral gain of the pd form")
    Kp: Array = param(0.0, key="gains.Kp", doc="scalar (form scalar) or 4 × 4 (form matrix)")
    Ki: Array = param(0.0, key="gains.Ki", doc="scalar (form scalar) or 4 × 4 (form matrix)")
    upsilon: float = param(2.0, key="gains.upsilon", check="nonneg", doc="Υ (> 1 in the paper's proof)")
    L_phi: float = param(1.0, key="gains.L_phi", check="nonneg", doc="Lipschitz constant of φ (tanh: 1)")
    ideal_W: Array = param((), key="lyapunov.ideal_W", doc="W* if known: adds ½‖W* − Ŵ‖²/η to V")

    plant_kinds = ("double-pendulum",)
    reference_keys = ("q", "dq", "ddq")
    learned = ("W",)
    ablations = {
        "learning-off": ("controller.gains.eta=0.0",),
        "network-removed": ("controller.gains.eta=0.0", "controller.network.W0=0.0"),
        "robust-off": ("controller.gains.upsilon=0.0",),
        "baseline": ("controller.gains.eta=0.0", "controller.network.W0=0.0"),
    }

    def validate(self, where: str) -> None:
        self.check_leakage(where)
        want = () if self.form == "scalar" else (N, N)
        for key in ("Kp", "Ki"):
            if self.form != "pd" and jnp.shape(getattr(self, key)) != want:
                raise ConfigError(f"{where}.gains.{key}: form '{self.form}' needs "
                                  f"{'a scalar' if not want else 'a 4 x 4 matrix'}")

    def gains(self) -> tuple[Array, Array]:
        if self.form == "pd":
            return pd_gains(self.kp, self.kd, self.ki)
        if self.form == "scalar":
            return self.Kp * jnp.eye(N), self.Ki * jnp.eye(N)
        return jnp.asarray(self.Kp, float), jnp.asarray(self.Ki, float)

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        # The neural model starts on the first measurement (w_per(0) = 0), Ŵ(0) as given, ∫e(0) = 0.
        return {"x": jnp.asarray(y0["x"], float), "W": jnp.broadcast_to(jnp.asarray(self.W0, float), (N, N)),
                "ie": jnp.zeros(N)}

    @staticmethod
    def reference(ref: RefView) -> tuple[Array, Array]:
        r = ref.sample()
        return jnp.concatenate([r["q"], r["dq"]]), jnp.concatenate([r["dq"], r["ddq"]])

    def law(self, c: dict[str, Array], x_p: Array, x_r: Array, f_r: Array) -> Array:
        """u of eq. (29)."""
        x, W, ie = c["x"], c["W"], c["ie"]
        Kp, Ki = self.gains()
        e = x_p - x_r
        a = -self.lam
        robust = self.upsilon * (0.5 + 0.5 * jnp.sum(W**2) * self.L_phi**2)
        bracket = (-W @ (jnp.tanh(x) - jnp.tanh(x_p)) - (a + 1.0) * (x - x_p) + Kp @ e + Ki @ ie - robust * e
                   + f_r - a * x_r - W @ jnp.tanh(x_r) - x_r + x_p)
        return actuated_rows(N, M).T @ bracket  # Ω⁺ = Ωᵀ for Ω = [0; I]

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        x_p = y["x"]
        x_r, f_r = self.reference(ref)
        u = self.law(c, x_p, x_r, f_r)
        e = x_p - x_r
        x = c["x"]
        cdot = {"x": rnn_rate(x, x, u, self.lam, c["W"], actuated_rows(N, M)),
                "W": self.leaked(self.law_rate("W", rnn_learning(e, x, self.eta)), c["W"], self.eta, norm(e)),
                "ie": e}
        w_per = x - x_p
        signals = {f"xnn_{n}": x[i] for i, n in enumerate(DoublePendulum.state_names)}
        signals.update({f"ie_{n}": c["ie"][i] for i, n in enumerate(DoublePendulum.state_names)})
        signals.update({"norm_W": norm(c["W"]), "norm_e": norm(e), "norm_wper": norm(w_per)})
        return u, cdot, signals

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: DoublePendulum) -> Array:
        x_r, _ = self.reference(ref)
        e = y["x"] - x_r
        _, Ki = self.gains()
        w = Ki @ c["ie"]
        return 0.5 * jnp.sum(e**2) + 0.5 * jnp.sum(w**2) + ideal_weight_term(self.ideal_W, c["W"], self.eta)
