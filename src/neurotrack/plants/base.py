"""What a plant is: continuous dynamics ẋ = f(x, u, t; params) on a flat state vector with names."""

from __future__ import annotations

from typing import ClassVar

import jax

from neurotrack.plants.drawing import Drawing
from neurotrack.plants.message_layout import MessageLayout
from neurotrack.signals import Signals, plant_signals

Array = jax.Array


class Plant:
    """Base class. Subclasses are ``@system`` dataclasses registered as ``plant`` kinds.

    A plant names its state components and inputs, measures itself (what a controller may read),
    and says which of its signals a reference tracks (``tracking_errors``).
    """

    kind: str = ""
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    tracked_names: tuple[str, ...] = ()  # keys of tracking_errors, in order
    reference_keys: tuple[str, ...] = ()  # what tracking_errors reads of the reference's sample
    # what the layers above read of a plant, declared on its class rather than looked up by its kind:
    message_layout: ClassVar[MessageLayout | None] = None  # its ROS 2 messages (None: the generic layout)
    log_replay: ClassVar[bool] = False  # the shipped experiment log (a Nexus Mecanum robot's) compares with it
    limit_keys: ClassVar[tuple[str, ...]] = ()  # parameters ``saturate``/``input_limits`` read (a law's model)
    # the parameters each kind of uncertainty moves (``neurotrack league``'s conditions are written in these roles,
    # so that "payload" or "friction ×3" means the same on every plant): "mass", "inertia", "gravity",
    # "viscous", "coulomb" (friction coefficients), "disturbance" (the amplitude of the plant's own sinusoidal
    # disturbance, one entry per force coordinate), "step" (a step disturbance's amplitude, the same shape:
    # ``plants.step_disturbance``), "limit" (actuator limits, in input units), "initial" (the
    # initial coordinates, one entry per coordinate). A role a plant lacks is absent: the league says so.
    uncertain_keys: ClassVar[dict[str, tuple[str, ...]]] = {}

    def drawing(self) -> Drawing | None:
        """What an animation draws of the plant (``plants.drawing``); None: nothing to draw."""
        return None
    units: ClassVar[dict[str, str]] = {}  # SI unit of each state, input and recorded signal ("1": unitless)
    default_unit: ClassVar[str] = ""  # the unit of a name ``units`` leaves out ("" where unknown)

    def signals(self) -> Signals:
        """The plant's signals with their units, roles and input limits (``neurotrack.signals``)."""
        return plant_signals(self)

    def input_limits(self) -> dict[str, tuple[float, float]]:
        """{input: (lower, upper)} of the inputs the plant limits (none by default)."""
        return {}

    def initial_state(self) -> Array:
        raise NotImplementedError

    def dynamics(self, x: Array, u: Array, t: Array) -> Array:
        raise NotImplementedError

    def measure(self, x: Array) -> dict[str, Array]:
        """Named measurements a controller reads (full state by default)."""
        return {"x": x}

    def saturate(self, u: Array) -> Array:
        """Actuator limits (identity by default)."""
        return u

    def tracking_errors(self, x: Array, ref: dict[str, Array]) -> dict[str, Array]:
        """Named errors reference − actual, as the metrics report them."""
        return {}

    def record(self, x: Array) -> dict[str, Array]:
        """Scalar signals to record; by default every state component by name."""
        return {n: x[i] for i, n in enumerate(self.state_names)}

    def validate(self, where: str) -> None:  # noqa: B027 - optional hook
        pass
