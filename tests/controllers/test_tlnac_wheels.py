"""Per-wheel TLNAC as on the robot (002 sec. IV, firmware): against the firmware's logged output, and
the sampled simulation of the 40 s experiment."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mutation import CORRECT, MUTANTS, lyapunov_holds, mutant_records

from neurotrack.controllers.tlnac import tanh_forward
from neurotrack.controllers.tlnac_wheels import TLNACWheels
from neurotrack.description import build, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.metrics import lyapunov_metrics
from neurotrack.plants.base import Plant
from neurotrack.plants.mecanum import Mecanum
from neurotrack.references.base import RefView
from neurotrack.references.paths import Circle
from neurotrack.results.runner import run_scenario
from neurotrack.scenarios import load_scenario
from neurotrack.sim import SimSettings
from neurotrack.tasks.actuator_space import actuator_demands
from neurotrack.workflows.explog import load_log, replay_controller

DESIRED = np.array([5.840, 10.915, 10.915, 5.840])


@pytest.fixture(scope="module")
def log():
    return load_log()


def test_firmware_law_reproduces_logged_pwm_with_network_off(log):
    """Fed the logged speeds, the controller gives the logged PWM (to a few counts) when G = 0 …"""
    sc = load_scenario("mecanum-tlnac-wheels", ["controller.gains.Gamma_W=0.0"])
    pwm = replay_controller(sc.loop, log)
    np.testing.assert_array_equal(pwm[0], log.pwm[0])  # (233, 254, 254, 233): kp·(e + Λ·0.1e), clipped
    rms = np.sqrt(np.mean((pwm - log.pwm) ** 2, axis=0))
    assert np.all(rms < 6.0)


def test_logged_pwm_is_not_the_g1500_law(log):
    """… and not with the log's stated G = 1500: Ŵ += 0.1·1500·(…)·r pins wheels 1 and 4 at 254."""
    sc = load_scenario("mecanum-tlnac-wheels")
    pwm = replay_controller(sc.loop, log)
    rms = np.sqrt(np.mean((pwm - log.pwm) ** 2, axis=0))
    assert rms[0] > 150 and rms[3] > 150
    assert np.all(pwm[10:, [0, 3]] == 254)


@pytest.fixture(scope="module")
def runs():
    paper = run_scenario("mecanum-tlnac-wheels")
    off = run_scenario("mecanum-tlnac-wheels", ["controller.gains.Gamma_W=0.0"])
    low = run_scenario("mecanum-tlnac-wheels", ["controller.gains.Gamma_W=0.0", "controller.gains.Kv=12.0",
                                                "controller.gains.Kp=72.0"])
    return paper, off, low


def _speeds(res):
    return np.stack([res[f"w{i}"] for i in range(1, 5)], axis=1)


def test_sampled_run_records_wheels_and_pwm(runs):
    paper, _, _ = runs
    assert paper.mode == "sampled" and paper.t[-1] == pytest.approx(40.0) and np.diff(paper.t)[0] == pytest.approx(0.1)
    m = paper.metrics()["tracking"]
    assert {"x", "y", "theta", "w1", "w2", "w3", "w4"} <= set(m)
    for i in range(1, 5):
        p = paper[f"pwm{i}"]
        assert np.all((p >= 0) & (p <= 254)) and np.all(p == np.round(p))
        np.testing.assert_allclose(paper[f"u{i}"], p * 12.0 / 254.0)
        np.testing.assert_allclose(paper[f"wd{i}"], DESIRED[i - 1], atol=1e-3)


def test_reaches_the_log_steady_speeds_on_average(runs, log):
    """Mean wheel speeds settle on the desired ones within the log's rise time (≤ 0.3 s to 90 %)."""
    for res in runs:
        w = _speeds(res)
        st = res.t >= 10.0
        np.testing.assert_allclose(w[st].mean(axis=0), log.speeds[100:].mean(axis=0), atol=0.3)
        for i in range(4):
            assert res.t[np.nonzero(w[:, i] >= 0.9 * DESIRED[i])[0][0]] <= 0.3


def test_firmware_gain_limit_cycles_on_the_nominal_motor(runs):
    """kp = 25 counts per rad/s at 0.1 s is beyond Jury's bound kp·g < 2/(2 + ΛT) for the nominal motor
    (g = (12/254)/(K_b r_e) = 0.055 rad/s per count → kp < 14): 0/254 limit cycle on wheels 1 and 4;
    kp = 12 (Λ kept at 6) settles. The robot's log does settle (speed std 0.1-0.2 rad/s)."""
    _, off, low = runs
    st = off.t >= 10.0
    assert np.all(_speeds(off)[st][:, [0, 3]].std(axis=0) > 2.0)
    assert np.all(_speeds(low)[st].std(axis=0) < 0.05)


def test_the_firmwares_robust_term_is_erased_by_the_truncation():
    """E·sign(r) = 0.001 counts never moves the truncated PWM: E = 0 is the same run to the last bit, on the
    firmware's gains and with the network off, so the controller declares no robust-off ablation."""
    from neurotrack.results.runner import run_batch

    base = ["sim.t_final=10.0"]
    for extra in ([], ["controller.gains.Gamma_W=0.0"]):
        full, no_e = run_batch([load_scenario("mecanum-tlnac-wheels", [*base, *extra]),
                                load_scenario("mecanum-tlnac-wheels", [*base, *extra, "controller.gains.E=0.0"])])
        np.testing.assert_array_equal(np.asarray(full.final_state["plant"]), np.asarray(no_e.final_state["plant"]))
        for i in range(1, 5):
            np.testing.assert_array_equal(full[f"pwm{i}"], no_e[f"pwm{i}"])
    assert "robust-off" not in TLNACWheels.ablations


def test_the_wheels_learning_rate_helps_little_and_only_on_a_stable_loop():
    """docs/ablations.md's Γ_W table on the stable gains (K_v = 12, K_p = 72): the best Γ_W is 0.01, 4 % better
    than the network off (8.14 against 8.50 cm); 0.1 shakes the wheels by about 1 rad/s, 1 and up break the loop.
    The retuned gains of docs/tuning.md: the stable loop is what helps, the network adds 1.4× at a millimetre."""
    from neurotrack.metrics import position_rms_steady
    from neurotrack.results.runner import run_batch

    Gs = (0.0, 0.01, 0.1, 1.0)
    retuned = ["controller.gains.Kv=5.989833495176261", "controller.gains.Kp=224.70999894606533"]  # docs/tuning.md
    res = run_batch([load_scenario("mecanum-tlnac-wheels", ["controller.gains.Kv=12.0", "controller.gains.Kp=72.0",
                                                            f"controller.gains.Gamma_W={g}"]) for g in Gs]
                    + [load_scenario("mecanum-tlnac-wheels", [*retuned, f"controller.gains.Gamma_W={g}"])
                       for g in (0.0, 0.01)])
    res, retuned_runs = res[:4], res[4:]
    # the retuned loop (K_v = 6, inside the stability bound): 1.47 mm with the network off, 1.07 mm at Γ_W = 0.01
    np.testing.assert_allclose([1e3 * position_rms_steady(r.metrics()) for r in retuned_runs], [1.468, 1.067],
                               rtol=1e-2)
    pos = [100 * position_rms_steady(r.metrics()) for r in res]
    np.testing.assert_allclose(pos[:2], [8.50, 8.14], rtol=5e-3)
    assert min(pos) == pos[1] and pos[3] > 5 * pos[0]
    spread = [max(r[f"w{i}"][r.t >= 10.0].std() for i in range(1, 5)) for r in res]
    assert spread[0] < 0.05 and spread[1] < 0.05 and spread[2] > 0.8


# ------------------------------------------------------------- each law, and its mutants, on exact wheels
LAW_MUTATIONS = (("tlnac-wheels", "W"), ("tlnac-wheels", "V"))
LAM = 6.0
N_HIDDEN = 2


@system
class NetworkWheels(Plant):
    """Four decoupled wheels whose unknown input is exactly the per-wheel network: with r_i = e_i + Λφ̃_i,
    J φ̈_i = k (u_i − h_i) + J Λ e_i, h_i = W*_iᵀ tanh(V*ᵀ x_i), x_i = [φ̃_i, e_i, 1] (J = k = 1, u in counts),
    so that ṙ_i = −(u_i − h_i): the loop of TLNACWheels' candidate ½ Σ r_i² + ½‖W̃‖²/Γ_W (+ ½‖Ṽ‖²/Γ_V)."""

    W_star: jax.Array = param(())           # 4 × hidden
    V_star: jax.Array = param(())           # 3 × hidden, every wheel
    model: Mecanum = None                   # the geometry of the desired wheel rates
    path: Circle = None
    rate0: jax.Array = param((0.0, 0.0, 0.0, 0.0))

    state_names = ("w1", "w2", "w3", "w4", "p1", "p2", "p3", "p4")
    input_names = ("u1", "u2", "u3", "u4")
    tracked_names = ("w1", "w2", "w3", "w4")

    def initial_state(self):
        return jnp.concatenate([jnp.asarray(self.rate0, float), jnp.zeros(4)])

    def desired(self, t):
        return actuator_demands(self.model, RefView(self.path, jnp.zeros(0), t))

    def dynamics(self, x, u, t):
        e = self.desired(t) - x[:4]
        X = jnp.stack([x[4:], e, jnp.ones(4)], axis=1)
        h = jax.vmap(lambda w, xi: tanh_forward(w[:, None], jnp.asarray(self.V_star), xi)[0][0])(
            jnp.asarray(self.W_star), X)
        return jnp.concatenate([u - h + LAM * e, e])

    def measure(self, x):
        return {"wheel_rates": x[:4]}

    def tracking_errors(self, x, ref):
        return dict(zip(self.tracked_names, self.desired(jnp.zeros(())) - x[:4], strict=True))


@pytest.fixture(scope="module")
def mutation_runs():
    """Continuous, output-first (the law read in continuous time), no clipping, quantization or E·sign term;
    the wheels start at their desired speeds (r(0) = 0) with the network wrong. W: V̂ = V_W fixed (Γ_V = 0,
    a large bias row: tanh saturates, the augmented law's remainder vanishes), Ŵ(0) = 0 learns; V: Ŵ = W*
    fixed (Γ_W = 0), V̂(0) = V* + ΔV learns."""
    rng = np.random.default_rng(5)
    W_star = 3.0 * rng.normal(size=(4, N_HIDDEN))
    V_star = 0.5 * rng.normal(size=(3, N_HIDDEN))
    V_W = 0.1 * V_star
    V_W[2] = 4.0 * np.sign(V_star[2])
    dV = 0.3 * rng.normal(size=(3, N_HIDDEN))
    path = Circle(phase0=np.pi / 2, direction=-1.0, heading="spin", heading_rate=-2 * np.pi / 15)
    model = Mecanum()
    wd = np.asarray(actuator_demands(model, RefView(path, jnp.zeros(0), jnp.zeros(()))))
    sim = SimSettings(t_final=2.0, dt=1e-3, record_dt=1e-2, lyapunov_rate=True)
    setups = {"W": (V_W, {"Gamma_W": 50.0, "Gamma_V": 0.0}, V_W, np.zeros((4, N_HIDDEN))),
              "V": (V_star, {"Gamma_W": 0.0, "Gamma_V": 20.0}, V_star + dV, W_star)}
    runs = {}
    for quantity, (V_plant, rates, V0, W0) in setups.items():
        plant = NetworkWheels(W_star=W_star, V_star=V_plant, model=model, path=path, rate0=wd)
        ctrl = build(TLNACWheels, {
            "gains": {"Kv": 25.0, "Kp": 25.0 * LAM, "E": 0.0, **rates},
            "network": {"n_hidden": N_HIDDEN, "learn_V": True, "V0": V0.tolist(), "W0": W0.tolist()},
            "firmware": {"pwm_min": -1e9, "pwm_max": 1e9, "volts_at_max": 1e9, "quantize": False,
                         "order": "output-first"},
            "lyapunov": {"mass": 1.0, "ideal_W": W_star.tolist(), "ideal_V": V_plant.tolist()}},
            "controller").with_model(model)
        runs.update(mutant_records(quantity, plant, ctrl, path, sim))
    return runs


@pytest.mark.parametrize("quantity", ["W", "V"])
def test_each_law_keeps_v_non_increasing(mutation_runs, quantity):
    assert lyapunov_holds(mutation_runs[quantity, CORRECT])


@pytest.mark.parametrize("mutant", sorted(MUTANTS))
@pytest.mark.parametrize("quantity", ["W", "V"])
def test_a_flipped_or_frozen_law_fails_the_lyapunov_test(mutation_runs, quantity, mutant):
    assert not lyapunov_holds(mutation_runs[quantity, mutant])


def test_sampled_mode_refuses_a_lyapunov_rate():
    """A sampled controller's state jumps once a period: V has no rate there, only a change per period."""
    with pytest.raises(ConfigError, match=r"sim\.lyapunov_rate"):
        load_scenario("mecanum-tlnac-wheels", ["sim.lyapunov_rate=true"])


def test_the_per_period_change_of_v_shows_the_limit_cycle(runs):
    """Recorded once a period, V's increments are its discrete ΔV_k: the nominal motor's 0/254 limit cycle at
    kp = 25 (wheels 1 and 4) keeps V rising and falling, kp = 12 settles it. (V = ½ Σ r_i² does not go to 0:
    the PI loop holds its voltage with r_i = u_i/kp ≠ 0, so on the robot V is a record, not a guarantee.)"""
    _, off, low = runs
    st = off.t >= 10.0
    cycle = lyapunov_metrics(off["lyapunov"][st])
    settled = lyapunov_metrics(low["lyapunov"][st])
    assert cycle["rise"] > 20 * settled["rise"] and cycle["rise_fraction"] > 0.3 > 0.02 > settled["rise_fraction"]
