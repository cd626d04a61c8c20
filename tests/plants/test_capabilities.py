"""Every registered Mechanical plant: τ linear in θ, the model agrees with the plant's own dynamics, actuation.

The checks loop over the registry, so a plant that declares ``Mechanical`` is checked as soon as it is
registered. ``TRUTH_OFF`` switches off, per kind, what the plant adds to its equations that no model knows
(disturbances; the Mecanum δ and its PWM drive): with it off, the model's inverse dynamics must reproduce
the plant's forward dynamics. Any plant's ``disturbance_amp`` field is set to zero anyway.
"""

from __future__ import annotations

import dataclasses
import inspect

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import neurotrack.plants  # noqa: F401 - registers the bundled plants
from neurotrack.description import build
from neurotrack.plants.capabilities import Mechanical, MotorDriven, Unicycle, capabilities
from neurotrack.plants.torque_limits import TorqueLimited
from neurotrack.registry import kinds, lookup

TRUTH_OFF: dict[str, dict] = {
    "mecanum": {"body_viscous": [0.0, 0.0, 0.0], "friction_viscous": [0.0] * 4, "friction_coulomb": [0.0] * 4,
                "drive": "linear"},
}
FULLY_ACTUATED = {"double-pendulum": True, "mecanum": True, "diffdrive": False, "diffdrive-wheels": False}
CAPABILITIES = {
    "double-pendulum": ("mechanical",),
    "diffdrive": ("mechanical", "nonholonomic", "unicycle"),
    "diffdrive-wheels": ("mechanical", "nonholonomic", "unicycle"),
    "mecanum": ("mechanical", "nonholonomic", "motor-driven"),
}
MECHANICAL = [k for k in kinds("plant") if issubclass(lookup("plant", k), Mechanical)]
UNICYCLE = [k for k in MECHANICAL if issubclass(lookup("plant", k), Unicycle)]
N_POINTS = 4


def model_plant(kind: str):
    """The plant with everything outside its model switched off."""
    cls = lookup("plant", kind)
    table = dict(TRUTH_OFF.get(kind, {}))
    for f in dataclasses.fields(cls):
        if f.name == "disturbance_amp" and f.name not in table:
            table[f.name] = np.zeros_like(np.asarray(f.default, float)).tolist()
    return build(cls, table, "plant")


def random_points(plant, seed: int):
    """(x, u) pairs near the plant's initial state: random coordinates, rates and inputs."""
    rng = np.random.default_rng(seed)
    x0 = np.asarray(plant.initial_state(), float)
    n_u = len(plant.input_names)
    for _ in range(N_POINTS):
        yield jnp.asarray(x0 + rng.normal(scale=1.0, size=x0.shape)), jnp.asarray(rng.normal(scale=2.0, size=n_u))


def rate_of(plant, x, xdot):
    """(q̇, ν̇) along ẋ: the tangent of ``coordinates`` (the plant's state layout, whatever it is)."""
    return jax.jvp(plant.coordinates, (x,), (xdot,))[1]


def closed_form_mass(plant, q):
    """The plant's own ``mass_matrix`` (with or without q), or None where it has none."""
    fn = getattr(plant, "mass_matrix", None)
    if fn is None:
        return None
    n = len(inspect.signature(fn).parameters)
    return fn() if n == 0 else fn(q) if n == 1 else None


def assert_close(a, b, rtol=1e-10):
    a, b = np.asarray(a), np.asarray(b)
    np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * max(1.0, float(np.max(np.abs(b), initial=0.0))))


def test_the_known_plants_are_mechanical():
    assert {"double-pendulum", "diffdrive", "diffdrive-wheels", "mecanum"} <= set(MECHANICAL)
    for kind, caps in CAPABILITIES.items():
        assert capabilities(model_plant(kind)) == caps, kind


@pytest.mark.parametrize("kind", MECHANICAL)
def test_names_and_layout(kind):
    plant = model_plant(kind)
    theta = np.asarray(plant.base_parameters())
    assert theta.ndim == 1 and len(plant.base_parameter_names) == theta.size
    assert len(set(plant.base_parameter_names)) == theta.size
    x = plant.initial_state()
    q, nu = plant.coordinates(x)
    assert q.shape == (plant.n_coordinates,) and nu.shape == (plant.n_velocities,)
    mq, mnu = plant.measured(plant.measure(x))
    np.testing.assert_array_equal(mq, q)
    np.testing.assert_array_equal(mnu, nu)
    assert plant.input_matrix(q).shape == (plant.n_velocities, len(plant.input_names))


@pytest.mark.parametrize("kind", MECHANICAL)
def test_torque_is_linear_in_theta_and_the_regressor_reproduces_it(kind):
    plant = model_plant(kind)
    theta = jnp.asarray(plant.base_parameters(), float)
    rng = np.random.default_rng(1)
    for x, _ in random_points(plant, 2):
        q, nu = plant.coordinates(x)
        nudot = jnp.asarray(rng.normal(size=plant.n_velocities))
        hess = jax.hessian(lambda th, q=q, nu=nu, nudot=nudot: plant.inverse_dynamics(q, nu, nudot, th))(theta)
        assert hess.shape == (plant.n_velocities, theta.size, theta.size)
        np.testing.assert_allclose(np.asarray(hess), 0.0, atol=1e-12)
        tau = plant.inverse_dynamics(q, nu, nudot)
        Y = plant.regressor(q, nu, nudot)
        assert Y.shape == (plant.n_velocities, theta.size)
        assert_close(Y @ theta, tau, rtol=1e-12)
        # and at another θ: Y does not depend on it
        other = theta * jnp.asarray(rng.uniform(0.5, 1.5, size=theta.size))
        assert_close(Y @ other, plant.inverse_dynamics(q, nu, nudot, other), rtol=1e-12)


@pytest.mark.parametrize("kind", MECHANICAL)
def test_inverse_dynamics_agrees_with_the_plants_dynamics(kind):
    plant = model_plant(kind)
    for x, u in random_points(plant, 3):
        q, nu = plant.coordinates(x)
        _, nudot = rate_of(plant, x, plant.dynamics(x, u, jnp.asarray(0.7)))
        assert_close(plant.inverse_dynamics(q, nu, nudot), plant.input_matrix(q) @ u)
        # and the other way: the model's forward dynamics under B u
        assert_close(plant.forward_acceleration(q, nu, plant.input_matrix(q) @ u), nudot)


@pytest.mark.parametrize("kind", MECHANICAL)
def test_inertia_matrix_is_spd_and_the_closed_form(kind):
    plant = model_plant(kind)
    for x, _ in random_points(plant, 4):
        q = plant.coordinates(x)[0]
        M = np.asarray(plant.inertia_matrix(q))
        assert M.shape == (plant.n_velocities, plant.n_velocities)
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * np.max(np.abs(M)))
        assert np.all(np.linalg.eigvalsh(M) > 0)
        closed = closed_form_mass(plant, q)
        if closed is not None:
            assert_close(M, closed, rtol=1e-12)
        # g(q) + C(q, ν)ν + F(ν) split as the mixin says
        nu = plant.coordinates(x)[1]
        assert_close(plant.bias_force(q, nu), plant.inverse_dynamics(q, nu, jnp.zeros(plant.n_velocities)))
        assert_close(plant.gravity_force(q), plant.inverse_dynamics(q, jnp.zeros_like(nu), jnp.zeros_like(nu)))


@pytest.mark.parametrize("kind", MECHANICAL)
def test_input_rank_and_input_for(kind):
    plant = model_plant(kind)
    assert (plant.input_rank() == plant.n_velocities) == plant.full_input_rank
    assert plant.velocity_actuated == plant.full_input_rank
    if not plant.velocity_actuated:
        return
    rng = np.random.default_rng(5)
    for x, _ in random_points(plant, 6):
        q = plant.coordinates(x)[0]
        f = jnp.asarray(rng.normal(scale=3.0, size=plant.n_velocities))
        u = plant.input_for(q, f)
        assert u.shape == (len(plant.input_names),)
        assert_close(plant.input_matrix(q) @ u, f)
        # the least-norm input: what the generic pseudo-inverse gives
        assert_close(u, np.linalg.pinv(np.asarray(plant.input_matrix(q))) @ np.asarray(f))


@pytest.mark.parametrize("kind", sorted(set(FULLY_ACTUATED) & set(MECHANICAL)))
def test_actuation(kind):
    plant = model_plant(kind)
    assert plant.fully_actuated is FULLY_ACTUATED[kind]
    n_u, n_q = len(plant.input_names), plant.n_coordinates
    word = "fully actuated" if FULLY_ACTUATED[kind] else "nonholonomic"
    assert plant.actuation_summary() == f"{word} with {n_u} inputs for {n_q} coordinates"


def test_diffdrive_actuation_summary():
    assert model_plant("diffdrive").actuation_summary() == "nonholonomic with 2 inputs for 3 coordinates"


@pytest.mark.parametrize("kind", UNICYCLE)
def test_unicycle_twist_and_kinematics(kind):
    plant = model_plant(kind)
    for x, u in random_points(plant, 7):
        q, nu = plant.coordinates(x)
        assert_close(plant.velocity_from_twist(plant.body_twist(nu)), nu, rtol=1e-12)
        assert_close(plant.body_twist(plant.velocity_from_twist(nu)), nu, rtol=1e-12)
        qdot, _ = rate_of(plant, x, plant.dynamics(x, u, jnp.asarray(0.3)))
        assert_close(plant.kinematics_matrix(q) @ nu, qdot, rtol=1e-12)
        # the unicycle: the pose moves along its heading at v and turns at ω
        v, omega = np.asarray(plant.body_twist(nu))
        assert_close(qdot, [v * np.cos(q[2]), v * np.sin(q[2]), omega], rtol=1e-12)


def test_mecanum_kinematics_and_linear_drive():
    """S = I (ν is the world-frame ξ̇), and the linear drive is B u − D ξ̇ exactly (the model's F)."""
    plant = model_plant("mecanum")
    assert isinstance(plant, MotorDriven) and plant.command_unit == "V"
    for x, u in random_points(plant, 8):
        q, nu = plant.coordinates(x)
        qdot, _ = rate_of(plant, x, plant.dynamics(x, u, jnp.asarray(0.0)))
        assert_close(plant.kinematics_matrix(q) @ nu, qdot, rtol=1e-14)
        theta = plant.base_parameters()
        assert_close(plant.drive_force(x, u), plant.input_matrix(q) @ u - plant.friction_force(nu, theta))
        np.testing.assert_allclose(plant.inertia_matrix(q), plant.mass_matrix(), rtol=1e-13)
        assert_close(plant.bias_force(q, nu) - plant.friction_force(nu, theta),
                     plant.coriolis(nu[2]) @ nu, rtol=1e-12)


def test_a_plant_that_declares_a_capability_it_does_not_write_is_refused_when_it_is_registered() -> None:
    """As Drake refuses a plant that is not what a controller needs, the registry refuses a class whose
    declaration is inconsistent, with one line naming what is wrong (before any scenario is built)."""
    import pytest

    from neurotrack.description import param, system
    from neurotrack.plants.base import Plant
    from neurotrack.registry import register

    @system
    class Half(Mechanical, Plant):
        mass: float = param(1.0)
        coordinate_names = ("q",)
        velocity_names = ("dq",)

    with pytest.raises(TypeError, match="plant 'half': declares capabilities without writing coordinates, "
                                        "measured, base_parameters, rigid_body_force, input_matrix"):
        register("plant", "half")(Half)

    @system
    class Misnamed(Half):
        theta_keys = ("mass", "length")

    with pytest.raises(TypeError, match="plant 'misnamed': theta_keys names length, not fields of the plant"):
        register("plant", "misnamed")(Misnamed)
    assert "half" not in kinds("plant") and "misnamed" not in kinds("plant")


ENCODED = [k for k in kinds("plant") if issubclass(lookup("plant", k), MotorDriven)
           and lookup("plant", k).actuator_names]


def test_the_mecanum_robot_offers_the_actuator_space_task():
    assert ENCODED == ["mecanum"]
    assert lookup("plant", "mecanum").actuator_names == ("w1", "w2", "w3", "w4")


@pytest.mark.parametrize("kind", ENCODED)
def test_actuator_rates_are_the_encoders_and_conjugate_to_the_inputs(kind):
    """ω = Jₐ(q)ν is what the encoders measure, and the power of the commands is Σ k_i u_i ω_i: B(q)ᵀν = Kω
    with K diagonal and the same at every point (virtual work through the transmission)."""
    plant = model_plant(kind)
    gains = []
    for x, _ in random_points(plant, 11):
        q, nu = plant.coordinates(x)
        w = np.asarray(plant.actuator_rates(q, nu))
        assert w.shape == (plant.n_actuators,) == (len(plant.input_names),)
        assert_close(plant.measured_actuator_rates(plant.measure(x)), w, rtol=1e-14)
        gains.append(np.asarray(plant.input_matrix(q)).T @ np.asarray(nu) / w)
    assert_close(gains, np.broadcast_to(gains[0], np.shape(gains)), rtol=1e-10)


@pytest.mark.parametrize("kind", ENCODED)
def test_actuator_model_keys_are_what_actuator_rates_read(kind):
    """``actuator_model_keys`` name the fields ``actuator_rates`` reads (the model of a per-actuator law)."""
    plant = model_plant(kind)
    x = next(random_points(plant, 12))[0]
    q, nu = plant.coordinates(x)
    reads = set()
    for f in dataclasses.fields(plant):
        value = getattr(plant, f.name)
        if f.metadata.get("static", False) or not np.issubdtype(np.asarray(value).dtype, np.floating):
            continue
        value = jnp.asarray(value, float)
        tangent = jax.jvp(lambda v, name=f.name: dataclasses.replace(plant, **{name: v}).actuator_rates(q, nu),
                          (value,), (jnp.ones_like(value),))[1]
        if float(jnp.max(jnp.abs(tangent))) > 0:
            reads.add(f.name)
    assert reads == set(type(plant).actuator_model_keys)


def test_a_plant_that_names_encoders_without_writing_their_rates_is_refused() -> None:
    from neurotrack.description import system
    from neurotrack.registry import register

    mecanum = lookup("plant", "mecanum")

    @system
    class Encoders(mecanum):
        pass

    Encoders.actuator_rates = MotorDriven.actuator_rates
    with pytest.raises(TypeError, match="plant 'encoders': declares capabilities without writing actuator_rates"):
        register("plant", "encoders")(Encoders)

    @system
    class Misnamed(mecanum):
        actuator_model_keys = ("wheel_radius", "track")

    with pytest.raises(TypeError, match="plant 'misnamed-encoders': actuator_model_keys names track, not fields"):
        register("plant", "misnamed-encoders")(Misnamed)
    assert "encoders" not in kinds("plant") and "misnamed-encoders" not in kinds("plant")


# finite limits where a plant's defaults have none, so that what saturate reads shows in its derivative
LIMITED = {kind: {"torque_limit": [5.0, 5.0]} for kind in kinds("plant")
           if issubclass(lookup("plant", kind), TorqueLimited)}


@pytest.mark.parametrize("kind", kinds("plant"))
def test_limit_keys_are_what_saturate_reads(kind):
    """``limit_keys`` name the fields ``saturate`` reads (a law's anti-windup reads them of its model)."""
    cls = lookup("plant", kind)
    plant = build(cls, LIMITED.get(kind, {}), "plant")
    u = jnp.asarray(np.linspace(-1e6, 1e6, len(plant.input_names)))
    reads = set()
    for f in dataclasses.fields(plant):
        value = getattr(plant, f.name)
        if f.metadata.get("static", False) or not np.issubdtype(np.asarray(value).dtype, np.floating):
            continue
        value = jnp.asarray(value, float)
        tangent = jax.jvp(lambda v, name=f.name: dataclasses.replace(plant, **{name: v}).saturate(u),
                          (value,), (jnp.ones_like(value),))[1]
        if float(jnp.max(jnp.abs(tangent))) > 0:
            reads.add(f.name)
    assert reads == set(cls.limit_keys), kind
    assert bool(cls.limit_keys) == bool(plant.input_limits()), kind


def test_a_replay_hands_the_encoders_what_the_log_says():
    """``with_measured_actuator_rates`` is the inverse of ``measured_actuator_rates``: a logged run's speeds,
    put into a measurement, are what a per-actuator law reads (the firmware replay, workflows/explog)."""
    import numpy as np

    from neurotrack.description import build
    from neurotrack.registry import kinds, lookup

    for kind in kinds("plant"):
        cls = lookup("plant", kind)
        if not getattr(cls, "actuator_names", ()):
            continue
        plant = build(cls, {}, "plant")
        y = plant.measure(plant.initial_state())
        rates = np.arange(1.0, len(cls.actuator_names) + 1.0)
        y2 = plant.with_measured_actuator_rates(y, rates)
        np.testing.assert_array_equal(plant.measured_actuator_rates(y2), rates)
        assert set(y2) == set(y)
