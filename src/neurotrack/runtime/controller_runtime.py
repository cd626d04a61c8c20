"""A scenario's controller as it runs on a robot: called once per sample period with a measurement, it
returns the saturated input and keeps its state (weights, estimates, integrators, the reference's own state)
between calls.

One call is the sampled engine's period (``sim/period.py``: ``control`` and ``reference_period``) as one
compiled program over flat arrays: numbers in, numbers out, no retracing. A Python loop of ``step`` against the
simulated plant (moved by ``sim.period.hold_period``) reproduces ``sim.mode = "sampled"`` to the last bits the
engine itself keeps when only its program's structure changes (XLA fuses multiply-adds by context; tests/runtime).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import jax
import numpy as np

from neurotrack.infra.errors import ConfigError, DivergedError
from neurotrack.infra.host import configure
from neurotrack.runtime import state_file
from neurotrack.runtime.compiled import period_program, warm
from neurotrack.runtime.initial import initial_state
from neurotrack.runtime.layout import MeasurementLayout, measurement_layout
from neurotrack.runtime.units import input_unit, measurement_unit
from neurotrack.scenarios.loader import Scenario, load_scenario
from neurotrack.sim.closed_loop import ClosedLoop
from neurotrack.sim.packing import Packing
from neurotrack.sim.simulate import to_precision


def sampled(loop: ClosedLoop) -> ClosedLoop:
    """The loop in sampled mode (a continuous scenario's runtime still runs at its ``sim.sample_time``)."""
    if loop.sim.mode == "sampled":
        return loop
    sim = dataclasses.replace(loop.sim, mode="sampled", lyapunov_rate=False)  # V̇ is a continuous-mode record
    sim.validate("sim")  # sample_time must be a whole number of dt: one line naming it
    return dataclasses.replace(loop, sim=sim)


def require_deployable(scenario: Scenario) -> None:
    """A one-line ConfigError for an oracle: its model is the simulation's truth, which no robot has."""
    ctrl = scenario.loop.controller
    if ctrl.reads_truth:
        raise ConfigError(f"controller.kind: {ctrl.kind} is an oracle (it is handed the true plant), not "
                          "deployable; run the same law with its model instead")


class ControllerRuntime:
    """The controller of one scenario, stepped at ``sample_time`` (see runtime_api in the docs: docs/export.md)."""

    def __init__(self, scenario: Scenario) -> None:
        configure()  # the host settings before anything here starts JAX
        require_deployable(scenario)
        self.scenario = scenario
        self.loop = sampled(scenario.loop)
        self.precision: str = self.loop.sim.precision
        self._dtype = np.float64 if self.precision == "float64" else np.float32
        self.layout: MeasurementLayout = measurement_layout(self.loop.plant)
        plant = self.loop.plant
        self.measurement_units = tuple(measurement_unit(n, plant) for n in self.layout.names)
        self.input_names: tuple[str, ...] = tuple(plant.input_names)
        self.input_units = tuple(input_unit(n, plant) for n in self.input_names)
        self._loop = jax.tree_util.tree_map(np.asarray, to_precision(self.loop, self.precision))
        self.reset()
        self._program = period_program(self._loop, self._packing, self.layout)
        args = (self._state_vectors, np.zeros(self.layout.size, self._dtype), np.zeros((), self._dtype))
        self.compile_time_s = warm(self._program, args, self.precision)  # compiled now, not on the first call

    @classmethod
    def from_scenario(cls, scenario: Scenario | str, overrides: list[str] | list[tuple[str, Any]] | None = None
                      ) -> ControllerRuntime:
        """The runtime of a scenario by bundled name or TOML path (with dotted overrides), or built already."""
        if isinstance(scenario, Scenario):
            if overrides:
                raise ConfigError("overrides: apply them when loading the scenario (a built Scenario is final)")
            return cls(scenario)
        return cls(load_scenario(scenario, overrides))

    @property
    def sample_time(self) -> float:
        """Seconds between calls of ``step``: the scenario's ``sim.sample_time``."""
        return float(self.loop.sim.sample_time)

    @property
    def measurement_names(self) -> tuple[str, ...]:
        return self.layout.names

    # --- state -----------------------------------------------------------------------------------------------

    def initial_state(self, measurement: Any = None) -> dict[str, Any]:
        """The state at t = 0 (numpy leaves in the runtime's precision): the controller started on the
        scenario's initial plant state, or on ``measurement`` (the robot's first one) when given."""
        y0 = None if measurement is None else self.layout.to_dict(self.layout.check(measurement))
        return initial_state(self.loop, self.precision, y0)

    def reset(self, measurement: Any = None) -> None:
        """Back to the initial state (``initial_state(measurement)``): weights, estimates, integrators, reference."""
        state = self.initial_state(measurement)
        self._packing = Packing.of(state)
        self._state_vectors = self._packing.pack_host(state)

    @property
    def state(self) -> dict[str, Any]:
        """``{"ctrl": the controller's state pytree, "ref": the reference's state}``, numpy copies."""
        vectors = tuple(np.asarray(v) for v in self._state_vectors)
        return jax.tree_util.tree_map(np.array, self._packing.unpack(vectors))

    @state.setter
    def state(self, tree: Any) -> None:
        self._set_named(state_file.named_leaves(tree), "state")

    def save_state(self, path: str | Path) -> Path:
        """The state to ``path`` (.npz of named arrays), e.g. the weights learned on a run, to resume later."""
        return state_file.save(path, self.state, {"scenario": self.scenario.name, "precision": self.precision})

    def load_state(self, path: str | Path) -> None:
        """Restore a state written by ``save_state`` (any precision); a file of another structure is refused."""
        arrays, meta = state_file.load(path)
        self._set_named(arrays, f"state file {path} (scenario {meta.get('scenario', '?')})")

    def _set_named(self, arrays: dict[str, np.ndarray], where: str) -> None:
        leaves = list(state_file.fitted(arrays, state_file.named_leaves(self.state), where).values())
        self._state_vectors = self._packing.pack_host(leaves)  # in pytree order, as named_leaves gives them

    # --- the call --------------------------------------------------------------------------------------------

    def step(self, measurement: Any, t: float) -> np.ndarray:
        """u (len(input_names), float64, saturated) for ``measurement`` (dict name -> number, or a 1-D array in
        ``measurement_names`` order) sampled at ``t`` seconds; the state advances by one ``sample_time``.
        A bad measurement or time raises ConfigError, a non-finite output DivergedError; either way the state
        is left as it was."""
        y = self.layout.check(measurement)
        if self._dtype is not np.float64:
            y = y.astype(self._dtype)
        tt = self._time(t)
        with jax.enable_x64(self.precision == "float64"):
            out, vectors = self._program(self._state_vectors, y, tt)
            out = np.asarray(out, dtype=np.float64)  # u and, last, 1 when u and the new state are finite
        if out[-1] != 1.0:
            raise DivergedError(f"controller: non-finite input or state at t = {float(tt):g} s from a finite "
                                "measurement; the state is kept as it was before this call")
        self._state_vectors = vectors
        return out[:-1]

    def _time(self, t: Any) -> np.ndarray:
        try:
            value = float(t)
        except (TypeError, ValueError):
            raise ConfigError(f"t: not a number ({t!r})") from None
        if not math.isfinite(value):
            raise ConfigError(f"t: must be finite, got {value}")
        return np.asarray(value, self._dtype)
