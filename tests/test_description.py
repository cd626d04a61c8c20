"""Descriptions built from config tables: every bad input names its key."""

from __future__ import annotations

import numpy as np
import pytest

from neurotrack.controllers.mlp_computed_torque import MLPComputedTorque
from neurotrack.description import build, to_table
from neurotrack.infra.errors import ConfigError
from neurotrack.plants.diffdrive import DiffDrive


def test_build_defaults_and_roundtrip():
    plant = build(DiffDrive, {"mass": 12}, "plant")
    assert float(plant.mass) == 12.0 and plant.pose0.shape == (3,)
    again = build(DiffDrive, to_table(plant), "plant")
    assert float(again.mass) == 12.0 and np.array_equal(again.pose0, plant.pose0)


@pytest.mark.parametrize(("table", "message"), [
    ({"mas": 1.0}, "unknown key 'plant.mas'"),
    ({"mass": "heavy"}, "plant.mass: expected a number"),
    ({"mass": True}, "plant.mass: expected a number"),
    ({"mass": -1.0}, "plant.mass: must be positive"),
    ({"pose0": [1.0, 2.0]}, "plant.pose0: expected shape 3"),
    ({"pose0": "origin"}, "plant.pose0: expected a number or a list"),
    ({"friction_viscous": [1.0, -1.0]}, "plant.friction_viscous: must be non-negative"),
])
def test_bad_plant_values_name_the_key(table, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        build(DiffDrive, table, "plant")


def test_grouped_keys_and_static_options():
    ctrl = build(MLPComputedTorque, {"gains": {"K4": 2}, "network": {"n_hidden": 4}}, "controller")
    assert float(ctrl.K4) == 2.0 and ctrl.n_hidden == 4
    assert to_table(ctrl)["gains"]["K4"] == 2.0
    with pytest.raises(ConfigError, match="controller.network.n_hidden: expected an integer"):
        build(MLPComputedTorque, {"network": {"n_hidden": 4.5}}, "controller")
    with pytest.raises(ConfigError, match="controller.lyapunov.terms: 'all' is not one of"):
        build(MLPComputedTorque, {"lyapunov": {"terms": "all"}}, "controller")
    with pytest.raises(ConfigError, match="controller.network.V0: expected shape 6x4"):  # 3m inputs, m = dim ν
        build(MLPComputedTorque, {"network": {"n_hidden": 4, "V0": [[0.0] * 3] * 6}}, "controller").with_model(
            DiffDrive()).check_model("controller")


def test_shared_leaves_flag_the_shared_parameters_wherever_they_are_in_the_tree():
    import jax

    from neurotrack.description import shared_leaves, shared_values
    from neurotrack.references.paths import Circle
    from neurotrack.references.selected import Selected

    inner = Selected(Circle(), Circle(radius=2.0), 1.0)
    tree = {"a": np.zeros(2), "sel": Selected(inner, Circle(), 0.0), "b": (np.ones(3), None)}
    leaves = jax.tree_util.tree_leaves(tree)
    flags = shared_leaves(tree)
    assert len(flags) == len(leaves) and sum(flags) == 2  # the two picks, and nothing else
    picks = [float(x) for x, s in zip(leaves, flags, strict=True) if s]
    assert sorted(picks) == [0.0, 1.0] and [float(x) for x in shared_values(tree)] == picks
    assert shared_leaves(Circle()) == [False] * len(jax.tree_util.tree_leaves(Circle()))
