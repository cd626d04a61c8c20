"""What a law needs of a plant, checked when a scenario is built (as Drake's ``InverseDynamicsController``
refuses a plant that is not fully actuated): the pairing is refused in one line naming what is missing.

A controller declares ``requires = Requires(...)``. The check reads the plant's declared capabilities
(``plants.capabilities``), never its kind.
"""

from __future__ import annotations

from dataclasses import dataclass

from neurotrack.plants.capabilities import Mechanical, MotorDriven, Unicycle
from neurotrack.tasks.actuator_space import offers_actuator_task


@dataclass(frozen=True)
class Requires:
    """The capabilities a law reads. ``velocity_actuated``: rank B = dim ν (computed torque on ν);
    ``fully_actuated``: also dim ν = dim q (a joint-space task); ``task``: a unicycle or a fully actuated
    plant (the plant's task gives ν_r, ν̇_r); ``motor_driven``: voltage or PWM commands;
    ``actuator_speeds``: motor-driven with each motor's speed measured, the actuator-space task
    ω_d = Jₐ(q_d)q̇_d of a per-actuator speed loop (``tasks.actuator_space``)."""

    mechanical: bool = False
    velocity_actuated: bool = False
    fully_actuated: bool = False
    task: bool = False
    motor_driven: bool = False
    actuator_speeds: bool = False

    def missing(self, law: str, plant: object) -> str | None:
        """None if ``plant`` offers all of it, else one line: what ``law`` needs and what ``plant`` is."""
        kind = getattr(plant, "kind", type(plant).__name__)
        if (self.mechanical or self.velocity_actuated or self.fully_actuated or self.task) \
                and not isinstance(plant, Mechanical):
            return f"{law} needs a mechanical plant (M(q)ν̇ + C(q,ν)ν + g(q) + F(ν) = B(q)u); {kind} declares none"
        if self.fully_actuated and not plant.fully_actuated:
            return f"{law} needs a fully actuated mechanical plant; {kind} is {plant.actuation_summary()}"
        if self.velocity_actuated and not plant.velocity_actuated:
            return f"{law} needs a mechanical plant whose inputs reach every velocity; {kind} is " \
                   f"{plant.actuation_summary()}"
        if self.task and not (isinstance(plant, Unicycle) or plant.fully_actuated):
            return f"{law} needs a plant with a task (a unicycle or a fully actuated plant); {kind} is " \
                   f"{plant.actuation_summary()}"
        if (self.motor_driven or self.actuator_speeds) and not isinstance(plant, MotorDriven):
            speeds = ", each motor's speed measured" if self.actuator_speeds else ""
            what = "takes torques" if isinstance(plant, Mechanical) else "declares no motors"
            return f"{law} needs a motor-driven plant (voltage or PWM commands{speeds}); {kind} {what}"
        if self.actuator_speeds and not offers_actuator_task(plant):
            return f"{law} needs a motor-driven plant that measures each motor's speed (an actuator-space task); " \
                   f"{kind} measures none"
        return None
