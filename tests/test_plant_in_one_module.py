"""Adding a plant is one module and one TOML: the two-link arm is named nowhere else under src/ (but in the
scenarios that run it: other laws on the arm), and no layer above the models branches on a plant's kind."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import neurotrack

SRC = Path(neurotrack.__file__).parent
ARM_FILES = {SRC / "plants" / "two_link_arm.py", SRC / "scenarios" / "arm-mlp-lewis.toml"}
# generated data that names every robot: the league's tuned gains (``neurotrack league --tune`` writes it whole)
GENERATED = {SRC / "workflows" / "league" / "tuned.toml"}
ABOVE_MODELS = ("sim", "scenarios", "workflows", "commands", "runtime", "envs")


def runs_the_arm(p: Path) -> bool:
    """A bundled scenario of the arm (another law on it): it names the arm by running it."""
    return p.parent == SRC / "scenarios" and p.suffix == ".toml" and \
        tomllib.loads(p.read_text(encoding="utf-8")).get("plant", {}).get("kind") == "two-link-arm"


def test_the_arm_lives_in_one_module_and_one_toml() -> None:
    names = re.compile(r"two[-_ ]link[-_ ]arm|TwoLinkArm|arm-mlp-lewis", re.IGNORECASE)
    naming = sorted(str(p.relative_to(SRC)) for p in SRC.rglob("*") if p.is_file() and p.suffix in (".py", ".toml")
                    and p not in ARM_FILES | GENERATED and not runs_the_arm(p)
                    and names.search(p.read_text(encoding="utf-8")))
    assert naming == []
    assert all(p.exists() for p in ARM_FILES)


def test_the_new_layers_do_not_branch_on_a_plant_kind() -> None:
    """The tasks, the requirements and the pair matrix read capabilities only."""
    from neurotrack.registry import kinds

    plant_kinds = "|".join(re.escape(k) for k in kinds("plant"))
    branch = re.compile(rf"""(==|!=|\bin\b|case)\s*\(?\s*["']({plant_kinds})["']""")
    files = [*(SRC / "tasks").glob("*.py"), SRC / "controllers" / "requirements.py",
             SRC / "plants" / "capabilities.py", SRC / "scenarios" / "pairs.py"]
    found = [f"{p.name}: {m.group(0)}" for p in files for m in branch.finditer(p.read_text(encoding="utf-8"))]
    assert found == []
