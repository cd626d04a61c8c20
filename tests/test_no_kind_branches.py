"""Nothing above the models layer branches on a plant's kind: what differs between plants is declared on the
plant classes (capabilities, ``drawing()``, ``message_layout``, ``log_replay``), never looked up by name."""

from __future__ import annotations

import re
from pathlib import Path

import neurotrack
import neurotrack.plants  # noqa: F401  (registers the plant kinds)
from neurotrack.registry import kinds, lookup

SRC = Path(neurotrack.__file__).parent
ABOVE_MODELS = ("sim", "scenarios", "workflows", "commands", "runtime", "envs")

def _branches() -> re.Pattern[str]:
    """A comparison with, or a table keyed by, a registered plant kind's string."""
    registered = sorted(kinds("plant"), key=len, reverse=True)  # longest first: diffdrive-wheels before diffdrive
    assert registered, "no plant kinds registered"
    plant_kinds = "|".join(re.escape(k) for k in registered)
    return re.compile(rf"""(==|!=|\bin\b|\bcase\b)\s*\(?\s*["']({plant_kinds})["']|["']({plant_kinds})["']\s*:""")


def _files() -> list[Path]:
    above = [p for d in ABOVE_MODELS for p in sorted((SRC / d).rglob("*.py"))]
    return [*above, *sorted(SRC.glob("*.py"))]  # the core modules at the top of the package (plotting, runner, …)


def test_no_layer_above_the_models_branches_on_a_plant_kind() -> None:
    branch = _branches()
    found = []
    for path in _files():
        rel = path.relative_to(SRC).as_posix()
        for n, text in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            found += [f"{rel}:{n}: {m.group(0)}" for m in branch.finditer(text)]
    assert found == [], "branches on a plant kind above the models layer:\n" + "\n".join(found)


def test_the_pattern_sees_the_branches_it_is_for() -> None:
    branch = _branches()
    for text in ('if plant.kind != "mecanum":', "if kind == 'double-pendulum'", 'if k in ("diffdrive", "x")',
                 'case "dnn-plant":', 'TABLE = {"diffdrive-wheels": 1}'):
        assert branch.search(text), text
    for text in ('Outline("mecanum-body", keys)', 'register("plant", "mecanum")', 'f"not a {kind}"'):
        assert not branch.search(text), text


def _plant_specific_modules() -> set[str]:
    """The modules of the registered plants and those named after one (``plants.mecanum``, ``tasks.mecanum_ik``:
    a robot's own equations), under ``plants/`` and ``tasks/``."""
    stems = {k.replace("-", "_") for k in kinds("plant")}
    own = {lookup("plant", k).__module__ for k in kinds("plant")}
    named = {f"neurotrack.{d}.{p.stem}" for d in ("plants", "tasks") for p in (SRC / d).glob("*.py")
             if any(p.stem == s or p.stem.startswith(s + "_") for s in stems)}
    return {m for m in own | named if m.startswith("neurotrack.")}


def test_the_laws_import_no_plant_and_name_no_plant_kind() -> None:
    """A law reads its model through the capabilities (``plants.capabilities``, the tasks): it imports no
    plant's module nor a robot's own kinematics, and no string in it is a plant kind."""
    import ast

    specific = _plant_specific_modules()
    assert {"neurotrack.plants.mecanum", "neurotrack.tasks.mecanum_ik", "neurotrack.plants.two_link_arm"} <= specific
    registered = set(kinds("plant"))
    found = []
    for path in sorted((SRC / "controllers").rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module:
                mods = {node.module, *(f"{node.module}.{a.name}" for a in node.names)}
            elif isinstance(node, ast.Import):
                mods = {a.name for a in node.names}
            else:
                mods = set()
            found += [f"{rel}:{node.lineno}: imports {m}" for m in sorted(mods & specific)]
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in registered:
                found.append(f"{rel}:{node.lineno}: names the plant kind '{node.value}'")
    assert found == [], "plant-specific code in the laws:\n" + "\n".join(found)
