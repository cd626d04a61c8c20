"""``dnn-indirect``: indirect neural adaptive control of a differential-drive robot by a dynamic NN (the
indirect-DNN paper: its copy here carries no title, authors or venue; docs/papers.md).

The robot's 6 states and 2 inputs cannot carry a square DNN; its velocity subsystem can. With x = ν,
u = τ̄ = B̄τ the plant is ẋ = f(x) + M̄⁻¹ u, M̄⁻¹ diagonal, the structure of the network

    x̂' = A x̂ + W_f S(x) + W_g S'(x) u,   A = −diag(λ)                              # eq. (7)

An outer kinematic loop (Kanayama's law, as in de Oliveira et al. 2000) turns the pose reference into the velocity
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

*On any plant.* The network identifies the velocity subsystem ν̇ = f(ν) + g u of any mechanical plant
whose inputs reach every velocity, with u the generalised force (τ = B̂⁻¹u through the model's input map),
behind the plant's task: Kanayama's law mapped into ν on a unicycle, q̇_d + Λe (``gains.Lambda``) on a
fully actuated plant. There the network is only an approximation: the plant's ν̇ also depends on q
(M(q), g(q)), which S(ν) does not see. λ, W_f(0), w_g(0) take a scalar or one value per velocity.

``leakage.*`` (networks/leakage.py) adds σ-, e-modification (‖E‖ as the error) or projection to the W_f law,
which the paper leaves without one (W_g has its projection above).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack.controllers.base import Controller, norm
from neurotrack.controllers.declared import forces, norm_of, per_name, per_velocity, scalar
from neurotrack.controllers.excitation import ExcitationFields
from neurotrack.controllers.requirements import Requires
from neurotrack.controllers.task_loop import TaskLoop
from neurotrack.description import option, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.networks.dynamic import affine_control, affine_learning, affine_rate, affine_weight_lyapunov
from neurotrack.networks.leakage import LeakageFields
from neurotrack.networks.projection import check_projection, project_gain_rate
from neurotrack.plants.capabilities import Mechanical
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal
from neurotrack.tasks.demands import error_signals, task_lyapunov_signal

Array = jax.Array

ERRORS = ("identification", "global", "global-wf")


@register("controller", "dnn-indirect")
@system
class DNNIndirect(LeakageFields, ExcitationFields, TaskLoop, Controller):
    """The plant's task + dynamic-NN indirect adaptive velocity control with W_g projection."""

    K1: float = param(3.0, key="gains.K1", check="nonneg", doc="Kanayama longitudinal gain, 1/s (chosen)")
    K2: float = param(40.0, key="gains.K2", check="positive", doc="lateral gain, 1/m^2 (chosen)")
    K3: float = param(6.0, key="gains.K3", check="nonneg", doc="heading gain, 1/m (chosen)")
    alpha1: float = param(4.0, key="gains.alpha1", check="nonneg", doc="W_f learning rate α1 (paper: 4)")
    alpha2: float = param(3.0, key="gains.alpha2", check="nonneg", doc="W_g learning rate α2 (paper: 3)")
    lam: Array = param(3.0, key="network.lam", check="positive",
                       doc="λ: scalar or per velocity (the paper's robot: 3, 6 on (v, ω), as its scenario sets)")
    slope: float = param(1.0, key="network.slope", check="positive", doc="sigmoid slope a")
    zeta: float = param(0.1, key="network.zeta", check="positive", doc="ζ of S' = S + ζ")
    Wf0: Array = param(0.01, key="network.Wf0", doc="W_f(0): scalar (every entry) or m × m (paper: 0.01)")
    wg0: Array = param(0.01, key="network.wg0", doc="w_g(0): scalar or m; signs kept (paper: 0.01)")
    projection: bool = option(True, key="projection.enabled", doc="project the W_g rate (eq. 25–27)")
    w_min: Array = param(0.005, key="projection.w_min", check="positive", doc="|w_g,i| ≥ w_min")
    w_max: float = param(5.0, key="projection.w_max", check="positive", doc="‖W_g‖ ≤ w_max (paper's W_g = 5)")
    barrier_rate: float = param(100.0, key="projection.barrier_rate", allow_inf=True,
                                doc="k, 1/s: faces attract at rate k (inf: the exact projection)")
    error: str = option("identification", key="learning.error", choices=ERRORS, doc="E in the W laws")
    identification_time: float = param(0.0, check="nonneg", doc="open-loop excitation before closing, s")
    ideal_Wf: Array = param((), key="lyapunov.ideal_Wf", doc="W_f* if known")
    ideal_wg: Array = param((), key="lyapunov.ideal_wg", doc="w_g* if known")

    requires = Requires(mechanical=True, velocity_actuated=True, task=True)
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

    @property
    def m(self) -> int:
        """dim ν of the model: the network's states and inputs (2 on the paper's robot: (v, ω), (force, moment))."""
        return self.model.n_velocities

    def check_model(self, where: str) -> None:
        self.check_excitation(self.m, where)   # in generalised force: (force, moment) on the paper's robot
        for key, value, shape in (("network.lam", self.lam, (self.m,)), ("network.Wf0", self.Wf0, (self.m, self.m)),
                                  ("network.wg0", self.wg0, (self.m,))):
            if jnp.ndim(value) and jnp.shape(value) != shape:
                raise ConfigError(f"{where}.{key}: a scalar or {'x'.join(map(str, shape))} (the {self.m} velocities "
                                  f"of plant '{self.model.kind}'), got {'x'.join(map(str, jnp.shape(value)))}")

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        m = self.m
        return {"xhat": jnp.asarray(self.model.measured(y0)[1], float),  # x̂(0): the first measured velocity
                "Wf": jnp.broadcast_to(jnp.asarray(self.Wf0, float), (m, m)),
                "wg": jnp.broadcast_to(jnp.asarray(self.wg0, float), (m,))}

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        q, x, d = self.demands(y, ref)
        x_r, x_r_dot, e_p = d.nu_r, d.nu_r_dot, d.error
        m = self.m
        xhat, Wf, wg = c["xhat"], c["Wf"], c["wg"]
        t = jnp.asarray(ref.t, float)
        identifying = t < self.identification_time
        u_ctrl = affine_control(x, x_r, x_r_dot, self.lam, Wf, wg, self.slope, self.zeta)
        u = jnp.where(identifying, self.excitation(t, m), u_ctrl)
        e_id, e_t, e = xhat - x, xhat - x_r, x_r - x
        E_f = e_id if self.error == "identification" else jnp.where(identifying, e_id, e)
        E_g = jnp.where(identifying, e_id, e) if self.error == "global" else e_id
        Wf_dot, _ = affine_learning(E_f, x, u, self.alpha1, self.alpha2, self.slope, self.zeta)
        _, raw = affine_learning(E_g, x, u, self.alpha1, self.alpha2, self.slope, self.zeta)
        Wf_dot = self.leaked(self.law_rate("Wf", Wf_dot), Wf, self.alpha1, norm(E_f))
        raw = self.law_rate("wg", raw)
        wg_dot = raw
        if self.projection:
            sign = jnp.where(jnp.broadcast_to(jnp.asarray(self.wg0, float), (m,)) >= 0.0, 1.0, -1.0)
            wg_dot = project_gain_rate(wg, raw, sign, self.w_min, self.w_max, self.barrier_rate)
        cdot = {"xhat": affine_rate(xhat, x, u, self.lam, Wf, wg, self.slope, self.zeta), "Wf": Wf_dot,
                "wg": wg_dot}
        # The model is the input map (the geometry r, L on the paper's robot); the rest is learned.
        tau = self.model.input_for(q, u)
        names = self.model.velocity_names
        signals = {
            **{f"{n}_c": x_r[i] for i, n in enumerate(names)}, **{f"e{i + 1}": e_p[i] for i in range(e_p.shape[0])},
            **{f"eid_{n}": e_id[i] for i, n in enumerate(names)}, **{f"et_{n}": e_t[i] for i, n in enumerate(names)},
            **{f"ec_{n}": e[i] for i, n in enumerate(names)}, **{f"xhat_{n}": xhat[i] for i, n in enumerate(names)},
            "norm_eid": norm(e_id), "norm_et": norm(e_t), "norm_Wf": norm(Wf), "norm_Wg": norm(wg),
            **{f"wg_{i + 1}": wg[i] for i in range(m)}, **dict(zip(self.model.force_names, u, strict=True)),
            "proj_removed": norm(raw - wg_dot),
            "closed": jnp.where(identifying, 0.0, 1.0), "V_kin": d.lyapunov,
        }
        return tau, cdot, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        model = self.model
        eid, et = per_velocity(model, "eid_"), per_velocity(model, "et_")
        return (*per_name(model, model.velocity_names, lambda n: f"{n}_c", "command"), *error_signals(model),
                *eid, *et, *per_velocity(model, "ec_"), *per_velocity(model, "xhat_"),
                norm_of("norm_eid", eid), norm_of("norm_et", et), scalar("norm_Wf"), scalar("norm_Wg"),
                *(scalar(f"wg_{i + 1}") for i in range(self.m)), *forces(model),
                scalar("proj_removed", "1/s"),   # ‖what the projection took off the w_g rate‖
                scalar("closed"), task_lyapunov_signal("V_kin"))

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: Mechanical) -> Array:
        _, x, d = self.demands(y, ref)
        x_r = d.nu_r
        if self.error == "identification":
            V = 0.5 * jnp.sum((c["xhat"] - x_r) ** 2) + 0.5 * jnp.sum((c["xhat"] - x) ** 2)   # eq. (24)
        else:
            V = 0.5 * jnp.sum((x_r - x) ** 2)                                                   # eq. (33)
        if jnp.size(self.ideal_Wf) and jnp.size(self.ideal_wg):
            V = V + affine_weight_lyapunov(c["Wf"], c["wg"], jnp.reshape(self.ideal_Wf, (self.m, self.m)),
                                           jnp.reshape(self.ideal_wg, (self.m,)), self.alpha1, self.alpha2)
        return V
