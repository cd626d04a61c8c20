"""Per-wheel motor identification from a speed-loop log (the Nexus robot's: PWM counts and wheel speeds at 0.1 s).

Each wheel i is fitted on its own as a discrete first-order system with a dead zone and Coulomb friction,

    ω_{k+1} = a ω_k + b·dz(p_k) − c·sign(ω_k),      dz(p) = sign(p)·max(|p| − p₀, 0),

p_k the PWM counts output at t_k (held over (t_k, t_{k+1}]; the firmware reads ω_k and writes p_k, so ω_{k+1} is
the first speed p_k can move), ω in rad/s. For a fixed dead zone p₀ the model is linear in (a, b, c): bounded
linear least squares (``scipy.optimize.lsq_linear``, 0 ≤ a ≤ A_MAX, b ≥ 0, c ≥ 0); p₀ by a 1-D search over the
residual (a grid of whole counts, then ``scipy.optimize.minimize_scalar`` inside the best cell). Reported:

    K = b/(1 − a)        steady speed per count above the dead zone, rad/s per count
    T = −Δt/ln a         time constant, s (0 when a = 0: faster than one period)
    p₀                   dead zone, counts
    C = c/(1 − a)        Coulomb friction as the steady speed it costs, rad/s (the torque is C/K counts' worth)

and the fit error: RMS and R² of the one-step prediction (ω_k from the log) and of the free run (the model driven
by the logged PWM from ω_0 alone, its own speed fed back), rad/s.

What such a fit can and cannot see is the caller's to say (``excitation``): in a closed loop the PWM follows the
speed (p_k ≈ const − k_p ω_k), so the two regressors are nearly collinear where the PWM varies little; with ω > 0
throughout, sign(ω) is a constant and c trades against b·p₀ (only samples with p < p₀ or ω = 0 tell them apart).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import lsq_linear, minimize_scalar

A_MAX = 0.999  # a < 1: a stable motor (a → 1 makes K = b/(1 − a) and T unbounded)


def dead_zone(p: np.ndarray, p0: float) -> np.ndarray:
    """dz(p) = sign(p)·max(|p| − p₀, 0)."""
    return np.sign(p) * np.maximum(np.abs(p) - p0, 0.0)


@dataclass(frozen=True)
class MotorFit:
    """One wheel's identified first-order motor and its fit error."""

    a: float
    b: float
    c: float
    dead_zone: float          # p₀, counts
    dt: float                 # s
    rms_one_step: float       # rad/s
    r2_one_step: float
    rms_free_run: float       # rad/s
    r2_free_run: float
    samples: int

    @property
    def gain(self) -> float:
        """K = b/(1 − a), rad/s per count."""
        return self.b / (1.0 - self.a)

    @property
    def time_constant(self) -> float:
        """T = −Δt/ln a, s (0 for a = 0)."""
        return -self.dt / float(np.log(self.a)) if self.a > 0.0 else 0.0

    @property
    def coulomb(self) -> float:
        """C = c/(1 − a): the steady speed the Coulomb term costs, rad/s."""
        return self.c / (1.0 - self.a)

    def as_dict(self) -> dict[str, float]:
        return {**asdict(self), "gain": self.gain, "time_constant": self.time_constant, "coulomb": self.coulomb}


def regressors(w: np.ndarray, p: np.ndarray, p0: float) -> np.ndarray:
    """(N−1, 3) rows [ω_k, dz(p_k), −sign(ω_k)] for targets ω_{k+1}."""
    return np.column_stack([w[:-1], dead_zone(p[:-1], p0), -np.sign(w[:-1])])


def _solve(w: np.ndarray, p: np.ndarray, p0: float) -> tuple[np.ndarray, float]:
    res = lsq_linear(regressors(w, p, p0), w[1:], bounds=([0.0, 0.0, 0.0], [A_MAX, np.inf, np.inf]),
                     method="bvls")
    return res.x, float(np.sum(res.fun**2))


def free_run(a: float, b: float, c: float, p0: float, w0: float, p: np.ndarray) -> np.ndarray:
    """The model's speeds driven by ``p`` from ω_0 = ``w0`` (its own speed fed back)."""
    out = np.empty(len(p))
    out[0] = w0
    u = b * dead_zone(p, p0)
    for k in range(len(p) - 1):
        out[k + 1] = a * out[k] + u[k] - c * np.sign(out[k])
    return out


def _r2(y: np.ndarray, yhat: np.ndarray) -> float:
    return float(1.0 - np.sum((y - yhat) ** 2) / np.sum((y - y.mean()) ** 2))


def fit_motor(w: np.ndarray, p: np.ndarray, dt: float, p0_max: float | None = None) -> MotorFit:
    """Least-squares fit of one wheel from its speeds ``w`` (rad/s) and PWM ``p`` (counts), both (N,)."""
    w, p = np.asarray(w, float), np.asarray(p, float)
    if w.shape != p.shape or w.ndim != 1 or len(w) < 4:
        raise ValueError(f"fit_motor: speeds and PWM must be equal 1-D arrays of ≥ 4 samples, got {w.shape}, {p.shape}")
    top = float(np.max(np.abs(p))) if p0_max is None else float(p0_max)
    grid = np.arange(0.0, np.floor(top) + 1.0)
    sse = np.array([_solve(w, p, g)[1] for g in grid])
    j = int(np.argmin(sse))
    lo, hi = grid[max(j - 1, 0)], grid[min(j + 1, len(grid) - 1)]
    best = float(grid[j])
    if hi > lo:  # the residual is piecewise smooth in p₀: refine inside the neighbouring cells
        r = minimize_scalar(lambda g: _solve(w, p, g)[1], bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-6})
        if r.fun < sse[j]:
            best = float(r.x)
    (a, b, c), _ = _solve(w, p, best)
    one = regressors(w, p, best) @ np.array([a, b, c])
    free = free_run(a, b, c, best, w[0], p)
    return MotorFit(a=float(a), b=float(b), c=float(c), dead_zone=best, dt=float(dt),
                    rms_one_step=float(np.sqrt(np.mean((w[1:] - one) ** 2))), r2_one_step=_r2(w[1:], one),
                    rms_free_run=float(np.sqrt(np.mean((w[1:] - free[1:]) ** 2))), r2_free_run=_r2(w[1:], free[1:]),
                    samples=len(w) - 1)


def excitation(w: np.ndarray, p: np.ndarray, skip: int = 0) -> dict[str, float]:
    """How much the data can tell, from sample ``skip`` on: PWM and speed spread, the correlation of ω_k and p_k
    (closed-loop collinearity of the two regressors) and the share of samples at the PWM limits (0 or 254)."""
    w, p = np.asarray(w, float)[skip:], np.asarray(p, float)[skip:]
    return {"pwm_std": float(p.std()), "pwm_range": float(np.ptp(p)), "speed_std": float(w.std()),
            "corr_speed_pwm": float(np.corrcoef(w[:-1], p[:-1])[0, 1]),
            "at_limits": float(np.mean((p <= 0.0) | (p >= 254.0)))}


# --- the motors inside the robot: the wheels coupled through the body ----------------------------------------------
# A wheel of a Mecanum robot is not a motor alone: four wheels share three degrees of freedom, so each wheel's speed
# is pulled by the others through the body (on the log's circle, wheels 2 and 3 at 10.9 rad/s and ≈ 235 counts drag
# wheels 1 and 4 at 5.8 rad/s on ≈ 30). ``fit_in_plant`` therefore fits the same four first-order motors (gain,
# time constant, dead zone, Coulomb) as the Mecanum plant's ``drive = "identified"`` inside the rigid body, driven
# by the logged PWM: output-error least squares (scipy.optimize.least_squares, Jacobian by jax.jacfwd) on the
# period-mean wheel speeds, each wheel's dead zone (counts) by a 1-D search. Run it with jax_enable_x64 (the
# scripts and tests do): the fitted values are pinned to 4 significant digits.

FIT_KEYS = ("motor_gain", "motor_time_constant", "motor_coulomb")
BOUNDS = {"motor_gain": (0.05, 20.0), "motor_time_constant": (1e-3, 2.0), "motor_coulomb": (0.0, 20.0)}


@dataclass(frozen=True)
class PlantFit:
    """The four wheels' identified motors in the plant (volts) and the open-loop replay error (rad/s)."""

    motor_gain: tuple[float, ...]            # rad/s per V
    motor_time_constant: tuple[float, ...]   # s
    motor_dead_zone: tuple[float, ...]       # V
    motor_coulomb: tuple[float, ...]         # rad/s
    rms: tuple[float, ...]                   # per wheel, the plant on the logged PWM vs the log, rad/s
    r2: tuple[float, ...]
    rms_steady: tuple[float, ...]            # t ≥ t_steady
    volts_per_count: float

    def overrides(self) -> list[str]:
        """The ``--set`` entries of the identified variant."""
        def vec(v: tuple[float, ...], nd: int) -> str:  # 4 significant digits; below 1e-9 (a bound reached) is 0
            return "[" + ", ".join(repr(float(f"{x:.{nd}g}")) if abs(x) >= 1e-9 else "0.0" for x in v) + "]"
        return ["plant.drive=identified", "plant.friction_viscous=[0.0, 0.0, 0.0, 0.0]",
                "plant.friction_coulomb=[0.0, 0.0, 0.0, 0.0]", f"plant.motor_gain={vec(self.motor_gain, 4)}",
                f"plant.motor_time_constant={vec(self.motor_time_constant, 4)}",
                f"plant.motor_dead_zone={vec(self.motor_dead_zone, 4)}",
                f"plant.motor_coulomb={vec(self.motor_coulomb, 4)}"]


def open_loop_speeds(plant, volts: np.ndarray, sample_time: float, substeps: int = 100):
    """(N, 4) period-mean wheel speeds of ``plant`` from rest at its pose0, the N rows of ``volts`` (V) each held
    over the period after its instant (row 0's mean: the speed at t = 0), RK4 with ``substeps`` per period."""
    import jax
    import jax.numpy as jnp

    h = sample_time / substeps

    def period(x, u):
        def rk4(carry, _):
            x, acc = carry
            k1 = plant.dynamics(x, u, 0.0)
            k2 = plant.dynamics(x + 0.5 * h * k1, u, 0.0)
            k3 = plant.dynamics(x + 0.5 * h * k2, u, 0.0)
            k4 = plant.dynamics(x + h * k3, u, 0.0)
            nxt = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            return (nxt, acc + 0.5 * h * (plant.wheel_rates(x) + plant.wheel_rates(nxt))), None

        (x, acc), _ = jax.lax.scan(rk4, (x, jnp.zeros(4)), None, length=substeps)
        return x, acc / sample_time

    x0 = plant.initial_state()
    _, means = jax.lax.scan(period, x0, jnp.asarray(volts[:-1]))
    return jnp.concatenate([plant.wheel_rates(x0)[None], means])


def fit_in_plant(plant, speeds: np.ndarray, pwm: np.ndarray, sample_time: float, volts_per_count: float,
                 dead_zones: tuple[float, ...] = (0.0, 5.0, 10.0, 20.0), t_steady_index: int = 100,
                 substeps: int = 20, check_substeps: int = 100) -> PlantFit:
    """Output-error least squares of the identified drive's K, T, C per wheel (``plant``: the Mecanum plant with
    ``drive = "identified"`` and no other wheel friction), from the plant's motor_* values; each wheel's dead zone
    (counts) by a 1-D search over ``dead_zones`` (one pass over the wheels, the others held). RK4 with
    ``substeps`` per period in the fit, the reported error with ``check_substeps`` (the scenarios' 1 ms)."""
    import dataclasses

    import jax
    import jax.numpy as jnp
    from scipy.optimize import least_squares

    volts = np.asarray(pwm, float) * volts_per_count
    target = np.asarray(speeds, float)

    def unpack(z):
        return {"motor_gain": jnp.exp(z[:4]), "motor_time_constant": jnp.exp(z[4:8]), "motor_coulomb": z[8:]}

    def make(z, u0):
        return dataclasses.replace(plant, **unpack(z), motor_dead_zone=jnp.asarray(u0) * volts_per_count)

    def residual(z, u0):
        return (open_loop_speeds(make(z, u0), volts, sample_time, substeps)[1:] - target[1:]).ravel()

    res_j, jac_j = jax.jit(residual), jax.jit(jax.jacfwd(residual))
    lo = np.concatenate([np.full(4, np.log(BOUNDS["motor_gain"][0])),
                         np.full(4, np.log(BOUNDS["motor_time_constant"][0])), np.zeros(4)])
    hi = np.concatenate([np.full(4, np.log(BOUNDS["motor_gain"][1])),
                         np.full(4, np.log(BOUNDS["motor_time_constant"][1])), np.full(4, BOUNDS["motor_coulomb"][1])])
    z0 = np.concatenate([np.log(np.asarray(plant.motor_gain, float)),
                         np.log(np.asarray(plant.motor_time_constant, float)), np.asarray(plant.motor_coulomb, float)])

    def solve(u0: np.ndarray, z: np.ndarray) -> tuple[float, np.ndarray]:
        r = least_squares(lambda v: np.asarray(res_j(v, u0)), np.clip(z, lo + 1e-9, hi - 1e-9),
                          jac=lambda v: np.asarray(jac_j(v, u0)), bounds=(lo, hi), x_scale="jac")
        return float(r.cost), r.x

    u0 = np.zeros(4)
    cost, z = solve(u0, z0)
    for i in range(4):
        for g in dead_zones:
            if g == u0[i]:
                continue
            trial = u0.copy()
            trial[i] = g
            c, zt = solve(trial, z)
            if c < cost:
                cost, z, u0 = c, zt, trial
    fitted = make(z, u0)
    sim = np.asarray(open_loop_speeds(fitted, volts, sample_time, check_substeps))
    err = sim[1:] - target[1:]
    sst = np.sum((target[1:] - target[1:].mean(axis=0)) ** 2, axis=0)

    def tup(x) -> tuple[float, ...]:
        return tuple(float(v) for v in np.asarray(x))

    return PlantFit(**{k: tup(v) for k, v in unpack(z).items()}, motor_dead_zone=tup(u0 * volts_per_count),
                    rms=tup(np.sqrt(np.mean(err**2, axis=0))), r2=tup(1.0 - np.sum(err**2, axis=0) / sst),
                    rms_steady=tup(np.sqrt(np.mean((sim - target)[t_steady_index:] ** 2, axis=0))),
                    volts_per_count=float(volts_per_count))
