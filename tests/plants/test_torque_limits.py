"""Symmetric actuator limits (``plants.torque_limits``): the loop's ``saturate`` clips at ±torque_limit, the
limits the metrics read are the same, "none" (or inf) means no limit, and the bundled robots ship theirs."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.description import build
from neurotrack.infra.errors import ConfigError
from neurotrack.plants.torque_limits import TorqueLimited
from neurotrack.registry import kinds, lookup
from neurotrack.scenarios.loader import find_scenario, load_scenario

LIMITED = [k for k in kinds("plant") if issubclass(lookup("plant", k), TorqueLimited)]


def test_the_torque_driven_paper_plants_are_limited():
    assert {"two-link-arm", "diffdrive", "diffdrive-wheels", "double-pendulum"} <= set(LIMITED)


@pytest.mark.parametrize("kind", LIMITED)
def test_saturate_clips_at_the_limits_the_metrics_read(kind):
    plant = build(lookup("plant", kind), {"torque_limit": [2.0, 3.0]}, "plant")
    np.testing.assert_array_equal(plant.saturate(jnp.array([5.0, -5.0])), [2.0, -3.0])
    np.testing.assert_array_equal(plant.saturate(jnp.array([1.5, -2.5])), [1.5, -2.5])   # inside: untouched
    a, b = plant.input_names
    assert plant.input_limits() == {a: (-2.0, 2.0), b: (-3.0, 3.0)}


@pytest.mark.parametrize("kind", LIMITED)
def test_none_and_inf_mean_no_limit_and_leave_the_input_bit_for_bit(kind):
    u = jnp.array([1e12, -3.0000000000000004])
    for value in ("none", [math.inf, math.inf]):
        plant = build(lookup("plant", kind), {"torque_limit": value}, "plant")
        np.testing.assert_array_equal(plant.saturate(u), u)
        assert plant.input_limits() == {}   # no input is limited


def test_a_limit_must_be_positive_and_nan_is_refused():
    cls = lookup("plant", "diffdrive")
    for bad in ([0.0, 1.0], [-1.0, 1.0], [math.nan, 1.0], "nothing"):
        with pytest.raises(ConfigError, match="torque_limit"):
            build(cls, {"torque_limit": bad}, "plant")


@pytest.mark.parametrize(("scenario", "limits"), [
    ("wmr-mlp-computed-torque", (2.0, 2.0)), ("wmr-torque-rbf", (18.8, 18.8)),
    ("pendulum-rnn-pi", (98.0, 49.0)), ("arm-computed-torque", (265.0, 113.0)),
    ("wmr-dnn-indirect", ())])
def test_each_robot_ships_its_physically_motivated_limits(scenario, limits):
    sc = load_scenario(scenario)
    assert tuple(hi for _, hi in sc.loop.plant.input_limits().values()) == limits
    assert "limits" in find_scenario(scenario)["notes"]   # and says why
