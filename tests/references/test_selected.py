"""``Selected``: one of two references by a number, exactly the picked one's, and one program for both."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.description import option, system
from neurotrack.references.duffing import Duffing
from neurotrack.references.joint_sinusoid import JointSinusoid
from neurotrack.references.paths import Circle, Harmonic
from neurotrack.references.selected import Selected, selectable
from neurotrack.references.velocity_profile import VelocityProfile
from neurotrack.results.runner import run_scenario
from neurotrack.scenarios import load_scenario
from neurotrack.sim.structure import program_signature

HARMONIC = Harmonic(heading="unwrapped", cos_amp=((1.0, 0.0), (0.0, 0.0)), sin_amp=((0.0, 1.0), (0.0, 0.0)),
                    omega=(0.3, 0.0))


@pytest.mark.parametrize("a,b", [(Circle(), HARMONIC), (Duffing(), JointSinusoid())], ids=["paths", "joints"])
def test_the_picked_reference_is_given_exactly(a, b):
    t = jnp.asarray(1.7)
    for pick, own in ((0.0, a), (1.0, b)):
        sel = Selected(a, b, pick)
        z = sel.initial_state()
        na = a.initial_state().shape[0]
        mine = z[:na] if pick == 0.0 else z[na:]
        with jax.enable_x64(True):
            got, want = sel.sample(z, t), own.sample(mine, t)
            assert jax.tree_util.tree_structure(got) == jax.tree_util.tree_structure(want)
            for x, y in zip(jax.tree_util.tree_leaves(got), jax.tree_util.tree_leaves(want), strict=True):
                np.testing.assert_array_equal(x, y)
            assert {k: float(v) for k, v in sel.record(got).items()} == {
                k: float(v) for k, v in own.record(want).items()}
            rate = sel.derivative(z, t)
            np.testing.assert_array_equal(rate[:na] if pick == 0.0 else rate[na:], own.derivative(mine, t))
            # the other stays where it starts (it cannot make the run read as diverged)
            np.testing.assert_array_equal(rate[na:] if pick == 0.0 else rate[:na], 0.0)
    # the pick is a number, not the structure: both picks are one program
    assert program_signature(Selected(a, b, 0.0)) == program_signature(Selected(a, b, 1.0))


def test_two_references_select_when_they_give_the_same_samples():
    assert selectable(Circle(), HARMONIC) and selectable(Duffing(), JointSinusoid())
    assert selectable(VelocityProfile(), HARMONIC)  # its unit heading too
    assert not selectable(Circle(), JointSinusoid())    # a path, joints


def test_a_run_on_the_selected_reference_is_the_run_on_it():
    """mecanum-tlnac, 3 s, on its circle picked beside a harmonic path: the robot's records those of the run on the
    circle (to rounding: another program); with the harmonic picked, another run."""
    base = ["sim.t_final=3.0", "sim.record_dt=0.01"]
    sc = load_scenario("mecanum-tlnac", base)
    alone = run_scenario(sc)
    circle = sc.loop.reference
    for pick, same in ((0.0, True), (1.0, False)):
        loop = dataclasses.replace(sc.loop, reference=Selected(circle, HARMONIC, pick))
        res = run_scenario(dataclasses.replace(sc, loop=loop))
        for name in ("x", "y", "theta", "x_r", "y_r"):
            close = np.allclose(res[name], alone[name], rtol=1e-12, atol=1e-12)
            assert close is same, (name, pick)


def test_a_sinusoid_widened_to_more_components_gives_the_same_samples_in_the_other_form():
    """``JointSinusoid.widened_to``: the paper arm's one sinusoid a joint in the shipped forms' two, rows of zeros
    added: the other's program, the same numbers compiled; no form for fewer components or another class."""
    one = JointSinusoid()
    two = JointSinusoid(amplitude=((0.5, 0.4), (0.2, 0.1)), omega=((0.7, 0.9), (1.3, 1.9)),
                        phase=((0.0, 0.1), (0.2, 0.3)), offset=(0.1, -0.1))
    wide = one.widened_to(two)
    assert program_signature(wide) == program_signature(two) != program_signature(one)
    with jax.enable_x64(True):
        both = jax.jit(lambda t: (one.sample(one.initial_state(), t), wide.sample(wide.initial_state(), t)))
        for t in (0.0, 0.37, 12.5, 181.0):
            got, want = both(jnp.asarray(t))
            for k in want:
                np.testing.assert_array_equal(got[k], want[k], err_msg=k)
    assert two.widened_to(one) is None and one.widened_to(one) is None and one.widened_to(HARMONIC) is None


CALLS = {"first": 0, "second": 0}


@system
class _Counted(Circle):
    """A circle that counts the evaluations of its samples (a host callback: under ``vmap``, one per run)."""

    tag: str = option("first")

    def sample(self, z, t):
        jax.debug.callback(lambda _t, tag=self.tag: CALLS.__setitem__(tag, CALLS[tag] + 1), t)
        return super().sample(z, t)


def test_a_block_of_one_pick_evaluates_the_picked_reference_alone():
    """``Selected.pick`` is shared: a batch's block whose runs have one pick gets it unbatched, and the cond on it
    runs one reference; a block of both picks runs both and keeps each run's own (to rounding: another program)."""
    from neurotrack.sim.simulate import simulate_batch

    sc = load_scenario("mecanum-tlnac", ["sim.t_final=0.2", "sim.record_dt=0.01"])
    first, second = _Counted(tag="first"), _Counted(radius=1.5, tag="second")

    def loops(picks):
        return [dataclasses.replace(sc.loop, reference=Selected(first, second, p)) for p in picks]

    def run(picks, block):
        CALLS.update(first=0, second=0)
        got = simulate_batch(loops(picks), devices=1, block=block, length_as_data=True)
        return got, dict(CALLS)

    one, calls = run([1.0] * 4, 2)
    assert calls["first"] == 0 and calls["second"] > 0
    both, calls = run([0.0, 1.0, 0.0, 1.0], 2)
    assert calls["first"] > 0 and calls["second"] > 0
    alone, _ = run([0.0] * 4, 2)
    for name in ("x", "y", "x_r"):
        np.testing.assert_allclose(both.records[name][1::2], one.records[name][1::2], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(both.records[name][::2], alone.records[name][::2], rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(one.records["x_r"] - alone.records["x_r"])) > 0.1  # the two circles differ
