"""The desired coordinates q_d with their exact rates q̇_d, q̈_d, whatever the reference's schema.

A reference either gives them (``q``, ``dq``, ``ddq``: a joint-space reference such as the Duffing
oscillator or a joint sinusoid) or gives a planar ``pose`` whose rates come by forward mode along the
reference's own motion (never by finite differences).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack.references.base import RefView

Array = jax.Array

JOINT_KEYS = ("q", "dq", "ddq")


def desired_pose(ref: RefView) -> tuple[Array, Array, Array]:
    """(ξ_d, ξ̇_d, ξ̈_d), exact: RefView.rate for ξ̇_d, and its own rate along the reference for ξ̈_d."""

    def pose_and_rate(z: Array, t: Array) -> tuple[Array, Array]:
        return RefView(ref.reference, z, t).rate(lambda s: s["pose"])

    t = jnp.asarray(ref.t, dtype=float)
    (p, pd), (_, pdd) = jax.jvp(pose_and_rate, (ref.z, t), (ref.zdot, jnp.ones_like(t)))
    return p, pd, pdd


def motion_keys(model: object) -> tuple[str, ...]:
    """What ``desired_motion`` reads of the reference for a plant that tracks these coordinates: its pose,
    where the plant tracks one, else the joint motion."""
    return ("pose",) if "pose" in getattr(model, "reference_keys", ()) else JOINT_KEYS


def gives_joint_motion(sample_keys: tuple[str, ...]) -> bool:
    return all(k in sample_keys for k in JOINT_KEYS)


def desired_velocity(ref: RefView) -> tuple[Array, Array]:
    """(q_d, q̇_d): the reference's joint motion where it gives one, else its pose and the pose's exact rate
    (forward mode, as ``desired_pose`` without the second rate)."""
    if gives_joint_motion(ref.reference.sample_keys):
        s = ref.sample()
        return s["q"], s["dq"]
    return ref.rate(lambda s: s["pose"])


def desired_motion(ref: RefView) -> tuple[Array, Array, Array]:
    """(q_d, q̇_d, q̈_d): the reference's joint motion where it gives one, else its pose's."""
    if gives_joint_motion(ref.reference.sample_keys):
        s = ref.sample()
        return s["q"], s["dq"], s["ddq"]
    return desired_pose(ref)
