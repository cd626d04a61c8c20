"""Every controller sees the plant only through its measurement and its own model (controller.model).

For every bundled scenario, with the state held fixed: the controller's output u and state rate have zero
derivative with respect to every parameter of the true plant that the measurement does not depend on,
and with respect to every parameter of its model that it does not declare in ``model_keys``; so does its
initial state. A law that read the truth (as p̂(0) = 0.6·p_true once did) fails here.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from neurotrack.description import configurable
from neurotrack.references.base import RefView
from neurotrack.scenarios import list_scenarios, load_scenario
from neurotrack.scenarios.pairs import pair_table

SCENARIOS = [name for name, _ in list_scenarios() if not name.endswith("-tuned")]  # -tuned: the base's law, other gains


def _pairs() -> list[tuple[str, str]]:
    """Every law on one plant of each kind it drives (a unicycle, a motor-driven platform, a torque-driven
    plant: the law's code paths differ by capability, not by plant), from the plant's bundled scenario."""
    from neurotrack.plants.capabilities import MotorDriven, Unicycle
    from neurotrack.registry import lookup

    seen, out = set(), []
    for p in pair_table():
        if not (p.ok and p.scenario is not None):
            continue
        cls = lookup("plant", p.plant)
        key = (p.controller, issubclass(cls, Unicycle), issubclass(cls, MotorDriven))
        if key not in seen:
            seen.add(key)
            out.append((p.scenario, p.controller))
    return out


PAIRS = _pairs()


def _loop(case: str | tuple[str, str]):
    if isinstance(case, str):
        return load_scenario(case).loop
    scenario, law = case
    return load_scenario(scenario, [("controller.kind", law)]).loop


CASES = [*SCENARIOS, *[pytest.param(pair, marks=pytest.mark.slow, id=f"{pair[1]}@{pair[0]}") for pair in PAIRS]]


def _leaves(desc) -> dict[str, jax.Array]:
    """The numeric parameters of a description by field name (the leaves derivatives are taken by)."""
    import dataclasses

    return {f.name: jnp.asarray(getattr(desc, f.name), float) for f in dataclasses.fields(desc)
            if configurable(f) and not f.metadata.get("static", False)
            and np.issubdtype(np.asarray(getattr(desc, f.name)).dtype, np.floating)}


def _with(desc, values: dict[str, jax.Array]):
    import dataclasses

    return dataclasses.replace(desc, **values)


def _derivatives(fn, params: dict[str, jax.Array]) -> dict[str, float]:
    """max |∂fn/∂p| over fn's outputs and p's elements, for each parameter p: the Jacobian in forward mode, in
    one compiled program (one trace of the law; op by op, one jvp a parameter, it took minutes a file). A
    parameter fn does not read gets a zero column; a NaN one (0 · ∞ in a chain rule) reads as nonzero: a
    spurious failure, never a missed read."""
    @jax.jit
    def every(params):
        jac = jax.jacfwd(fn)(params)
        cols = jax.tree_util.tree_leaves(jac, is_leaf=lambda x: isinstance(x, dict) and x.keys() == params.keys())
        return {name: jnp.max(jnp.stack([jnp.max(jnp.abs(c[name]), initial=0.0) for c in cols]), initial=0.0)
                for name in params}

    return {name: float(v) for name, v in every(params).items()}


def _state_and_time(loop):
    s = loop.initial_state()
    # away from t = 0 and off the initial pose, where some laws are degenerate
    s = jax.tree_util.tree_map(lambda a: jnp.asarray(a, float) * 1.01 + 0.01, s)
    return s, jnp.asarray(0.37)


@pytest.mark.parametrize("name", CASES)
def test_the_law_sees_the_truth_only_through_the_measurement(name):
    loop = _loop(name)
    s, t = _state_and_time(loop)
    truth = _leaves(loop.plant)

    def measured(p):  # what a sensor reports: now, and at the start (the controller's first measurement)
        plant = _with(loop.plant, p)
        return plant.measure(s["plant"]), plant.measure(plant.initial_state())

    def law(p):
        plant = _with(loop.plant, p)
        ctrl = loop.controller.with_model(plant) if loop.controller.reads_truth else loop.controller
        y = plant.measure(s["plant"])
        u, cdot, _ = ctrl.step(s["ctrl"], y, RefView(loop.reference, s["ref"], t))
        c0 = ctrl.initial_state(plant.measure(plant.initial_state()))
        return u, cdot, c0

    sensed = _derivatives(measured, truth)
    reads = _derivatives(law, truth)
    unsensed = [k for k, v in sensed.items() if v == 0.0]
    assert unsensed, "every plant parameter reaches the measurement: nothing to check"
    leaked = {k: reads[k] for k in unsensed if reads[k] != 0.0}
    if loop.controller.reads_truth:  # the oracle, known by its flag: it must read the truth, or it is no oracle
        assert leaked, f"{name}: {loop.controller.kind} declares reads_truth but reads none of the plant"
        return
    assert not leaked, f"{name}: the controller reads true parameters it cannot measure: {leaked}"


@pytest.mark.parametrize("name", CASES)
def test_the_law_reads_of_its_model_only_what_it_declares(name):
    loop = _loop(name)
    ctrl = loop.controller
    s, t = _state_and_time(loop)
    belief = _leaves(ctrl.model)
    declared = set(ctrl.model_keys_for(loop.plant))
    y = loop.plant.measure(s["plant"])

    def law(p):
        c = ctrl.with_model(_with(ctrl.model, p))
        u, cdot, _ = c.step(s["ctrl"], y, RefView(loop.reference, s["ref"], t))
        return u, cdot, c.initial_state(y)

    reads = _derivatives(law, belief)
    undeclared = {k: v for k, v in reads.items() if v != 0.0 and k not in declared}
    assert not undeclared, f"{name}: the law reads model parameters it does not declare: {undeclared}"
    assert all(k in belief for k in declared), f"{name}: model_keys names a non-numeric or unknown parameter"
    if declared:  # and it does read what it declares (else the declaration is stale)
        assert any(reads[k] != 0.0 for k in declared), f"{name}: reads none of its declared model_keys"


def test_truth_and_belief_are_set_apart():
    robot = load_scenario("mecanum-tlnac", ["plant.K_a=0.02"])
    belief = load_scenario("mecanum-tlnac", ["controller.model.K_a=0.02"])
    nominal = load_scenario("mecanum-tlnac")
    assert float(robot.loop.plant.K_a) == 0.02 and float(robot.loop.controller.model.K_a) == 0.0134
    assert float(belief.loop.plant.K_a) == 0.0134 and float(belief.loop.controller.model.K_a) == 0.02
    assert robot.table["controller"]["model"]["K_a"] == 0.0134 and belief.table["plant"]["K_a"] == 0.0134
    s, t = _state_and_time(nominal.loop)

    def u(sc):
        lp = sc.loop
        return lp.controller.step(s["ctrl"], lp.plant.measure(s["plant"]), RefView(lp.reference, s["ref"], t))[0]

    np.testing.assert_array_equal(u(robot), u(nominal))              # a stronger motor: same command
    np.testing.assert_allclose(u(belief), u(nominal) * 0.0134 / 0.02, rtol=1e-12)  # believed stronger: less


def test_the_resolved_scenario_keeps_the_belief():
    from neurotrack.scenarios.loader import build_scenario

    sc = load_scenario("wmr-torque-rbf", ["plant.mass_platform=40"])
    import tomllib

    again = build_scenario(tomllib.loads(sc.to_toml()))
    assert float(again.loop.plant.mass_platform) == 40.0
    assert float(again.loop.controller.model.mass_platform) == 30.0


def test_a_model_key_the_law_does_not_read_is_refused():
    from neurotrack.infra.errors import ConfigError

    with pytest.raises(ConfigError, match=r"controller\.model\.mass: not part of the controller's model"):
        load_scenario("wmr-mlp-computed-torque", ["controller.model.mass=13"])
    with pytest.raises(ConfigError, match=r"controller\.model\.wheel_radius: must be positive"):
        load_scenario("wmr-mlp-computed-torque", ["controller.model.wheel_radius=-1"])
