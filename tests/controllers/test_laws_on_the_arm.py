"""The neural laws, written against capabilities, on a plant none of their papers had: the two-link arm.

Lewis' MLP (the book's own controller on this arm), TLNAC and the RNN + PI law each track q_d = (sin t,
cos t) with the arm's friction and disturbance unknown to them; the MLP's learning does the work it claims
(frozen or flipped, it tracks worse), which is the arm's version of the papers' mutation tests."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from mutation import mutant_records
from unlimited import UNLIMITED

from neurotrack.results.runner import run_scenario
from neurotrack.scenarios.loader import load_scenario
from neurotrack.sim.simulate import simulate


def steady_rms(rec: dict[str, np.ndarray]) -> float:
    """RMS of both joints' angle errors over the last third of the run."""
    n = len(rec["q1"])
    err = np.stack([rec["q1_r"] - rec["q1"], rec["q2_r"] - rec["q2"]])[:, 2 * n // 3:]
    return float(np.sqrt(np.mean(err**2)))


@pytest.fixture(scope="module")
def mlp_runs() -> dict[str, float]:
    sc = load_scenario("arm-mlp-lewis", [("sim.record_dt", 0.05)])
    loop = sc.loop
    recs = mutant_records("W", loop.plant, loop.controller, loop.reference, loop.sim)
    out = {mutant: steady_rms(rec) for (_, mutant), rec in recs.items()}
    frozen = dataclasses.replace(loop, controller=dataclasses.replace(loop.controller, F=0.0, G=0.0))
    out["no-learning"] = steady_rms(simulate(frozen).records)
    return out


@pytest.mark.slow
def test_lewis_mlp_learns_to_track_the_arm(mlp_runs: dict[str, float]) -> None:
    assert mlp_runs["correct"] < 0.06                      # 0.047 rad measured
    assert mlp_runs["no-learning"] > 4 * mlp_runs["correct"]  # 0.27 rad: the network does the work


@pytest.mark.slow
@pytest.mark.parametrize("mutant", ["flipped", "frozen"])
def test_a_wrong_output_layer_law_tracks_worse(mlp_runs: dict[str, float], mutant: str) -> None:
    assert mlp_runs[mutant] > 1.5 * mlp_runs["correct"]


@pytest.mark.slow
@pytest.mark.parametrize(("law", "bound"), [("tlnac", 1e-3), ("rnn-pi", 0.06)])
def test_the_other_fully_actuated_laws_track_the_arm_with_their_defaults(law: str, bound: float) -> None:
    # on the arm as Lewis gives it, without limits: at the arm's ±265 / ±113 N m TLNAC's defaults saturate the
    # elbow and track to 57 mrad (the league's two-link-arm table)
    m = run_scenario("arm-mlp-lewis", [("controller.kind", law), ("sim.record_dt", 0.05), *UNLIMITED]).metrics()
    m = m["tracking"]
    assert max(m["q1"]["rms_steady"], m["q2"]["rms_steady"]) < bound
