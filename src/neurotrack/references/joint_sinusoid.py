"""``joint-sinusoid``: every joint follows its own sinusoid, or a sum of them, with exact rates.

    q_d,i = offset_i + Σ_k amplitude_ki sin(ω_ki t + φ_ki)
    q̇_d,i = Σ_k amplitude_ki ω_ki cos(ω_ki t + φ_ki),   q̈_d,i = −Σ_k amplitude_ki ω_ki² sin(ω_ki t + φ_ki)

The default, q_d = (sin t, cos t), is the desired trajectory of Lewis, Jagannathan & Yeşildirek's two-link
arm examples (1999, ch. 4). The number of joints is the length of ``amplitude``; given as a matrix (one row a
component k, one column a joint, and ``omega``, ``phase`` alike), each joint follows the sum of its column's
sinusoids: the persistently exciting reference an adaptive law needs to identify its parameters (Slotine &
Li 1991, *Applied Nonlinear Control*, ch. 8; for a linear plant n/2 distinct frequencies excite n parameters,
Boyd & Sastry 1986, Automatica 22(6)).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack._ops.sincos import cos_sin
from neurotrack.description import param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.references.base import Reference, joint_reference_signals
from neurotrack.registry import register
from neurotrack.signals import Signal

Array = jax.Array


@register("reference", "joint-sinusoid")
@system
class JointSinusoid(Reference):
    """A sinusoid per joint, q_d = offset + amplitude ⊙ sin(ω t + φ), or a sum of them (one row a component)."""

    sample_keys = ("q", "dq", "ddq")

    amplitude: Array = param((1.0, 1.0), doc="amplitude per joint, rad; a matrix (component x joint): a sum")
    omega: Array = param((1.0, 1.0), check="nonneg", doc="angular frequency per joint, rad/s (amplitude's shape)")
    phase: Array = param((0.0, 1.5707963267948966), doc="φ per joint, rad (π/2: a cosine; amplitude's shape)")
    offset: Array = param((0.0, 0.0), doc="rad")

    def validate(self, where: str) -> None:
        shape = np.shape(self.amplitude)
        if len(shape) not in (1, 2):
            raise ConfigError(f"{where}.amplitude: one value per joint, or a matrix (component x joint), got "
                              f"{len(shape)} dimensions")
        n = shape[-1]
        for name in ("omega", "phase"):
            if np.shape(getattr(self, name)) != shape:
                raise ConfigError(f"{where}.{name}: needs amplitude's shape ({'x'.join(map(str, shape))}), got "
                                  f"{'x'.join(map(str, np.shape(getattr(self, name)))) or 'a scalar'}")
        if np.shape(self.offset) != (n,):
            raise ConfigError(f"{where}.offset: needs one value per joint ({n}, as amplitude), got "
                              f"{np.size(self.offset)}")

    def sample(self, z: Array, t: Array) -> dict[str, Array]:
        omega = jnp.asarray(self.omega, float)
        c, s = cos_sin(omega * t + jnp.asarray(self.phase, float))
        a = jnp.asarray(self.amplitude, float)
        q, dq, ddq = a * s, a * omega * c, -a * omega**2 * s
        if a.ndim == 2:  # a sum of sinusoids: one row a component
            q, dq, ddq = jnp.sum(q, axis=0), jnp.sum(dq, axis=0), jnp.sum(ddq, axis=0)
        return {"q": jnp.asarray(self.offset, float) + q, "dq": dq, "ddq": ddq}

    def widened_to(self, other: Reference) -> JointSinusoid | None:
        """Fewer components in ``other``'s number of them: the rows added of amplitude, ω and φ zero, whose terms
        are zeros, and x + 0 is x: the same samples bit for bit (tests/references/test_selected.py)."""
        mine, theirs = np.shape(self.amplitude), np.shape(other.amplitude) if isinstance(other, JointSinusoid) else ()
        if len(theirs) != 2 or mine[-1] != theirs[-1] or (len(mine) == 2 and mine[0] >= theirs[0]):
            return None

        def rows(a: Array) -> np.ndarray:
            a = np.atleast_2d(np.asarray(a, float))
            return np.concatenate([a, np.zeros((theirs[0] - a.shape[0], a.shape[1]))])

        return dataclasses.replace(self, amplitude=rows(self.amplitude), omega=rows(self.omega),
                                   phase=rows(self.phase), offset=np.asarray(self.offset, float))

    def record(self, sample: dict[str, Array]) -> dict[str, Array]:
        n = sample["q"].shape[0]
        return {**{f"q{i + 1}_r": sample["q"][i] for i in range(n)},
                **{f"dq{i + 1}_r": sample["dq"][i] for i in range(n)}}

    def declared_signals(self) -> tuple[Signal, ...]:
        return joint_reference_signals(int(np.shape(self.offset)[0]))
