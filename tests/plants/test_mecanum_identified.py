"""The Mecanum plant's identified drive (per-wheel first-order motors from the robot's log): the nominal motor is
one of its cases, its dead zone and friction act as stated, and the scenario's variant runs and settles."""

import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.description import build
from neurotrack.plants.mecanum import Mecanum
from neurotrack.results.runner import run_by_structure, run_scenario
from neurotrack.scenarios import load_scenario

STATES = [jnp.array([0.2, 1.0, 0.3, 0.1, -0.2, 0.4]), jnp.array([-1.0, 0.5, 7.0, -0.6, 0.3, -2.0])]
INPUTS = [jnp.array([3.0, -12.0, 0.5, 7.0]), jnp.array([0.0, 0.1, -0.1, 12.0])]


def _nominal_equivalent(plant: Mecanum) -> dict:
    d = plant.gear_ratio**2 * (plant.K_a * plant.K_b / plant.R_a + plant.k_v)
    return {"motor_gain": [float(plant.voltage_gain() / d)] * 4,
            "motor_time_constant": list(np.asarray(plant.wheel_inertia()) / d)}


def test_wheel_inertia_is_the_inverse_mobility():
    p = Mecanum()
    E, M = np.asarray(p.jacobian()), np.asarray(p.mass_matrix())
    np.testing.assert_allclose(p.wheel_inertia(), 1.0 / np.diag(E @ np.linalg.solve(M, E.T)), rtol=1e-12)


@pytest.mark.parametrize("x, u", list(zip(STATES, INPUTS, strict=True)))
def test_the_linear_drive_is_a_case_of_the_identified_one(x, u):
    """K = (K_a r_e/R_a)/d, T = J/d, no dead zone or Coulomb: eq. (3) to rounding (friction as the linear's)."""
    lin = Mecanum()
    idf = build(Mecanum, {"drive": "identified", **_nominal_equivalent(lin)}, "plant")
    np.testing.assert_allclose(idf.dynamics(x, u, 0.0), lin.dynamics(x, u, 0.0), rtol=1e-10, atol=1e-12)


def test_the_defaults_are_the_nominal_motor_rounded():
    p = Mecanum()
    eq = _nominal_equivalent(p)
    np.testing.assert_allclose(p.motor_gain, eq["motor_gain"], rtol=1e-3)
    np.testing.assert_allclose(p.motor_time_constant, eq["motor_time_constant"], rtol=5e-3)


def test_dead_zone_and_coulomb():
    p = build(Mecanum, {"drive": "identified", "motor_dead_zone": [1.0, 1.0, 1.0, 1.0],
                        "motor_coulomb": [0.5, 0.5, 0.5, 0.5]}, "plant")
    zero = jnp.zeros(4)
    np.testing.assert_array_equal(p.identified_torque(jnp.array([0.9, -0.9, 0.0, 0.5]), zero), zero)
    t = np.asarray(p.identified_torque(jnp.array([3.0, -3.0, 0.0, 0.0]), zero))
    d = np.asarray(p.wheel_inertia() / p.motor_time_constant)
    np.testing.assert_allclose(t[:2], d[:2] * np.asarray(p.motor_gain[:2]) * [2.0, -2.0], rtol=1e-12)
    spin = np.asarray(p.identified_torque(zero, jnp.array([5.0, -5.0, 0.0, 0.0])))
    np.testing.assert_allclose(spin[:2], -d[:2] * (np.array([5.0, -5.0]) + 0.5 * np.tanh([50.0, -50.0])), rtol=1e-12)


def test_the_identified_variant_builds_and_runs():
    sc = load_scenario("mecanum-tlnac-wheels")
    variant = next(v["set"] for v in sc.variants if v["label"].startswith("identified motors"))
    run = run_scenario(load_scenario("mecanum-tlnac-wheels", [*variant, "sim.t_final=8.0",
                                                              "controller.gains.Gamma_W=0.0"]))
    assert not run.diverged
    plant = load_scenario("mecanum-tlnac-wheels", variant).loop.plant
    assert plant.drive == "identified" and np.all(np.asarray(plant.friction_coulomb) == 0.0)
    w = np.stack([run[f"w{i}"] for i in range(1, 5)], axis=1)[run.t >= 5.0]
    np.testing.assert_allclose(w.mean(axis=0), [5.84, 10.92, 10.92, 5.84], atol=0.1)  # the integral term's mean


@pytest.mark.slow
def test_the_identified_motors_end_the_limit_cycle():
    """docs/motors.md: on the nominal motor the firmware's kp = 25 puts wheels 1 and 4 into a 0/254 limit cycle
    (speed std ≈ 5.8 rad/s after 10 s); on the identified motors it is gone (0.96, 0.92, 0.22, 0.27 rad/s; the log:
    0.20, 0.10, 0.15, 0.19): wheels 3 and 4 near the log's spread, wheels 1 and 2 still several times it."""
    sc = load_scenario("mecanum-tlnac-wheels")
    variant = next(v["set"] for v in sc.variants if v["label"].startswith("identified motors"))
    common = ["controller.gains.Gamma_W=0.0", "sim.t_final=20.0"]
    nominal, identified = run_by_structure([load_scenario("mecanum-tlnac-wheels", common),
                                            load_scenario("mecanum-tlnac-wheels", [*variant, *common])])

    def spread(r) -> np.ndarray:
        return np.array([r[f"w{i}"][r.t >= 10.0].std() for i in range(1, 5)])

    nom, idf = spread(nominal), spread(identified)
    assert nom[0] > 4.0 and nom[3] > 4.0, nom
    assert np.all(idf < 1.5) and idf[2] < 0.4 and idf[3] < 0.4, idf
