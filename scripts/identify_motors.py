"""Identify the Nexus robot's wheel motors from its log and redo the per-wheel results on them (docs/motors.md).

    python scripts/identify_motors.py            # prints the tables
    python scripts/identify_motors.py --write    # and writes docs/motors.md

1. Each wheel alone (``workflows.motor_fit.fit_motor``): ω_{k+1} = a ω_k + b·dz(p_k) − c·sign(ω_k) by bounded linear
   least squares, the dead zone by a 1-D search; with the log's excitation and closed-loop collinearity.
2. The four motors inside the rigid body (``fit_in_plant``: the Mecanum plant's ``drive = "identified"`` on the
   logged PWM, output-error least squares): the shipped variant of mecanum-tlnac-wheels.toml, and the floor any
   rigid-body plant has on the log (the log's speeds leave the no-slip subspace).
3. On the identified motors (the scenario's variant, as shipped) against the nominal model and the log: the wheels'
   steady speed spread (the limit cycle), the Γ_W sweep, and the closed-loop replay (``replay-log``).
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import numpy as np

from neurotrack.infra.host import configure

configure()

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

from neurotrack.metrics import position_rms_steady  # noqa: E402
from neurotrack.results.runner import run_batch, run_by_structure  # noqa: E402
from neurotrack.scenarios import load_scenario  # noqa: E402
from neurotrack.workflows import explog, motor_fit, replay_log  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "motors.md"
SCENARIO = "mecanum-tlnac-wheels"
VARIANT = "identified motors (scripts/identify_motors.py)"
NO_FRICTION = ["plant.drive=identified", "plant.friction_viscous=[0.0, 0.0, 0.0, 0.0]",
               "plant.friction_coulomb=[0.0, 0.0, 0.0, 0.0]"]
STEADY = 100  # log rows from t = 10 s: the steady window of the spreads (as docs/ablations.md)
GAMMAS = (0.0, 0.001, 0.01, 0.1, 1.0, 10.0, 100.0, 1500.0)
GAINS = ((25.0, 150.0), (12.0, 72.0))


def f3(v, nd: int = 3) -> str:
    return ", ".join(f"{x:.{nd}g}" for x in v)


def f0(v) -> str:
    return ", ".join(f"{x:.0f}" for x in v)


def shipped_variant() -> list[str]:
    sc = load_scenario(SCENARIO)
    for v in sc.variants:
        if v["label"] == VARIANT:
            return list(v["set"])
    raise SystemExit(f"{SCENARIO}: no variant '{VARIANT}'")


def alone_section(log: explog.ExperimentLog) -> tuple[str, list[motor_fit.MotorFit]]:
    rows = ["| wheel | a | b (rad/s per count) | K = b/(1−a) | T (s) | dead zone (counts) | C (rad/s) | "
            "one-step RMS, R² | free-run RMS, R² | PWM std, t ≥ 0.3 s (counts) | corr(ω_k, p_k) |\n"
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- | ---: | ---: |\n"]
    fits = [motor_fit.fit_motor(log.speeds[:, i], log.pwm[:, i], log.sample_time) for i in range(4)]
    for i, f in enumerate(fits):
        ex = motor_fit.excitation(log.speeds[:, i], log.pwm[:, i], skip=3)
        rows.append(f"| {i + 1} | {f.a:.3f} | {f.b:.4f} | {f.gain:.3g} | {f.time_constant:.3g} | {f.dead_zone:.3g} | "
                    f"{f.coulomb:.3g} | {f.rms_one_step:.3f}, {f.r2_one_step:.2f} | {f.rms_free_run:.3f}, "
                    f"{f.r2_free_run:.2f} | {ex['pwm_std']:.1f} | {ex['corr_speed_pwm']:.2f} |\n")
    return "".join(rows), fits


def rigid_floor(log: explog.ExperimentLog) -> np.ndarray:
    """Per wheel, the least RMS any rigid no-slip plant has on the log: φ̇ = E Rᵀξ̇ keeps n·φ̇ = 0, n = (1, 1, −1, −1)
    (the null space of Eᵀ), so the log's component along n (slip, quantization) is out of its reach."""
    n = np.array([1.0, 1.0, -1.0, -1.0])
    along = log.speeds[1:] @ n / 4.0
    return np.full(4, float(np.sqrt(np.mean(along**2))))


def plant_section(log: explog.ExperimentLog, fit: motor_fit.PlantFit, nominal_rms: np.ndarray,
                  nominal_mean: np.ndarray, fitted_mean: np.ndarray) -> str:
    vpc = fit.volts_per_count
    rows = ["| wheel | K (rad/s per V; per count) | T (s) | dead zone (counts) | C (rad/s) | "
            "open-loop RMS vs log, whole; t ≥ 10 s (rad/s) | R² | nominal model: RMS (rad/s) | "
            "steady mean: identified, nominal, log (rad/s) |\n"
            "| --- | --- | ---: | ---: | ---: | --- | ---: | ---: | --- |\n"]
    for i in range(4):
        rows.append(f"| {i + 1} | {fit.motor_gain[i]:.3g}; {fit.motor_gain[i] * vpc:.3g} | "
                    f"{fit.motor_time_constant[i]:.3g} | {fit.motor_dead_zone[i] / vpc:.3g} | "
                    + (f"{fit.motor_coulomb[i]:.2g}" if fit.motor_coulomb[i] >= 1e-9 else "0")
                    + f" | {fit.rms[i]:.3f}; {fit.rms_steady[i]:.3f} | {fit.r2[i]:.2f} | "
                    f"{nominal_rms[i]:.2f} | {fitted_mean[i]:.2f}, {nominal_mean[i]:.2f}, "
                    f"{log.speeds[STEADY:, i].mean():.2f} |\n")
    return "".join(rows)


def open_loop(sc_overrides: list[str], log: explog.ExperimentLog) -> np.ndarray:
    plant = load_scenario(SCENARIO, sc_overrides).loop.plant
    vpc = float(plant.supply) / explog.PWM_RANGE[1]
    return np.asarray(motor_fit.open_loop_speeds(plant, log.pwm * vpc, log.sample_time))


def spread_section(log: explog.ExperimentLog, variant: list[str]) -> tuple[str, dict]:
    models = {"nominal": [], "identified": variant}
    cells = list(itertools.product(models, (0.0, 1500.0)))
    res = run_by_structure([load_scenario(SCENARIO, [*models[m], f"controller.gains.Gamma_W={g}"]) for m, g in cells])
    rows = ["| motors | Γ_W | wheel speed std, t ≥ 10 s (rad/s) | peak-to-peak (rad/s) | PWM std (counts) | "
            "position RMS, steady (cm) |\n| --- | ---: | --- | --- | --- | ---: |\n"]
    out = {}
    for (m, g), r in zip(cells, res, strict=True):
        st = r.t >= 10.0
        w = np.stack([r[f"w{i}"][st] for i in explog.WHEELS], axis=1)
        pwm = explog.sim_pwm(r.signals, 12.0 / 254.0)[st]
        out[(m, g)] = w.std(axis=0)
        rows.append(f"| {m} | {g:g} | {f3(w.std(axis=0), 2)} | {f3(np.ptp(w, axis=0), 2)} | {f0(pwm.std(axis=0))} | "
                    f"{100 * position_rms_steady(r.metrics()):.3g} |\n")
    ws = log.speeds[STEADY:]
    rows.append(f"| the robot's log | 1500 (G column) | {f3(ws.std(axis=0), 2)} | {f3(np.ptp(ws, axis=0), 2)} | "
                f"{f0(log.pwm[STEADY:].std(axis=0))} | – |\n")
    out["log"] = ws.std(axis=0)
    return "".join(rows), out


def sweep_section(variant: list[str]) -> tuple[str, str]:
    cells = list(itertools.product(GAINS, GAMMAS))
    res = run_batch([load_scenario(SCENARIO, [*variant, f"controller.gains.Kv={kv}", f"controller.gains.Kp={kp}",
                                              f"controller.gains.Gamma_W={g}"]) for (kv, kp), g in cells])
    rows = ["| K_v, K_p | Γ_W | position RMS, t ≥ 26.7 s (cm) | wheel speed std, t ≥ 10 s (rad/s) |\n"
            "| --- | ---: | ---: | --- |\n"]
    pos = {}
    for ((kv, kp), g), r in zip(cells, res, strict=True):
        st = r.t >= 10.0
        pos[(kv, g)] = 100 * position_rms_steady(r.metrics())
        rows.append(f"| {kv:g}, {kp:g} | {g:g} | {pos[(kv, g)]:.3g} | "
                    f"{f3([r[f'w{i}'][st].std() for i in explog.WHEELS], 2)} |\n")
    said = []
    for kv, _ in GAINS:
        best = min(GAMMAS, key=lambda g, kv=kv: pos[(kv, g)])
        said.append(f"K_v = {kv:g}: the best Γ_W is {best:g} ({pos[(kv, best)]:.3g} cm against {pos[(kv, 0.0)]:.3g} "
                    f"cm with the network off, contribution {pos[(kv, 0.0)] / pos[(kv, best)]:.3g}×; Γ_W = 1500: "
                    f"{pos[(kv, 1500.0)]:.3g} cm)")
    return "".join(rows), "; ".join(said) + "."


def replay_section(variant: list[str]) -> tuple[str, dict]:
    rows = ["| motors | Γ_W | ω RMS sim − log per wheel (rad/s) | PWM RMS sim − log (counts) | "
            "steady PWM sim (log) |\n| --- | ---: | --- | --- | --- |\n"]
    got = {}
    for m, ov in (("nominal", []), ("identified", variant)):
        for g in (0.0, 1500.0):
            d = replay_log.replay(SCENARIO, [*ov, f"controller.gains.Gamma_W={g}"], None)
            w = got[(m, g)] = d["wheels"]
            rows.append(f"| {m} | {g:g} | {f3([r['speed_rms_diff'] for r in w])} | "
                        f"{f3([r['pwm_rms_diff'] for r in w])} | "
                        + ", ".join(f"{r['pwm_ss_sim']:.0f} ({r['pwm_ss_log']:.0f})" for r in w) + " |\n")
    return "".join(rows), got


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help=f"write {DOC.relative_to(ROOT)}")
    args = ap.parse_args()
    t0 = time.perf_counter()
    log = explog.load_log()
    alone, fits = alone_section(log)
    print(alone)
    plant = load_scenario(SCENARIO, NO_FRICTION).loop.plant
    fit = motor_fit.fit_in_plant(plant, log.speeds, log.pwm, log.sample_time,
                                 float(plant.supply) / explog.PWM_RANGE[1])
    fresh = fit.overrides()
    variant = shipped_variant()
    if fresh != variant:
        print("note: the fresh fit differs from the scenario's shipped variant:\n  fresh:   "
              + "\n           ".join(fresh) + "\n  shipped: " + "\n           ".join(variant))
    nom = open_loop([], log)
    idf = open_loop(variant, log)
    nominal_rms = np.sqrt(np.mean((nom - log.speeds)[1:] ** 2, axis=0))
    in_plant = plant_section(log, fit, nominal_rms, nom[STEADY:].mean(axis=0), idf[STEADY:].mean(axis=0))
    floor = rigid_floor(log)
    print(in_plant)
    spread, spreads = spread_section(log, variant)
    print(spread)
    sweep, sweep_said = sweep_section(variant)
    print(sweep + "\n" + sweep_said)
    replay, replays = replay_section(variant)
    print(replay)
    if not args.write:
        return
    nominal = load_scenario(SCENARIO).loop.plant
    d0 = nominal.gear_ratio**2 * (nominal.K_a * nominal.K_b / nominal.R_a + nominal.k_v)
    g_nom = float(nominal.voltage_gain() / d0) * fit.volts_per_count       # rad/s per count, T ≪ 0.1 s
    t_nom = float(nominal.wheel_inertia()[0] / d0)
    ctrl = load_scenario(SCENARIO).loop.controller
    kv, kp = float(ctrl.Kv), float(ctrl.Kp)
    kp_fw = kv  # the firmware's kp is K_v (the PWM per rad/s of error)
    bound = 2.0 / (2.0 + kp / kv * log.sample_time)
    b = np.array([f.b for f in fits])
    r2 = [f.r2_one_step for f in fits]
    st = log.speeds[STEADY:].mean(axis=0), log.pwm[STEADY:].mean(axis=0)
    slow = [fit.motor_time_constant[i] for i in (0, 3)]
    b_plant = [k * fit.volts_per_count * (1.0 - np.exp(-log.sample_time / tc))
               for k, tc in zip(fit.motor_gain, fit.motor_time_constant, strict=True)]
    idf0, nom0, log_sd = spreads[("identified", 0.0)], spreads[("nominal", 0.0)], spreads["log"]

    def rms_of(rows: list[dict], key: str) -> float:
        return float(np.sqrt(np.mean([r[key] ** 2 for r in rows])))

    w_id, w_nom = (rms_of(replays[(m, 0.0)], "speed_rms_diff") for m in ("identified", "nominal"))
    p_id, p_nom = (rms_of(replays[(m, 0.0)], "pwm_rms_diff") for m in ("identified", "nominal"))
    speed_gain, pwm_gain = w_nom / w_id, p_nom / p_id
    nom_pwm = ", ".join(f"{replays[('nominal', 0.0)][i]['pwm_ss_sim']:.0f}" for i in (0, 3))
    log_pwm = ", ".join(f"{replays[('nominal', 0.0)][i]['pwm_ss_log']:.0f}" for i in (0, 3))
    DOC.write_text(f"""# The Nexus robot's wheel motors, identified from its log

What the per-wheel firmware scenario (`{SCENARIO}`) can learn about the robot's motors from the shipped log
(`src/neurotrack/data/nexus_tlnac_exp_g1500.mat`: PWM counts and encoder speeds every 0.1 s, 40 s of the 15 s
circle), and the per-wheel results redone on the identified motors. Everything here is written by
`python scripts/identify_motors.py --write`.

## Each wheel alone

ω_{{k+1}} = a ω_k + b·dz(p_k) − c·sign(ω_k), dz(p) = max(p − p₀, 0), bounded linear least squares
(0 ≤ a ≤ {motor_fit.A_MAX}, b, c ≥ 0), p₀ by a 1-D search (`neurotrack.workflows.motor_fit.fit_motor`), on all
{fits[0].samples} steps; K = b/(1 − a) rad/s per count, T = −Δt/ln a, C = c/(1 − a) rad/s.

{alone}
This is not the robot's motor. The log holds one operating point: after the start (0.3 s) the desired wheel
speeds are constant and the PWM moves only by the loop's reaction to the encoders' 0.082 rad/s quantization, a few
counts, against the speed it is computed from (kp = {kp_fw:g}: the correlation above), so a and the offset are
barely identifiable; the one-step R² is {min(r2):.2f}-{max(r2):.2f} and the free run is worse than the log's mean
(R² < 0). Wheels 1 and 4 come out as slow or near-integrating motors (wheel 4's a at its bound, K and T unbounded)
because their speed is not set by their own PWM: four wheels share the body's three degrees of freedom, and wheels
2 and 3 (≈ {st[1][1]:.0f}, {st[1][2]:.0f} counts, {st[0][1]:.1f} rad/s) drag wheels 1 and 4 (≈ {st[1][0]:.0f},
{st[1][3]:.0f} counts, {st[0][0]:.1f} rad/s), which the nominal motor would drive at {g_nom * st[1][0]:.1f} rad/s on
{st[1][0]:.0f} counts. What is identified is b, the speed one period of one count moves: {b.min():.3f}-{b.max():.3f}
rad/s per count on every wheel, {g_nom / b.max():.2g}-{g_nom / b.min():.2g}× below the nominal model's
{g_nom:.4f}, so that kp·b = {kp_fw * b.min():.2f}-{kp_fw * b.max():.2f} is inside the discrete loop's bound
kp·b < 2/(2 + ΛT) = {bound:.2f} (kp = {kp_fw:g}, Λ = K_p/K_v = {kp / kv:g}, T = {log.sample_time:g} s) where the
nominal's {kp_fw * g_nom:.2f} is outside it.

## The four motors inside the robot

The same first-order motors as the Mecanum plant's `drive = "identified"` (wheel i a speed servo of gain K_i above
a dead zone, time constant T_i, Coulomb C_i, as a shaft torque on the rigid body: the plant's docstring), fitted
by output-error least squares: the plant on the logged PWM (volts = counts·12/254, held per period) from rest,
its period-mean wheel speeds against the log's (`motor_fit.fit_in_plant`, scipy's least_squares, Jacobian by
jax.jacfwd; each wheel's dead zone by a search over 0, 5, 10, 20 counts). The per-wheel viscous and Coulomb
friction of the nominal model are set to 0 (the fit holds all of the wheel's friction). The nominal column is
the nominal plant on the same PWM.

{in_plant}
The variant `{VARIANT}` of {SCENARIO}.toml ships these values:

    {chr(10).join('    ' + s if k else s for k, s in enumerate(variant))}

The fit reproduces the steady speeds from the logged PWM (the nominal model cannot: on the PWM that held wheels 1
and 4 at {st[0][0]:.1f} rad/s it runs them at the steady means above), but not the fluctuations: over t ≥ 10 s its
error is larger than the log's own spread, R² < 0. Part of that no rigid-body plant can reach: the log's speeds
leave the no-slip subspace (ω1 + ω2 − ω3 − ω4 ≠ 0 by slip and quantization), a floor of {floor[0]:.3f} rad/s per
wheel. Dead zone and Coulomb friction are not identified: Coulomb C comes out at its bound 0 on every wheel (the
offset the data ask for has the other sign: wheels 1 and 4 run faster than their PWM alone would drive them) and
no dead zone lowers the residual (no PWM of the steady part falls near one). The gains say how each motor is
loaded, not four different motors: wheels 1 and 4, lightly driven, show a small damping d = J/T
(T = {min(slow):.2g}-{max(slow):.2g} s against the nominal {1e3 * t_nom:.0f} ms: a freewheeling bridge, as the
`fast-decay` drive supposes); wheel 2 is near the nominal motor (K = {fit.motor_gain[1]:.3g} rad/s per V,
T = {1e3 * fit.motor_time_constant[1]:.0f} ms against {g_nom / fit.volts_per_count:.3g}, {1e3 * t_nom:.0f}). A wheel
driven alone moves in one period K(1 − e^(−Δt/T)) = {f3(b_plant, 2)} rad/s per count: wheels 3 and 4 below the
per-wheel b above, wheels 1 and 2 above it and above the loop's bound {bound / kp_fw:.3f}.

## On the identified motors: the limit cycle

The scenario on the nominal and on the identified motors (the shipped variant), firmware gains K_v = 25, K_p = 150,
with the network off (Γ_W = 0, what the log's PWM is consistent with) and as the firmware (1500):

{spread}
On the identified motors the 0/254 limit cycle is gone: with the network off the wheels' steady spread is
{f3(idf0, 2)} rad/s against the nominal model's {f3(nom0, 2)} and the log's {f3(log_sd, 2)}. Wheels 3 and 4 come
near the log's size; wheels 1 and 2 still shake {idf0[0] / log_sd[0]:.2g}× and {idf0[1] / log_sd[1]:.2g}× more than
on the robot: their identified motors move more per count in one period than the robot's did (above), the loop
nearer its bound. The fit matches the steady speeds and the start, not the period-to-period response, which the log
barely excites. An honest partial result: the identified model explains the settled mean PWM and most of the
spread, not all of it.

## On the identified motors: the Γ_W sweep

As docs/ablations.md's, on the identified motors:

{sweep}
{sweep_said} The per-wheel loops do not see the pose: the steady position error is mostly what the start's
wheel-speed errors integrated to, so slower motors leave a larger one, and there a learning rate that shortens the
start helps; large rates break the loop on these motors as on the nominal ones.

## On the identified motors: the replay

`neurotrack replay-log {SCENARIO}` (with `--set` of the variant for the identified rows): the closed loop's
speeds and PWM against the log's (the firmware law replayed on the logged speeds reads no plant, the same on both
models).

{replay}
With the network off the closed loop on the identified motors is {speed_gain:.2g}× nearer the log's wheel speeds
than on the nominal model (RMS over the wheels {w_id:.2f} against {w_nom:.2f} rad/s) and {pwm_gain:.2g}× nearer its
PWM ({p_id:.0f} against {p_nom:.0f} counts): the nominal model needs {nom_pwm} counts to hold wheels 1 and 4 where the
robot used {log_pwm}. With Γ_W = 1500 neither model is near the log: the robot ran with the network effectively off.

_Generated in {time.perf_counter() - t0:.0f} s by `python scripts/identify_motors.py --write`._
""")
    print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
