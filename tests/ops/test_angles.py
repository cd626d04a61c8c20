"""wrap_angle against atan2(sin, cos)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack._ops.angles import wrap_angle


def test_wrap_angle_range_and_agreement_with_atan2():
    a = np.linspace(-40.0, 40.0, 200_001)
    w = np.asarray(jax.jit(wrap_angle)(jnp.asarray(a)))
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    np.testing.assert_allclose(w, np.arctan2(np.sin(a), np.cos(a)), atol=1e-14)
    assert float(wrap_angle(-np.pi)) == pytest.approx(np.pi)   # the cut belongs to +π
    assert float(jax.grad(wrap_angle)(2.0)) == 1.0
