"""--param, --robust, --objective and --risk: what they mean, and one-line errors (exit 2) for bad input."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from neurotrack.cli import main
from neurotrack.infra.errors import ConfigError
from neurotrack.workflows.tune import TuneSetup, TuneSpec
from neurotrack.workflows.tune.objective import Objective, reduce, risk_weights
from neurotrack.workflows.tune.space import parse_param, parse_robust

NAME = "wmr-mlp-computed-torque"
SHORT = ["sim.t_final=1.0"]


def setup(**kw) -> TuneSetup:
    return TuneSetup.create(TuneSpec.create(NAME, SHORT, **kw))


def test_parse_every_search_space():
    p = parse_param(" controller.gains.K4 = loguniform(0.1, 100) ")
    assert (p.key, p.index, p.dist, p.args, p.log) == ("controller.gains.K4", None, "loguniform", (0.1, 100), True)
    d = p.distribution()
    assert (d.low, d.high, d.log) == (0.1, 100.0, True)
    i = parse_param("controller.network.seed=int(0, 9)")
    assert i.distribution().low == 0 and i.distribution().high == 9 and i.contains(3) and not i.contains(3.5)
    c = parse_param("controller.gains.kappa=choice(0, 0.01, 0.1)")
    assert c.distribution().choices == (0, 0.01, 0.1) and c.contains(0.01) and not c.contains(0.02)
    e = parse_param("plant.pose0[1]=uniform(-2, -1)")
    assert (e.column, e.index) == ("plant.pose0[1]", (1,)) and not e.log and e.contains(-1.5)
    assert parse_param(p.canonical).canonical == p.canonical


@pytest.mark.parametrize(("text", "message"), [
    ("controller.gains.K4", "expected KEY=SPACE"),
    ("controller.gains.K4=5", "malformed search space"),
    ("controller.gains.K4=normal(1,2)", "normal is not a search space"),
    ("controller.gains.K4=const(1)", "const is not a search space"),
    ("controller.gains.K4=gauss(1,2)", "unknown search space 'gauss'"),
    ("controller.gains.K4=uniform(5,5)", "needs a < b"),
    ("controller.gains.K4=loguniform(0,1)", "needs 0 < a < b"),
    ("controller.gains.K4=int(3,3)", "int(a, b) needs a < b"),
    ("controller.gains.K4=int(1.5,3)", "int(a, b) takes integers"),
    ("controller.gains.K4=choice(1)", "at least two different values"),
    ("controller.gains.K4=choice([1,2],3)", "choice takes numbers, strings or booleans"),
    ("controller.gains.K4=uniform(1,2,3)", "takes 2 arguments"),
    ("K4=uniform(1,2)", "malformed key"),
])
def test_bad_param_spec_is_one_line(text, message):
    with pytest.raises(ConfigError) as exc:
        parse_param(text)
    msg = str(exc.value)
    assert msg.startswith(f"--param '{text}'") and message in msg and "\n" not in msg


def test_robust_specs_are_sweep_specs_with_their_own_name():
    assert parse_robust("plant.mass=normal(10, 0.5)").dist == "normal"
    with pytest.raises(ConfigError, match=r"^--robust 'plant.mass=uniform\(3,2\)': uniform\(a, b\) needs a < b"):
        parse_robust("plant.mass=uniform(3,2)")


@pytest.mark.parametrize(("kw", "message"), [
    ({"params": ["controller.gains.K9=uniform(1,2)"]}, "unknown key 'controller.gains.K9'"),
    ({"params": ["sim.t_final=uniform(1,2)"]}, "a static option"),
    ({"params": ["controller.network.n_hidden=int(4,8)"]}, "a static option"),
    ({"params": ["controller.kind=choice(a,b)"]}, "a static option"),
    ({"params": ["controller.gains.K4=uniform(-1,2)"]}, "controller.gains.K4: must be non-negative"),
    ({"params": ["plant.pose0[5]=uniform(1,2)"]}, "index 5 is out of range"),
    ({"params": ["plant.mass=uniform(9,11)"]}, "also varied by --robust"),
    ({"params": ["controller.gains.K4=uniform(1,2)", "controller.gains.K4=uniform(2,3)"]}, "tuned twice"),
    ({"robust": ["sim.dt=uniform(1e-3,2e-3)"]}, "cannot vary within a robust set"),
    ({"robust": ["plant.massx=uniform(8,12)"]}, "unknown key 'plant.massx'"),
    ({"robust_samples": 0}, "--robust-samples: must be an integer ≥ 1"),
    ({"objective": "z.rms"}, "--objective 'z.rms': not a metric of this scenario"),
    ({"objective": "q1.rms_steady"}, "not a metric of this scenario"),
    ({"risk": "median"}, "--risk 'median': expected mean, max or cvarNN"),
    ({"effort_weight": -1.0}, "--effort-weight: must be a finite number ≥ 0"),
    ({"effort": "max"}, "--effort 'max': expected rms or peak"),
    ({"method": "grad", "params": ["controller.network.seed=int(0,3)"]}, "continuous values only"),
    ({"method": "grad", "objective": "x.max_abs"}, "needs a smooth objective"),
    ({"sampler": "grid"}, "--sampler 'grid'"),
    ({"seed": 3, "holdout_seed": 3}, "--holdout-seed: must differ from --seed"),
])
def test_bad_setup_is_one_line(kw, message):
    with pytest.raises(ConfigError) as exc:
        setup(**kw)
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_defaults_come_from_the_tune_table_and_options_replace_them():
    s = setup()
    assert [p.column for p in s.params] == ["controller.gains.K4", "controller.gains.F", "controller.gains.G",
                                            "controller.gains.K3"]
    # the table prices the peak torque (issue 25): 0.013 m/(N m)
    assert s.samples == 16 and s.objective.describe() == "mean of position.rms_steady + 0.013·peak effort"
    assert (s.objective.effort, s.spec.effort, s.spec.effort_weight) == ("peak", "peak", 0.013)
    assert setup(effort="rms", effort_weight=0.0).objective.describe() == "mean of position.rms_steady"
    assert s.shipped_values() == {"controller.gains.K4": 5.0, "controller.gains.F": 5.0, "controller.gains.G": 5.0,
                                  "controller.gains.K3": 5.0}
    s2 = setup(params=["controller.gains.K4=uniform(1,10)"], robust=[], robust_samples=8, risk="cvar90")
    assert [p.column for p in s2.params] == ["controller.gains.K4"] and s2.objective.risk == "cvar90"
    assert s2.samples == 1  # nothing varies and no noise: one nominal run
    assert s.paper_builder(0) is not None  # wmr-mlp-computed-torque-paper-gains exists
    assert TuneSpec.create(NAME, SHORT).spec_id() != TuneSpec.create(NAME, ["sim.t_final=2.0"]).spec_id()


def test_risk_reductions_and_their_gradient_weights():
    s = np.array([1.0, 4.0, 2.0, 3.0])
    assert reduce(s, "mean") == 2.5 and reduce(s, "max") == 4.0
    assert reduce(s, "cvar50") == 3.5 and reduce(s, "cvar90") == 4.0  # the worst ⌈0.5·4⌉ = 2, ⌈0.1·4⌉ = 1
    assert reduce(np.arange(16.0), "cvar90") == 14.5                  # 16 samples: the worst 2
    assert reduce([1.0, math.inf], "mean") == math.inf and reduce([1.0, math.nan], "cvar50") == math.inf
    for risk in ("mean", "max", "cvar50"):  # the weights give the risk as a weighted sum, so its gradient too
        assert np.isclose(risk_weights(s, risk) @ s, reduce(s, risk))


def test_a_diverged_run_scores_inf_never_nan():
    o = Objective.create("position.rms_steady", "mean", 0.5, ("x", "y", "theta"), ("tau_r", "tau_l"))
    row = {"position.rms_steady": 0.1, "tau_r.rms": 3.0, "tau_l.rms": 4.0, "run.diverged": False}
    assert o.score(row) == pytest.approx(0.1 + 0.5 * 5.0)
    assert o.score({**row, "run.diverged": True}) == math.inf
    assert o.score({**row, "position.rms_steady": math.nan}) == math.inf


def test_the_peak_effort_prices_the_largest_input_and_a_weight_of_0_is_the_metric_alone():
    row = {"position.rms_steady": 0.1, "tau_r.rms": 3.0, "tau_l.rms": 4.0, "tau_r.max_abs": 7.0,
           "tau_l.max_abs": 9.0, "run.diverged": False}

    def score(weight, effort, **changed):
        o = Objective.create("position.rms_steady", "mean", weight, ("x", "y", "theta"), ("tau_r", "tau_l"), effort)
        return o.score({**row, **changed})

    assert score(0.5, "peak") == pytest.approx(0.1 + 0.5 * 9.0)            # max over the inputs of max |u|
    assert score(0.5, "peak", **{"tau_r.max_abs": 20.0}) == pytest.approx(0.1 + 0.5 * 20.0)  # grows with the peak
    assert score(0.5, "peak", **{"tau_l.rms": 40.0}) == score(0.5, "peak")   # the RMS is not priced
    assert score(0.5, "rms") == pytest.approx(0.1 + 0.5 * 5.0)              # the default: sqrt(Σ rms²)
    for effort in ("rms", "peak"):                                          # no price: the metric, exactly
        assert score(0.0, effort, **{"tau_r.max_abs": 1e9}) == 0.1
    assert score(0.5, "peak", **{"run.diverged": True}) == math.inf


def test_a_study_stored_before_the_effort_option_resumes_as_rms():
    s = TuneSpec.create(NAME, SHORT, effort="rms", effort_weight=0.0)
    old = s.compared()
    del old["effort"]
    assert s.differences(old) == []
    assert TuneSpec.create(NAME, SHORT).differences(old) == ['effort: "rms" → "peak"', "effort_weight: 0.0 → 0.013"]


def test_the_new_metrics_are_objectives_and_a_run_that_never_settles_scores_inf():
    settle = Objective.create("x.settling_time", "mean", 0.0, ("x", "y", "theta"), ("tau_r", "tau_l"))
    assert not settle.smooth                              # the gradient method refuses it
    assert settle.score({"x.settling_time": 2.5, "run.diverged": False}) == 2.5
    assert settle.score({"x.settling_time": math.nan, "run.diverged": False}) == math.inf   # never settled
    for metric in ("tau_r.tv_per_s", "tau_l.at_limit_fraction"):
        assert not Objective.create(metric, "max", 0.0, ("x",), ("tau_r", "tau_l")).smooth


@pytest.mark.parametrize(("args", "message"), [
    (["--param", "controller.gains.K4=uniform(3,2)"], "--param 'controller.gains.K4=uniform(3,2)': uniform(a, b) "
                                                      "needs a < b"),
    (["--param", "controller.gains.K9=loguniform(1,2)"], "unknown key 'controller.gains.K9'"),
    (["--robust", "plant.mass=uniform(12,8)"], "--robust 'plant.mass=uniform(12,8)'"),
    (["--objective", "nope.rms"], "--objective 'nope.rms'"),
    (["--effort", "max"], "--effort 'max': expected rms or peak"),
    (["--trials", "0"], "--trials: must be at least 1"),
    (["--method", "grad", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler: runs the Optuna backend"),
])
def test_cli_bad_input_exits_2_with_one_line(args, message, tmp_path, monkeypatch, capsys):
    out = tmp_path / "never"
    monkeypatch.setattr(sys, "argv", ["neurotrack", "tune", NAME, "--set", "sim.t_final=1.0", *args,
                                      "--out", str(out)])
    with pytest.raises(SystemExit) as exit_:
        main()
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_cmaes_sampler_needs_its_package(tmp_path):
    from neurotrack.workflows.tune import tune

    try:
        import cmaes  # noqa: F401
    except ImportError:
        with pytest.raises(ConfigError, match=r"^neurotrack tune --sampler cmaes needs the 'tune' extra: "
                                              r"pip install 'neurotrack\[tune\]'$"):
            tune(TuneSpec.create(NAME, SHORT, sampler="cmaes"), tmp_path / "never", trials=2)
        assert not (tmp_path / "never").exists()
    else:
        from neurotrack.workflows.tune.study import make_sampler

        assert type(make_sampler(setup(sampler="cmaes"))).__name__ == "CmaEsSampler"
