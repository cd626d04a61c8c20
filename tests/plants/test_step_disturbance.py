"""The step disturbance a ⊙ H(t − t_s) (``plants.step_disturbance``): absent before t_s, a constant force on the
plant's force coordinates from t_s on (its accelerations affine in a), and exactly nothing at its default a = 0."""

from __future__ import annotations

import numpy as np
import pytest

from neurotrack.description import build
from neurotrack.plants.step_disturbance import step
from neurotrack.registry import kinds, lookup

STEPPED = [k for k in kinds("plant") if "step" in lookup("plant", k).uncertain_keys]


def test_every_paper_plant_can_take_a_step():
    assert {"two-link-arm", "mecanum", "diffdrive", "diffdrive-wheels", "double-pendulum"} <= set(STEPPED)


def test_step_is_zero_before_and_the_amplitude_from_its_time_on():
    a = np.array([1.5, -2.0])
    np.testing.assert_array_equal(step(a, 5.0, np.float64(4.999)), [0.0, 0.0])
    np.testing.assert_array_equal(step(a, 5.0, np.float64(5.0)), a)
    np.testing.assert_array_equal(step(a, 5.0, np.float64(30.0)), a)


def _rates(kind: str, t: float, a: np.ndarray | None = None) -> np.ndarray:
    table = {} if a is None else {"disturbance_step": a, "disturbance_step_time": 5.0}
    plant = build(lookup("plant", kind), table, "plant")
    x = np.asarray(plant.initial_state(), float) + 0.1   # off the rest state: friction and the Coriolis terms act
    u = np.full(len(plant.input_names), 0.3)
    return np.asarray(plant.dynamics(x, u, np.float64(t)), float)


@pytest.mark.parametrize("kind", STEPPED)
def test_a_step_acts_from_its_time_on_as_a_constant_force(kind):
    n = lookup("plant", kind)().n_velocities
    a = np.linspace(0.5, 1.0, n)
    np.testing.assert_array_equal(_rates(kind, 7.0, np.zeros(n)), _rates(kind, 7.0))   # a = 0: exactly nothing
    np.testing.assert_array_equal(_rates(kind, 4.0, a), _rates(kind, 4.0))              # before t_s: nothing
    base = _rates(kind, 7.0)
    once, twice = _rates(kind, 7.0, a) - base, _rates(kind, 7.0, 2 * a) - base
    assert np.max(np.abs(once)) > 1e-3                     # from t_s on it moves the accelerations ...
    np.testing.assert_allclose(twice, 2 * once, rtol=1e-9, atol=1e-12)   # ... in proportion: a force
    flipped = _rates(kind, 7.0, -a) - base
    np.testing.assert_allclose(flipped, -once, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("kind", [k for k in STEPPED if k != "mecanum"])
def test_the_step_adds_to_the_plants_own_disturbance(kind):
    n = lookup("plant", kind)().n_velocities
    a = np.linspace(0.5, 1.0, n)
    plain = build(lookup("plant", kind), {}, "plant")
    stepped = build(lookup("plant", kind), {"disturbance_step": a, "disturbance_step_time": 5.0}, "plant")
    for t, added in ((4.0, 0.0 * a), (7.0, a)):
        np.testing.assert_allclose(np.asarray(stepped.disturbance(np.float64(t))) -
                                   np.asarray(plain.disturbance(np.float64(t))), added, atol=1e-15)
