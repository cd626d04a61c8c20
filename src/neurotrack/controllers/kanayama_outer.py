"""Kanayama's kinematic law as the outer loop of a velocity-level controller (003 eq. 14–15).

A mixin of fields and methods: a controller that inherits it reads ``gains.K1``–``gains.K3`` and turns the
pose error into the commanded body velocity v_c with its exact rate v̇_c (forward mode along the motion),
which its inner loop then tracks (003's MLP computed torque, 000's dynamic-NN velocity loop). A controller
may re-declare the three fields to give them its own defaults.
"""

from __future__ import annotations

import dataclasses

import jax

from neurotrack.description import param
from neurotrack.kinematic.kanayama import kanayama_commanded, kanayama_lyapunov
from neurotrack.references.base import RefView

Array = jax.Array


@dataclasses.dataclass(frozen=True, eq=False)
class KanayamaOuterLoop:
    """``gains.K1``–``K3`` and v_c = Kanayama(e_p) with v̇_c exact."""

    K1: float = param(0.5, key="gains.K1", check="nonneg", doc="longitudinal gain, 1/s")
    K2: float = param(2.0, key="gains.K2", check="positive", doc="lateral gain, 1/m^2")
    K3: float = param(5.0, key="gains.K3", check="nonneg", doc="heading gain, 1/m")

    def commanded(self, q: Array, nu: Array, ref: RefView) -> tuple[Array, Array, Array]:
        """(v_c, v̇_c, e_p): v̇_c is the exact rate along q̇ = S(q)ν and the reference's own motion."""
        return kanayama_commanded(q, nu, ref, self.K1, self.K2, self.K3)

    def kinematic_lyapunov(self, e_p: Array) -> Array:
        """V_kin = ½(e1² + e2²) + (1 − cos e3)/K2."""
        return kanayama_lyapunov(e_p, self.K2)
