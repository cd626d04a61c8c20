"""The actuator-space task: the reference's motion as the speed each motor should turn at, for a law that
runs one speed loop per actuator (the Nexus robot's firmware: a PI-plus-network loop per wheel; López &
Llama, sec. IV).

    ω_d = Jₐ(q_d) q̇_d,      ω̃ = ω_d − ω                  (ω: the encoders)

Jₐ is the plant's transmission (``MotorDriven.actuator_rates``: ω = Jₐ(q)ν, the rates conjugate to the motor
torques, ∝ B(q)ᵀν by virtual work); on the four-Mecanum-wheel robot it is the inverse kinematics
φ̇_d = E R(θ_d)ᵀ ξ̇_d of ``tasks.mecanum_ik``. q̇_d is exact (forward mode through the reference). A plant
offers the task when it is motor-driven and measures each motor's speed (``offers_actuator_task``).
"""

from __future__ import annotations

import jax

from neurotrack.plants.capabilities import MotorDriven
from neurotrack.references.base import RefView
from neurotrack.tasks.desired import desired_velocity

Array = jax.Array


def offers_actuator_task(model: object) -> bool:
    """Whether ``model`` is motor-driven with each motor's speed measured (``actuator_names``)."""
    return isinstance(model, MotorDriven) and bool(model.actuator_names)


def actuator_demands(model: MotorDriven, ref: RefView) -> Array:
    """ω_d = Jₐ(q_d) q̇_d by the model's kinematics, one a motor."""
    q_d, dq_d = desired_velocity(ref)
    return model.actuator_rates(q_d, dq_d)


def actuator_errors(model: MotorDriven, y: dict[str, Array], ref: RefView) -> tuple[Array, Array]:
    """(ω_d, ω̃ = ω_d − ω): the demands and the speed errors of the measured motors."""
    w_d = actuator_demands(model, ref)
    return w_d, w_d - model.measured_actuator_rates(y)
