"""Every plant's uncertainty roles (``Plant.uncertain_keys``, what the league's conditions move) name real
parameters of the plant, of the shape the role means."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from neurotrack.description import build
from neurotrack.registry import kinds, lookup
from neurotrack.workflows.league.catalog import ROLES

PLANTS = [k for k in kinds("plant") if lookup("plant", k).uncertain_keys]


def test_every_paper_plant_declares_its_roles():
    assert {"two-link-arm", "mecanum", "diffdrive", "diffdrive-wheels", "double-pendulum"} <= set(PLANTS)


@pytest.mark.parametrize("kind", PLANTS)
def test_roles_name_real_parameters_of_the_right_shape(kind):
    cls = lookup("plant", kind)
    plant = build(cls, {}, "plant")
    fields = {f.name for f in dataclasses.fields(cls)}
    roles = cls.uncertain_keys
    assert set(roles) <= set(ROLES)
    for role, keys in roles.items():
        assert keys and set(keys) <= fields, (role, keys)
    for role in ("disturbance", "step"):  # one amplitude per force coordinate
        if role in roles:
            assert np.shape(getattr(plant, roles[role][0])) == (plant.n_velocities,), role
    if "initial" in roles:      # the initial coordinates
        assert np.shape(getattr(plant, roles["initial"][0])) == (len(plant.coordinate_names),)
    if "limit" in roles:        # what input_limits reads
        assert set(roles["limit"]) <= set(cls.limit_keys)
    for role in ("mass", "inertia", "gravity", "viscous", "coulomb"):
        for key in roles.get(role, ()):
            assert np.all(np.asarray(getattr(plant, key), float) >= 0), (role, key)
