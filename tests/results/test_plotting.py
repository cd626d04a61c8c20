"""The static figures: every axis has its unit, inputs show the actuator's limits, one time label per stack."""

from __future__ import annotations

import numpy as np
import pytest

from neurotrack.results.plotting import axis_label, input_limits, plant_from_toml, plot_result, plt, signal_unit
from neurotrack.results.result import Result
from neurotrack.scenarios import load_scenario


@pytest.mark.parametrize(("name", "kind", "unit"), [
    ("e_x", "diffdrive", "m"), ("x_r", "diffdrive", "m"), ("e_theta", "diffdrive", "rad"),
    ("tau_l", "diffdrive", "N m"), ("u1", "mecanum", "V"), ("u1", "dnn-plant", None), ("e_w3", "mecanum", "rad/s"),
    ("eid_omega", "diffdrive", "rad/s"), ("xnn_v", "diffdrive", "m/s"), ("ie_q1", "double-pendulum", "rad s"),
    ("dq2_r", "double-pendulum", "rad/s"), ("norm_W", "diffdrive", None), ("t", None, "s"),
    ("tau_x", "mecanum", "N"), ("f_hat_omega", "diffdrive", "N m"), ("r_x", "mecanum", "m/s")])
def test_signal_units(name, kind, unit):
    from neurotrack.description import build
    from neurotrack.registry import lookup

    plant = build(lookup("plant", kind), {}, "plant") if kind else None
    assert signal_unit(name, plant) == unit
    assert axis_label(name, plant) == (f"{name} ({unit})" if unit else name)


def test_input_limits_come_from_the_plants_saturate():
    mecanum = load_scenario("mecanum-tlnac").loop.plant
    assert input_limits(mecanum) == {f"u{i}": (-12.0, 12.0) for i in range(1, 5)}
    wmr = load_scenario("wmr-mlp-computed-torque").loop.plant
    assert input_limits(wmr) == {n: (-2.0, 2.0) for n in ("tau_r", "tau_l")}
    assert input_limits(load_scenario("wmr-dnn-indirect").loop.plant) == {}   # its robot declares none


def _mecanum_result() -> Result:
    toml = load_scenario("mecanum-tlnac", ["sim.t_final=1"]).to_toml()
    t = np.linspace(0.0, 1.0, 11)
    s = {"t": t, **{f"e_{n}": 0.1 * t for n in ("x", "y", "theta", "w1", "w2", "w3", "w4")},
         **{f"u{i}": 12.0 * np.sin(t) for i in range(1, 5)}, "x": t, "y": t, "x_r": t, "y_r": t,
         "norm_W": t, "norm_e": t, "lyapunov": 1.0 + t}
    assert plant_from_toml(toml).kind == "mecanum"
    return Result("mecanum-tlnac", s, ("x", "y", "theta", "w1", "w2", "w3", "w4"), ("u1", "u2", "u3", "u4"), 1e-3,
                  "continuous", 1.0, 0.5, scenario_toml=toml)


def test_every_axis_of_a_runs_figures_has_its_unit():
    figs = plot_result(_mecanum_result())
    try:
        path, errors, inputs, weights, lyapunov = figs
        assert (path.axes[0].get_xlabel(), path.axes[0].get_ylabel()) == ("x (m)", "y (m)")
        assert [a.get_ylabel() for a in errors.axes] == ["e_x (m)", "e_y (m)", "e_theta (rad)", "e_w1 (rad/s)",
                                                         "e_w2 (rad/s)", "e_w3 (rad/s)", "e_w4 (rad/s)"]
        assert [a.get_xlabel() for a in errors.axes] == [""] * 6 + ["t (s)"]   # one time label, at the foot
        assert [a.get_ylabel() for a in inputs.axes] == [f"u{i} (V)" for i in range(1, 5)]
        limits = sorted(round(line.get_ydata()[0], 6) for line in inputs.axes[0].lines[1:3])
        assert limits == [-12.0, 12.0]                                    # the actuator's limits drawn
        assert [ln.get_label() for ln in weights.axes[0].lines] == ["norm_W"]   # an error norm is not a weight
        assert lyapunov.axes[0].get_yscale() == "log"
    finally:
        for f in figs:
            plt.close(f)


def test_a_result_without_a_scenario_still_plots(tmp_path):
    t = np.linspace(0, 1, 5)
    res = Result("hand", {"t": t, "e_x": t, "u": t}, ("x",), ("u",), 1e-3, "continuous", 1.0, 0.5)
    made = res.plot(tmp_path)
    assert [p.name for p in made] == ["errors.png", "inputs.png"]
