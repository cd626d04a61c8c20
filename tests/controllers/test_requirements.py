"""What a law needs of a plant is read off the plant's capabilities, never its kind: the per-wheel TLNAC
needs a motor-driven plant that measures each motor's speed (the actuator-space task), and its model is what
the plant's actuator rates read."""

from __future__ import annotations

import dataclasses

import neurotrack.plants  # noqa: F401 - registers the bundled plants
from neurotrack.controllers.requirements import Requires
from neurotrack.plants.capabilities import MotorDriven
from neurotrack.registry import kinds, lookup
from neurotrack.scenarios import load_scenario

WHEELS = lookup("controller", "tlnac-wheels")


def test_requires_names_capabilities_only() -> None:
    assert "written_for" not in {f.name for f in dataclasses.fields(Requires)}
    assert WHEELS.requires == Requires(motor_driven=True, actuator_speeds=True)


def test_the_per_wheel_law_drives_exactly_the_plants_with_encoders_on_their_motors() -> None:
    for kind in kinds("plant"):
        cls = lookup("plant", kind)
        plant = cls()
        offers = isinstance(plant, MotorDriven) and bool(cls.actuator_names)
        assert (WHEELS.refusal(plant) is None) == offers, kind


def test_a_motor_driven_plant_without_encoders_is_refused_naming_them() -> None:
    mecanum = lookup("plant", "mecanum")
    blind = type("Blind", (mecanum,), {"actuator_names": (), "kind": "blind-robot"})()
    assert WHEELS.refusal(blind) == ("tlnac-wheels needs a motor-driven plant that measures each motor's speed "
                                     "(an actuator-space task); blind-robot measures none")
    torque = lookup("plant", "two-link-arm")()
    assert WHEELS.refusal(torque) == ("tlnac-wheels needs a motor-driven plant (voltage or PWM commands, each "
                                      "motor's speed measured); two-link-arm takes torques")
    assert Requires(motor_driven=True).missing("law", torque) == ("law needs a motor-driven plant (voltage or PWM "
                                                                  "commands); two-link-arm takes torques")
    assert Requires(motor_driven=True).missing("law", blind) is None


def test_the_model_of_the_per_wheel_law_is_what_the_plant_s_actuator_rates_read() -> None:
    sc = load_scenario("mecanum-tlnac-wheels")
    plant = sc.loop.plant
    assert sc.loop.controller.model_keys_for(plant) == type(plant).actuator_model_keys
    assert tuple(sc.table["controller"]["model"]) == type(plant).actuator_model_keys
    assert sc.loop.controller.reference_keys == ("pose",)
