"""Classical PID behind the plant's task: a PI loop on the velocity error, scaled by the model's inertia, with
back-calculation anti-windup at the model's actuator limits.

    ν_r, ν̇_r = task(q, ν, reference)                  (``TaskLoop``: Kanayama, or q̇_d + Λe)
    r = ν_r − ν,   z = ∫ r                             (the integrator, the controller's state "z")
    τ = M̂(q)(K_ff ν̇_r + K_p r + K_i z)                 ("PID with inertia scaling": gains in 1/s, 1/s²)
    u = B̂(q)⁻¹ τ                                        (the model's input map, as every law here)
    ż = r + (1/(K_i T_t)) M̂(q)⁻¹ B̂(q)(sat(u) − u)        (back-calculation; Åström & Murray 2008,
                                                         *Feedback Systems*, §10.4 and Fig. 10.11;
                                                         Åström & Hägglund 2006, *Advanced PID Control*,
                                                         ch. 3, "Integrator windup")

*A PID on the position error.* On a fully actuated plant the task's ν_r = q̇_d + Λe makes r = ė + Λe, so the
PI loop on r is a PID on e = q_d − q with no differentiation of a measurement:
K_p r + K_i ∫r = K_p ė + (K_p Λ + K_i) e + K_i Λ ∫e, i.e. K_D = K_p, K_P = K_p Λ + K_i, K_I = K_i Λ (each
times M̂(q)). On a unicycle the task is Kanayama's, and the law is the PI velocity loop on its demands
(ν_r, ν̇_r): Fierro & Lewis' (1998) structure with a PI inner loop in place of their computed torque.

*Why M̂(q).* The same gains in 1/s then work on an arm and a wheeled platform alike: with the exact inertia and
the rest of the dynamics h = Cν + g + F + τ_d as a disturbance, ṙ = −K_p r − K_i z + (1 − K_ff)ν̇_r + M⁻¹h, so
r = s·d/(s² + K_p s + K_i) for d = (1 − K_ff)ν̇_r + M⁻¹h: a constant d (gravity at rest, a constant load) is
removed by the integrator, and K_i = K_p²/4 places both poles at −K_p/2 (the defaults: 20 and 100). That is a
reading of the model's dynamics (``reads_model_dynamics``); no Coriolis, gravity or friction term is
computed, which is what separates it from computed torque (``computed-torque``). ``gains.Kff`` = 1 adds the
inertial feed-forward M̂ν̇_r of the demanded acceleration (off by default: the classical PID has none).

*Anti-windup.* The limits are the model's belief (``model.saturate``; its ``limit_keys``), and the tracking
term is the integral term's excess over what the actuators can give, mapped back from inputs to forces by
B̂ and to the integral term's units by M̂⁻¹: with I = K_i z (the integral term, an acceleration) it reads
İ = K_i r + (1/T_t)(a_sat − a), Åström's form, so I is reset with the time constant T_t while u saturates
and the loop is untouched while it does not. ``gains.Tt = inf`` switches it off; a plant without limits
(``saturate`` the identity) never feeds it. Åström & Hägglund advise T_t between T_d and T_i; here the
velocity loop's T_i = K_p/K_i (0.2 s with the defaults) and the default T_t is 0.1 s.

What the defaults give on each plant is measured in docs/baselines.md.

The integrator is not a learned law (as ``rnn-pi``'s ∫e): it has no ``learned`` entry, and the tests check
a negative K_i instead of a flipped law.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from neurotrack._ops.smallmat import mm, solve
from neurotrack.controllers.base import Controller, norm
from neurotrack.controllers.declared import forces, norm_of, per_velocity
from neurotrack.controllers.requirements import Requires
from neurotrack.controllers.task_loop import TaskLoop
from neurotrack.description import param, system
from neurotrack.plants.base import Plant
from neurotrack.plants.capabilities import Mechanical
from neurotrack.references.base import RefView
from neurotrack.registry import register
from neurotrack.signals import Signal, per_second, times_second
from neurotrack.tasks.demands import error_signals

Array = jax.Array


@register("controller", "pid")
@system
class PID(TaskLoop, Controller):
    """The plant's task + a PI velocity loop through M̂(q) (a PID on e), back-calculation anti-windup."""

    Kp: float = param(20.0, key="gains.Kp", check="nonneg", doc="proportional gain on r = ν_r − ν (K_p·M̂), 1/s")
    Ki: float = param(100.0, key="gains.Ki", check="nonneg", doc="integral gain on ∫r (K_i·M̂), 1/s²")
    Kff: float = param(0.0, key="gains.Kff", check="nonneg",
                       doc="feed-forward of the demanded acceleration, K_ff·M̂ν̇_r (1: inertial feed-forward)")
    Tt: float = param(0.1, key="gains.Tt", check="positive", allow_inf=True,
                      doc="tracking time constant of the back-calculation anti-windup, s (inf: off)")

    requires = Requires(mechanical=True, velocity_actuated=True, task=True)
    reads_model_dynamics = True   # M̂(q) scales the gains (no Ĉ, ĝ, F̂ is computed)
    classical = True
    ablations = {"integral-off": ("controller.gains.Ki=0.0",), "anti-windup-off": ("controller.gains.Tt=inf",)}

    def model_keys_for(self, plant: Plant) -> tuple[str, ...]:
        """Those of a law that reads its model's dynamics, and the model's actuator limits (anti-windup)."""
        return tuple(dict.fromkeys((*super().model_keys_for(plant), *getattr(plant, "limit_keys", ()))))

    def initial_state(self, y0: dict[str, Array]) -> dict[str, Array]:
        return {"z": jnp.zeros(self.model.n_velocities)}

    def step(self, c: dict[str, Array], y: dict[str, Array], ref: RefView
             ) -> tuple[Array, dict[str, Array], dict[str, Array]]:
        model: Mechanical = self.model
        q, nu, d = self.demands(y, ref)
        r, z = d.nu_r - nu, c["z"]
        M = model.inertia_matrix(q)
        a = self.Kff * d.nu_r_dot + self.Kp * r + self.Ki * z   # the commanded acceleration
        tau = mm(M, a)
        u = model.input_for(q, tau)
        # the integral term's excess a − a_sat, from the inputs back through B̂ and M̂⁻¹ (0 within the limits)
        excess = solve(M, mm(model.input_matrix(q), model.saturate(u) - u))
        Ki = jnp.asarray(self.Ki, float)
        # 1/(K_i T_t): 0 for T_t = inf (off) and for K_i = 0 (no integral term to wind up)
        tracking = jnp.where(Ki > 0, 1.0 / (jnp.where(Ki > 0, Ki, 1.0) * self.Tt), 0.0)
        zdot = r + tracking * excess
        names = model.velocity_names
        signals = {**{f"nu_r_{n}": d.nu_r[i] for i, n in enumerate(names)},
                   **{f"r_{n}": r[i] for i, n in enumerate(names)},
                   **{f"z_{n}": z[i] for i, n in enumerate(names)},
                   **{f"e{i + 1}": d.error[i] for i in range(d.error.shape[0])},
                   **{n: tau[i] for i, n in enumerate(model.force_names)}, "norm_r": norm(r),
                   "windup": norm(excess)}
        return u, {"z": zdot}, signals

    def declared_signals(self) -> tuple[Signal, ...]:
        model, r = self.model, per_velocity(self.model, "r_")
        return (*per_velocity(model, "nu_r_", "command"), *r, *per_velocity(model, "z_", unit=times_second),
                *error_signals(model), *forces(model), norm_of("norm_r", r),
                norm_of("windup", per_velocity(model, "", unit=per_second)))   # an acceleration's excess

    def lyapunov(self, c: dict[str, Array], y: dict[str, Array], ref: RefView, plant: Mechanical) -> Array:
        """½ rᵀ M r with the true M: recorded as a diagnostic, not a guarantee (the integrator and the
        unmodelled C, g, F enter V̇ with either sign)."""
        q, nu, d = self.demands(y, ref)
        return plant.kinetic_metric(q, d.nu_r - nu)
