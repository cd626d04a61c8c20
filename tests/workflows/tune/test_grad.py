"""The gradient backend: the JAX objective equals the metrics, its gradient equals central finite differences,
and the gradient method lowers the objective where it is smooth."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from neurotrack.workflows.tune import TuneSetup, TuneSpec, tune
from neurotrack.workflows.tune.evaluate import Evaluator, call_size
from neurotrack.workflows.tune.grad import GradRunner, Transform, gradient_program
from neurotrack.workflows.tune.study import open_study

NAME = "wmr-mlp-computed-torque"
PARAMS = ["controller.gains.K4=loguniform(0.5,50)", "controller.gains.F=loguniform(0.1,20)"]


def spec(**kw) -> TuneSpec:
    args = {"params": PARAMS, "robust": ["plant.mass=uniform(8,12)"], "robust_samples": 2, "method": "grad",
            "seed": 2, **kw}
    return TuneSpec.create(NAME, ["sim.t_final=1.0"], **args)


@pytest.fixture(scope="module")
def runner(tmp_path_factory):
    s = TuneSetup.create(spec())
    study = open_study(s, f"sqlite:///{tmp_path_factory.mktemp('grad') / 'g.db'}", "g")
    r = GradRunner(study, s, Evaluator(s, call=4))  # 4 runs a call, as the other tests of this scenario
    return r, gradient_program(s, "forward"), r._stacked()


def evaluate(runner, theta):
    r, program, (loops, n_pad) = runner
    return r._evaluate(program, np.asarray(theta, dtype=float), loops, n_pad)


def test_the_jax_objective_is_the_metric(runner):
    r = runner[0]
    theta = np.zeros(2)  # the shipped gains
    scores, _, out = evaluate(runner, theta)
    rows = r.evaluator.run([(0, r.setup.shipped_values(), i) for i in range(r.setup.samples)])
    # the table's price on the peak torque (0.013·max |u|) included: the JAX max is the metrics' max_abs
    assert r.setup.objective.effort == "peak" and r.setup.objective.effort_weight == 0.013
    want = [r.setup.objective.score(row) for row in rows]
    np.testing.assert_allclose(scores, want, rtol=1e-12)
    assert np.all(np.asarray(want) > [row["position.rms_steady"] for row in rows])
    # rows from the gradient run's own records: the same metrics (another compiled program: to rounding)
    mine, theirs = pd.DataFrame(r._rows(theta, out)), pd.DataFrame(rows)
    assert list(mine.columns) == list(theirs.columns)
    pd.testing.assert_frame_equal(mine, theirs, check_exact=False, rtol=1e-9, atol=1e-12)


def test_gradient_matches_central_finite_differences(runner):
    theta = np.array([math.log(3.0 / 5.0), math.log(2.0 / 5.0)])  # K4 = 3, F = 2 (shipped: 5, 5)
    scores, grads, _ = evaluate(runner, theta)
    h = 1e-5
    for k in range(len(theta)):
        e = np.zeros_like(theta)
        e[k] = h
        fd = (evaluate(runner, theta + e)[0] - evaluate(runner, theta - e)[0]) / (2 * h)
        np.testing.assert_allclose(grads[:, k], fd, rtol=2e-5, atol=1e-9)
    assert np.all(np.abs(grads) > 1e-6)  # both gains matter over the run


def test_grad_method_lowers_the_objective(tmp_path):
    # the error alone (no price on the peak torque, whose max is not smooth): Adam's steps descend monotonically
    outcome = tune(spec(grad_mode="forward", effort_weight=0.0), tmp_path / "g", trials=5)
    trials = outcome.trials
    assert trials["accepted"].all() and np.isfinite(trials["value"]).all()
    v = trials["value"].to_numpy()
    assert v[-1] < v[0] and np.all(np.diff(v) < 0)  # Adam's small steps descend on this smooth objective
    run = outcome.summary["run"]
    assert run["mode"] == "forward" and run["iterations"] == 5 and run["forward_s"] > 0
    held = outcome.holdout.set_index("gains")
    assert held.loc["tuned", "tuning"] < held.loc["shipped", "tuning"]
    assert math.isclose(held.loc["shipped", "tuning"], v[0], rel_tol=1e-12)  # iteration 0 is the shipped gains
    for f in ("best.toml", "trials.parquet", "history.png", "importance.png", "holdout.csv"):
        assert (outcome.out / f).exists()
    # resumes from the stored optimizer state
    more = tune(spec(grad_mode="forward", effort_weight=0.0), tmp_path / "g", trials=7)
    assert more.summary["run"]["resumed_from"] == 5 and len(more.trials) == 7
    assert more.trials["value"].iloc[5] < v[-1]


def test_transform_keeps_values_in_range():
    from neurotrack.workflows.tune.space import parse_param

    t = Transform(parse_param("controller.gains.K4=loguniform(0.5,50)"), 5.0)
    assert t.log and t.theta(5.0) == 0.0 and t.value_float(0.0) == 5.0  # θ = 0 is the start value, exactly
    assert math.isclose(t.value_float(t.theta(100.0)), 50.0) and t.value_float(10.0) == 50.0
    assert np.allclose(t.bounds, (math.log(0.1), math.log(10.0)))
    u = Transform(parse_param("plant.pose0[0]=uniform(-1,1)"), 0.0)
    assert not u.log and u.bounds == (-0.5, 0.5) and u.value_float(0.25) == 0.5


@pytest.mark.slow
def test_reverse_mode_gradient_equals_forward_mode(runner):
    r, forward, (loops, n_pad) = runner
    reverse = gradient_program(r.setup, "reverse")
    theta = np.array([math.log(3.0 / 5.0), math.log(2.0 / 5.0)])
    _, g_fwd, _ = r._evaluate(forward, theta, loops, n_pad)
    _, g_rev, _ = r._evaluate(reverse, theta, loops, n_pad)
    np.testing.assert_allclose(g_rev, g_fwd, rtol=1e-9)


@pytest.mark.slow
def test_truncated_windows_cut_the_state_gradient(tmp_path):
    """A window as long as the run changes nothing; a short one gives another, finite gradient (each window's
    error from the state it started at)."""
    theta = np.array([math.log(3.0 / 5.0), math.log(2.0 / 5.0)])
    grads = {}
    for window in (None, 2.0, 0.2):
        s = TuneSetup.create(spec(grad_window=window))
        study = open_study(s, f"sqlite:///{tmp_path / f'w{window}.db'}", "w")
        r = GradRunner(study, s, Evaluator(s, call=call_size(s.samples)))
        loops, n_pad = r._stacked()
        grads[window] = r._evaluate(gradient_program(s, "forward"), theta, loops, n_pad)[1]
    np.testing.assert_allclose(grads[2.0], grads[None], rtol=1e-12)
    assert np.all(np.isfinite(grads[0.2])) and not np.allclose(grads[0.2], grads[None], rtol=1e-3)
