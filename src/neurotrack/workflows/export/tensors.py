"""Named tensors of an exported controller step: what each input and output is, its shape, order and units."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

# units of the reference sample keys (per component); a derivative of order n divides by s^n
REFERENCE_UNITS = {"pose": ("m", "m", "rad"), "vel": ("m/s", "rad/s"), "pose_rate": ("m/s", "m/s", "rad/s"),
                   "heading_cs": ("1", "1"), "q": ("rad", "rad"), "dq": ("rad/s", "rad/s"),
                   "ddq": ("rad/s^2", "rad/s^2")}


@dataclass(frozen=True)
class Tensor:
    """One named input or output: ``role`` is state, measurement, reference, time, input or next_state."""

    name: str
    shape: tuple[int, ...]
    role: str
    description: str
    components: tuple[str, ...] = ()
    units: tuple[str, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self, dtype: str) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "shape": list(self.shape), "dtype": dtype, "role": self.role,
                               "description": self.description}
        if self.components:
            out["components"] = list(self.components)
        if self.units:
            out["units"] = list(self.units)
        return {**out, **self.extra}


def per_second(unit: str, order: int) -> str:
    """The unit of the ``order``-th time derivative: m -> m/s -> m/s^2; m/s -> m/s^2; 1 -> 1/s."""
    if order == 0 or not unit:
        return unit
    base, _, den = unit.partition("/")
    power = 0
    if den:
        s, _, p = den.partition("^")
        if s != "s":
            return f"({unit})/s^{order}"
        power = int(p or 1)
    power += order
    return f"{base}/s" if power == 1 else f"{base}/s^{power}"


def reference_units(key: str, order: int, size: int) -> tuple[str, ...]:
    units = REFERENCE_UNITS.get(key)
    if units is None or len(units) != size:
        return ()
    return tuple(per_second(u, order) for u in units)


def nested_list(a: np.ndarray) -> Any:
    """An array as (nested) lists of Python floats (a scalar as one float), for JSON."""
    return np.asarray(a, dtype=np.float64).tolist()
