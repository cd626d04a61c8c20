"""The first paper's controller: the laws' signs (Lyapunov), learning pays, the paper's gains run."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.controllers.mlp_computed_torque import MLPComputedTorque
from neurotrack.description import param, system
from neurotrack.metrics import position_rms_steady
from neurotrack.networks.mlp import mlp_forward
from neurotrack.plants.diffdrive import DiffDrive
from neurotrack.references.velocity_profile import VelocityProfile
from neurotrack.sim import ClosedLoop, SimSettings, simulate

OMEGA_R = 0.5
RNG = np.random.default_rng(3)
V_STAR = np.zeros((6, 8))
V_STAR[4:, :] = RNG.uniform(-2, 2, (2, 8))       # the ideal net reads ν only
W_STAR = RNG.uniform(-1, 1, (8, 2))


@system
class NetworkFrictionRobot(DiffDrive):
    """A robot whose unknown f(x) is exactly W*ᵀσ(V*ᵀx) when v_c is constant (spinning in place)."""

    W_star: jnp.ndarray = param(tuple(map(tuple, W_STAR)))
    V_star: jnp.ndarray = param(tuple(map(tuple, V_STAR)))
    omega_r: float = param(OMEGA_R)

    def friction(self, nu):
        x = jnp.concatenate([jnp.array([0.0, self.omega_r, 0.0, 0.0]), nu])
        return mlp_forward(self.W_star, self.V_star, x)[0]


@system
class FlippedWLaw(MLPComputedTorque):
    """The same controller with the sign of the output-layer law flipped."""

    def step(self, c, y, ref):
        u, cdot, signals = super().step(c, y, ref)
        return u, {"W": -cdot["W"], "V": cdot["V"]}, signals


def _known_network_loop(controller_cls: type) -> ClosedLoop:
    plant = NetworkFrictionRobot(pose0=np.zeros(3), nu0=np.array([0.3, -0.4]), disturbance_amp=np.zeros(2))
    # v_r = 0, ω_r constant: v_c = (0, ω_r) whatever the pose, so v̇_c = 0 and f = F̄(ν) exactly.
    ref = VelocityProfile(segments=np.array([[100.0, 0.0, 0.0, OMEGA_R, OMEGA_R, 0.0, 0.0, 0.0]]), pose0=np.zeros(3))
    ctrl = controller_cls(K1=0.0, K4=2.0, F=2.0, G=0.0, kappa=0.0, augmented=False, V0=V_STAR,
                          ideal_W=W_STAR, ideal_V=V_STAR, lyapunov_terms="velocity")
    sim = SimSettings(t_final=4.0, dt=1e-3, record_dt=1e-3, lyapunov_rate=True)
    return ClosedLoop(plant=plant, controller=ctrl, reference=ref, sim=sim)


@pytest.fixture(scope="module")
def lyapunov_runs():
    return {cls.__name__: simulate(_known_network_loop(cls)).records for cls in (MLPComputedTorque, FlippedWLaw)}


def test_lyapunov_decreases_with_known_ideal_weights(lyapunov_runs):
    rec = lyapunov_runs["MLPComputedTorque"]
    V, Vdot = rec["lyapunov"], rec["lyapunov_dot"]
    assert Vdot.max() <= 1e-10 * V.max()
    # V̇ = −K4‖e_c‖² exactly: the recorded rate is the theory's, not just non-positive
    ec2 = rec["ec_v"] ** 2 + rec["ec_omega"] ** 2
    np.testing.assert_allclose(Vdot, -2.0 * ec2, atol=1e-9)
    assert np.all(np.diff(V) <= 1e-9)
    assert V[-1] < 0.5 * V[0]


def test_flipped_weight_law_breaks_lyapunov_decrease(lyapunov_runs):
    rec = lyapunov_runs["FlippedWLaw"]
    assert rec["lyapunov_dot"].max() > 1e-3
    assert np.any(np.diff(rec["lyapunov"]) > 1e-6)


def test_network_halves_steady_position_error(paper1_runs):
    learn, frozen = paper1_runs
    e_learn = position_rms_steady(learn.metrics())
    e_frozen = position_rms_steady(frozen.metrics())
    assert not learn.diverged and not frozen.diverged
    assert e_learn <= 0.5 * e_frozen
    assert frozen["norm_W"].max() == 0.0
    assert learn["norm_W"][-1] > 0.1          # the network visibly learned


def test_robot_reverses_then_joins_the_line(paper1_runs):
    learn, _ = paper1_runs
    assert learn["v"][: len(learn["v"]) // 20].min() < -0.05   # backs up first: the line is behind it
    m = learn.metrics()["tracking"]
    assert m["x"]["final_abs"] < 0.05 and m["y"]["final_abs"] < 0.05 and m["theta"]["final_abs"] < 0.05
    assert np.isfinite(learn["norm_V"]).all() and learn["norm_V"].max() < 100


def test_paper_gains_lag_where_the_scenarios_gains_track(paper1_runs):
    """The paper's K4 = 0.5, F = 1e-3, G = 5e-3 cannot overcome this robot's friction: a steady lag of metres
    (measured 1.8 m in x) that the scenario's gains (K4 = F = G = 5) bring to millimetres (7 mm)."""
    from neurotrack.runner import run_scenario

    paper = run_scenario("wmr-mlp-computed-torque-paper-gains")
    tuned = paper1_runs[0]
    assert not paper.diverged
    steady = {k: (paper.metrics()["tracking"][k]["rms_steady"], tuned.metrics()["tracking"][k]["rms_steady"])
              for k in ("x", "y")}
    assert all(p_ > 1.0 and p_ > 50 * t_ for p_, t_ in steady.values()), steady
    assert paper["norm_W"][-1] < 0.1 * tuned["norm_W"][-1]   # the paper's rates barely train the network
