"""``RefView``: a reference at one instant, its state's rate evaluated once however often it is read."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack.references.base import RefView
from neurotrack.references.velocity_profile import VelocityProfile
from neurotrack.scenarios import load_scenario


class Counting(VelocityProfile):
    """The velocity profile, counting the evaluations of its state's rate outside its own sample (which gives the
    pose rate from it): at trace time, one per place in the program."""

    calls: list[int] = []   # noqa: RUF012 - not fields: the count (each test empties it), and whether in sample
    sampling: list[int] = []  # noqa: RUF012

    def derivative(self, z, t):
        if not Counting.sampling:
            Counting.calls.append(1)
        return super().derivative(z, t)

    def sample(self, z, t):
        Counting.sampling.append(1)
        try:
            return super().sample(z, t)
        finally:
            Counting.sampling.pop()


def test_a_view_evaluates_its_references_rate_once_and_gives_it_to_every_reader():
    Counting.calls.clear()
    ref = Counting()
    z, t = ref.initial_state(), jnp.asarray(7.3)
    with jax.enable_x64(True):
        rv = RefView(ref, z, t)
        zdot = rv.zdot
        (pose, pose_rate) = rv.rate(lambda s: s["pose"])
        again = rv.zdot
    assert len(ref.calls) == 1 and again is zdot
    # the same numbers as the rate taken with a fresh derivative
    with jax.enable_x64(True):
        want = jax.jvp(lambda z, t: ref.sample(z, t)["pose"], (z, t), (ref.derivative(z, t), jnp.ones_like(t)))
    np.testing.assert_array_equal(pose, want[0])
    np.testing.assert_array_equal(pose_rate, want[1])


def test_the_loops_derivative_reads_one_evaluation_of_the_references_rate():
    """Hoang's wheeled robot (a Kanayama law reads the reference's rate): one derivative of the velocity profile in
    the loop's derivative, where the loop's state rate and the law's forward-mode rate each evaluated one (a
    ``lax.cond`` that picks the reference is not merged by XLA: that was two a stage)."""
    Counting.calls.clear()
    sc = load_scenario("wmr-torque-rbf")
    ref = Counting(**{f.name: getattr(sc.loop.reference, f.name) for f in dataclasses.fields(VelocityProfile)})
    loop = dataclasses.replace(sc.loop, reference=ref)
    with jax.enable_x64(True):
        jax.make_jaxpr(loop.derivative)(loop.initial_state(), jnp.asarray(3.0))
    assert len(ref.calls) == 1


def test_the_velocity_profiles_segment_is_the_one_t_is_in():
    """At every start, between and past the end: v_r and ω_r as the segments' table gives them (NumPy)."""
    ref = VelocityProfile()
    seg = np.asarray(ref.segments)
    starts = np.concatenate([[0.0], np.cumsum(seg[:, 0])[:-1]])
    ts = np.concatenate([starts, starts + 0.3, [-1.0, 49.99, 50.0, 80.0]])
    with jax.enable_x64(True):
        got = np.array([np.asarray(ref.velocity(jnp.asarray(t))) for t in ts])
    i = np.clip(np.searchsorted(starts, ts, side="right") - 1, 0, len(seg) - 1)
    d, v0, v1, w0, w1, turn, k0, k1 = seg[i].T
    tau = np.clip(ts - starts[i], 0.0, d)
    blend = 0.5 * (1.0 - np.cos(np.pi * tau / d))
    v = v0 + (v1 - v0) * blend
    w = w0 + (w1 - w0) * blend + (turn / d) * (1.0 - np.cos(2.0 * np.pi * tau / d)) + (k0 + (k1 - k0) * blend) * v
    np.testing.assert_allclose(got, np.stack([v, w], axis=1), rtol=0, atol=1e-15)
