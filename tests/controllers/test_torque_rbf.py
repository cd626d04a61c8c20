"""Hoang 2013's torque-RBF controller: the laws' signs (exact V̇), adaptation, other paths, bad config."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mutation import lyapunov_holds

from neurotrack.controllers.base import unit_direction, with_law_factors
from neurotrack.controllers.torque_rbf import TorqueRBF
from neurotrack.description import build, param, system
from neurotrack.infra.errors import ConfigError
from neurotrack.metrics import lyapunov_metrics
from neurotrack.plants.diffdrive_wheels import DiffDriveWheels
from neurotrack.references.base import RefView
from neurotrack.references.paths import Circle
from neurotrack.results.runner import run_scenario
from neurotrack.scenarios import load_scenario
from neurotrack.sim import ClosedLoop, SimSettings, simulate_batch
from neurotrack.tasks.lyapunov_sinc import wheel_speeds
from neurotrack.workflows.compare import Variant, compare

# The robot starts exactly on a 1 m circle (period 15 s) with the feed-forward wheel rates, so the
# outer loop starts exact and e_c(0) = 0: only the inner laws move V.
RADIUS, PERIOD = 1.0, 15.0
V_REF = 2 * np.pi * RADIUS / PERIOD
W_START = np.asarray(wheel_speeds(jnp.array([V_REF, V_REF / RADIUS]), 0.15, 0.75))
POSE_START = np.array([RADIUS, 0.0, np.pi / 2])
W_STAR = np.array([[2.0, -1.5], [-1.0, 2.5]])   # ideal RBF weights of the representable disturbance
SIM = SimSettings(t_final=4.0, dt=1e-3, record_dt=1e-3, lyapunov_rate=True)


LAW_MUTATIONS = (("torque-rbf", "p_hat"), ("torque-rbf", "W"))


@system
class RBFDisturbedWheels(DiffDriveWheels):
    """A robot whose unknown torque disturbance is exactly W*ᵀφ(e_c): what the RBF can represent."""

    law: TorqueRBF = None        # the outer loop and RBF geometry that define e_c and φ
    path: Circle = None
    W_star: jnp.ndarray = param(tuple(map(tuple, W_STAR)))

    def dynamics(self, x, u, t):
        w_c = self.law.commanded(x[:3], x[3:5], RefView(self.path, jnp.zeros(0), t))[0]
        d = jnp.asarray(self.W_star).T @ self.law.features(x[3:5] - w_c)
        return super().dynamics(x, u + d, t)


@pytest.fixture(scope="module")
def lyapunov_runs():
    """Eight runs in ONE vmapped program (network.enabled and the laws' factors are traced), all starting on
    the circle.

    d = 0 and the RBF off (W* = 0): correct p̂ law, no adaptation (Γ = 0), flipped and frozen p̂ law.
    d = W*ᵀφ(e_c), ideal weights in V: correct laws (δ = 0), flipped and frozen Ŵ law (δ = 0), correct with
    δ = 10.
    """
    path = Circle(radius=RADIUS, period=PERIOD)

    def robot(W_star):
        return RBFDisturbedWheels(pose0=POSE_START, w0=W_START, disturbance_amp=np.zeros(2),
                                  law=TorqueRBF().with_model(DiffDriveWheels()),
                                  path=path, W_star=W_star)

    zero = np.zeros((2, 2))
    cases = {  # name: (W*, enabled, Γ, δ, p̂ law factor, Ŵ law factor)
        "adapt": (zero, False, 5.0, 0.0, 1.0, 1.0),
        "frozen": (zero, False, 0.0, 0.0, 1.0, 1.0),
        "flip_p": (zero, False, 5.0, 0.0, -1.0, 1.0),
        "zero_p": (zero, False, 5.0, 0.0, 0.0, 1.0),
        "rbf": (W_STAR, True, 5.0, 0.0, 1.0, 1.0),
        "flip_w": (W_STAR, True, 5.0, 0.0, 1.0, -1.0),
        "zero_w": (W_STAR, True, 5.0, 0.0, 1.0, 0.0),
        "rbf_robust": (W_STAR, True, 5.0, 10.0, 1.0, 1.0),
    }
    loops = [ClosedLoop(plant=robot(Ws), controller=with_law_factors(
                 TorqueRBF(enabled=on, Gamma=np.full(3, g), delta=dl, ideal_W=Ws, lyapunov_terms="velocity"),
                 {"p_hat": fp, "W": fw}), reference=path, sim=SIM)
             for Ws, on, g, dl, fp, fw in cases.values()]
    raw = simulate_batch(loops)
    return {name: {k: v[i] for k, v in raw.records.items()} for i, name in enumerate(cases)}


def _ec_sq(rec):
    return rec["ec_right"] ** 2 + rec["ec_left"] ** 2


def test_parameter_adaptation_alone_drives_ec_to_zero(lyapunov_runs):
    adapt, frozen = lyapunov_runs["adapt"], lyapunov_runs["frozen"]
    assert np.all(adapt["tau_nn_r"] == 0) and np.all(adapt["norm_W"] == 0)     # the RBF is off
    # Without adaptation p̃ = −0.4p leaves the offset e_c = K_D⁻¹ Y_c p̃ on a circle; with it e_c → 0.
    assert np.sqrt(_ec_sq(frozen)[-1]) > 5e-3
    assert np.sqrt(_ec_sq(adapt)[-1]) < 0.05 * np.sqrt(_ec_sq(frozen)[-1])
    assert np.all(np.isfinite(adapt["p_hat3"])) and abs(adapt["p_hat3"][-1] - adapt["p_hat3"][0]) > 1e-3


def test_velocity_lyapunov_decreases_exactly_as_theory(lyapunov_runs):
    rec = lyapunov_runs["adapt"]
    V, Vdot = rec["lyapunov"], rec["lyapunov_dot"]
    assert Vdot.max() <= 1e-12
    np.testing.assert_allclose(Vdot, -5.0 * _ec_sq(rec), atol=1e-12)   # V̇ = −e_cᵀK_De_c, K_D = 5I
    assert np.all(np.diff(V) <= 1e-12) and V[-1] < V[0]


def test_flipped_parameter_law_breaks_lyapunov(lyapunov_runs):
    rec = lyapunov_runs["flip_p"]
    assert rec["lyapunov_dot"].max() > 1e-4
    assert np.any(np.diff(rec["lyapunov"]) > 1e-8)


def test_rbf_law_keeps_vdot_nonpositive_with_known_ideal_weights(lyapunov_runs):
    plain, robust = lyapunov_runs["rbf"], lyapunov_runs["rbf_robust"]
    for rec in (plain, robust):
        assert rec["lyapunov_dot"].max() <= 1e-12
        assert np.all(np.diff(rec["lyapunov"]) <= 1e-12)
    np.testing.assert_allclose(plain["lyapunov_dot"], -5.0 * _ec_sq(plain), atol=1e-12)
    # the robust term adds exactly −δ‖e_c‖²/(‖e_c‖ + ε)
    n = np.sqrt(_ec_sq(robust))
    np.testing.assert_allclose(robust["lyapunov_dot"], -5.0 * n**2 - 10.0 * n**2 / (n + 0.05), atol=1e-12)
    # the network takes up the disturbance (with p̂ it cancels it: no PE, so the split is not unique)
    # and the wheel error dies out
    ec = np.sqrt(_ec_sq(plain))
    assert plain["norm_W"][-1] > 0.5
    assert ec[-1] < 0.05 * ec.max()


def test_flipped_weight_law_breaks_lyapunov(lyapunov_runs):
    rec = lyapunov_runs["flip_w"]
    assert rec["lyapunov_dot"].max() > 1e-3
    assert np.any(np.diff(rec["lyapunov"]) > 1e-6)


@pytest.mark.parametrize("correct, mutants", [("adapt", ("flip_p", "zero_p")), ("rbf", ("flip_w", "zero_w"))])
def test_a_flipped_or_frozen_law_fails_the_lyapunov_test(lyapunov_runs, correct, mutants):
    """p̂ (the RBF off, d = 0) and Ŵ (d = W*ᵀφ): the correct law passes, its flipped and frozen mutants fail."""
    assert lyapunov_holds(lyapunov_runs[correct])
    for name in mutants:
        assert not lyapunov_holds(lyapunov_runs[name]), name


def test_full_lyapunov_adds_the_pose_term():
    plant = DiffDriveWheels()
    path = Circle(radius=RADIUS, period=PERIOD)
    y = {"q": jnp.array([0.3, -0.2, 0.4]), "w": jnp.array([1.0, 2.0])}
    rv = RefView(path, jnp.zeros(0), jnp.asarray(0.7))
    full, vel = TorqueRBF().with_model(plant), TorqueRBF(lyapunov_terms="velocity").with_model(plant)

    @jax.jit  # one compile instead of many eager dispatches
    def parts():
        c = full.initial_state(y)
        e_p = full.commanded(y["q"], y["w"], rv)[2]
        return full.lyapunov(c, y, rv, plant) - vel.lyapunov(c, y, rv, plant), 0.5 * jnp.sum(e_p**2)

    dv, vp = parts()
    assert vp > 1e-3
    np.testing.assert_allclose(dv, vp, rtol=1e-12)


def test_the_papers_eta_is_gamma_w_eta_times_eta_plus_one():
    """Eq. (22): τ_NN = (η+1)Wσ − δe_c/‖e_c‖, ẇ_i = −η e_c σ_i. With Ŵ = −(η+1)Wᵀ the law's output and rate are
    the paper's exactly when Γ_w = η(η+1) (not η, as the docstring once said)."""
    eta, plant = 3.0, DiffDriveWheels()
    law = TorqueRBF(Gamma_w=eta * (eta + 1.0), delta=0.0, Gamma=0.0).with_model(plant)
    y = {"q": jnp.array([0.3, -0.2, 0.4]), "w": jnp.array([1.0, 2.0])}
    rv = RefView(Circle(radius=RADIUS, period=PERIOD), jnp.zeros(0), jnp.asarray(0.7))
    W_paper = jnp.array([[0.3, -0.7], [0.5, 0.2]])            # 2 outputs × 2 nodes: d̂ = W σ

    @jax.jit
    def both():
        c = {**law.initial_state(y), "W": -(eta + 1.0) * W_paper.T}
        _, rate, sig = law.step(c, y, rv)
        e_c = jnp.array([sig["ec_right"], sig["ec_left"]])
        sigma = law.features(e_c)
        tau_nn = jnp.array([sig["tau_nn_r"], sig["tau_nn_l"]])
        return tau_nn, (eta + 1.0) * W_paper @ sigma, rate["W"], -(eta + 1.0) * (-eta * jnp.outer(e_c, sigma)).T

    tau_nn, paper_out, W_dot, paper_rate = both()
    np.testing.assert_allclose(tau_nn, paper_out, rtol=1e-12)
    np.testing.assert_allclose(W_dot, paper_rate, rtol=1e-12)


def test_initial_estimate_is_a_fraction_of_the_models_parameters_not_the_truths():
    nominal = load_scenario("wmr-torque-rbf")
    heavier_robot = load_scenario("wmr-torque-rbf", ["plant.mass_platform=40"])
    heavier_belief = load_scenario("wmr-torque-rbf", ["controller.model.mass_platform=40"])
    p0 = {k: np.asarray(sc.loop.initial_state()["ctrl"]["p_hat"]) for k, sc in
          (("nominal", nominal), ("robot", heavier_robot), ("belief", heavier_belief))}
    np.testing.assert_allclose(p0["nominal"], 0.6 * nominal.loop.plant.parameters(), rtol=1e-14)
    np.testing.assert_array_equal(p0["robot"], p0["nominal"])       # the truth moved, the belief did not
    np.testing.assert_allclose(p0["belief"], 0.6 * heavier_robot.loop.plant.parameters(), rtol=1e-14)
    assert np.all(np.asarray(nominal.loop.initial_state()["ctrl"]["W"]) == 0)


CASES = {
    "line": ["reference.kind=line", "reference.velocity=[0.5, 0.5]", "plant.pose0=[2.2, -1.2, 0.5]"],
    "circle": ["reference.kind=circle", "reference.radius=2.0", "plant.pose0=[2.3, -0.3, 1.3]"],
    "lemniscate": ["reference.kind=lemniscate", "reference.a=2.0", "reference.period=20.0",
                   "plant.pose0=[0.2, -0.2, 0.4]"],
}


@pytest.fixture(scope="module")
def other_paths():
    """The paper's scenario (its δ = 10) on three other references, changed only by overrides (compare, one by
    one)."""
    return compare("wmr-torque-rbf-paper-gains", [Variant(k, tuple(v)) for k, v in CASES.items()],
                   ["sim.t_final=10", "plant.torque_limit=none"])   # unlimited: on the circle from this start the
    # law saturates at the wheels' ±18.8 N m and its p̂ grows to 16


@pytest.mark.parametrize("kind", sorted(CASES))
def test_same_controller_tracks_other_references(other_paths, kind):
    assert not other_paths.batched      # the reference kinds differ: one program each
    res = other_paths.result(kind)
    assert not res.diverged
    pos = np.hypot(res["e_x"], res["e_y"])
    assert pos[-1] < 0.1 * pos[0]
    assert abs(res["e_theta"][-1]) < 0.02
    assert res["norm_ec"][-1] < 0.02
    assert res["norm_p_hat"].max() < 10 and res["norm_W"].max() < 10


@pytest.mark.parametrize("table, key", [
    ({"network": {"n_nodes": 3, "centres": [[0.0, 0.0], [1.0, 1.0]]}}, "network.centres"),
    ({"network": {"widths": [1.0, -1.0]}}, "network.widths"),
    ({"lyapunov": {"ideal_W": [1.0, 2.0, 3.0]}}, "lyapunov.ideal_W"),
    ({"gains": {"KD": [5.0]}}, "gains.KD"),
    ({"robust": {"mode": "tanh"}}, "robust.mode"),
])
def test_bad_settings_are_config_errors(table, key):
    """Refused on its own (a setting) or once its model gives the sizes (the paper's robot: 2 wheels, 3 p's)."""
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        build(TorqueRBF, table, "controller").with_model(DiffDriveWheels()).check_model("controller")


def test_more_nodes_default_to_a_ring():
    ctrl = build(TorqueRBF, {"network": {"n_nodes": 5}}, "controller").with_model(DiffDriveWheels())
    c = np.asarray(ctrl.rbf_centres())
    assert c.shape == (5, 2)
    np.testing.assert_allclose(np.hypot(c[:, 0], c[:, 1]), np.sqrt(0.5))
    np.testing.assert_allclose(np.asarray(TorqueRBF().with_model(DiffDriveWheels()).rbf_centres()),
                               [[0.5, 0.5], [-0.5, -0.5]], atol=1e-15)


def test_the_ring_on_one_velocity_lies_on_its_axis():
    """A plant with one velocity (a single-link pendulum): the ring's first axis, not a 2-column ring."""
    from types import SimpleNamespace

    c = np.asarray(TorqueRBF().with_model(SimpleNamespace(n_velocities=1)).rbf_centres())
    assert c.shape == (2, 1)
    np.testing.assert_allclose(c[:, 0], [0.5, -0.5], atol=1e-15)


def test_robust_direction_boundary_layer_and_exact_sign():
    e = jnp.array([0.3, -0.4])

    @jax.jit
    def parts():
        zero = jnp.zeros(2)
        jac0 = jax.jacfwd(lambda x: unit_direction(x, 0.05))(zero)
        return unit_direction(e, 0.05), unit_direction(e, 0.0), unit_direction(zero, 0.0), jac0

    bl, sign, at0, jac0 = parts()
    np.testing.assert_allclose(bl, e / 0.55, rtol=1e-14)
    np.testing.assert_allclose(sign, e / 0.5, rtol=1e-14)
    assert not np.any(np.asarray(at0)) and np.all(np.isfinite(np.asarray(jac0)))
    np.testing.assert_allclose(jac0, np.eye(2) / 0.05, rtol=1e-14)     # slope δ/ε through 0
    assert TorqueRBF(robust_mode="sign", delta=10.0).robust(e)[0] == pytest.approx(10 * 0.6)


@pytest.fixture(scope="module")
def sign_and_boundary():
    """The paper's scenario (δ = 10 > ‖d‖: V̇ ≤ 0 in theory for this candidate), its first 5 s with the velocity
    candidate and its exact rate recorded every step: the exact sign law e_c/‖e_c‖ (robust.eps = 0: the same
    program as the boundary layer's) and the boundary layer."""
    base = ["controller.lyapunov.terms=velocity", "sim.t_final=5", "sim.record_dt=0.001", "sim.lyapunov_rate=true"]
    runs = [run_scenario("wmr-torque-rbf-paper-gains", [*base, f"controller.robust.eps={eps}"]) for eps in (0.0, 0.05)]
    return dict(zip(("sign", "boundary"), runs, strict=True))


def test_the_exact_sign_law_raises_v_only_by_integration(sign_and_boundary):
    """V̇ ≤ 0 at every recorded state (δ = 10 > |d|), yet V rises between them: the sign term chatters across
    e_c = 0 within RK4 steps of 1 ms, which the V growth metric reports."""
    res = sign_and_boundary["sign"]
    assert res["lyapunov_dot"].max() <= 0.0
    growth = lyapunov_metrics(res["lyapunov"])
    assert growth["rise"] > 0.05 * growth["max"] and np.mean(np.diff(res["lyapunov"]) > 0) > 0.2


def test_the_boundary_layer_raises_v_by_its_own_rate(sign_and_boundary):
    """Inside the layer δ‖e_c‖²/(‖e_c‖ + ε) no longer dominates eᵀd: V̇ > 0 there, and V rises as V̇ says."""
    res = sign_and_boundary["boundary"]
    rises = np.diff(res["lyapunov"]) > 0
    assert res["lyapunov_dot"].max() > 0.0
    assert np.all(rises <= ((res["lyapunov_dot"][:-1] > 0) | (res["lyapunov_dot"][1:] > 0)))
