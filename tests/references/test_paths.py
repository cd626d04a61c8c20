"""Every reference kind: pose, velocity and their derivatives agree with finite differences."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.references.paths import Circle, Harmonic, Lemniscate, Line
from neurotrack.references.velocity_profile import VelocityProfile
from neurotrack.sim.integrate import rk4_step

PATHS = [Line(), Circle(radius=1.5, period=12.0, center=(1.0, -1.0), phase0=0.3),
         Circle(direction=-1.0, heading="spin", heading_rate=-0.4), Lemniscate(a=2.0, period=20.0),
         Harmonic(drift=(0.25, 0.0), cos_amp=((0.0, 0.0), (0.0, 0.0)), sin_amp=((0.3, 0.0), (0.0, 0.5)),
                  omega=(0.5, 0.3))]


@pytest.mark.parametrize("ref", PATHS, ids=lambda r: f"{r.kind}-{r.heading}")
def test_path_velocities_match_finite_differences(ref):
    z = ref.initial_state()
    h = 1e-5
    for t in (0.3, 2.0, 7.7):
        s0, s1, s2 = (ref.sample(z, jnp.asarray(t + d)) for d in (-h, 0.0, h))
        pose_dot = (s2["pose"] - s0["pose"]) / (2 * h)
        th, (v, w) = s1["pose"][2], s1["vel"]
        np.testing.assert_allclose(pose_dot[2], w, rtol=1e-6, atol=1e-8)
        if ref.heading == "tangent":   # a unicycle-feasible path: q̇_r = S(θ_r) ν_r
            np.testing.assert_allclose(pose_dot[:2], [v * np.cos(th), v * np.sin(th)], rtol=1e-6, atol=1e-8)
        else:
            np.testing.assert_allclose(np.hypot(*pose_dot[:2]), v, rtol=1e-6)


def test_rate_gives_exact_second_derivative():
    from neurotrack.references.base import RefView

    ref = Circle(radius=2.0, period=10.0)
    z = ref.initial_state()

    def pose_dot(t):
        return RefView(ref, z, t).rate(lambda s: s["pose"])[1]

    t = jnp.asarray(1.3)
    qd = pose_dot(t)
    th, (v, w) = ref.sample(z, t)["pose"][2], ref.sample(z, t)["vel"]
    np.testing.assert_allclose(qd, [v * jnp.cos(th), v * jnp.sin(th), w], rtol=1e-12)
    acc = jax.jvp(pose_dot, (t,), (jnp.ones_like(t),))[1]
    # centripetal: |p̈| = R (2π/T)²
    np.testing.assert_allclose(float(jnp.linalg.norm(acc[:2])), 2.0 * (2 * np.pi / 10.0) ** 2, rtol=1e-10)


def test_velocity_profile_segments_and_u_turn():
    ref = VelocityProfile()   # Hoang 2013: straight run, U-turn of radius 1.5 m, return
    v = np.array([ref.velocity(jnp.asarray(t))[0] for t in (0.0, 2.5, 5.0, 30.0, 47.5, 50.0, 60.0)])
    np.testing.assert_allclose(v, [0.0, 0.25, 0.5, 0.5, 0.25, 0.0, 0.0], atol=1e-12)
    dt = 1e-3

    def step(z, k):
        z = rk4_step(ref.derivative, z, k * dt, dt)
        return z, z

    z, path = jax.lax.scan(step, ref.initial_state(), jnp.arange(50_000))
    np.testing.assert_allclose(float(z[2]), np.pi, atol=1e-9)          # turned exactly π
    # a radius-1.5 m U-turn (entered through 1 s curvature blends): the paper's plot, x ∈ [0, 12.75], y ∈ [0, 3]
    np.testing.assert_allclose(float(path[:, 1].max()), 3.0, atol=0.02)
    np.testing.assert_allclose(float(path[:, 0].max()), 12.75, atol=0.02)
    w = jax.vmap(ref.velocity)(jnp.arange(0.0, 50.0, 1e-3))[:, 1]
    assert float(jnp.max(jnp.abs(jnp.diff(w)))) < 1e-3             # ω_r is continuous


@pytest.mark.parametrize("ref", [*PATHS, Line(heading="fixed", heading0=2.5)], ids=lambda r: f"{r.kind}-{r.heading}")
def test_unit_heading_is_cos_sin_of_the_heading(ref):
    z = ref.initial_state()
    for t in (0.0, 1.1, 6.4):
        s = ref.sample(z, jnp.asarray(t))
        th = float(s["pose"][2])
        np.testing.assert_allclose(s["heading_cs"], [np.cos(th), np.sin(th)], atol=1e-15)


def test_unit_heading_of_a_reference_at_rest_is_that_of_theta_zero():
    s = Line(velocity=(0.0, 0.0), heading="tangent").sample(jnp.zeros(0), jnp.asarray(1.0))
    assert float(s["pose"][2]) == 0.0
    np.testing.assert_array_equal(s["heading_cs"], [1.0, 0.0])


def test_harmonic_paths_are_the_circle_and_the_figure_eight():
    t = jnp.linspace(0.0, 30.0, 7)
    circle, c = Circle(radius=1.5, period=20.0), Harmonic(cos_amp=((1.5, 0.0),), sin_amp=((0.0, 1.5),),
                                                          omega=(2 * np.pi / 20.0,))
    eight, e = Lemniscate(a=1.0, period=40.0), Harmonic(cos_amp=((0.0, 0.0), (0.0, 0.0)),
                                                        sin_amp=((1.0, 0.0), (0.0, 0.5)),
                                                        omega=(2 * np.pi / 40.0, 4 * np.pi / 40.0))
    for a, b in ((circle, c), (eight, e)):
        np.testing.assert_allclose(jax.vmap(a.position)(t), jax.vmap(b.position)(t), atol=1e-12)


def test_a_harmonic_path_needs_one_row_a_harmonic_in_each():
    from neurotrack.description import build
    from neurotrack.infra.errors import ConfigError

    with pytest.raises(ConfigError, match="one row each per harmonic"):
        build(Harmonic, {"omega": [0.1, 0.2]}, "reference")


def test_an_unwrapped_heading_is_the_tangent_made_continuous():
    ref = Lemniscate(a=1.0, period=20.0, heading="unwrapped")
    tangent = Lemniscate(a=1.0, period=20.0)
    dt, ts = 0.01, jnp.arange(2000) * 0.01  # one figure-eight: the tangent wraps where the path heads along −x

    def step(z, t):
        s = ref.sample(z, t)
        assert_rate = ref.derivative(z, t) - s["vel"][1]  # the state's rate is the sample's ω
        return rk4_step(ref.derivative, z, t, dt), (s["pose"][2], assert_rate[0])

    _, (thetas, gap) = jax.lax.scan(step, ref.initial_state(), ts)
    wrapped = jax.vmap(lambda t: tangent.sample(tangent.initial_state(), t)["pose"][2])(ts)
    thetas, wrapped = np.asarray(thetas), np.asarray(wrapped)
    np.testing.assert_allclose(np.asarray(gap), 0.0, atol=1e-12)
    assert np.max(np.abs(np.diff(wrapped))) > 6.0          # the wrapped tangent jumps by 2π
    assert np.max(np.abs(np.diff(thetas))) < 0.05          # the unwrapped one does not
    np.testing.assert_allclose(np.angle(np.exp(1j * (thetas - wrapped))), 0.0, atol=1e-6)
