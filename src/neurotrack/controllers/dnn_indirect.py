"""``dnn-indirect``: indirect neural adaptive control of a differential-drive robot by a dynamic NN (000).

The robot's 6 states and 2 inputs cannot carry a square DNN; its velocity subsystem can. With x = ν,
u = τ̄ = B̄τ the plant is ẋ = f(x) + M̄⁻¹ u, M̄⁻¹ diagonal, the structure of the network

    x̂' = A x̂ + W_f S(x) + W_g S'(x) u,   A = −diag(λ)                              # eq. (7)

An outer kinematic loop (Kanayama's law, as in 003) turns the pose reference into the velocity
reference of the DNN loop: x_r = v_c, ẋ_r = v̇_c (exact, forward mode along the motion).

    u = (W_g S'(x))⁻¹ (−A x_r − W_f S(x) + ẋ_r)                                    # eq. (22): ė_t = A e_t
    W_f' = −α1 E S(x)ᵀ,   w_g' = P(−α2 S'(x) ⊙ u ⊙ E)                               # eq. (25)–(27), (35)
    τ = B̄⁻¹ u

``learning.error`` picks E: ``identification`` E = e_id = x̂ − x (eq. 25–26, Theorem 2);
``global`` E = e = x_r − x in both laws (eq. 35 read so that V̇ = −e ᵀΛe in eq. 34: the global
error obeys ė = A e + W̃_f S + W̃_g S'u, the same structure as e_id); ``global-wf`` E = e in the W_f law
only, e_id in the W_g law, as the text of eq. (35) prints it. P is the projection of
``networks/projection.py`` (|w_g,i| ≥ w_min, ‖W_g‖ ≤ w_max).

``identification_time`` > 0: for t below it the controller drives the robot open loop with the
excitation (``excitation.*``, in τ̄ units) and learns from e_id; then it closes the loop with the
weights it has learned ("adequate initial values for the control stage", section IV-B).

Lyapunov candidate recorded (Theorem 2, eq. 24): V = ½‖e_t‖² + ½‖e_id‖² (``identification``) or
V = ½‖e‖² (eq. 33, the global variants), plus ‖W̃_f‖²/(2α1) + ‖W̃_g‖²/(2α2) when ideal weights are
given (they are not known for the robot: the network only approximates M̄⁻¹ and the friction).

``leakage.*`` (networks/leakage.py) adds σ-, e-modification (‖E‖ as the error) or projection to the W_f law,
which the paper leaves without one (W_g has its projection above).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack.controllers.base import Controller, norm
from neurotrack.controllers.excitation import ExcitationFields
from neurotrack.controllers.kanayama_outer import KanayamaOuterLoop
from neurotrack.description import option, param, system
from neurotrack.networks.dynamic import affine_control, affine_learning, affine_rate, affine_weight_lyapunov
from neurotrack.networks.leakage import LeakageFields
from neurotrack.networks.projection import check_projection, project_gain_rate
from neurotrack.plants.diffdrive import DiffDrive, wheel_torques
from neurotrack.references.base import RefView
from neurotrack.registry import register

Array = jax.Array

ERRORS = ("identification", "global", "global-wf")


@register("controller", "dnn-indirect")
@system
class DNNIndirect(LeakageFields, ExcitationFields, KanayamaOuterLoop, Controller):
    """Kanayama outer loop + dynamic-NN indirect adaptive velocity control with W_g projection (000)."""

    K1: float = param(3.0, key="gains.K1", check="nonneg", doc="Kanayama longitudinal gain, 1/s (chosen)")
    K2: float = param(40.0, key="gains.K2", check="positive", doc="lateral gain, 1/m^2 (chosen)")
    K3: float = param(6.0, key="gains.K3", check="nonneg", doc="heading gain, 1/m (chosen)")
    alpha1: float = param(4.0, key="gains.alpha1", check="nonneg", doc="W_f learning rate α1 (paper: 4)")
    alpha2: float = param(3.0, key="gains.alpha2", check="nonneg", doc="W_g learning rate α2 (paper: 3)")
    lam: Array = param((3.0, 6.0), key="network.lam", shape=(2,), check="positive", doc="λ on (v, ω) (paper)")
    slope: float = param(1.0, key="network.slope", check="positive", doc="sigmoid slope a")
    zeta: float = param(0.1, key="network.zeta", check="positive", doc="ζ of S' = S + ζ")
    Wf0: Array = param(0.01, key="network.Wf0", doc="W_f(0): scalar (every entry) or 2 × 2 (paper: 0.01)")
    wg0: Array = param(0.01, key="network.wg0", doc="w_g(0): scalar or 2; signs kept (paper: 0.01)")
    projection: bool = option(True, key="projection.enabled", doc="project the W_g rate (eq. 25–27)")
    w_min: Array = param(0.005, key="projection.w_min", check="positive", doc="|w_g,i| ≥ w_min")
    w_max: float = param(5.0, key="projection.w_max", check="positive", doc="‖W_g‖ ≤ w_max (paper's W_g = 5)")
    barrier_rate: float = param(100.0, key="projection.barrier_rate", allow_inf=True,
                                doc="k, 1/s: faces attract at rate k (inf: the exact projection)")
    error: str = option("identification", key="learning.error", choices=ERRORS, doc="E in the W laws")
    identification_time: float = param(0.0, check="nonneg", doc="open-loop excitation before closing, s")
    ideal_Wf: Array = param((), key="lyapunov.ideal_Wf", doc="W_f* if known")
    ideal_wg: Array = param((), key="lyapunov.ideal_wg", doc="w_g* if known")

    plant_kinds = ("diffdrive",)
    reference_keys = ("pose", "vel")
    model_keys = ("wheel_radius", "half_axle")
    learned = ("Wf", "wg")
    # The law is the network's inverse (u = (W_g S')⁻¹(…)): there is no network-free term to keep, so no
    # network-removed or baseline; learning-off runs the inverse of the initial network.
    ablations = {
        "learning-off": ("controller.gains.alpha1=0.0", "controller.gains.alpha2=0.0"),
        "Wf-learning-off": ("controller.gains.alpha1=0.0",),
        "Wg-learning-off": ("controller.gains.alpha2=0.0",),
    }

    def validate(self, where: str) -> None:
        self.check_leakage(where)
        check_projection(self.wg0, self.w_min, self.w_max, self.barrier_rate, where)

    def check_model(self, where: str) -> None:
        self.check_excitation(2, where)   # (force, moment)

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        return {"xhat": jnp.asarray(y0["nu"], float),  # x̂(0): the first measured velocity
                "Wf": jnp.broadcast_to(jnp.asarray(self.Wf0, float), (2, 2)),
                "wg": jnp.broadcast_to(jnp.asarray(self.wg0, float), (2,))}

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        q, x = y["q"], y["nu"]
        x_r, x_r_dot, e_p = self.commanded(q, x, ref)
        xhat, Wf, wg = c["xhat"], c["Wf"], c["wg"]
        t = jnp.asarray(ref.t, float)
        identifying = t < self.identification_time
        u_ctrl = affine_control(x, x_r, x_r_dot, self.lam, Wf, wg, self.slope, self.zeta)
        u = jnp.where(identifying, self.excitation(t, 2), u_ctrl)
        e_id, e_t, e = xhat - x, xhat - x_r, x_r - x
        E_f = e_id if self.error == "identification" else jnp.where(identifying, e_id, e)
        E_g = jnp.where(identifying, e_id, e) if self.error == "global" else e_id
        Wf_dot, _ = affine_learning(E_f, x, u, self.alpha1, self.alpha2, self.slope, self.zeta)
        _, raw = affine_learning(E_g, x, u, self.alpha1, self.alpha2, self.slope, self.zeta)
        Wf_dot = self.leaked(self.law_rate("Wf", Wf_dot), Wf, self.alpha1, norm(E_f))
        raw = self.law_rate("wg", raw)
        wg_dot = raw
        if self.projection:
            sign = jnp.where(jnp.broadcast_to(jnp.asarray(self.wg0, float), (2,)) >= 0.0, 1.0, -1.0)
            wg_dot = project_gain_rate(wg, raw, sign, self.w_min, self.w_max, self.barrier_rate)
        cdot = {"xhat": affine_rate(xhat, x, u, self.lam, Wf, wg, self.slope, self.zeta), "Wf": Wf_dot,
                "wg": wg_dot}
        # The model is the geometry (r, L); mass, inertia, friction and the disturbance are learned.
        tau = wheel_torques(u, self.model.wheel_radius, self.model.half_axle)
        signals = {
            "v_c": x_r[0], "omega_c": x_r[1], "e1": e_p[0], "e2": e_p[1], "e3": e_p[2],
            "eid_v": e_id[0], "eid_omega": e_id[1], "et_v": e_t[0], "et_omega": e_t[1],
            "ec_v": e[0], "ec_omega": e[1], "xhat_v": xhat[0], "xhat_omega": xhat[1],
            "norm_eid": norm(e_id), "norm_et": norm(e_t), "norm_Wf": norm(Wf), "norm_Wg": norm(wg),
            "wg_1": wg[0], "wg_2": wg[1], "force": u[0], "moment": u[1],
            "proj_removed": norm(raw - wg_dot),
            "closed": jnp.where(identifying, 0.0, 1.0), "V_kin": self.kinematic_lyapunov(e_p),
        }
        return tau, cdot, signals

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: DiffDrive) -> Array:
        x = y["nu"]
        x_r, _, _ = self.commanded(y["q"], x, ref)
        if self.error == "identification":
            V = 0.5 * jnp.sum((c["xhat"] - x_r) ** 2) + 0.5 * jnp.sum((c["xhat"] - x) ** 2)   # eq. (24)
        else:
            V = 0.5 * jnp.sum((x_r - x) ** 2)                                                   # eq. (33)
        if jnp.size(self.ideal_Wf) and jnp.size(self.ideal_wg):
            V = V + affine_weight_lyapunov(c["Wf"], c["wg"], jnp.reshape(self.ideal_Wf, (2, 2)),
                                           jnp.reshape(self.ideal_wg, (2,)), self.alpha1, self.alpha2)
        return V
