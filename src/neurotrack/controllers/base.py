"""What a controller is: an output law and the derivative of its own state (weights, estimates, ∫e).

A controller is handed *its model* of the plant (``model``), never the simulated truth, as Drake's
``InverseDynamicsController`` is handed "the model of the plant for control". The model is an
instance of the plant's own class, filled from the scenario's nominal plant when the scenario is built
(``controller.model.*`` sets it apart from the truth, ``plant.*``), and a law reads of it only the
parameters its class declares in ``model_keys``. The laws see the plant only through ``measure``.

``step`` returns the plant input u, the time derivative of the controller's state pytree and named
scalar signals to record; ``declared_signals`` declares each of them (role, unit). In continuous mode the
engine integrates that derivative with the plant; in sampled mode ``update`` advances it once per sample
period (forward Euler by default, as firmware).
``lyapunov`` is a diagnostic: the loop hands it the true plant, which the candidate may read.

*Learned laws and their mutations.* ``learned`` names the state entries whose rates are learning laws
(weights, parameter estimates). Every such rate passes through ``law_rate(name, rate)`` — the identity —
before any leakage or projection is applied, which is the hook the test suite turns: ``with_law_factors``
gives a copy of a controller whose laws are multiplied by traced factors (−1 flips a law, 0 freezes it), so
the correct law and its mutants run as one vmapped batch, and every Lyapunov test is checked to fail on a
wrong law.

*Ablations.* ``ablations`` names, for ``neurotrack ablate``, the overrides that switch parts of the law off
(the standard names in ``ABLATIONS``: ``learning-off`` freezes the weights at their initial values,
``network-removed`` zeroes the network's output term, ``robust-off`` the robust term, ``adaptation-off``
freezes a parameter estimate, ``baseline`` removes every learned term); ``full`` is the law as configured.
A controller declares the ones that apply to it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.controllers.requirements import Requires
from neurotrack.description import param, system
from neurotrack.plants.base import Plant
from neurotrack.references.base import RefView
from neurotrack.signals import Signal

Array = jax.Array
State = Any  # a pytree of arrays

# the standard ablations of a neuro-adaptive law, in the order ``neurotrack ablate`` runs and prints them
ABLATIONS = ("full", "learning-off", "network-removed", "robust-off", "adaptation-off", "baseline")


def model_field() -> Any:
    """The controller's model of the plant: a pytree child set by the scenario builder, not a config key."""
    return dataclasses.field(default=None, metadata={"static": False, "model": True})


@dataclasses.dataclass(frozen=True, eq=False)
class Controller:
    """Base class. Subclasses are ``@system`` dataclasses registered as ``controller`` kinds."""

    model: Plant | None = model_field()

    kind: ClassVar[str] = ""
    requires: ClassVar[Requires] = Requires()  # the plant capabilities the law reads (checked when built)
    reference_keys: ClassVar[tuple[str, ...]] = ()  # what it reads of the reference's sample
    model_keys: ClassVar[tuple[str, ...]] = ()  # what the law reads of its model (``controller.model.*``)
    learned: ClassVar[tuple[str, ...]] = ()  # state entries whose rates are learning laws (``law_rate``)
    ablations: ClassVar[Mapping[str, tuple[str, ...]]] = {}  # name -> ``--set`` overrides (``neurotrack ablate``)
    # the law runs on the encoders alone, as the robot's firmware did: replay-log replays it on a logged run
    firmware_replay: ClassVar[bool] = False
    # the law reads its model's dynamics (M̂, Ĉ, ĝ, F̂: the plant's θ), so every parameter θ is made of
    reads_model_dynamics: ClassVar[bool] = False
    # a non-deployable reference: the law is handed the true plant as its model (``computed-torque-oracle``),
    # the only controller allowed to read the truth; results and tables label it so
    reads_truth: ClassVar[bool] = False
    # a classical baseline (PID, computed torque, Slotine–Li, sliding mode, disturbance observer): what a law
    # is compared against (``neurotrack ablate --baselines``, the league)
    classical: ClassVar[bool] = False
    # the base class whose step this one's is, where the class adds only facts such as ``reads_truth`` (not
    # inherited: see ``as_run``)
    runs_as: ClassVar[type[Controller] | None] = None

    @property
    def unused_keys(self) -> tuple[str, ...]:
        """Settings this controller declares but does not read on its model's plant (``TaskLoop``: the other
        task's gains); a search space leaves them out."""
        return ()

    def ablation_overrides(self) -> dict[str, tuple[str, ...]]:
        """``full`` (no override) and the declared ablations, standard names first (see ``ABLATIONS``)."""
        order = [n for n in ABLATIONS if n in self.ablations] + [n for n in self.ablations if n not in ABLATIONS]
        return {"full": (), **{n: tuple(self.ablations[n]) for n in order if n != "full"}}

    def law_rate(self, name: str, rate: Array) -> Array:
        """The rate of the learned quantity ``name`` as its law gives it (the identity: the mutation hook)."""
        return rate

    @classmethod
    def refusal(cls, plant: Plant) -> str | None:
        """None if this law can drive ``plant``, else one line naming the missing capability."""
        return cls.requires.missing(cls.kind, plant)

    def model_keys_for(self, plant: Plant) -> tuple[str, ...]:
        """The model parameters the law reads on ``plant``: its own ``model_keys``; for a law that reads its
        model's dynamics, every parameter θ is made of (``theta_keys``); for a law that maps a generalised
        force to the inputs through its model, what that map reads (``input_model_keys``); for a law
        behind the plant's task, what the task reads of the model (``twist_keys``); and for a law behind the
        actuator-space task, what the plant's actuator rates read (``actuator_model_keys``)."""
        dynamics = getattr(plant, "theta_keys", ()) if self.reads_model_dynamics else ()
        extra = getattr(plant, "input_model_keys", ()) if self.requires.mechanical else ()
        task = getattr(plant, "twist_keys", ()) if self.requires.task else ()
        actuators = getattr(plant, "actuator_model_keys", ()) if self.requires.actuator_speeds else ()
        return tuple(dict.fromkeys((*self.model_keys, *dynamics, *extra, *task, *actuators)))

    def as_run(self) -> Controller:
        """This controller as the engine runs it: an instance of the class whose law it runs where its own class
        declares one (``runs_as``, not inherited: a subclass that changes the law is its own program), so that
        two laws with one step are one compiled program (the oracle is computed torque handed the truth)."""
        cls = program_class(type(self))
        if cls is type(self):
            return self
        run = object.__new__(cls)
        for f in dataclasses.fields(self):
            object.__setattr__(run, f.name, getattr(self, f.name))
        return run

    def with_model(self, model: Plant) -> Controller:
        """This controller holding ``model`` as its belief of the plant."""
        return dataclasses.replace(self, model=model)

    def check_model(self, where: str) -> None:  # noqa: B027 - optional hook
        """Checks of the settings against the model (sizes, channels), once the scenario has set it."""

    def initial_state(self, y0: dict[str, Array]) -> State:
        """The controller's state at t = 0, from its settings, its model and the first measurement ``y0``."""
        raise NotImplementedError

    def step(self, c: State, y: dict[str, Array], ref: RefView) -> tuple[Array, State, dict[str, Array]]:
        raise NotImplementedError

    def declared_signals(self) -> tuple[Signal, ...]:
        """Every signal ``step`` records, with its role and unit (``neurotrack.controllers.declared``): static,
        from the settings and the model's Signals table. Each law declares its own (tests check the set is
        exactly what ``step`` records); a law that declares nothing leaves its signals' units unknown."""
        return ()

    def update(self, c: State, cdot: State, sample_time: float) -> State:
        """Discrete update of the controller state over one sample period."""
        return jax.tree_util.tree_map(lambda a, b: a + sample_time * b, c, cdot)

    def lyapunov(self, c: State, y: dict[str, Array], ref: RefView, plant: Plant) -> Array:
        """The Lyapunov candidate of the closed loop (0 where the controller states none); ``plant`` is the
        truth, which a diagnostic may read and a law may not."""
        return jax.numpy.zeros(())

    def validate(self, where: str) -> None:  # noqa: B027 - optional hook
        pass


def program_class(cls: type[Controller]) -> type[Controller]:
    """The class whose step ``cls``'s is: its own ``runs_as`` (a base class with the same fields: what it adds
    are class facts, such as being handed the truth), else ``cls``."""
    base = vars(cls).get("runs_as")
    if base is None:
        return cls
    if not issubclass(cls, base) or [f.name for f in dataclasses.fields(base)] != [f.name for f in
                                                                                   dataclasses.fields(cls)]:
        raise TypeError(f"{cls.__qualname__}.runs_as: {base.__qualname__} must be a base class with the same fields")
    return base


def weighted_sq(err: Array, gain: Array) -> Array:
    """Σ err²/gain over the entries with gain > 0: the weight-error term of a Lyapunov candidate (a zero
    gain freezes that estimate: no term, rather than a division by zero)."""
    gain = jnp.broadcast_to(gain, err.shape)
    safe = jnp.where(gain > 0, gain, 1.0)
    return jnp.sum(jnp.where(gain > 0, err**2 / safe, 0.0))


def ideal_weight_term(ideal: Array, estimate: Array, gain: Array) -> Array:
    """½ Σ (W* − Ŵ)²/Γ when the ideal weights W* are given (an empty ``ideal``: 0), the weight part of every
    candidate here; W* is reshaped to Ŵ's shape."""
    if not jnp.size(ideal):
        return jnp.zeros(())
    return 0.5 * weighted_sq(jnp.reshape(jnp.asarray(ideal, float), jnp.shape(estimate)) - estimate,
                             jnp.asarray(gain))


def norm(a: Array) -> Array:
    """‖a‖ (Frobenius for matrices), the weight and error norms every controller records."""
    return jnp.sqrt(jnp.sum(a**2))


def unit_direction(e: Array, eps: Array = 0.0) -> Array:
    """e/(‖e‖ + ε): the boundary-layer sign of a robust term (Hoang et al. 2013, eq. 21); with ε = 0 the exact
    e/‖e‖, 0 at e = 0 (López & Llama's α(r), eq. 8). Its value and derivatives stay finite at e = 0 (no NaN in a
    jvp or a grad)."""
    sq = jnp.sum(e**2)
    n = jnp.where(sq > 0, jnp.sqrt(jnp.where(sq > 0, sq, 1.0)), 0.0)  # ‖e‖ with a finite derivative at 0
    denom = n + eps
    safe = jnp.where(denom > 0, denom, 1.0)  # keeps 0/0 out of the value and its derivative
    return jnp.where(denom > 0, e / safe, jnp.zeros_like(e))


_MUTABLE: dict[type, type] = {}


def _mutable_class(cls: type) -> type:
    """``cls`` with a traced ``law_factors`` leaf (one factor per entry of ``cls.learned``) on its laws."""
    if cls not in _MUTABLE:
        def law_rate(self: Any, name: str, rate: Array) -> Array:
            factor = self.law_factors[type(self).learned.index(name)]
            return factor * super(sub, self).law_rate(name, rate)

        sub = type(f"{cls.__name__}Mutable", (cls,), {
            "__module__": cls.__module__, "__qualname__": f"{cls.__qualname__}Mutable",
            "__annotations__": {"law_factors": "Array"}, "law_rate": law_rate,
            "law_factors": param((), doc="factor on each learned law's rate, in the order of ``learned``")})
        _MUTABLE[cls] = system(sub)
    return _MUTABLE[cls]


def with_law_factors(controller: Controller, factors: Mapping[str, float] | None = None) -> Controller:
    """A copy of ``controller`` whose learned laws' rates are multiplied by ``factors[name]`` (1 for a name
    not given): −1 flips a law, 0 freezes it. The factors are traced, so the correct law and its mutants are
    one compiled program (a vmapped batch). For tests: a Lyapunov test that passes on the law must fail on
    its mutants."""
    cls = type(controller)
    unknown = sorted(set(factors or {}) - set(cls.learned))
    if unknown:
        raise ValueError(f"{cls.__name__} learns {', '.join(cls.learned) or 'nothing'}, not {', '.join(unknown)}")
    values = {f.name: getattr(controller, f.name) for f in dataclasses.fields(controller) if f.init}
    values.pop("law_factors", None)
    base = cls.__mro__[1] if cls in _MUTABLE.values() else cls
    vector = np.asarray([float((factors or {}).get(n, 1.0)) for n in cls.learned], dtype=np.float64)
    return _mutable_class(base)(**values, law_factors=vector)
