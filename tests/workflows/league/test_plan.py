"""A league's plan: the oracle's peak runs only where a condition is scaled by them; a reference asked for runs."""

from __future__ import annotations

import importlib

import pytest

from neurotrack.infra.errors import ConfigError
from neurotrack.workflows.league import LeagueSpec
from neurotrack.workflows.league.catalog import shipped
from neurotrack.workflows.league.cells import Peaks

plan_module = importlib.import_module("neurotrack.workflows.league.plan")  # the package exports its function


def test_the_shipped_conditions_that_read_the_peaks():
    reading = {name for name, c in shipped().conditions.items() if c.reads_peaks}
    assert reading == {"friction", "disturbance", "saturation"}
    assert not shipped().seeded.reads_peaks


def test_the_peaks_are_run_only_where_a_condition_reads_them(monkeypatch):
    runs: list[str] = []

    def peaks(entrant, docs):
        runs.append(entrant.robot)
        return [Peaks((10.0, 10.0), (5.0, 5.0))] * len(docs)

    monkeypatch.setattr(plan_module, "nominal_peaks", peaks)
    quick = LeagueSpec(plants=("two-link-arm",), controllers=("pid", "computed-torque"), quick=True, seeds=1)
    groups, _, found, _ = plan_module.plan(quick)
    assert found == {} and runs == [] and len(groups) == 2
    spec = LeagueSpec(plants=("two-link-arm",), controllers=("pid", "computed-torque"),
                      conditions=("nominal", "disturbance"), references=("paper",), seeds=1)
    groups, _, found, _ = plan_module.plan(spec)
    assert runs == ["two-link-arm"] and set(found) == {"two-link-arm|paper"}  # one run a robot and reference
    cell = dict(next(pairs for labels, pairs in groups[0].cells if labels["condition"] == "disturbance"))
    assert cell["plant.disturbance_amp"] == [2.0, 2.0]  # 20 % of the peak force the oracle's run gave


def test_a_reference_the_user_asked_for_that_fits_no_pair_is_refused_in_one_line():
    arm = {"plants": ("two-link-arm",), "controllers": ("pid",), "quick": True, "seeds": 1}
    with pytest.raises(ConfigError) as err:  # a mistyped kind: the league would otherwise run without it
        plan_module.plan(LeagueSpec(**arm, user_references=("y:reference.kind=nothing",)))
    assert "reference 'y': fits none of this league's pairs" in str(err.value)
    assert "unknown reference kind 'nothing'" in str(err.value) and "\n" not in str(err.value)
    circle = "wide:reference.kind=circle,reference.radius=3"  # a planar path: no form for a joint-space arm
    with pytest.raises(ConfigError, match="reference 'wide': fits none"):
        plan_module.plan(LeagueSpec(**arm, user_references=(circle,)))
    both = {**arm, "plants": ("two-link-arm", "diffdrive-wheels")}
    groups, skipped, _, _ = plan_module.plan(LeagueSpec(**both, user_references=(circle,)))
    assert "pid@two-link-arm on wide" in skipped  # where it fits one robot, the other's rows say why not
    assert {labels["reference"] for g in groups for labels, _ in g.cells} == {"paper", "wide"}
