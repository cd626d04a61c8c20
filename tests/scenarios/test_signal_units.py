"""One Signals table a plant declares (issue 22): the unit of every signal every bundled scenario records,
pinned as the four unit tables (plotting, result_set, runtime/units, export) resolved it before they were
merged, and the signals the derivation rules newly know listed apart.

Since the columns are declared (``ClosedLoop.columns``: the engine, the reference and the controller declare
each column's role and unit), every unit the tables left unknown (None) is declared (``DECLARED``), every unit
they knew is kept — but one, ``CORRECTED`` — and the name-based derivation stays as the fallback of a run
directory written before (``unit_from_name``), pinned as it was."""

from __future__ import annotations

import math

import pytest

import neurotrack.plants  # noqa: F401  (the bundled plants register themselves)
from neurotrack.description import build
from neurotrack.registry import kinds, lookup
from neurotrack.results.plotting import axis_label, input_limits, signal_unit
from neurotrack.results.result_set import UNITS as RESULT_SET_UNITS
from neurotrack.results.result_set import unit_label
from neurotrack.runtime.layout import measurement_layout
from neurotrack.runtime.units import input_unit, measurement_unit
from neurotrack.scenarios import list_scenarios, load_scenario
from neurotrack.signals import MIXED, UNITS, Signal, Signals

# signal_unit(name, plant kind) of every recorded signal, computed with the code before the merge (None: no unit)
ARM = {
    "dq1": "rad/s", "dq1_c": None, "dq1_r": "rad/s", "dq2": "rad/s", "dq2_c": None, "dq2_r": "rad/s", "e1": None,
    "e2": None, "e_dq1": "rad/s", "e_dq2": "rad/s", "e_q1": "rad", "e_q2": "rad", "ec_dq1": None, "ec_dq2": None,
    "f_hat_dq1": None, "f_hat_dq2": None, "lyapunov": None, "norm_V": None, "norm_W": None, "q1": "rad",
    "q1_r": "rad", "q2": "rad", "q2_r": "rad", "t": "s", "tau1": "N m", "tau2": "N m",
}
MECANUM = {
    "e_theta": "rad", "e_w1": "rad/s", "e_w2": "rad/s", "e_w3": "rad/s", "e_w4": "rad/s", "e_x": "m", "e_y": "m",
    "f_hat_theta": "N m", "f_hat_x": "N", "f_hat_y": "N", "lyapunov": None, "norm_V": None, "norm_W": None,
    "omega_r": "rad/s", "r_theta": None, "r_x": None, "r_y": None, "t": "s", "tau_theta": "N m", "tau_x": "N",
    "tau_y": "N", "theta": "rad", "theta_r": "rad", "thetadot": "rad/s", "u1": "V", "u2": "V", "u3": "V", "u4": "V",
    "v_norm": "m/s", "v_r": "m/s", "w1": "rad/s", "w2": "rad/s", "w3": "rad/s", "w4": "rad/s", "x": "m", "x_r": "m",
    "xdot": "m/s", "y": "m", "y_r": "m", "ydot": "m/s",
}
MECANUM_WHEELS = {
    "e_theta": "rad", "e_w1": "rad/s", "e_w2": "rad/s", "e_w3": "rad/s", "e_w4": "rad/s", "e_x": "m", "e_y": "m",
    "f1": None, "f2": None, "f3": None, "f4": None, "lyapunov": None, "norm_V": None, "norm_W": None,
    "omega_r": "rad/s", "pwm1": None, "pwm2": None, "pwm3": None, "pwm4": None, "r1": None, "r2": None, "r3": None,
    "r4": None, "t": "s", "theta": "rad", "theta_r": "rad", "thetadot": "rad/s", "u1": "V", "u2": "V", "u3": "V",
    "u4": "V", "v_r": "m/s", "w1": "rad/s", "w2": "rad/s", "w3": "rad/s", "w4": "rad/s", "wd1": None, "wd2": None,
    "wd3": None, "wd4": None, "x": "m", "x_r": "m", "xdot": "m/s", "y": "m", "y_r": "m", "ydot": "m/s",
}
PENDULUM = {
    "dq1": "rad/s", "dq1_r": "rad/s", "dq2": "rad/s", "dq2_r": "rad/s", "e_dq1": "rad/s", "e_dq2": "rad/s",
    "e_q1": "rad", "e_q2": "rad", "ie_dq1": "rad/s s", "ie_dq2": "rad/s s", "ie_q1": "rad s", "ie_q2": "rad s",
    "lyapunov": None, "norm_W": None, "norm_e": None, "norm_wper": None, "q1": "rad", "q1_r": "rad", "q2": "rad",
    "q2_r": "rad", "t": "s", "tau1": "N m", "tau2": "N m", "xnn_dq1": "rad/s", "xnn_dq2": "rad/s", "xnn_q1": "rad",
    "xnn_q2": "rad",
}
DNN_INDIRECT = {
    "V_kin": None, "closed": None, "e1": None, "e2": None, "e3": None, "e_theta": "rad", "e_x": "m", "e_y": "m",
    "ec_omega": "rad/s", "ec_v": "m/s", "eid_omega": "rad/s", "eid_v": "m/s", "et_omega": None, "et_v": None,
    "force": None, "lyapunov": None, "moment": None, "norm_Wf": None, "norm_Wg": None, "norm_eid": None,
    "norm_et": None, "omega": "rad/s", "omega_c": "rad/s", "omega_r": "rad/s", "proj_removed": None, "t": "s",
    "tau_l": "N m", "tau_r": "N m", "theta": "rad", "theta_r": "rad", "v": "m/s", "v_c": "m/s", "v_r": "m/s",
    "wg_1": None, "wg_2": None, "x": "m", "x_r": "m", "xhat_omega": None, "xhat_v": None, "y": "m", "y_r": "m",
}
MLP_CT = {
    "e1": None, "e2": None, "e3": None, "e_theta": "rad", "e_x": "m", "e_y": "m", "ec_omega": "rad/s", "ec_v": "m/s",
    "f_hat_omega": "N m", "f_hat_v": "N", "lyapunov": None, "norm_V": None, "norm_W": None, "omega": "rad/s",
    "omega_c": "rad/s", "omega_r": "rad/s", "t": "s", "tau_l": "N m", "tau_r": "N m", "theta": "rad",
    "theta_r": "rad", "v": "m/s", "v_c": "m/s", "v_r": "m/s", "x": "m", "x_r": "m", "y": "m", "y_r": "m",
}
TORQUE_RBF = {
    "e1": None, "e2": None, "e3": None, "e_theta": "rad", "e_x": "m", "e_y": "m", "ec_left": "rad/s",
    "ec_right": "rad/s", "lyapunov": None, "norm_W": None, "norm_ec": None, "norm_p_hat": None, "omega": "rad/s",
    "omega_c": "rad/s", "omega_r": "rad/s", "p_hat1": None, "p_hat2": None, "p_hat3": None, "t": "s", "tau_l": "N m",
    "tau_nn_l": "N m", "tau_nn_r": "N m", "tau_r": "N m", "theta": "rad", "theta_r": "rad", "v": "m/s", "v_c": "m/s",
    "v_r": "m/s", "w11": None, "w12": None, "w21": None, "w22": None, "w_c_left": "rad/s", "w_c_right": "rad/s",
    "w_left": "rad/s", "w_right": "rad/s", "x": "m", "x_r": "m", "y": "m", "y_r": "m",
}
# the laws on the arm since issue 23, pinned as the derivation resolves them (no table before the merge knew them)
ARM_JOINT_TASK = {
    "dq1": "rad/s", "dq1_r": "rad/s", "dq2": "rad/s", "dq2_r": "rad/s", "e1": None, "e2": None, "e_dq1": "rad/s",
    "e_dq2": "rad/s", "e_q1": "rad", "e_q2": "rad", "f_dq1": None, "f_dq2": None, "lyapunov": None,
    "nu_r_dq1": None, "nu_r_dq2": None, "q1": "rad", "q1_r": "rad", "q2": "rad", "q2_r": "rad", "t": "s",
    "tau1": "N m", "tau2": "N m",
}
ARM_COMPUTED_TORQUE = {**ARM_JOINT_TASK, "norm_r": None, "r_dq1": None, "r_dq2": None}
ARM_DOB = {**ARM_COMPUTED_TORQUE, "d_hat_dq1": "N m", "d_hat_dq2": "N m"}
ARM_SLIDING_MODE = {**ARM_JOINT_TASK, "k_dq1": "N m", "k_dq2": "N m", "norm_s": None, "s_dq1": "rad/s",
                    "s_dq2": "rad/s", "s_over_phi": None}
ARM_PID = {**ARM_COMPUTED_TORQUE, "windup": None, "z_dq1": None, "z_dq2": None}  # the integrator ∫r, its windup
ARM_SLOTINE_LI = {**ARM_JOINT_TASK, "norm_s": None, "s_dq1": "rad/s", "s_dq2": "rad/s",  # s = ν_r − q̇, θ̂ by name
                  **{f"theta_hat_{n}": None for n in ("inertia_1", "inertia_2", "inertia_12", "gravity_1",
                                                      "gravity_2", "viscous_1", "viscous_2", "coulomb_1",
                                                      "coulomb_2")}}
BEFORE = {
    "arm-computed-torque": ARM_COMPUTED_TORQUE,
    "arm-dob": ARM_DOB,
    "arm-pid": ARM_PID,
    "arm-mlp-lewis": ARM,
    "arm-sliding-mode": ARM_SLIDING_MODE,
    "arm-slotine-li": ARM_SLOTINE_LI,
    "mecanum-tlnac": MECANUM,
    "mecanum-tlnac-tuned": MECANUM,
    "mecanum-tlnac-wheels": MECANUM_WHEELS,
    "mecanum-tlnac-wheels-tuned": MECANUM_WHEELS,
    "pendulum-rnn-pi": PENDULUM,
    "pendulum-rnn-pi-scalar-gains": PENDULUM,
    "pendulum-rnn-pi-tuned": PENDULUM,
    "wmr-dnn-indirect": DNN_INDIRECT,
    "wmr-dnn-indirect-paper-gains": DNN_INDIRECT,
    "wmr-dnn-indirect-tuned": DNN_INDIRECT,
    "wmr-mlp-computed-torque": MLP_CT,
    "wmr-mlp-computed-torque-paper-gains": MLP_CT,
    "wmr-mlp-computed-torque-tuned": MLP_CT,
    "wmr-torque-rbf": TORQUE_RBF,
    "wmr-torque-rbf-paper-gains": TORQUE_RBF,
    "wmr-torque-rbf-tuned": TORQUE_RBF,
}

# what the old tables did not know and the derivation now gives: the arm's velocity command, velocity error and
# network estimate of the generalised force (named after its velocities), TLNAC's filtered error r = ė + Λe
GAINED = {
    "arm-mlp-lewis": {"dq1_c": "rad/s", "dq2_c": "rad/s", "ec_dq1": "rad/s", "ec_dq2": "rad/s",
                      "f_hat_dq1": "N m", "f_hat_dq2": "N m"},
    **{s: {"r_x": "m/s", "r_y": "m/s", "r_theta": "rad/s"} for s in ("mecanum-tlnac", "mecanum-tlnac-tuned")},
}


# --- the units declared for what the tables above left unknown (None) -------------------------------------------
# the task error e1, e2 (e3) is in the coordinates' units (Kanayama's e_p in the robot frame: m, m, rad); a force
# along a velocity in N or N m; a norm in the unit its entries share (MIXED where they differ: rad and rad/s);
# a weight, a flag, a ratio "1"; a Lyapunov candidate MIXED (½ rᵀMr plus weight terms); PWM counts "count"
_ARM_TASK = {"e1": "rad", "e2": "rad", "f_dq1": "N m", "f_dq2": "N m", "lyapunov": MIXED, "nu_r_dq1": "rad/s",
             "nu_r_dq2": "rad/s"}
_ARM_CT = {**_ARM_TASK, "norm_r": "rad/s", "r_dq1": "rad/s", "r_dq2": "rad/s"}
_THETA = {"inertia_1": "kg m^2", "inertia_2": "kg m^2", "inertia_12": "kg m^2", "gravity_1": "N m",
          "gravity_2": "N m", "viscous_1": "N m s", "viscous_2": "N m s", "coulomb_1": "N m", "coulomb_2": "N m"}
_MECANUM = {"lyapunov": MIXED, "norm_V": "1", "norm_W": "1"}
_WHEELS = {**_MECANUM, **{f"{k}{i}": u for i in range(1, 5)
                          for k, u in (("f", "count"), ("pwm", "count"), ("r", "rad/s"), ("wd", "rad/s"))}}
_PENDULUM = {"lyapunov": MIXED, "norm_W": "1", "norm_e": MIXED, "norm_wper": MIXED}
_UNICYCLE_TASK = {"e1": "m", "e2": "m", "e3": "rad", "lyapunov": MIXED}
_DNN_INDIRECT = {**_UNICYCLE_TASK, "V_kin": MIXED, "closed": "1", "et_omega": "rad/s", "et_v": "m/s", "force": "N",
                 "moment": "N m", "norm_Wf": "1", "norm_Wg": "1", "norm_eid": MIXED, "norm_et": MIXED,
                 "proj_removed": "1/s", "wg_1": "1", "wg_2": "1", "xhat_omega": "rad/s", "xhat_v": "m/s"}
_MLP_CT = {**_UNICYCLE_TASK, "norm_V": "1", "norm_W": "1"}
_TORQUE_RBF = {**_UNICYCLE_TASK, "norm_W": "1", "norm_ec": "rad/s", "norm_p_hat": "kg m^2", "p_hat1": "kg m^2",
               "p_hat2": "kg m^2", "p_hat3": "kg m^2", "w11": "1", "w12": "1", "w21": "1", "w22": "1"}
_DECLARED_BY_TABLE = {
    id(ARM_COMPUTED_TORQUE): _ARM_CT, id(ARM_DOB): _ARM_CT,
    id(ARM_PID): {**_ARM_CT, "windup": "rad/s^2", "z_dq1": "rad/s s", "z_dq2": "rad/s s"},
    id(ARM): {"e1": "rad", "e2": "rad", "lyapunov": MIXED, "norm_V": "1", "norm_W": "1"},
    id(ARM_SLIDING_MODE): {**_ARM_TASK, "norm_s": "rad/s", "s_over_phi": "1"},
    id(ARM_SLOTINE_LI): {**_ARM_TASK, "norm_s": "rad/s", **{f"theta_hat_{k}": u for k, u in _THETA.items()}},
    id(MECANUM): _MECANUM, id(MECANUM_WHEELS): _WHEELS, id(PENDULUM): _PENDULUM, id(DNN_INDIRECT): _DNN_INDIRECT,
    id(MLP_CT): _MLP_CT, id(TORQUE_RBF): _TORQUE_RBF,
}
DECLARED = {name: _DECLARED_BY_TABLE[id(table)] for name, table in BEFORE.items()}
# a unit the old tables knew and had wrong: TLNAC's v_norm = ‖v‖ of its robust term v (eq. 8), a force added to τ
# (eq. 7a) — N along x, y and N m about θ — not a speed (UNITS said "m/s")
CORRECTED = {s: {"v_norm": MIXED} for s in ("mecanum-tlnac", "mecanum-tlnac-tuned")}


def _declared(name: str) -> dict[str, str]:
    return {**BEFORE[name], **GAINED.get(name, {}), **DECLARED[name], **CORRECTED.get(name, {})}


def _plant(kind: str):
    return build(lookup("plant", kind), {}, "plant")


def test_every_bundled_scenario_is_pinned():
    assert sorted(BEFORE) == sorted(name for name, _ in list_scenarios())


@pytest.mark.parametrize("name", sorted(BEFORE))
def test_every_recorded_signal_declares_its_unit_and_keeps_the_known_ones(name):
    loop = load_scenario(name).loop
    columns = loop.columns()
    declared = _declared(name)
    assert set(loop.signal_names()) == set(declared)      # a new signal: pin its unit here
    assert {n: columns[n].unit for n in loop.signal_names()} == declared
    assert None not in declared.values()                                 # no unknown unit left
    known = {n: u for n, u in {**BEFORE[name], **GAINED.get(name, {})}.items() if u is not None}
    kept = {n: u for n, u in known.items() if n not in CORRECTED.get(name, {})}
    assert {n: columns[n].unit for n in kept} == kept
    # an axis prints the declared unit, none for "1" or a mixed sum
    assert {n: signal_unit(n, columns) for n in columns} == {n: None if u in ("1", MIXED) else u
                                                             for n, u in declared.items()}
    assert not set(DECLARED[name]) - {n for n, u in BEFORE[name].items() if u is None}   # only the unknown ones


@pytest.mark.parametrize("name", sorted(BEFORE))
def test_the_name_fallback_of_an_old_run_directory_is_kept(name):
    """A run directory without declared columns: units from the plant's table and the names, as before (only
    the wrong ``v_norm`` is no longer given)."""
    loop = load_scenario(name).loop
    plant = loop.plant
    expected = {**BEFORE[name], **GAINED.get(name, {}), **{n: None for n in CORRECTED.get(name, {})}}
    assert {n: signal_unit(n, plant) for n in loop.signal_names()} == expected
    signals = plant.signals()
    assert {n: signal_unit(n, signals) for n in loop.signal_names()} == expected   # the table or the plant
    # the runtime's and the export's units: the same, "" where no unit is known
    layout = measurement_layout(plant)
    assert [measurement_unit(n, plant) for n in layout.names] == [expected[n] or "" for n in layout.names]
    assert [input_unit(n, plant) for n in plant.input_names] == [expected[n] for n in plant.input_names]


def test_a_plant_builds_its_signals_from_its_names_and_units():
    s = _plant("diffdrive").signals()
    assert [x.name for x in s.states] == ["x", "y", "theta", "v", "omega"]
    assert s.inputs == (Signal("tau_r", "N m", "input"), Signal("tau_l", "N m", "input"))
    assert s.of("measurement") == s.measurements and s.unit("omega") == "rad/s" and s.unit("nope") == ""
    assert [(x.name, x.unit) for x in _plant("diffdrive-wheels").signals().recorded] == [("v", "m/s"),
                                                                                        ("omega", "rad/s")]
    with pytest.raises(ValueError, match="role"):
        s.of("output")


def shipped_plants() -> list[str]:
    """The plant kinds neurotrack ships (other tests register plants of their own in the same registry)."""
    return [k for k in kinds("plant") if lookup("plant", k).__module__.startswith("neurotrack.")]


def test_every_plant_gives_every_state_and_input_a_unit():
    for kind in shipped_plants():
        s = _plant(kind).signals()
        missing = [x.name for x in (*s.states, *s.inputs, *s.recorded) if not x.unit]
        assert missing == [], kind


def test_input_limits_are_the_plants_saturation():
    for kind in shipped_plants():
        plant = _plant(kind)
        declared = {x.name: x.limits for x in plant.signals().inputs
                    if x.limits is not None and all(math.isfinite(b) for b in x.limits)}
        assert declared == input_limits(plant), kind
    mecanum = _plant("mecanum").signals()
    assert {x.limits for x in mecanum.inputs} == {(-12.0, 12.0)}


def test_the_dnn_plant_is_unitless():
    plant = _plant("dnn-plant")
    assert {x.unit for x in (*plant.signals().states, *plant.signals().inputs)} == {"1"}
    assert measurement_unit("x1", plant) == input_unit("u1", plant) == "1"
    assert signal_unit("u1", plant) is None and axis_label("eid_x1", plant) == "eid_x1"   # no "(1)" on an axis


def test_without_a_plant_only_the_plant_independent_units_are_known():
    assert RESULT_SET_UNITS is UNITS
    assert signal_unit("t") == "s" and signal_unit("x") is None and unit_label("t") == "t (s)"
    assert Signals().resolve("ie_t") == "s s"
