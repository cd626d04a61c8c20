"""What a reference is, and the view of it a controller sees at one instant.

A reference may carry its own state ``z`` (a velocity-profile unicycle, a Duffing oscillator) that the
engine integrates with the plant; closed-form paths have an empty state.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import jax
import jax.numpy as jnp

from neurotrack.signals import Signal

Array = jax.Array


# what a pose reference records: the pose and the body twist it moves with (v_r, ω_r whatever the plant)
POSE_REFERENCE_SIGNALS = (Signal("x_r", "m", "reference", of="x"), Signal("y_r", "m", "reference", of="y"),
                          Signal("theta_r", "rad", "reference", of="theta"), Signal("v_r", "m/s", "reference"),
                          Signal("omega_r", "rad/s", "reference"))


def joint_reference_signals(n: int) -> tuple[Signal, ...]:
    """What a joint reference records: q_i,r (rad) and q̇_i,r (rad/s) of each of its n joints."""
    return (*(Signal(f"q{i + 1}_r", "rad", "reference", of=f"q{i + 1}") for i in range(n)),
            *(Signal(f"dq{i + 1}_r", "rad/s", "reference", of=f"dq{i + 1}") for i in range(n)))


class Reference:
    """Base class. Subclasses are ``@system`` dataclasses registered as ``reference`` kinds."""

    kind: str = ""
    sample_keys: tuple[str, ...] = ()  # the keys of ``sample``, checked against what plant and controller read

    def initial_state(self) -> Array:
        return jnp.zeros(0)

    def derivative(self, z: Array, t: Array) -> Array:
        return jnp.zeros_like(z)

    def sample(self, z: Array, t: Array) -> dict[str, Array]:
        """Named desired quantities at ``t``; differentiable in (z, t)."""
        raise NotImplementedError

    def record(self, sample: dict[str, Array]) -> dict[str, Array]:
        """Scalar signals to record (``x_r``, ``y_r``, ``theta_r`` ...)."""
        return {}

    def declared_signals(self) -> tuple[Signal, ...]:
        """What ``record`` records: role ``"reference"``, its unit, ``of`` the plant signal it is the reference
        of (static: from the settings)."""
        return ()

    def validate(self, where: str) -> None:  # noqa: B027 - optional hook
        pass

    def widened_to(self, other: Reference) -> Reference | None:
        """This reference in ``other``'s form (its class and shapes, so one compiled program runs both), giving
        the same samples, or None where it has none (the default)."""
        return None


@dataclass(frozen=True)
class RefView:
    """A reference at one instant: its state ``z``, time ``t`` and the rate ``zdot`` of its state."""

    reference: Reference
    z: Array
    t: Array

    @cached_property
    def zdot(self) -> Array:
        """ż at (z, t), evaluated once a view: the loop's derivative and a law's ``rate`` read the same one. XLA
        does not merge two evaluations where a ``lax.cond`` picks the reference (``Selected``), and a wheeled
        robot's velocity profile then ran its derivative twice an RK4 stage."""
        return self.reference.derivative(self.z, self.t)

    def sample(self) -> dict[str, Array]:
        return self.reference.sample(self.z, self.t)

    def rate(self, fn: Callable[..., Any], primals: tuple = (), tangents: tuple = ()) -> tuple[Any, Any]:
        """Value and exact time derivative of ``fn(*primals, sample)`` along the motion (forward mode).

        ``primals``/``tangents`` are the plant-side arguments and their rates (e.g. pose and
        S(q)ν); the reference side is moved along its own state rate and ``dt = 1``.
        """
        ref = self.reference

        def g(*args: Any) -> Any:
            *ps, z, t = args
            return fn(*ps, ref.sample(z, t))

        t = jnp.asarray(self.t, dtype=jnp.result_type(float))
        return jax.jvp(g, (*primals, self.z, t), (*tangents, self.zdot, jnp.ones_like(t)))
