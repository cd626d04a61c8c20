"""The second paper's experiment (Hoang 2013, figs. 4–8): with τ_NN the position errors are smaller."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from neurotrack.references.velocity_profile import VelocityProfile
from neurotrack.workflows.compare import compare, write_comparison


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    """Both runs of the paper (50 s, dt 1 ms) from the scenario's own [[variants]], written to disk."""
    comp = compare("wmr-torque-rbf-paper-gains")  # the paper's experiment (δ = 10)
    out = tmp_path_factory.mktemp("wmr-torque-rbf-paper-gains")
    write_comparison(comp, out, plots=True)
    return comp, out


def test_variants_are_the_papers_comparison(paper):
    comp, _ = paper
    assert comp.labels == ["with-nn", "without-nn"]
    assert comp.batched              # network.enabled is a traced switch: both runs in one program
    assert not comp.diverged


def test_network_makes_the_steady_position_error_clearly_smaller(paper):
    comp, _ = paper
    rows = {r["label"]: r for r in comp.rows()}
    with_nn, without = rows["with-nn"], rows["without-nn"]
    assert with_nn["position.rms_steady"] < 0.3 * without["position.rms_steady"]
    for s in ("x", "y", "theta"):
        assert with_nn[f"{s}.rms_steady"] < 0.5 * without[f"{s}.rms_steady"]
    # the wheel-rate error is where the disturbance shows: τ_NN removes most of it
    ec = {k: comp.result(k)["norm_ec"] for k in rows}
    n = len(ec["with-nn"]) * 2 // 3
    assert ec["with-nn"][n:].max() < 0.1 * ec["without-nn"][n:].mean()


def test_estimates_and_weights_stay_bounded(paper):
    comp, _ = paper
    for label in comp.labels:
        r = comp.result(label)
        for s in ("norm_p_hat", "norm_W", "p_hat1", "p_hat2", "p_hat3"):
            assert np.all(np.isfinite(r[s]))
        assert r["norm_p_hat"].max() < 2.0
    r = comp.result("with-nn")
    weights = np.stack([r[w] for w in ("w11", "w12", "w21", "w22")])
    assert 0.1 < np.abs(weights).max() < 5.0      # the four weights of fig. 6 move and stay bounded
    assert comp.result("without-nn")["norm_W"].max() == 0.0
    assert np.abs(r["tau_r"]).max() < 20 and np.abs(r["tau_l"]).max() < 20


def test_robot_joins_the_u_turn_reference(paper):
    comp, _ = paper
    m = comp.result("with-nn").metrics()["tracking"]
    assert m["y"]["max_abs"] == pytest.approx(0.5)          # the start offset
    for s in ("x", "y", "theta"):
        assert m[s]["final_abs"] < 0.01


def test_files_written(paper):
    comp, out = paper
    df = pd.read_csv(out / "comparison.csv")
    assert list(df["label"]) == comp.labels and df.columns[0] == "label"
    for col in ("x.rms_steady", "y.rms_steady", "theta.rms_steady", "position.rms_steady", "tau_r.rms",
                "tau_l.rms", "run.diverged"):
        assert col in df.columns
    assert all("." in c for c in df.columns[1:])
    for name in ("compare_path.png", "compare_errors.png", "compare_inputs.png"):
        assert (out / name).stat().st_size > 1000
    for label in comp.labels:
        assert (out / label / "metrics.json").exists() and (out / label / "timeseries.csv").exists()


def test_default_profile_is_the_papers_u_turn():
    ref = VelocityProfile()
    for t, v, w in ((2.0, 0.25 * (1 - np.cos(np.pi * 2 / 5)), 0.0), (10.0, 0.5, 0.0),
                    (28.0, 0.5, 0.5 / 1.5), (40.0, 0.5, 0.0),          # on the arc: ω_r = v_r/1.5
                    (47.0, 0.25 * (1 + np.cos(np.pi * 2 / 5)), 0.0)):
        np.testing.assert_allclose(ref.velocity(t), [v, w], atol=1e-12)


@pytest.mark.slow
def test_the_rbfs_contribution_falls_along_delta_and_p_hat_reaches_p_only_without_d_and_rbf():
    """docs/ablations.md: contribution (Γ_w = 0 / full) 5.4× at δ = 0.1, 4.04× at 0.5, 1.07× at 5.6 (the δ curve);
    ‖p̂ − p‖/‖p‖ 0.41 at 50 s in the scenario, 0.5 % with d = 0 and τ_NN off (the path excites the regressor)."""
    from neurotrack.metrics import position_rms_steady
    from neurotrack.results.runner import run_batch
    from neurotrack.scenarios import load_scenario

    cells = [(d, g) for d in (0.1, 0.5, 5.623) for g in ([], ["controller.gains.Gamma_w=0.0"])]
    clean = ["plant.disturbance_amp=[0.0, 0.0]", "controller.network.enabled=false"]
    scs = [load_scenario("wmr-torque-rbf", [f"controller.gains.delta={d}", *g]) for d, g in cells]
    res = run_batch([*scs, load_scenario("wmr-torque-rbf", clean)])
    err = [position_rms_steady(r.metrics()) for r in res[:-1]]
    np.testing.assert_allclose([err[1] / err[0], err[3] / err[2], err[5] / err[4]], [5.40, 4.04, 1.07], rtol=1e-2)
    p = np.asarray(scs[0].loop.plant.base_parameters())

    def p_err(r):
        return np.linalg.norm([r[f"p_hat{i}"][-1] for i in (1, 2, 3)] - p) / np.linalg.norm(p)
    assert p_err(res[2]) == pytest.approx(0.41, abs=0.01)       # δ = 0.5 with the RBF: the scenario
    assert p_err(res[-1]) < 0.01
