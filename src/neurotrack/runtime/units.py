"""Units of the measurements and inputs a runtime reads and writes (SI; ``""`` where unknown)."""

from __future__ import annotations

from neurotrack.result_set import UNITS

# measurement components beyond the signals every result names (result_set.UNITS)
_MEASURED = {"v": "m/s", "omega": "rad/s", "w_right": "rad/s", "w_left": "rad/s", "xdot": "m/s", "ydot": "m/s",
             "thetadot": "rad/s"}
# inputs whose unit depends on the plant: the Mecanum robot's armature voltages, the DNN plant's unitless u
_INPUTS_BY_PLANT = {"mecanum": "V", "dnn-plant": "1"}


def measurement_unit(name: str, plant_kind: str) -> str:
    """The unit of one flat measurement component (``"m"``, ``"rad/s"``); the DNN plant's states are unitless."""
    if plant_kind == "dnn-plant":
        return "1"
    return _MEASURED.get(name, UNITS.get(name, ""))


def input_unit(name: str, plant_kind: str) -> str:
    """The unit of one plant input (``"N m"``, ``"V"``)."""
    return _INPUTS_BY_PLANT.get(plant_kind, UNITS.get(name, ""))
