"""pendulum-rnn-pi (004): both links track the Duffing reference with matrix gains, not with scalar ones."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.controllers.rnn_pi import pd_gains
from neurotrack.errors import ConfigError
from neurotrack.runner import run_scenario
from neurotrack.scenarios.loader import load_scenario


@pytest.fixture(scope="module")
def matrix_run():
    return run_scenario("pendulum-rnn-pi")


@pytest.fixture(scope="module")
def scalar_run():
    return run_scenario("pendulum-rnn-pi-scalar-gains")


def test_both_links_track_the_duffing_reference(matrix_run) -> None:
    assert not matrix_run.diverged and matrix_run.t_final == 200.0
    tr = matrix_run.metrics()["tracking"]
    for q in ("q1", "q2"):
        assert tr[q]["rms_steady"] < 0.05, q
        assert tr[q]["max_abs"] > 0.5, q             # it started well off the reference
    for dq in ("dq1", "dq2"):
        assert tr[dq]["rms_steady"] < 0.05, dq
    assert np.ptp(matrix_run["q1_r"]) > 2.0          # the reference visits both wells


def test_weights_stay_bounded(matrix_run) -> None:
    assert matrix_run["norm_W"].max() < 5.0


def test_scalar_gains_do_not_track_positions(scalar_run) -> None:
    tr = scalar_run.metrics()["tracking"]
    assert tr["q1"]["rms_steady"] > 0.3 and tr["q2"]["rms_steady"] > 0.3
    assert tr["dq1"]["rms_steady"] < 0.05 and tr["dq2"]["rms_steady"] < 0.05   # velocities do
    W = scalar_run["norm_W"]
    assert W[-1] > 10.0 and W[-1] > 1.5 * W[len(W) // 2]   # Ŵ keeps growing (7.3 at 15 s, 13.3 at 30 s)


def test_pd_gains_act_on_positions_in_the_actuated_rows() -> None:
    Kp, Ki = pd_gains(25.0, 10.0, 5.0)
    np.testing.assert_allclose(Kp[2:], jnp.hstack([-25.0 * jnp.eye(2), -10.0 * jnp.eye(2)]))
    np.testing.assert_allclose(Ki[2:], jnp.hstack([-5.0 * jnp.eye(2), jnp.zeros((2, 2))]))
    assert not np.any(Kp[:2]) and not np.any(Ki[:2])


def test_matrix_form_needs_matrices() -> None:
    with pytest.raises(ConfigError, match="gains.Kp"):
        load_scenario("pendulum-rnn-pi", ["controller.gains.form=matrix", "controller.gains.Kp=3.0"])
