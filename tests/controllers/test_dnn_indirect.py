"""wmr-dnn-indirect (indirect DNN control of a WMR):
the robot converges to the 0.1 m circle; e_id, e_c fall; W_g stays in its set."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mutation import CORRECT, MUTANTS, lyapunov_holds, mutant_records

from neurotrack.description import param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.metrics import position_rms_steady
from neurotrack.networks.dynamic import features, sigmoid_biased
from neurotrack.plants.diffdrive import DiffDrive, generalized_force
from neurotrack.results.runner import run_scenario
from neurotrack.scenarios.loader import load_scenario
from neurotrack.tasks.unicycle import pose_rate


@pytest.fixture(scope="module")
def run():
    return run_scenario("wmr-dnn-indirect")


def thirds(a: np.ndarray) -> tuple[float, float]:
    n = len(a) // 3
    return float(np.sqrt(np.mean(a[:n] ** 2))), float(np.sqrt(np.mean(a[-n:] ** 2)))


def test_converges_to_the_circle(run) -> None:
    assert not run.diverged
    m = run.metrics()
    assert position_rms_steady(m) < 3e-3          # x, y within millimetres of a 0.1 m circle
    assert m["tracking"]["x"]["max_abs"] > 0.3    # from a start 0.5 m away
    radius = np.hypot(run["x"] - 0.4, run["y"])[run.t > 7.0]
    assert np.all(np.abs(radius - 0.1) < 5e-3)


def test_identification_and_tracking_errors_fall(run) -> None:
    for name in ("norm_eid", "ec_v", "ec_omega"):
        first, last = thirds(run[name])
        assert last < 0.1 * first, name


def test_network_follows_its_reference_exactly(run) -> None:
    # eq. (23): ė_t = A e_t, so e_t decays like e^{−3t} at least.
    t, et = run.t, run["norm_et"]
    assert np.all(et[t > 5.0] <= et[0] * np.exp(-3.0 * 5.0) + 1e-9)


def test_wg_never_reaches_zero_and_weights_stay_bounded(run) -> None:
    ctrl = load_scenario("wmr-dnn-indirect").loop.controller
    w_min, w_max = float(ctrl.w_min), float(ctrl.w_max)
    assert min(run["wg_1"].min(), run["wg_2"].min()) >= w_min * (1 - 1e-6)
    assert run["norm_Wg"].max() <= w_max * (1 + 1e-6)
    assert run["norm_Wf"].max() < 50.0
    assert run["proj_removed"].max() > 0.0          # the projection was needed on the way


def test_identifier_weights_settle_but_not_on_the_robots_input_gain() -> None:
    """docs/ablations.md: over 60 s ‖W_f‖ and w_g stop moving (< 0.02 over 50-60 s), on an input gain w_g S'(x) of
    (0.161, 0.493) where the robot's M̄⁻¹ is (0.086, 0.996): one operating point cannot separate f from g."""
    r = run_scenario("wmr-dnn-indirect", ["sim.t_final=60"])
    last = r.t >= 50.0
    for n in ("norm_Wf", "wg_1", "wg_2"):
        assert np.ptp(r[n][last]) < 0.02, n
    assert r["norm_Wf"][-1] == pytest.approx(16.77, abs=0.01)
    c = load_scenario("wmr-dnn-indirect").loop.controller
    x = np.array([r["v"][-1], r["omega"][-1]])
    g = np.array([r["wg_1"][-1], r["wg_2"][-1]]) * np.asarray(sigmoid_biased(x, c.slope, c.zeta))
    np.testing.assert_allclose(g, [0.161, 0.493], rtol=1e-2)


def test_wg0_below_w_min_is_refused() -> None:
    with pytest.raises(ConfigError, match="wg0"):
        load_scenario("wmr-dnn-indirect", ["controller.network.wg0=0.001"])


# ----------------------------------------------------- Theorem 2: each law, and its mutants, on an exact DNN
LAW_MUTATIONS = (("dnn-indirect", "Wf"), ("dnn-indirect", "wg"))
LAM = np.array([3.0, 6.0])


@system
class NetworkVelocityRobot(DiffDrive):
    """A robot whose velocity subsystem *is* the dynamic network of eq. (7): ν̇ = Aν + W_f* S(ν) + W_g* S'(ν) τ̄."""

    Wf_star: jax.Array = param(((1.0, -0.5), (0.3, 2.0)))
    wg_star: jax.Array = param((0.8, 1.5))

    def dynamics(self, x, u, t):
        nu = x[3:5]
        tau_bar = generalized_force(u, self.wheel_radius, self.half_axle)
        nudot = (-jnp.asarray(LAM) * nu + jnp.asarray(self.Wf_star) @ features(nu)
                 + jnp.asarray(self.wg_star) * sigmoid_biased(nu, 1.0, 0.1) * tau_bar)
        return jnp.concatenate([pose_rate(x[2], nu), nudot])


@pytest.fixture(scope="module")
def mutation_runs():
    """The scenario's law (projection on, far from its faces) on the exact-network robot, started on the circle
    with its reference velocity (e_t(0) = e_id(0) = 0) and the network wrong (W_f(0) = 0.01, w_g(0) = 0.3):
    Theorem 2's V = ½‖e_t‖² + ½‖e_id‖² + ‖W̃_f‖²/2α1 + ‖W̃_g‖²/2α2 has V̇ = −Σλ(e_t² + e_id²) for the correct laws."""
    sc = load_scenario("wmr-dnn-indirect", ["sim.t_final=2.0", "sim.lyapunov_rate=true", "controller.network.wg0=0.3",
                                            "controller.lyapunov.ideal_Wf=[[1.0, -0.5], [0.3, 2.0]]",
                                            "controller.lyapunov.ideal_wg=[0.8, 1.5]"])
    loop = sc.loop
    start = loop.reference.sample(loop.reference.initial_state(), jnp.zeros(()))
    plant = NetworkVelocityRobot(pose0=np.asarray(start["pose"]), nu0=np.asarray(start["vel"]),
                                 disturbance_amp=np.zeros(2), **{k: getattr(loop.plant, k) for k in
                                                                 ("mass", "inertia", "half_axle", "wheel_radius")})
    runs = {}
    for quantity in ("Wf", "wg"):
        runs.update(mutant_records(quantity, plant, loop.controller, loop.reference, loop.sim))
    return runs


@pytest.mark.parametrize("quantity", ["Wf", "wg"])
def test_each_law_keeps_v_non_increasing(mutation_runs, quantity):
    rec = mutation_runs[quantity, CORRECT]
    assert lyapunov_holds(rec)
    theory = -(LAM[0] * (rec["et_v"] ** 2 + rec["eid_v"] ** 2)
               + LAM[1] * (rec["et_omega"] ** 2 + rec["eid_omega"] ** 2))
    assert np.all(rec["lyapunov_dot"] <= theory + 1e-9 * np.max(np.abs(rec["lyapunov_dot"])))


@pytest.mark.parametrize("mutant", sorted(MUTANTS))
@pytest.mark.parametrize("quantity", ["Wf", "wg"])
def test_a_flipped_or_frozen_law_fails_the_lyapunov_test(mutation_runs, quantity, mutant):
    assert not lyapunov_holds(mutation_runs[quantity, mutant])
