"""Who plays in the league: every valid (controller × robot) pair, as it runs.

A *robot* is a plant as a paper built it: each distinct [plant] table of the bundled scenarios (the two
differential drives of the MLP and dynamic-NN papers are two robots, 10 kg with a 1 m axle and 11.6 kg with a
10 cm one). It is named by its plant kind, with its first scenario's name where two robots share a kind
(``diffdrive:wmr-dnn-indirect``), and runs from that first scenario (by name), which fixes its own reference
and the run's settings for every law on it. A pair is valid when that scenario builds with ``controller.kind``
switched to the law (``scenarios.pairs.judge``, as ``neurotrack list --pairs``). Its gains are the *shipped*
ones: those of the law's own bundled scenario on that robot when there is one (its paper's), the law's defaults
otherwise; a league may run a pair a second time at its tuned gains (``gains = "tuned"``).
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from typing import Any

from neurotrack.infra.errors import ConfigError
from neurotrack.registry import kinds, lookup
from neurotrack.scenarios.loader import apply_overrides, bundled_scenarios, read_scenario
from neurotrack.scenarios.pairs import judge


@dataclass(frozen=True)
class Entrant:
    robot: str
    plant: str
    controller: str
    scenario: str                 # the robot's scenario the pair runs from
    gains_from: str               # the bundled scenario whose [controller] table it runs, or "defaults"
    oracle: bool                  # handed the true plant: a reference, never a winner
    classical: bool
    doc: dict[str, Any] = field(repr=False, compare=False)
    gains: str = "shipped"        # "shipped", or "tuned": the doc carries the pair's tuned gains (``plan.with_tuned``)

    @property
    def name(self) -> str:
        return f"{self.controller}@{self.robot}"

    @property
    def family(self) -> str:
        """"oracle", "classical" or "neural" (every law that is not a classical baseline learns)."""
        return "oracle" if self.oracle else "classical" if self.classical else "neural"


def robots() -> dict[str, list[str]]:
    """Robot name -> the bundled scenarios that run it (by name; the first is the robot's own)."""
    groups: dict[str, list[str]] = {}
    for name, path in sorted(bundled_scenarios().items()):
        plant = read_scenario(path).get("plant")
        if isinstance(plant, dict) and isinstance(plant.get("kind"), str):
            groups.setdefault(json.dumps(plant, sort_keys=True), []).append(name)
    kinds_of = [json.loads(k)["kind"] for k in groups]
    return {(kind if kinds_of.count(kind) == 1 else f"{kind}:{names[0]}"): names
            for kind, names in zip(kinds_of, groups.values(), strict=True)}


def entrants(plants: list[str] | None = None, controllers: list[str] | None = None) -> list[Entrant]:
    """The valid pairs (robots then laws by name), restricted to ``plants`` (plant kinds or robot names) and
    ``controllers`` when given."""
    rs = robots()
    known_plants = sorted({*kinds("plant"), *rs})
    for option, chosen, known in (("--plants", plants, known_plants), ("--controllers", controllers,
                                                                        kinds("controller"))):
        unknown = sorted(set(chosen or ()) - set(known))
        if unknown:
            what = "plant or robot" if option == "--plants" else "controller"
            raise ConfigError(f"{option}: unknown {what} {', '.join(unknown)} (known: {', '.join(known)})")
    out = []
    for robot, names in rs.items():
        base = read_scenario(bundled_scenarios()[names[0]])
        kind = base["plant"]["kind"]
        if plants and kind not in plants and robot not in plants:
            continue
        own = {read_scenario(bundled_scenarios()[n])["controller"]["kind"]: n for n in reversed(names)}
        for law in kinds("controller"):
            if controllers and law not in controllers:
                continue
            if not judge(kind, law, names[0]).ok:
                continue
            doc = apply_overrides(base, [("controller.kind", law)])
            for k in ("tune", "variants", "notes"):
                doc.pop(k, None)
            gains_from = own.get(law, "defaults")
            if gains_from != "defaults":
                doc["controller"] = copy.deepcopy(read_scenario(bundled_scenarios()[gains_from])["controller"])
            cls = lookup("controller", law)
            out.append(Entrant(robot, kind, law, names[0], gains_from, cls.reads_truth, cls.classical, doc))
    if not out:
        raise ConfigError("no valid (controller, plant) pair matches --plants and --controllers "
                          "(see neurotrack list --pairs)")
    return out
