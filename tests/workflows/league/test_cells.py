"""A league cell's overrides: each condition moves what it names, on the plant's own keys, and nothing else."""

from __future__ import annotations

import numpy as np
import pytest

from neurotrack.description import table_get
from neurotrack.workflows.league.catalog import shipped, user_conditions
from neurotrack.workflows.league.cells import Peaks, cell_overrides, cell_rng, cell_scenario, placed
from neurotrack.workflows.league.entrants import entrants

PEAKS = Peaks(force=(50.0, 25.0), input=(40.0, 20.0))


@pytest.fixture(scope="module")
def arm():
    es = {e.controller: e for e in entrants(["two-link-arm"], ["pid", "computed-torque-oracle"])}
    ref = shipped().references["paper"]
    return {k: (e, *placed(e, ref)) for k, e in es.items()}


def _cell(arm, law, condition, seed=0, peaks=PEAKS):
    cat = shipped()
    e, doc, base = arm[law]
    cond = cat.conditions[condition] if condition in cat.conditions else user_conditions([condition])[
        condition.partition(":")[0]]
    pairs, notes = cell_overrides(e, base, cond, cat.seeded, peaks, cell_rng(0, e, "paper", cond.name, seed))
    return dict(pairs), notes, cell_scenario(doc, pairs, "test"), base


def test_payload_moves_the_truth_not_the_model(arm):
    pairs, notes, sc, base = _cell(arm, "pid", "payload")
    for key in ("m1", "m2"):
        assert table_get(sc.table, f"plant.{key}") == pytest.approx(1.5 * table_get(base.table, f"plant.{key}"))
        assert table_get(sc.table, f"controller.model.{key}") == table_get(base.table, f"controller.model.{key}")
    assert notes == ["truth.inertia: the plant has none"]  # the arm's point masses: no inertia of its own


def test_wrong_model_moves_the_model_not_the_truth(arm):
    pairs, _, sc, base = _cell(arm, "pid", "wrong-model")
    ratio = table_get(sc.table, "controller.model.m1") / table_get(base.table, "controller.model.m1")
    assert ratio == pytest.approx(0.7) or ratio == pytest.approx(1.3)
    g = table_get(sc.table, "controller.model.g") / table_get(base.table, "controller.model.g")
    assert g == pytest.approx(0.8) or g == pytest.approx(1.2)
    assert table_get(sc.table, "plant.m1") == table_get(base.table, "plant.m1")


def test_the_oracle_has_no_model_to_be_wrong(arm):
    pairs, notes, _, _ = _cell(arm, "computed-torque-oracle", "wrong-model")
    assert not any(k.startswith("controller.model") for k in pairs)
    assert "model.mass: the oracle has no model of its own" in notes


def test_disturbance_and_saturation_are_scaled_by_the_peaks(arm):
    pairs, _, sc, _ = _cell(arm, "pid", "disturbance")
    assert pairs["plant.disturbance_amp"] == pytest.approx([10.0, 5.0])  # 20 % of the peak force, per joint
    assert pairs["plant.disturbance_step"] == pytest.approx([10.0, 5.0])  # and a step of as much, from t_s on
    pairs, _, sc, _ = _cell(arm, "pid", "saturation")
    assert pairs["plant.torque_limit"] == pytest.approx([48.0, 24.0])    # 1.2× the peak input, per input
    assert sc.loop.plant.input_limits() == {"tau1": (-48.0, 48.0), "tau2": (-24.0, 24.0)}


def test_friction_scales_and_adds_coulomb(arm):
    pairs, _, _, base = _cell(arm, "pid", "friction")
    visc, coul = (np.asarray(table_get(base.table, f"plant.friction_{k}")) for k in ("viscous", "coulomb"))
    assert pairs["plant.friction_viscous"] == pytest.approx(3 * visc)
    assert pairs["plant.friction_coulomb"] == pytest.approx(3 * coul + 0.02 * np.array(PEAKS.force))


def test_sensing_samples_the_law_with_noise_and_a_sample_of_delay(arm):
    pairs, _, sc, _ = _cell(arm, "pid", "sensing")
    sim = sc.table["sim"]
    assert (sim["mode"], sim["noise_std"], sim["latency"]) == ("sampled", 0.001, 1.0)


def test_the_seeded_start_depends_on_the_cell_and_seed_alone(arm):
    a = _cell(arm, "pid", "nominal", seed=0)[0]["plant.q0"]
    assert _cell(arm, "pid", "nominal", seed=0)[0]["plant.q0"] == a
    assert _cell(arm, "pid", "nominal", seed=1)[0]["plant.q0"] != a
    assert _cell(arm, "pid", "payload", seed=0)[0]["plant.q0"] != a


def test_a_reference_form_that_does_not_fit_is_skipped_for_the_next():
    e = entrants(["two-link-arm"], ["pid"])[0]
    doc, sc = placed(e, shipped().references["circle"])  # the WMR circle is refused, the joint form fits
    assert sc.table["reference"]["kind"] == "joint-sinusoid"
    assert sc.table["sim"]["t_final"] == 40.0  # every shipped reference but the paper's runs 40 s


def test_a_peak_in_other_coordinates_is_left_out_and_a_limit_never_loosened():
    cat = shipped()
    e = entrants(["mecanum"], ["pid"])[0]
    doc, base = placed(e, cat.references["paper"])
    peaks = Peaks(force=(300.0, 300.0, 30.0), input=(5.0, 11.0, 10.0, 6.0))
    pairs, notes = cell_overrides(e, base, cat.conditions["friction"], cat.seeded, peaks, cell_rng(0, e, "p", "f", 0))
    coulomb = np.asarray(table_get(base.table, "plant.friction_coulomb"))
    assert dict(pairs)["plant.friction_coulomb"] == pytest.approx(3 * coulomb)  # per wheel: no force peak added
    assert any("coulomb: the peak term left out" in n for n in notes)
    pairs, _ = cell_overrides(e, base, cat.conditions["saturation"], cat.seeded, peaks, cell_rng(0, e, "p", "s", 0))
    assert dict(pairs)["plant.supply"] == pytest.approx(12.0)  # 1.2 × 11 V would loosen the 12 V supply
    tight = Peaks(force=peaks.force, input=(2.0, 5.0, 4.0, 3.0))
    pairs, _ = cell_overrides(e, base, cat.conditions["saturation"], cat.seeded, tight, cell_rng(0, e, "p", "s", 0))
    assert dict(pairs)["plant.supply"] == pytest.approx(6.0)


def test_a_cell_does_not_record_the_lyapunov_candidate_which_no_row_reads(arm):
    _, _, sc, _ = _cell(arm, "pid", "nominal")
    assert sc.loop.sim.record_lyapunov is False
    assert "lyapunov" not in sc.loop.signal_names()
