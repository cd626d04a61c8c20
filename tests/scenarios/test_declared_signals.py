"""Every column a run records is declared where it is produced (issue 22): the engine, the reference and each
controller declare role and unit, and the declared set is exactly what is recorded — on every bundled scenario
and every valid (law, plant) pair. The names are traced for their shapes only (``ClosedLoop.signal_names``:
``jax.eval_shape``, nothing runs)."""

from __future__ import annotations

import re

import pytest

import neurotrack.plants  # noqa: F401  (the bundled plants register themselves)
from neurotrack.scenarios import list_scenarios, load_scenario
from neurotrack.scenarios.loader import apply_overrides, build_scenario, bundled_scenarios, read_scenario
from neurotrack.scenarios.pairs import pair_table
from neurotrack.signals import COLUMN_ROLES, COUNT, MIXED

VALID = [p for p in pair_table() if p.ok and p.scenario is not None]

# an SI-ish unit: products (by a space) of base symbols with an optional power, over at most one "/" of them
_BASE = r"(?:m|s|rad|N|V|A|kg|J|W)(?:\^-?\d)?"
_PRODUCT = rf"{_BASE}(?: {_BASE})*"
UNIT = re.compile(rf"^(?:1|{_PRODUCT})(?:/{_PRODUCT})?(?: s)?$")


def known_unit(unit: str) -> bool:
    """``"m"``, ``"rad/s"``, ``"N m"``, ``"kg m^2"``, ``"N s/m"``, ``"rad/s s"``, ``"1/s"``; ``"1"``, ``"count"``,
    ``"mixed"``; never ``""``."""
    return unit in ("1", COUNT, MIXED) or bool(UNIT.match(unit))


def _pair_loop(plant: str, controller: str, scenario: str):
    doc = apply_overrides(read_scenario(bundled_scenarios()[scenario]), [("controller.kind", controller)])
    doc.pop("tune", None)
    doc.pop("variants", None)
    return build_scenario(doc, source=scenario).loop


def _check(loop, where: str) -> None:
    recorded, declared = set(loop.signal_names()), loop.columns()
    assert sorted(recorded - set(declared)) == [], f"{where}: recorded, not declared"
    assert sorted(set(declared) - recorded) == [], f"{where}: declared, not recorded"
    assert {s.role for s in declared.values()} <= set(COLUMN_ROLES), where
    errors = declared.errors()
    assert tuple(errors) == tuple(loop.plant.tracked_names), where      # the tracked errors are declared ones
    assert all(declared[e].unit == loop.plant.signals().unit(n) for n, e in errors.items()), where


@pytest.mark.parametrize("name", sorted(n for n, _ in list_scenarios()))
def test_a_bundled_scenario_declares_exactly_what_it_records(name):
    _check(load_scenario(name).loop, name)


@pytest.mark.parametrize("pair", VALID, ids=lambda p: f"{p.controller}-on-{p.plant}")
def test_every_valid_pair_declares_exactly_what_it_records(pair):
    _check(_pair_loop(pair.plant, pair.controller, pair.scenario), f"{pair.controller} on {pair.plant}")


@pytest.mark.parametrize("pair", VALID, ids=lambda p: f"{p.controller}-on-{p.plant}")
def test_every_declared_unit_is_a_known_one(pair):
    columns = _pair_loop(pair.plant, pair.controller, pair.scenario).columns()
    unknown = {n: s.unit for n, s in columns.items() if not known_unit(s.unit)}
    assert unknown == {}


@pytest.mark.parametrize("name", sorted(n for n, _ in list_scenarios()))
def test_every_declared_unit_of_a_bundled_scenario_is_a_known_one(name):
    columns = load_scenario(name).loop.columns()
    assert {n: s.unit for n, s in columns.items() if not known_unit(s.unit)} == {}


def test_the_unit_pattern_refuses_what_is_no_unit():
    assert all(map(known_unit, ("m", "rad/s", "N m", "kg m^2", "N s/m", "rad/s s", "1/s", "m/s^2", "count")))
    assert not any(map(known_unit, ("", "metres", "N m /s", "rad//s")))


def test_a_controller_that_records_an_undeclared_signal_is_caught():
    """The check above fails on a law whose declaration misses what it records (and on one that declares more)."""
    import dataclasses

    loop = load_scenario("arm-computed-torque").loop
    law = loop.controller
    fewer = type("Fewer", (type(law),), {"declared_signals": lambda self: type(law).declared_signals(self)[1:]})
    more = type("More", (type(law),), {"declared_signals": lambda self: (
        *type(law).declared_signals(self), dataclasses.replace(type(law).declared_signals(self)[0], name="ghost"))})
    for cls in (fewer, more):
        bad = dataclasses.replace(loop, controller=cls(**{f.name: getattr(law, f.name)
                                                          for f in dataclasses.fields(law) if f.init}))
        with pytest.raises(AssertionError, match="not declared|not recorded"):
            _check(bad, cls.__name__)
