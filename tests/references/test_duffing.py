"""The Duffing reference of 004 (eq. 30): its state moves with the run, its derivatives are consistent."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.description import build
from neurotrack.references.base import RefView
from neurotrack.references.duffing import Duffing


@pytest.fixture(scope="module")
def duffing() -> Duffing:
    return build(Duffing, {}, "reference")


def test_initial_state_is_the_papers(duffing: Duffing) -> None:
    np.testing.assert_allclose(duffing.initial_state(), [1.0, 0.114])
    s = duffing.sample(duffing.initial_state(), 0.0)
    np.testing.assert_allclose(s["q"], [1.0, 1.0])
    np.testing.assert_allclose(s["dq"], [0.114, 0.114])


@pytest.mark.parametrize("z, t", [((1.0, 0.114), 0.0), ((-0.7, 0.4), 3.3), ((1.4, -0.9), 17.0)])
def test_ddq_is_the_ode(duffing: Duffing, z: tuple, t: float) -> None:
    x, v = z
    s = duffing.sample(jnp.array(z), t)
    ode = x - x**3 + 0.114 * np.cos(1.1 * t)     # ẍ − x + x³ = 0.114 cos(1.1 t)
    np.testing.assert_allclose(s["ddq"], [ode, ode], atol=1e-14)


@pytest.mark.parametrize("scale, offset", [((1.0, 1.0), (0.0, 0.0)), ((-1.0, 0.5), (0.2, -0.3))])
def test_ddq_is_the_rate_of_dq_and_dq_of_q(scale: tuple, offset: tuple) -> None:
    ref = build(Duffing, {"scale": list(scale), "offset": list(offset)}, "reference")
    view = RefView(ref, jnp.array([-0.7, 0.4]), jnp.asarray(2.5))
    (dq, q), (ddq_jvp, dq_jvp) = view.rate(lambda s: (s["dq"], s["q"]))
    s = view.sample()
    np.testing.assert_allclose(ddq_jvp, s["ddq"], atol=1e-14)
    np.testing.assert_allclose(dq_jvp, s["dq"], atol=1e-14)
    np.testing.assert_allclose(q, np.asarray(scale) * -0.7 + np.asarray(offset))


def test_record_names(duffing: Duffing) -> None:
    rec = duffing.record(duffing.sample(duffing.initial_state(), 0.0))
    assert set(rec) == {"q1_r", "q2_r", "dq1_r", "dq2_r"}
