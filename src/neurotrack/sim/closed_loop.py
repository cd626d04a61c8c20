"""The closed loop: plant + controller + reference + run settings, one description, one state pytree.

State: ``{"plant": x, "ctrl": controller pytree, "ref": reference state}``. ``plant`` is the simulated
truth; the controller holds its own model of it (``controller.model``) and reads the truth only through
``plant.measure``. A loop built without a model hands the controller a copy of the plant as its model.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp

from neurotrack.controllers.base import Controller
from neurotrack.description import option, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.plants.base import Plant
from neurotrack.references.base import Reference, RefView
from neurotrack.signals import MIXED, Columns, Signal, declared_unit

Array = jax.Array
State = dict[str, Any]


@system
class SimSettings:
    """How a scenario is run. All options are static: they fix the shape of the compiled program."""

    t_final: float = option(10.0, check="positive", doc="s")
    dt: float = option(1e-3, check="positive", doc="RK4 step, s")
    mode: str = option("continuous", choices=("continuous", "sampled"),
                       doc="controller inside every RK4 stage, or every sample_time with zero-order hold")
    sample_time: float = option(0.01, check="positive", doc="controller period in sampled mode, s")
    record_dt: float = option(0.01, check="positive", doc="spacing of recorded samples, s")
    steady_fraction: float = option(1.0 / 3.0, check="positive", doc="steady window: the last fraction")
    divergence_limit: float = param(1e6, check="positive", doc="|plant state| beyond this is divergence")
    record_lyapunov: bool = option(True, doc="record the controller's Lyapunov candidate (evaluated on the true "
                                             "plant, a diagnostic the law never reads); off for runs judged on "
                                             "tracking and effort alone, whose program it is then not part of")
    lyapunov_rate: bool = option(False, doc="record V̇ along the vector field (jvp; continuous mode only: "
                                            "sampled, V's per-period change is the recorded lyapunov's)")
    precision: str = option("float64", choices=("float64", "float32"),
                            doc="arithmetic of the compiled run; float32 for large batches, checked in tests")
    noise_std: float = param(0.0, check="nonneg", doc="std of Gaussian noise on every measurement (sampled)")
    noise_seed: int = param(0, doc="seed of the measurement noise")
    jitter: float = param(0.0, check="nonneg",
                          doc="input latency jitter: each new input applies after U(0, jitter)·sample_time (sampled)")
    latency: float = param(0.0, check="nonneg",
                           doc="fixed input latency, a fraction of the sample period: each new input applies after "
                               "min(latency + U(0, jitter), 1)·sample_time (1: one sample of delay; sampled)")

    def validate(self, where: str) -> None:
        if self.dt > self.t_final:
            raise ConfigError(f"{where}.dt: step {self.dt} is longer than t_final {self.t_final}")
        if self.mode == "sampled":
            self._ratio(self.sample_time, self.dt, f"{where}.sample_time", "dt")
        self._ratio(self.record_dt, self.base_dt, f"{where}.record_dt",
                    "sample_time" if self.mode == "sampled" else "dt")
        simulated = self.n_records * self.steps_per_record * self.base_dt
        if abs(simulated - self.t_final) > 1e-9 * max(self.t_final, 1.0):  # a run ends on a recorded instant
            raise ConfigError(f"{where}.t_final: {self.t_final:g} s is not a whole number of record_dt = "
                              f"{self.record_dt:g} s (the run would end at {simulated:g} s)")
        if self.lyapunov_rate and not self.record_lyapunov:
            raise ConfigError(f"{where}.lyapunov_rate: needs sim.record_lyapunov = true (V̇ is V's rate)")
        if self.mode == "sampled" and self.lyapunov_rate:
            # a sampled controller's state jumps once a period: V has no rate, only a change per period
            raise ConfigError(f"{where}.lyapunov_rate: needs sim.mode = 'continuous'; in sampled mode record "
                              "every period (record_dt = sample_time) and read the change of the recorded "
                              "lyapunov (metrics.lyapunov_metrics: its rises)")
        if self.mode != "sampled":
            for name in ("noise_std", "jitter", "latency"):
                if float(getattr(self, name)) > 0:
                    raise ConfigError(f"{where}.{name}: needs sim.mode = 'sampled' (the controller samples)")
        for name in ("jitter", "latency"):
            if not 0.0 <= float(getattr(self, name)) <= 1.0:
                raise ConfigError(f"{where}.{name}: a fraction of the sample period in [0, 1], got "
                                  f"{float(getattr(self, name))}")
        if not 0.0 < self.steady_fraction <= 1.0:
            raise ConfigError(f"{where}.steady_fraction: must be in (0, 1], got {self.steady_fraction}")

    @staticmethod
    def _ratio(a: float, b: float, where: str, name: str) -> int:
        n = round(a / b)
        if n < 1 or abs(n * b - a) > 1e-9 * max(a, 1.0):
            raise ConfigError(f"{where}: {a} must be a whole multiple of {name} = {b}")
        return n

    @property
    def base_dt(self) -> float:
        """Time advanced by one engine step: dt (continuous) or one controller period (sampled)."""
        return self.sample_time if self.mode == "sampled" else self.dt

    @property
    def substeps(self) -> int:
        return round(self.sample_time / self.dt) if self.mode == "sampled" else 1

    @property
    def steps_per_record(self) -> int:
        return max(1, round(self.record_dt / self.base_dt))

    @property
    def n_records(self) -> int:
        return max(1, round(self.t_final / (self.base_dt * self.steps_per_record)))

    def as_run(self) -> SimSettings:
        """These settings as the engine's run reads them: the options it does not read set alike (the steady
        window, which the metrics read after the run; a continuous run's ``sample_time``; ``t_final`` and
        ``record_dt`` as the whole steps they come to), so runs that differ only there are one compiled program
        (the league's robots from different papers' scenarios, a run 40 s long however it was written)."""
        step = self.steps_per_record * self.base_dt
        return dataclasses.replace(
            self, steady_fraction=1.0 / 3.0, sample_time=self.sample_time if self.mode == "sampled" else self.dt,
            record_dt=step, t_final=self.n_records * step)


@system
class ClosedLoop:
    """Plant, controller and reference with the settings to run them."""

    plant: Plant
    controller: Controller
    reference: Reference
    sim: SimSettings

    def __post_init__(self) -> None:
        if self.controller.model is None:  # a loop built by hand: the controller believes the plant as given
            object.__setattr__(self, "controller", self.controller.with_model(self.plant))

    def as_run(self) -> ClosedLoop:
        """This loop as the engine's run reads it: its settings (``SimSettings.as_run``) and its controller
        (``Controller.as_run``) set alike where they differ only outside the program."""
        return dataclasses.replace(self, controller=self.controller.as_run(), sim=self.sim.as_run())

    def initial_state(self) -> State:
        x0 = self.plant.initial_state()
        s = {"plant": x0, "ctrl": self.controller.initial_state(self.plant.measure(x0)),
             "ref": self.reference.initial_state()}
        if self.sim.mode == "sampled":  # the input on hold from the last period (latency jitter)
            s["hold"] = jnp.zeros(len(self.plant.input_names))
        return s

    def measure(self, x: Array, noise_key: Array | None = None, noise: Any = None) -> Any:
        """What the controller reads of plant state ``x``: ``plant.measure``, plus ``sim.noise_std`` Gaussian noise
        on every leaf when a key is given (the sampled run's, the environments' and the ROS robot's one draw), or
        ``sim.noise_std`` times ``noise``: standard normal draws made ahead (``measurement_noise``)."""
        y = self.plant.measure(x)
        if noise_key is not None:
            noise = self.measurement_noise(noise_key, y)
        if noise is None:
            return y
        return jax.tree_util.tree_map(lambda a, z: a + self.sim.noise_std * z, y, noise)

    @staticmethod
    def measurement_noise(noise_key: Array, y: Any) -> Any:
        """Standard normal draws shaped as measurement ``y``'s leaves, one key of ``noise_key`` a leaf."""
        leaves, treedef = jax.tree_util.tree_flatten(y)
        keys = jax.random.split(noise_key, len(leaves))
        return jax.tree_util.tree_unflatten(treedef, [jax.random.normal(k, jnp.shape(a))
                                                      for a, k in zip(leaves, keys, strict=True)])

    def control(self, s: State, t: Array, noise_key: Array | None = None
                ) -> tuple[Array, Any, dict[str, Array], RefView]:
        """Measure (with noise when a key is given), sample the reference, run the controller; u saturated."""
        y = self.measure(s["plant"], noise_key)
        rv = RefView(self.reference, s["ref"], t)
        u, cdot, signals = self.controller.step(s["ctrl"], y, rv)
        return self.plant.saturate(u), cdot, signals, rv

    def derivative(self, s: State, t: Array) -> tuple[State, Array, dict[str, Array]]:
        """ṡ of the continuous loop, with the input and controller signals at (s, t)."""
        u, cdot, signals, rv = self.control(s, t)
        sdot = {"plant": self.plant.dynamics(s["plant"], u, t), "ctrl": cdot, "ref": rv.zdot}
        return sdot, u, signals

    def lyapunov(self, s: State, t: Array) -> Array:
        """The controller's Lyapunov candidate, a diagnostic: handed the true plant (the law never is)."""
        y = self.plant.measure(s["plant"])
        return self.controller.lyapunov(s["ctrl"], y, RefView(self.reference, s["ref"], t), self.plant)

    def signal_names(self) -> tuple[str, ...]:
        """The names of the recorded signals (in the pytree order a result keeps them), known before the run:
        the first record traced for its shapes only (``jax.eval_shape``: nothing is computed or compiled)."""

        def first() -> dict[str, Array]:
            s, t = self.initial_state(), jnp.zeros(())
            if self.sim.mode == "sampled":
                u, _, signals, _ = self.control(s, t)
                return self.record(s, t, u, signals)
            sdot, u, signals = self.derivative(s, t)
            return self.record(s, t, u, signals, sdot)

        return tuple(jax.eval_shape(first))

    def columns(self, recorded: Any = None) -> Columns:
        """Every signal a run records, declared with its role and unit where it is produced (static: nothing is
        traced): time; the plant's states and records and its inputs (its Signals table); the reference's
        records (``Reference.declared_signals``); the error e_<name> of each tracked signal, in that signal's
        unit by construction; the controller's (``Controller.declared_signals``); the Lyapunov candidate. A
        recorded name no one declares (a law written outside neurotrack that declares nothing) gets role
        ``"controller"`` and an unknown unit ``""`` from the result (``Result.from_raw``). Given the names a run
        ``recorded``, the plant's part is read from them and the units its class declares, evaluating nothing
        (a warm run traces no program); without, from its Signals table."""
        if recorded is None:   # the plant's records by evaluating its equations once (its Signals table)
            table = self.plant.signals()
            plant: tuple[Signal, ...] = (*table.states, *table.recorded)
            inputs = tuple(Signal(x.name, x.unit, "input", x.limits) for x in table.inputs)
        else:
            plant, inputs = self._plant_columns(recorded)
        unit = {s.name: s.unit for s in plant}
        errors = tuple(Signal(f"e_{n}", unit.get(n, declared_unit(self.plant, n)), "error", of=n)
                       for n in self.plant.tracked_names)
        lyapunov = ((Signal("lyapunov", MIXED, "lyapunov"),
                     *((Signal("lyapunov_dot", MIXED, "lyapunov", of="lyapunov"),)
                       if self.sim.lyapunov_rate and self.sim.mode != "sampled" else ()))
                    if self.sim.record_lyapunov else ())
        reference, controller = self.reference.declared_signals(), self.controller.declared_signals()
        if recorded is not None:   # what the reference and the controller declare is theirs, not the plant's
            names = {s.name for s in (*reference, *controller)}
            plant = tuple(s for s in plant if s.name not in names)
        return Columns((Signal("t", "s", "time"), *plant, *reference, *errors, *inputs, *controller, *lyapunov),
                       plant=self.plant)

    def _plant_columns(self, recorded: Any) -> tuple[tuple[Signal, ...], tuple[Signal, ...]]:
        """The plant's states and records and its inputs, from the names a run recorded and the units the plant
        class declares (static: ``Plant.signals`` would evaluate the plant's equations, eagerly, to name its
        records and measurement components)."""
        states, inputs = tuple(self.plant.state_names), tuple(self.plant.input_names)
        limits = self.plant.input_limits()
        engine = {"t", "lyapunov", "lyapunov_dot", *inputs, *(f"e_{n}" for n in self.plant.tracked_names)}
        extra = [n for n in recorded if n not in states and n not in engine]
        return ((*(Signal(n, declared_unit(self.plant, n), "state") for n in states),
                 *(Signal(n, declared_unit(self.plant, n), "recorded") for n in extra)),
                tuple(Signal(n, declared_unit(self.plant, n), "input", limits.get(n)) for n in inputs))

    def plant_record(self, s: State, t: Array, u: Array) -> dict[str, Array]:
        """The recorded signals that do not need the controller: time, plant, reference, errors e_*, inputs."""
        sample = self.reference.sample(s["ref"], t)
        rec: dict[str, Array] = {"t": jnp.asarray(t, float)}
        rec.update(self.plant.record(s["plant"]))
        rec.update(self.reference.record(sample))
        rec.update({f"e_{k}": v for k, v in self.plant.tracking_errors(s["plant"], sample).items()})
        rec.update({n: u[i] for i, n in enumerate(self.plant.input_names)})
        return {k: jnp.asarray(v, float) for k, v in rec.items()}

    def record(self, s: State, t: Array, u: Array, signals: dict[str, Array],
               sdot: State | None = None) -> dict[str, Array]:
        """The named scalar signals of one recorded instant: ``plant_record``'s, the controller's, its Lyapunov
        candidate (unless ``sim.record_lyapunov`` is off)."""
        rec = self.plant_record(s, t, u)
        rec.update(signals)
        if sdot is not None and self.sim.lyapunov_rate:
            t = jnp.asarray(t, float)
            V, Vdot = jax.jvp(self.lyapunov, (s, t), (sdot, jnp.ones_like(t)))
            rec["lyapunov"], rec["lyapunov_dot"] = V, Vdot
        elif self.sim.record_lyapunov:
            rec["lyapunov"] = self.lyapunov(s, t)
        return {k: jnp.asarray(v, float) for k, v in rec.items()}
