"""The league's conditions and references: the shipped TOML files, a user's files, and ``NAME:KEY=VALUE,...``.

A condition (``conditions.toml``'s header says the format) changes the truth, the controller's model or any
scenario key, written in the plants' uncertainty roles (``Plant.uncertain_keys``); a reference is a list of
forms, the first one a pair builds with being used (``references.toml``). On the command line::

    --condition heavy:truth.mass.scale=2,truth.inertia.scale=2      roles: (truth|model).ROLE.OP=VALUE
    --condition noisy:sim.mode=sampled,sim.noise_std=0.01          any scenario key
    --condition my-conditions.toml                                 a file in conditions.toml's format
    --reference wide:reference.kind=circle,reference.radius=3,initial=[0,-3,0],t_final=60

Every mistake is a one-line ConfigError naming the condition or reference and the key.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from neurotrack.infra.errors import ConfigError
from neurotrack.infra.textsplit import split_top_level
from neurotrack.scenarios.loader import SECTIONS

ROLES = ("mass", "inertia", "gravity", "viscous", "coulomb", "disturbance", "step", "limit", "initial")
OPS = ("scale", "add", "peak", "add_peak")
TARGETS = ("truth", "model")
PAPER = "paper"
LONG = "long"   # the shipped condition whose runs the drift and weight growth are read on (league.md)


@dataclass(frozen=True)
class RoleChange:
    """One role's change on one target: every key becomes nominal × scale + add + add_peak × P (peak × P)."""

    target: str          # "truth" (the plant) or "model" (the controller's model)
    role: str
    scale: Any = 1.0     # a number or a distribution's text, drawn once per seed
    add: Any = 0.0       # drawn once per element per seed
    peak: float | None = None
    add_peak: float = 0.0

    @property
    def reads_peaks(self) -> bool:
        """Whether the plant's nominal peak P enters it (``peak`` or ``add_peak``)."""
        return self.peak is not None or self.add_peak != 0.0


@dataclass(frozen=True)
class Condition:
    name: str
    about: str
    changes: tuple[RoleChange, ...] = ()
    sets: tuple[tuple[str, Any], ...] = ()   # (dotted scenario key, value or a distribution's text)
    references: tuple[str, ...] = ()         # the references it runs on (none: every one)
    default: bool = True                     # in the league when --conditions does not name the conditions

    @property
    def reads_peaks(self) -> bool:
        """Whether a change of it is scaled by the plant's nominal peaks (``peak``, ``add_peak``)."""
        return any(c.reads_peaks for c in self.changes)


@dataclass(frozen=True)
class ReferenceDef:
    name: str
    about: str
    forms: tuple[dict[str, Any], ...] = ()   # each {"reference": {...}, "initial": [...]?}; none: the paper's
    t_final: float | None = None


@dataclass(frozen=True)
class Catalog:
    conditions: dict[str, Condition]
    references: dict[str, ReferenceDef]
    seeded: Condition = field(default_factory=lambda: Condition("seeded", ""))
    # the references a user named or defined (--references, --reference): each must fit some pair of the league
    asked: frozenset[str] = frozenset()


def shipped() -> Catalog:
    """The conditions and references that ship with neurotrack."""
    root = resources.files("neurotrack.workflows.league")
    conds = tomllib.loads(root.joinpath("conditions.toml").read_text())
    seeded = parse_condition("seeded", conds.pop("seeded", {}), "conditions.toml")
    refs = tomllib.loads(root.joinpath("references.toml").read_text())
    return Catalog({n: parse_condition(n, d, "conditions.toml") for n, d in conds.items()},
                   {n: parse_reference(n, d, "references.toml") for n, d in refs.items()}, seeded)


def parse_condition(name: str, doc: Any, where: str) -> Condition:
    """A condition from its TOML table (``conditions.toml``'s format)."""
    at = f"{where}: condition '{name}'"
    if not isinstance(doc, dict):
        raise ConfigError(f"{at}: expected a table, got {doc!r}")
    unknown = set(doc) - {"about", "set", "references", "default", *TARGETS}
    if unknown:
        raise ConfigError(f"{at}: unknown entries {sorted(unknown)} (known: about, set, truth, model, references, "
                          "default)")
    refs, default = doc.get("references", []), doc.get("default", True)
    if not isinstance(refs, list) or not all(isinstance(r, str) for r in refs):
        raise ConfigError(f"{at}.references: expected a list of reference names, got {refs!r}")
    if not isinstance(default, bool):
        raise ConfigError(f"{at}.default: expected true or false, got {default!r}")
    changes = []
    for target in TARGETS:
        for role, ops in doc.get(target, {}).items():
            changes.append(_role_change(at, target, role, ops))
    sets = doc.get("set", {})
    if not isinstance(sets, dict):
        raise ConfigError(f"{at}.set: expected a table of dotted keys")
    for key in sets:
        _check_key(at, key)
    return Condition(name, str(doc.get("about", "")), tuple(changes), tuple(sets.items()), tuple(refs), default)


def _role_change(at: str, target: str, role: str, ops: Any) -> RoleChange:
    if role not in ROLES:
        raise ConfigError(f"{at}: unknown role '{target}.{role}' (known: {', '.join(ROLES)})")
    if not isinstance(ops, dict) or not ops or set(ops) - set(OPS):
        raise ConfigError(f"{at}: '{target}.{role}' must be a table of {', '.join(OPS)}, got {ops!r}")
    for op in ("peak", "add_peak"):
        if op in ops and not _is_number(ops[op]):
            raise ConfigError(f"{at}: '{target}.{role}.{op}' must be a number, got {ops[op]!r}")
    return RoleChange(target, role, ops.get("scale", 1.0), ops.get("add", 0.0), ops.get("peak"),
                      float(ops.get("add_peak", 0.0)))


def parse_reference(name: str, doc: Any, where: str) -> ReferenceDef:
    at = f"{where}: reference '{name}'"
    if not isinstance(doc, dict) or set(doc) - {"about", "form", "t_final"}:
        raise ConfigError(f"{at}: expected a table of about, t_final and [[form]]s")
    forms = doc.get("form", [])
    if name != PAPER and not forms:
        raise ConfigError(f"{at}: has no [[form]] (only '{PAPER}' is the scenario's own)")
    for f in forms:
        if not isinstance(f, dict) or not isinstance(f.get("reference"), dict) or set(f) - {"reference", "initial"}:
            raise ConfigError(f"{at}: a form is a table with 'reference' (a table) and optionally 'initial'")
    t_final = doc.get("t_final")
    if t_final is not None and (not _is_number(t_final) or t_final <= 0):
        raise ConfigError(f"{at}: t_final must be a positive number of seconds, got {t_final!r}")
    return ReferenceDef(name, str(doc.get("about", "")), tuple(forms), None if t_final is None else float(t_final))


def user_conditions(specs: list[str]) -> dict[str, Condition]:
    """``--condition`` arguments: ``NAME:KEY=VALUE,...`` or a TOML file of conditions."""
    out: dict[str, Condition] = {}
    for spec in specs:
        if spec.endswith(".toml"):
            for name, doc in _read_toml(spec, "--condition").items():
                out[name] = parse_condition(name, doc, spec)
            continue
        name, pairs = _name_and_pairs(spec, "--condition")
        doc: dict[str, Any] = {"about": f"--condition {spec}"}
        for key, value in pairs:
            head, _, rest = key.partition(".")
            if head in TARGETS:
                role, _, op = rest.partition(".")
                if not role or not op:
                    raise ConfigError(f"--condition '{spec}': '{key}' must be {head}.ROLE.OP "
                                      f"(OP one of {', '.join(OPS)})")
                doc.setdefault(head, {}).setdefault(role, {})[op] = value
            else:
                doc.setdefault("set", {})[key] = value
        out[name] = parse_condition(name, doc, "--condition")
    return out


def user_references(specs: list[str]) -> dict[str, ReferenceDef]:
    """``--reference`` arguments: ``NAME:reference.KEY=VALUE,...[,initial=[...]][,t_final=S]`` or a TOML file."""
    out: dict[str, ReferenceDef] = {}
    for spec in specs:
        if spec.endswith(".toml"):
            for name, doc in _read_toml(spec, "--reference").items():
                out[name] = parse_reference(name, doc, spec)
            continue
        name, pairs = _name_and_pairs(spec, "--reference")
        form: dict[str, Any] = {"reference": {}}
        doc: dict[str, Any] = {"about": f"--reference {spec}", "form": [form]}
        for key, value in pairs:
            if key in ("initial", "t_final"):
                (form if key == "initial" else doc)[key] = value
            elif key.startswith("reference.") and key.count(".") == 1:
                form["reference"][key.removeprefix("reference.")] = value
            else:
                raise ConfigError(f"--reference '{spec}': unknown key '{key}' (expected reference.NAME, initial "
                                  "or t_final)")
        if "kind" not in form["reference"]:
            raise ConfigError(f"--reference '{spec}': needs reference.kind")
        out[name] = parse_reference(name, doc, "--reference")
    return out


def _name_and_pairs(spec: str, option: str) -> tuple[str, list[tuple[str, Any]]]:
    name, sep, rest = spec.partition(":")
    name = name.strip()
    if not sep or not name or not rest.strip():
        raise ConfigError(f"{option} '{spec}': expected NAME:KEY=VALUE,KEY=VALUE or a .toml file")
    try:
        parts = split_top_level(rest)
    except ValueError as exc:
        raise ConfigError(f"{option} '{spec}': {exc}") from None
    pairs = []
    for part in parts:
        key, eq, raw = part.partition("=")
        if not eq or not key.strip():
            raise ConfigError(f"{option} '{spec}': '{part}' is not KEY=VALUE")
        pairs.append((key.strip(), _value(raw.strip())))
    return name, pairs


def _value(raw: str) -> Any:
    """A TOML value (numbers, lists, strings); anything else (``choice(0.7, 1.3)``, a bare word) stays text."""
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def _read_toml(path: str, option: str) -> dict[str, Any]:
    try:
        return tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise ConfigError(f"{option} {path}: cannot read it ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{option} {path}: not valid TOML ({exc})") from None


def _check_key(at: str, key: str) -> None:
    section = key.partition(".")[0]
    if section not in SECTIONS or "." not in key:
        raise ConfigError(f"{at}: '{key}' is not a dotted scenario key (sections: {', '.join(SECTIONS)})")


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)
