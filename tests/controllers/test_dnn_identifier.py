"""The identifier's learning laws (000 eq. 16–17, 25–26; 004 eq. 24), each against its mutants: on a plant that
*is* a network of the identifier's form, V = ½‖e_id‖² + the weight-error terms has V̇ = −Σλ e_id² for the correct
laws (Theorem 1); started with e_id(0) = 0 and the weights wrong, a flipped or frozen law lets V rise."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mutation import CORRECT, MUTANTS, lyapunov_holds, mutant_records

from neurotrack.description import param, system
from neurotrack.plants.double_pendulum import DoublePendulum
from neurotrack.scenarios.loader import build_scenario

LAW_MUTATIONS = (("dnn-identifier", "Wf"), ("dnn-identifier", "wg"), ("dnn-identifier", "W"))
LAM = 5.0
W_STAR = 0.8 * np.random.default_rng(2).normal(size=(4, 4))


@system
class NetworkPendulum(DoublePendulum):
    """A four-state plant that is the fixed-input network of 004: ẋ = −λx + W* tanh(x) + Ω u, Ω = [0; I]."""

    W_star: jax.Array = param(tuple(map(tuple, W_STAR)))

    def dynamics(self, x, u, t):
        return -LAM * x + jnp.asarray(self.W_star) @ jnp.tanh(x) + jnp.concatenate([jnp.zeros(2), u])


def _scenario(form: str):
    """The affine identifier on the dnn-plant (000's network with known W_f*, W_g*), or the rnn identifier on a
    pendulum's kind (its plant swapped for the exact network below); short runs with V̇ recorded."""
    ctrl = {"kind": "dnn-identifier", "network": {"lam": LAM}, "gains": {"alpha1": 4.0, "alpha2": 3.0, "eta": 2.0},
            "excitation": {"amplitude": [2.0, 2.0], "seed": 3}}
    if form == "affine":
        plant = {"kind": "dnn-plant", "lam": [LAM, LAM], "Wf": [[1.0, -0.5], [0.3, 2.0]], "wg": [0.8, 1.5],
                 "zeta": 0.1}
        ctrl["lyapunov"] = {"ideal_Wf": plant["Wf"], "ideal_wg": plant["wg"]}
    else:
        plant = {"kind": "double-pendulum", "q0": [0.3, -0.2]}
        ctrl["lyapunov"] = {"ideal_W": W_STAR.tolist()}
    return build_scenario({"name": f"identifier-{form}", "plant": plant, "controller": ctrl,
                           "sim": {"t_final": 3.0, "dt": 1e-3, "record_dt": 0.01, "lyapunov_rate": True},
                           "reference": {"kind": "line"} if form == "affine" else {"kind": "duffing"}})


@pytest.fixture(scope="module")
def mutation_runs():
    runs = {}
    for form, quantities in (("affine", ("Wf", "wg")), ("rnn", ("W",))):
        loop = _scenario(form).loop
        plant = loop.plant if form == "affine" else NetworkPendulum(q0=np.array([0.3, -0.2]))
        for quantity in quantities:
            runs.update(mutant_records(quantity, plant, loop.controller, loop.reference, loop.sim))
    return runs


@pytest.mark.parametrize("quantity", ["Wf", "wg", "W"])
def test_each_law_keeps_v_non_increasing(mutation_runs, quantity):
    rec = mutation_runs[quantity, CORRECT]
    assert lyapunov_holds(rec)
    e2 = sum(rec[k] ** 2 for k in rec if k.startswith("eid_"))
    np.testing.assert_allclose(rec["lyapunov_dot"], -LAM * e2, atol=1e-9 * np.max(np.abs(rec["lyapunov_dot"])))


@pytest.mark.parametrize("mutant", sorted(MUTANTS))
@pytest.mark.parametrize("quantity", ["Wf", "wg", "W"])
def test_a_flipped_or_frozen_law_fails_the_lyapunov_test(mutation_runs, quantity, mutant):
    assert not lyapunov_holds(mutation_runs[quantity, mutant])


# --- the subsystem follows the plant's capabilities, not its kind --------------------------------------------
PLANT_KINDS = ("diffdrive", "double-pendulum", "dnn-plant", "two-link-arm", "mecanum")


def test_subsystem_has_no_branch_on_a_plant_kind():
    import ast
    import inspect

    from neurotrack.controllers import subsystems
    from neurotrack.registry import kinds

    tree = ast.parse(inspect.getsource(subsystems))
    constants = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)}
    assert not constants & set(kinds("plant")), constants & set(kinds("plant"))
    assert not [n for n in ast.walk(tree) if isinstance(n, ast.Attribute) and n.attr == "kind"]


@pytest.mark.parametrize(("kind", "form", "size"), [("diffdrive", "affine", (2, 2)), ("double-pendulum", "rnn", (4, 2)),
                                                    ("dnn-plant", "affine", (2, 2)), ("two-link-arm", "rnn", (4, 2)),
                                                    ("mecanum", "rnn", (6, 3))])
def test_subsystem_from_capabilities(kind, form, size):
    from neurotrack.controllers.dnn_identifier import DNNIdentifier
    from neurotrack.controllers.subsystems import subsystem
    from neurotrack.registry import lookup

    plant = lookup("plant", kind)()
    sub = subsystem(plant)
    assert (sub.form, sub.size(plant)) == (form, size)
    assert DNNIdentifier.refusal(plant) is None
    assert subsystem(kind).form == form   # a kind names its default plant


def test_tuned_defaults_stay_on_their_plants():
    from neurotrack.controllers.subsystems import subsystem

    assert subsystem("diffdrive").defaults == {
        "network": {"lam": [0.5, 1.0]}, "gains": {"alpha1": 4.0, "alpha2": 3.0},
        "excitation": {"amplitude": [8.0, 3.0], "f_min": 0.2, "f_max": 2.0}}
    assert subsystem("double-pendulum").defaults == {
        "network": {"lam": 20.0}, "gains": {"eta": 50.0},
        "excitation": {"amplitude": [2.0, 1.0], "f_min": 0.05, "f_max": 2.0}}
    assert subsystem("dnn-plant").defaults == {
        "network": {"lam": [3.0, 6.0]}, "gains": {"alpha1": 4.0, "alpha2": 3.0}, "excitation": {"amplitude": 3.0}}
    assert subsystem("two-link-arm").defaults == {
        "network": {"lam": 60.0}, "gains": {"eta": 20.0},
        "excitation": {"amplitude": [1.0, 1.0], "f_min": 0.05, "f_max": 2.0}}


def test_a_plant_without_an_identifiable_subsystem_is_refused():
    from neurotrack.controllers.dnn_identifier import DNNIdentifier
    from neurotrack.plants.dnn_plant import DNNPlant

    @system
    class PartlyMeasured(DNNPlant):
        def measure(self, x):
            return {"y1": x[:1]}

    line = DNNIdentifier.refusal(PartlyMeasured())
    assert line is not None and line.startswith("dnn-identifier needs") and "does not measure its full state" in line


@pytest.fixture(scope="module")
def new_plant_reports():
    from neurotrack.workflows.identify import identify

    return {name: identify(name, t_final=10.0)[0] for name in ("arm-mlp-lewis", "mecanum-tlnac")}


def test_identifier_runs_on_the_two_link_arm(new_plant_reports):
    rep = new_plant_reports["arm-mlp-lewis"]
    assert rep["form"] == "rnn" and rep["states"] == ["q1", "q2", "dq1", "dq2"]
    held = rep["held_out"]
    for n in rep["states"]:
        assert np.isfinite(held["rms_error_trained"][n])
        assert held["rms_error_trained"][n] < held["rms_error_untrained"][n], n


def test_identifier_runs_on_mecanum_through_its_voltage_map(new_plant_reports):
    from neurotrack.workflows.identify import falling

    rep = new_plant_reports["mecanum-tlnac"]
    assert rep["form"] == "rnn" and rep["states"] == ["x", "y", "theta", "xdot", "ydot", "thetadot"]
    ident = rep["identification"]
    assert np.isfinite(ident["norm_last_third"]) and falling(rep)
    assert ident["norm_last_third"] < 0.5 * ident["norm_first_third"]


# --- on the two-link arm with its own defaults (``TwoLinkArm.identifier_defaults``) --------------------------
ARM_STATES = ("q1", "q2", "dq1", "dq2")


def _quarters(rec: dict[str, np.ndarray], prefix: str) -> tuple[float, float]:
    """‖·‖ RMS over the first and the last quarter of the run."""
    a = np.stack([rec[f"{prefix}{n}"] for n in ARM_STATES], axis=1)
    k = len(a) // 4
    return float(np.sqrt(np.mean(np.sum(a[:k] ** 2, 1)))), float(np.sqrt(np.mean(np.sum(a[-k:] ** 2, 1))))


def identifies_the_arm(rec: dict[str, np.ndarray]) -> bool:
    """e_id falls: its last-quarter RMS is below a fifth of its first quarter's and below a quarter of the
    state's own RMS over the last quarter (W frozen at 0: e_id ≈ −x, falling only as the swing decays)."""
    if not all(np.all(np.isfinite(rec[f"eid_{n}"])) for n in ARM_STATES):
        return False
    first, last = _quarters(rec, "eid_")
    return last < 0.2 * first and last < 0.25 * _quarters(rec, "")[1]


@pytest.fixture(scope="module")
def arm_runs():
    """60 s of the identify workflow's learning run on the arm (the arm's defaults), the W law and its mutants."""
    from neurotrack.controllers.subsystems import subsystem
    from neurotrack.scenarios.loader import find_scenario

    doc = find_scenario("arm-mlp-lewis")
    for key in ("variants", "tune"):
        doc.pop(key, None)
    doc["controller"] = {"kind": "dnn-identifier", **subsystem("two-link-arm").defaults}
    doc["sim"] = {**doc["sim"], "t_final": 60.0}
    loop = build_scenario(doc, source="arm-mlp-lewis").loop
    return mutant_records("W", loop.plant, loop.controller, loop.reference, loop.sim)


def test_the_identifier_learns_the_arm_with_its_defaults(arm_runs):
    rec = arm_runs["W", CORRECT]
    assert identifies_the_arm(rec)
    first, last = _quarters(rec, "eid_")
    assert last < 0.45 and last < 0.12 * first   # measured 3.4 → 0.33


@pytest.mark.parametrize("mutant", sorted(MUTANTS))
def test_a_flipped_or_frozen_law_does_not_learn_the_arm(arm_runs, mutant):
    assert not identifies_the_arm(arm_runs["W", mutant])
