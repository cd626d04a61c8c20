"""The league's conditions and references: the shipped files parse, a user's additions parse, mistakes are one line."""

from __future__ import annotations

import pytest

from neurotrack.infra.errors import ConfigError
from neurotrack.workflows.league.catalog import ROLES, shipped, user_conditions, user_references
from neurotrack.workflows.league.spec import LeagueSpec, resolve


def test_the_shipped_catalog_has_the_issues_conditions_and_references():
    cat = shipped()
    assert list(cat.conditions) == ["nominal", "payload", "friction", "wrong-model", "disturbance", "sensing",
                                    "saturation", "long"]
    assert [n for n, c in cat.conditions.items() if not c.default] == ["long"]
    assert list(cat.references) == ["paper", "circle", "figure-eight", "varying-speed", "step"]
    assert all(c.about for c in cat.conditions.values())
    assert {ch.role for c in cat.conditions.values() for ch in c.changes} <= set(ROLES)
    assert [ch.role for ch in cat.seeded.changes] == ["initial"]


def test_a_user_condition_in_roles_and_in_scenario_keys():
    got = user_conditions(["heavy:truth.mass.scale=2,truth.inertia.scale=2,sim.noise_std=0.01"])["heavy"]
    assert [(c.target, c.role, c.scale) for c in got.changes] == [("truth", "mass", 2), ("truth", "inertia", 2)]
    assert got.sets == (("sim.noise_std", 0.01),)
    drawn = user_conditions(["odd:model.mass.scale=choice(0.5, 2.0)"])["odd"]
    assert drawn.changes[0].scale == "choice(0.5, 2.0)"


def test_a_user_reference():
    ref = user_references(["wide:reference.kind=circle,reference.radius=3,initial=[0,-3,0],t_final=60"])["wide"]
    assert ref.forms == ({"reference": {"kind": "circle", "radius": 3}, "initial": [0, -3, 0]},)
    assert ref.t_final == 60


@pytest.mark.parametrize(("make", "needle"), [
    (lambda: user_conditions(["nocolon"]), "expected NAME:KEY=VALUE"),
    (lambda: user_conditions(["x:truth.weight.scale=2"]), "unknown role 'truth.weight'"),
    (lambda: user_conditions(["x:truth.mass=2"]), "must be truth.ROLE.OP"),
    (lambda: user_conditions(["x:truth.mass.times=2"]), "must be a table of scale, add, peak, add_peak"),
    (lambda: user_conditions(["x:nosection.key=1"]), "is not a dotted scenario key"),
    (lambda: user_conditions(["/nonexistent/c.toml"]), "cannot read it"),
    (lambda: user_references(["r:reference.radius=3"]), "needs reference.kind"),
    (lambda: user_references(["r:plant.mass=3"]), "unknown key 'plant.mass'"),
    (lambda: resolve(LeagueSpec(conditions=("nominal", "nosuch"))), "--conditions: unknown nosuch"),
    (lambda: resolve(LeagueSpec(references=("nosuch",))), "--references: unknown nosuch"),
    (lambda: resolve(LeagueSpec(seeds=0)), "--seeds: must be at least 1"),
])
def test_mistakes_are_one_line_naming_the_problem(make, needle):
    with pytest.raises(ConfigError) as err:
        make()
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_user_additions_join_the_selection():
    _, conds, refs = resolve(LeagueSpec(conditions=("nominal",), references=("paper",),
                                        user_conditions=("heavy:truth.mass.scale=2",),
                                        user_references=("wide:reference.kind=circle,reference.radius=3",)))
    assert [c.name for c in conds] == ["nominal", "heavy"]
    assert [r.name for r in refs] == ["paper", "wide"]


def test_a_condition_on_references_names_known_ones(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[odd]\nabout = "x"\nreferences = ["nosuch"]\n')
    with pytest.raises(ConfigError, match="condition 'odd': references unknown nosuch"):
        resolve(LeagueSpec(user_conditions=(str(f),)))
    f.write_text('[odd]\nabout = "x"\ndefault = "no"\n')
    with pytest.raises(ConfigError, match="default: expected true or false"):
        resolve(LeagueSpec(user_conditions=(str(f),)))
