"""cos_sin against libm in both precisions; exact derivatives; non-finite inputs stay non-finite."""

import jax
import jax.numpy as jnp
import numpy as np

from neurotrack._ops.sincos import cos_sin

_cos_sin = jax.jit(cos_sin)


def test_float64_agrees_with_libm_to_the_last_bits():
    x = np.concatenate([np.linspace(-60.0, 60.0, 240_001), np.linspace(-2.0**29, 2.0**29, 50_001),
                        np.arange(-64, 65) * (np.pi / 4)])  # every quadrant boundary near the origin
    c, s = (np.asarray(v) for v in _cos_sin(jnp.asarray(x)))
    assert c.dtype == np.float64
    assert np.max(np.abs(c - np.cos(x))) <= 2.3e-16 and np.max(np.abs(s - np.sin(x))) <= 2.3e-16


def test_float32_agrees_with_libm_in_its_range():
    x = np.linspace(-8192.0, 8192.0, 400_001).astype(np.float32)
    with jax.enable_x64(False):
        c, s = (np.asarray(v) for v in jax.jit(cos_sin)(jnp.asarray(x)))
    assert c.dtype == np.float32
    exact = x.astype(np.float64)
    assert np.max(np.abs(c - np.cos(exact))) <= 1.8e-7 and np.max(np.abs(s - np.sin(exact))) <= 1.8e-7


def test_derivatives_are_exactly_minus_sin_and_cos():
    x = jnp.linspace(-7.0, 7.0, 101)
    c, s = cos_sin(x)
    (_, _), (dc, ds) = jax.jvp(cos_sin, (x,), (jnp.ones_like(x),))
    np.testing.assert_array_equal(dc, -s)
    np.testing.assert_array_equal(ds, c)
    second = jax.vmap(jax.grad(jax.grad(lambda a: cos_sin(a)[1])))(x)  # reverse mode, twice
    np.testing.assert_array_equal(second, -s)


def test_non_finite_inputs_give_nan_so_divergence_is_seen():
    c, s = _cos_sin(jnp.asarray([np.inf, -np.inf, np.nan]))
    assert np.all(np.isnan(c)) and np.all(np.isnan(s))


def test_batched_first_paper_step_calls_no_library_trigonometry():
    from neurotrack.scenarios import load_scenario
    from neurotrack.sim.simulate import run_loop, stack

    loop = load_scenario("wmr-mlp-computed-torque", ["sim.t_final=0.02"]).loop
    batch = stack([loop, loop])
    s0 = jax.vmap(lambda lp: lp.initial_state())(batch)
    text = jax.jit(jax.vmap(run_loop)).lower(batch, s0).compile().as_text()
    assert " sine(" not in text and " cosine(" not in text
