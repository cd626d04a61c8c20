"""A league group's cells as few programs: the paper's reference and the shipped ones one program a mode, their
lengths data, and the same runs as each cell's own program."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from neurotrack.description import shared_values
from neurotrack.references.joint_sinusoid import JointSinusoid
from neurotrack.results.runner import run_batch
from neurotrack.sim.structure import program_signature
from neurotrack.workflows.league import LeagueSpec
from neurotrack.workflows.league.plan import plan
from neurotrack.workflows.league.programs import batches, one_reference, run_batches, segment_program

SPEC = LeagueSpec(plants=("two-link-arm",), controllers=("pid",), conditions=("nominal", "sensing"),
                  references=("paper", "circle"), seeds=2, gains="shipped")


@pytest.fixture(scope="module")
def scenarios():
    groups, *_ = plan(SPEC, 1)
    (group,) = groups
    return group.scenarios()


def test_the_paper_and_the_shipped_references_are_one_program_a_mode(scenarios):
    # as built: the paper's sinusoid (one harmonic) and the circle (two), each 20 s and 40 s, continuous and sampled
    assert len({repr(program_signature(sc.loop.as_run())) for sc in scenarios}) == 4
    placed = one_reference(scenarios)
    assert len({segment_program(sc) for sc in placed}) == 2
    assert {sc.loop.sim.mode for sc in placed} == {"continuous", "sampled"}
    # the paper's sinusoid in the shipped form (a second component of zeros): one reference evaluated, not two
    assert all(type(sc.loop.reference) is JointSinusoid and np.shape(sc.loop.reference.amplitude) == (2, 2)
               for sc in placed)
    found = batches(placed)
    assert sorted(i for idx, _ in found for i in idx) == list(range(len(scenarios)))  # every cell once
    for program in {segment_program(sc) for sc in placed}:  # one block size a program, however many batches
        blocks = {block for idx, block in found if segment_program(placed[idx[0]]) == program}
        lengths = {placed[idx[0]].loop.sim.t_final for idx, _ in found if segment_program(placed[idx[0]]) == program}
        assert len(blocks) == 1 and lengths == {20.0, 40.0}


def test_references_that_do_not_select_stay_as_they_are(scenarios):
    from neurotrack.scenarios import load_scenario

    placed = one_reference(scenarios)
    assert one_reference(placed) == placed  # one structure: nothing to select
    paper = [sc for sc in scenarios if sc.loop.sim.t_final == 20.0]
    assert one_reference(paper) == paper
    joints_and_a_path = [*paper, load_scenario("mecanum-tlnac")]  # a joint sinusoid and a circle: no one sample
    assert one_reference(joints_and_a_path) == joints_and_a_path


@pytest.mark.slow  # six programs
def test_each_cell_runs_as_it_ran_in_its_own_program(scenarios):
    merged = {i: r for idx, results in run_batches(scenarios, run_batch) for i, r in zip(idx, results, strict=True)}
    by_sig: dict[str, list[int]] = {}
    for i, sc in enumerate(scenarios):
        by_sig.setdefault(repr(program_signature(sc.loop)), []).append(i)
    for idx in by_sig.values():
        for i, own in zip(idx, run_batch([scenarios[i] for i in idx], devices=1), strict=True):
            got = merged[i]
            assert got.t_final == own.t_final and got.mode == own.mode
            for name in ("q1", "q2", "q1_r", "tau1"):
                np.testing.assert_allclose(got[name], own[name], rtol=1e-10, atol=1e-10, err_msg=name)
            assert _numbers(got.metrics()) == pytest.approx(_numbers(own.metrics()), rel=1e-9, abs=1e-12)


def _numbers(tree, at=""):
    if isinstance(tree, dict):
        return {k: v for key, sub in tree.items() for k, v in _numbers(sub, f"{at}.{key}").items()}
    timing = at.endswith("_time_s")
    return {at: float(tree)} if isinstance(tree, int | float) and not isinstance(tree, bool) and not timing else {}


def test_a_selecting_pairs_batches_each_have_one_pick():
    """A wheeled robot's paper circle and the shipped harmonic paths select (``Selected``): every batch holds
    cells of one pick, so each block's program is given it unbatched and evaluates one reference."""
    from neurotrack.references.selected import Selected
    from neurotrack.sim.simulate import _shared_of, stack

    spec = LeagueSpec(plants=("diffdrive-wheels",), controllers=("pid",), conditions=("nominal", "payload"),
                      references=("paper", "circle"), seeds=2, gains="shipped")
    (group,) = plan(spec, 1)[0]
    placed = one_reference(group.scenarios())
    assert all(type(sc.loop.reference) is Selected for sc in placed)
    assert {float(sc.loop.reference.pick) for sc in placed} == {0.0, 1.0}
    # every cell as long as the shipped forms': the picks alone tell the batches apart
    placed = [dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, sim=dataclasses.replace(
        sc.loop.sim, t_final=40.0))) for sc in placed]
    found = batches(placed)
    assert sorted(i for idx, _ in found for i in idx) == list(range(len(placed))) and len(found) == 2
    for idx, _ in found:
        assert len({float(placed[i].loop.reference.pick) for i in idx}) == 1
        assert _shared_of(stack([placed[i].loop for i in idx])) is not None


@pytest.fixture(scope="module")
def two_robots():
    """PID on the two differential drives (one plant class, two papers' robots): their papers' paths (a circle,
    a line) and the shipped circle, continuous."""
    spec = LeagueSpec(plants=("diffdrive",), controllers=("pid",), conditions=("nominal",),
                      references=("paper", "circle"), seeds=1, gains="shipped")
    groups, *_ = plan(spec, 1)
    assert len(groups) == 2
    return [sc for g in groups for sc in g.scenarios()]


def test_two_robots_of_one_class_on_three_paths_are_one_program_each_cell_its_own_path(two_robots):
    from neurotrack.references.selected import Selected

    assert len({repr(program_signature(sc.loop.reference)) for sc in two_robots}) == 3
    placed = one_reference(two_robots)
    assert len({segment_program(sc) for sc in placed}) == 1
    assert all(type(sc.loop.reference) is Selected for sc in placed)
    picks = [tuple(float(np.asarray(a)) for a in shared_values(sc.loop.reference)) for sc in placed]
    assert len(set(picks)) == 3  # one pick a path, nested: Selected(first, Selected(second, third))
    for own, sc in zip(two_robots, placed, strict=True):
        ref, mine = sc.loop.reference, own.loop.reference
        for t in (0.0, 1.3, 7.0):
            got, want = ref.sample(ref.initial_state(), t), mine.sample(mine.initial_state(), t)
            for key in want:  # to rounding: a branch of a conditional is fused apart from its caller
                np.testing.assert_allclose(np.asarray(got[key]), np.asarray(want[key]), rtol=1e-14, atol=1e-14,
                                           err_msg=key)
    assert one_reference(placed) == placed


@pytest.mark.slow  # three programs
def test_two_robots_in_one_program_run_as_each_in_its_own(two_robots):
    merged = {i: r for idx, results in run_batches(two_robots, run_batch)
              for i, r in zip(idx, results, strict=True)}
    for i, sc in enumerate(two_robots):  # each robot's paper path (a circle, a line) and the shipped circle
        (own,) = run_batch([sc], devices=1)
        assert _numbers(merged[i].metrics()) == pytest.approx(_numbers(own.metrics()), rel=1e-9, abs=1e-12)
