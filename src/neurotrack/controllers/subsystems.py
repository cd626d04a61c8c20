"""Which subsystem of a plant a dynamic neural network identifies, and how its input reaches the plant.

| plant | network state x | network input | plant input | form |
| --- | --- | --- | --- | --- |
| ``diffdrive`` | ν = (v, ω) | τ̄ = B̄τ = (force, moment) | τ = B̄⁻¹τ̄ | affine (000): square, g = M̄⁻¹ diagonal |
| ``double-pendulum`` | (q1, q2, dq1, dq2) | joint torques τ | τ | fixed-input (004): Ω = [0; I] |
| ``dnn-plant`` | its state | u | u | affine (000): exact, no approximation error |

The ``plant`` each function receives is the controller's *model* of the plant (its geometry), never the
simulated truth.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import jax

from neurotrack.errors import ConfigError
from neurotrack.plants.base import Plant
from neurotrack.plants.diffdrive import wheel_torques

Array = jax.Array


@dataclass(frozen=True)
class Subsystem:
    """The part of a plant a dynamic network identifies, and how its input reaches the plant."""

    form: str                                           # "affine" (000) or "rnn" (004)
    state: Callable[[Plant, dict[str, Array]], Array]   # network state x from the measurement
    to_plant: Callable[[Plant, Array], Array]           # network input -> plant input
    size: Callable[[Plant], tuple[int, int]]            # (n states, m inputs)
    labels: Callable[[Plant], tuple[str, ...]]          # names of the network's states
    note: str
    defaults: dict[str, Any] = field(default_factory=dict)  # identifier settings that suit this plant
    model_keys: tuple[str, ...] = ()                        # what ``to_plant`` reads of the model
    t_final: float = 60.0                                   # default length of the learning run, s


def _diffdrive_to_plant(plant: Any, tau_bar: Array) -> Array:
    # Geometry (r, L) is known; mass, inertia and friction are what the network learns.
    return wheel_torques(tau_bar, plant.wheel_radius, plant.half_axle)


SUBSYSTEMS: dict[str, Subsystem] = {
    "diffdrive": Subsystem(
        form="affine", state=lambda p, y: y["nu"], to_plant=_diffdrive_to_plant, size=lambda p: (2, 2),
        labels=lambda p: ("v", "omega"),
        note="velocity subsystem ν = (v, ω), input τ̄ = B̄τ (force, moment); g = M̄⁻¹ is diagonal",
        model_keys=("wheel_radius", "half_axle"),
        defaults={"network": {"lam": [0.5, 1.0]}, "gains": {"alpha1": 4.0, "alpha2": 3.0},
                  "excitation": {"amplitude": [8.0, 3.0], "f_min": 0.2, "f_max": 2.0}}),
    "double-pendulum": Subsystem(
        form="rnn", state=lambda p, y: y["x"], to_plant=lambda p, u: u, size=lambda p: (4, 2),
        labels=lambda p: ("q1", "q2", "dq1", "dq2"),
        note="full state (q1, q2, dq1, dq2), input the joint torques through Ω = [0; I]",
        defaults={"network": {"lam": 20.0}, "gains": {"eta": 50.0},
                  "excitation": {"amplitude": [2.0, 1.0], "f_min": 0.05, "f_max": 2.0}}),
    "dnn-plant": Subsystem(
        form="affine", state=lambda p, y: y["x"], to_plant=lambda p, u: u,
        size=lambda p: (len(p.wg), len(p.wg)), labels=lambda p: tuple(p.state_names),
        note="the plant's own state; the plant is an affine DNN (no approximation error)",
        defaults={"network": {"lam": [3.0, 6.0]}, "gains": {"alpha1": 4.0, "alpha2": 3.0},
                  "excitation": {"amplitude": 3.0}}),
}


def subsystem(plant_kind: str, where: str = "plant.kind") -> Subsystem:
    if plant_kind not in SUBSYSTEMS:
        raise ConfigError(f"{where}: no identifiable subsystem known for plant '{plant_kind}' "
                          f"(known: {', '.join(sorted(SUBSYSTEMS))})")
    return SUBSYSTEMS[plant_kind]
