"""``dnn-identifier``: drive a plant open loop with an excitation and identify it by a dynamic NN online.

Not a tracking controller: its output is the excitation (``excitation.*``), mapped onto the plant's
input, and its state is the network (x̂ and the weights), learning by

    affine (the indirect-DNN paper):  x̂' = A x̂ + W_f S(x) + W_g S'(x) u,  W_f' = −α1 e_id S(x)ᵀ,
                                      w_g' = P(−α2 S'(x) ⊙ u ⊙ e_id)         # eq. (7), (16)–(17), (25)–(27)
    rnn (Pérez et al. 2013):          x̂' = A x̂ + W σ(x) + Ω u,  W' = −η e_id σ(x)ᵀ         # section 4, eq. (24)

with e_id = x̂ − x (eq. 12) on the subsystem the plant exposes (see ``neurotrack.workflows.identify``). Both
read the measured x in their activations (series-parallel), which is what makes
V = ½‖e_id‖² + ‖W̃‖²/(2α) non-increasing when the plant is a network of the same structure
(Theorem 1). ``network.free_run = true`` feeds x̂ instead (a parallel, free-running model), used to
judge frozen weights on held-out data.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack.controllers.base import Controller, ideal_weight_term, norm
from neurotrack.controllers.declared import norm_of, per_name, scalar, unit_of
from neurotrack.controllers.excitation import ExcitationFields
from neurotrack.controllers.requirements import Requires
from neurotrack.controllers.subsystems import subsystem, why_not
from neurotrack.description import option, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.networks.dynamic import (
    actuated_rows,
    affine_learning,
    affine_rate,
    affine_weight_lyapunov,
    rnn_learning,
    rnn_rate,
)
from neurotrack.networks.projection import check_projection, project_gain_rate
from neurotrack.plants.base import Plant
from neurotrack.plants.capabilities import Mechanical
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal, force_along

Array = jax.Array


def _full(value: Array, shape: tuple[int, ...], where: str) -> Array:
    a = jnp.asarray(value, float)
    try:
        return jnp.broadcast_to(a, shape)
    except ValueError:
        raise ConfigError(f"{where}: expected a scalar or shape {'x'.join(map(str, shape))}, "
                          f"got {'x'.join(map(str, a.shape))}") from None


@register("controller", "dnn-identifier")
@system
class DNNIdentifier(ExcitationFields, Controller):
    """Open-loop excitation + online dynamic-NN identification of the plant's subsystem."""

    form: str = option("auto", key="network.form", choices=("auto", "affine", "rnn"),
                       doc="auto: the plant's form (rnn on a fully actuated mechanical plant, affine otherwise)")
    free_run: bool = param(False, key="network.free_run",
                           doc="activations read the network's own x̂ (parallel) instead of the measured x")
    bias: bool = option(False, key="network.bias", doc="append a constant feature to S(x) (W_f: n × (n+1))")
    lam: Array = param(5.0, key="network.lam", check="positive", doc="λ, A = −diag(λ): scalar or per state")
    slope: float = param(1.0, key="network.slope", check="positive", doc="sigmoid slope a (affine)")
    zeta: float = param(0.1, key="network.zeta", check="positive", doc="ζ of S' = S + ζ (affine)")
    Wf0: Array = param(0.01, key="network.Wf0", doc="W_f(0): scalar (every entry) or n × n, n × (n+1) with bias")
    wg0: Array = param(0.01, key="network.wg0", doc="w_g(0): scalar or n; its signs are kept (affine)")
    W0: Array = param(0.0, key="network.W0", doc="W(0): scalar or n × n (rnn)")
    alpha1: float = param(4.0, key="gains.alpha1", check="nonneg", doc="W_f learning rate α1 (affine)")
    alpha2: float = param(3.0, key="gains.alpha2", check="nonneg", doc="W_g learning rate α2 (affine)")
    eta: float = param(1.0, key="gains.eta", check="nonneg", doc="W learning rate η (rnn)")
    projection: bool = option(True, key="projection.enabled", doc="project the W_g rate (eq. 25–27)")
    w_min: Array = param(0.005, key="projection.w_min", check="nonneg", doc="|w_g,i| ≥ w_min")
    w_max: float = param(5.0, key="projection.w_max", check="positive", doc="‖W_g‖ ≤ w_max")
    barrier_rate: float = param(float("inf"), key="projection.barrier_rate", allow_inf=True,
                                doc="k, 1/s: faces attract at rate k (inf: the exact projection)")
    ideal_Wf: Array = param((), key="lyapunov.ideal_Wf", doc="W_f* if known (a dnn-plant): adds ‖W̃_f‖²/2α1")
    ideal_wg: Array = param((), key="lyapunov.ideal_wg", doc="w_g* if known")
    ideal_W: Array = param((), key="lyapunov.ideal_W", doc="W* if known (rnn)")

    requires = Requires()   # read by capability in ``refusal``: a subsystem ``subsystems.subsystem`` derives
    learned = ("Wf", "wg", "W")   # the affine form learns W_f and w_g, the rnn form W

    def validate(self, where: str) -> None:
        if self.projection:
            check_projection(self.wg0, self.w_min, self.w_max, self.barrier_rate, where)

    @classmethod
    def refusal(cls, plant: Plant) -> str | None:
        """None if ``plant`` has a subsystem to identify (``subsystems.why_not``), else one line."""
        reason = why_not(plant)
        if reason is None:
            return None
        kind = getattr(plant, "kind", type(plant).__name__)
        return (f"{cls.kind} needs a velocity-actuated mechanical plant, or one that measures its full state with "
                f"one input per state; {kind} is {reason}")

    def model_keys_for(self, plant: Plant) -> tuple[str, ...]:
        return subsystem(plant).model_keys

    def check_model(self, where: str) -> None:
        self.check_excitation(self._sizes()[1], where)

    def network_form(self) -> str:
        """The network's form on the plant the controller's model is of."""
        return subsystem(self.model).form if self.form == "auto" else self.form

    def _sizes(self) -> tuple[int, int]:
        plant = self.model
        n, m = subsystem(plant).size(plant)
        if self.network_form() == "affine" and n != m:
            raise ConfigError(f"controller.network.form: the affine network needs as many inputs as states; "
                              f"plant '{plant.kind}' gives {n} states and {m} inputs (use 'rnn')")
        return n, m

    def gain_sign(self, n: int) -> Array:
        return jnp.where(_full(self.wg0, (n,), "controller.network.wg0") >= 0.0, 1.0, -1.0)

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        n, _ = self._sizes()
        x0 = subsystem(self.model).state(self.model, y0)   # x̂(0): the first measurement
        if self.network_form() == "affine":
            return {"xhat": x0, "Wf": _full(self.Wf0, (n, n + int(self.bias)), "controller.network.Wf0"),
                    "wg": _full(self.wg0, (n,), "controller.network.wg0")}
        return {"xhat": x0, "W": _full(self.W0, (n, n), "controller.network.W0")}

    def rates(self, c: dict[str, Array], x: Array, u: Array) -> tuple[dict[str, Array], Array]:
        """(ċ, ‖what the projection removed from the W_g rate‖): the network's state rate and its
        learning laws, the projection applied."""
        xhat = c["xhat"]
        # a traced flag, not an option: the held-out runs of ``identify`` share one compiled program
        z = jnp.where(self.free_run, xhat, x)
        e_id = xhat - x
        if self.network_form() == "affine":
            xhat_dot = affine_rate(xhat, z, u, self.lam, c["Wf"], c["wg"], self.slope, self.zeta, self.bias)
            Wf_dot, raw = affine_learning(e_id, z, u, self.alpha1, self.alpha2, self.slope, self.zeta, self.bias)
            Wf_dot, raw = self.law_rate("Wf", Wf_dot), self.law_rate("wg", raw)
            wg_dot = raw
            if self.projection:
                wg_dot = project_gain_rate(c["wg"], raw, self.gain_sign(x.shape[0]), self.w_min, self.w_max,
                                           self.barrier_rate)
            return {"xhat": xhat_dot, "Wf": Wf_dot, "wg": wg_dot}, norm(raw - wg_dot)
        Omega = actuated_rows(*self._sizes())
        # e_id = x̂ − x, so W' = −η e_id σᵀ is eq. (24) with the plant-minus-model error.
        cdot = {"xhat": rnn_rate(xhat, z, u, self.lam, c["W"], Omega),
                "W": self.law_rate("W", rnn_learning(-e_id, z, self.eta))}
        return cdot, jnp.zeros(())

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        model = self.model
        sub = subsystem(model)
        n, m = self._sizes()
        x = sub.state(model, y)
        u = self.excitation(jnp.asarray(ref.t, float), m)
        cdot, removed = self.rates(c, x, u)
        e_id = c["xhat"] - x
        labels = sub.labels(model)
        signals = {f"eid_{k}": e_id[i] for i, k in enumerate(labels)}
        signals.update({f"xnn_{k}": c["xhat"][i] for i, k in enumerate(labels)})
        signals.update({f"unn_{j + 1}": u[j] for j in range(m)})
        signals["norm_eid"] = norm(e_id)
        if "wg" in c:
            signals["norm_Wf"] = norm(c["Wf"])
            signals["norm_Wg"] = norm(c["wg"])
            signals.update({f"wg_{i + 1}": c["wg"][i] for i in range(n)})
            signals["proj_removed"] = removed
        else:
            signals["norm_W"] = norm(c["W"])
        return sub.to_plant(model, y, u), cdot, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        model = self.model
        n, m = self._sizes()
        labels = subsystem(model).labels(model)
        eid = per_name(model, labels, lambda k: f"eid_{k}")
        # the network's input: a generalised force along each velocity, or the plant's own input
        mechanical = isinstance(model, Mechanical)
        along = model.velocity_names if mechanical else model.input_names
        unn = tuple(Signal(f"unn_{j + 1}", force_along(unit_of(model, along[j])) if mechanical
                           else unit_of(model, along[j]), "controller", of=along[j]) for j in range(m))
        out = (*eid, *per_name(model, labels, lambda k: f"xnn_{k}"), *unn, norm_of("norm_eid", eid))
        if self.network_form() == "affine":
            return (*out, scalar("norm_Wf"), scalar("norm_Wg"), *(scalar(f"wg_{i + 1}") for i in range(n)),
                    scalar("proj_removed", "1/s"))
        return (*out, scalar("norm_W"))

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: Plant) -> Array:
        """V = ½‖e_id‖² [+ ‖W̃_f‖²/(2α1) + ‖W̃_g‖²/(2α2), or ‖W̃‖²/(2η), when the ideal weights are given]."""
        e_id = c["xhat"] - subsystem(plant).state(plant, y)
        V = 0.5 * jnp.sum(e_id**2)
        if "wg" in c and jnp.size(self.ideal_Wf) and jnp.size(self.ideal_wg):
            V = V + affine_weight_lyapunov(c["Wf"], c["wg"], jnp.reshape(self.ideal_Wf, c["Wf"].shape),
                                           jnp.reshape(self.ideal_wg, c["wg"].shape), self.alpha1, self.alpha2)
        if "W" in c:
            V = V + ideal_weight_term(self.ideal_W, c["W"], self.eta)
        return V
