"""What an inner loop asks of its task: the velocities ν_r and their rate ν̇_r it should track.

The task follows from the plant's capabilities, never its name: a ``Unicycle`` plant gets Kanayama's
kinematic law (Kanayama et al. 1990; Fierro & Lewis 1998 eq. 15) mapped into its velocities ν; a fully
actuated ``Mechanical`` plant gets the joint-space reference velocity q̇_d + Λe (``joint_space``), with
q_d from the reference's joint motion or its pose.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from neurotrack.plants.capabilities import Unicycle
from neurotrack.references.base import RefView
from neurotrack.signals import MIXED, Signal, declared_unit
from neurotrack.tasks.desired import desired_motion
from neurotrack.tasks.joint_space import joint_lyapunov, reference_velocity
from neurotrack.tasks.kanayama import kanayama_commanded, kanayama_lyapunov
from neurotrack.tasks.lyapunov_sinc import pose_error, pose_lyapunov, sinc_law
from neurotrack.tasks.unicycle import pose_rate

Array = jax.Array


class Demands(NamedTuple):
    """ν_r and ν̇_r for the inner loop, the task's error e (e_p for a unicycle, q_d − q otherwise) and
    the task's own Lyapunov term."""

    nu_r: Array
    nu_r_dot: Array
    error: Array
    lyapunov: Array
    twist: Array | None = None   # a unicycle's commanded body twist (v_c, ω_c)


def task_name(model: object) -> str:
    """'kanayama' for a unicycle, 'joint-space' for every other mechanical plant."""
    return "kanayama" if isinstance(model, Unicycle) else "joint-space"


def error_signals(model: object, prefix: str = "e") -> tuple[Signal, ...]:
    """The declared task error e1, e2, ... (``Demands.error``): one per coordinate of the model, in its unit —
    Kanayama's e_p = T(θ)(q_r − q) is (m, m, rad) in the robot frame, the joint task's q_d − q the coordinates'."""
    return tuple(Signal(f"{prefix}{i + 1}", declared_unit(model, n), "controller")
                 for i, n in enumerate(model.coordinate_names))  # type: ignore[attr-defined]


def task_lyapunov_signal(name: str) -> Signal:
    """The task's own Lyapunov term (``Demands.lyapunov``): a sum in mixed units (½‖e‖² + (1 − cos e3)/K2)."""
    return Signal(name, MIXED, "controller")


def velocity_demands(model: object, q: Array, nu: Array, ref: RefView, K1: Array, K2: Array, K3: Array,
                     Lam: Array) -> Demands:
    """The plant's task evaluated on the measured (q, ν): K1–K3 are Kanayama's gains, Λ the joint task's."""
    if isinstance(model, Unicycle):
        v_c, v_c_dot, e_p = kanayama_commanded(q, model.body_twist(nu), ref, K1, K2, K3)
        return Demands(model.velocity_from_twist(v_c), model.velocity_from_twist(v_c_dot), e_p,
                       kanayama_lyapunov(e_p, K2), v_c)
    nu_r, nu_r_dot, e, _ = reference_velocity(q, nu, *desired_motion(ref), Lam)
    return Demands(nu_r, nu_r_dot, e, joint_lyapunov(e, jnp.asarray(Lam)))


def sinc_outer(model: Unicycle, q: Array, sample: dict[str, Array], k1: Array, k3: Array
               ) -> tuple[Array, tuple[Array, Array]]:
    """ν_c in the plant's velocities and (e_p, (v_c, ω_c)) of the Lyapunov-sinc law (Hoang et al. 2013,
    eq. 5, 7, 8) at pose q."""
    e_p = pose_error(q, sample["pose"])
    twist = sinc_law(e_p, sample["vel"], k1, k3)
    return model.velocity_from_twist(twist), (e_p, twist)


def sinc_demands(model: object, q: Array, nu: Array, ref: RefView, k1: Array, k3: Array, Lam: Array,
                 rate: bool = True) -> Demands:
    """The Lyapunov-sinc law's demands on a unicycle (ν̇_c exact along q̇ = S(q)ν and the reference's motion;
    ``rate = False``: a plain evaluation, ν̇_c not computed), else the joint-space task with Λ."""
    if not isinstance(model, Unicycle):
        nu_r, nu_r_dot, e, _ = reference_velocity(q, nu, *desired_motion(ref), Lam)
        return Demands(nu_r, nu_r_dot, e, joint_lyapunov(e, jnp.asarray(Lam)))
    def outer(q: Array, sample: dict[str, Array]) -> tuple[Array, tuple[Array, Array]]:
        return sinc_outer(model, q, sample, k1, k3)

    if not rate:
        nu_c, (e_p, twist) = outer(q, ref.sample())
        return Demands(nu_c, jnp.zeros_like(nu_c), e_p, pose_lyapunov(e_p), twist)
    qdot = pose_rate(q[2], model.body_twist(nu))
    (nu_c, (e_p, twist)), (nu_c_dot, _) = ref.rate(outer, (q,), (qdot,))
    return Demands(nu_c, nu_c_dot, e_p, pose_lyapunov(e_p), twist)
