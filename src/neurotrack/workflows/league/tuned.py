"""Tuned gains as a file: what ``neurotrack league --tune`` writes (``OUT/tuned.toml``) and what ships with the
package (``neurotrack/workflows/league/tuned.toml``), which the league runs by default beside the shipped gains.

    [meta]
    command = "neurotrack league --tune --budget 32 --seeds 3 --out DIR"
    commit = "abc1234"              # the commit that made it (``git describe --always --dirty``), when known
    objective = "..."                # ``tuning.OBJECTIVE``
    [pairs."pid@mecanum"]
    doc_key = "…"                    # SHA-256 of the shipped document it was tuned from: a changed pair is stale
    training_shipped = 0.0067        # the training objective at the shipped gains, and at the tuned ones
    training_tuned = 0.00054
    trials = 32
    ...
    [pairs."pid@mecanum".gains]
    "controller.gains.Kp" = 68.5

A pair's tuned gains apply only to the document they were tuned on (``doc_key``): a pair whose shipped gains or
scenario changed since is run at its shipped gains alone, and ``league.json`` says it is stale.
"""

from __future__ import annotations

import subprocess
import tomllib
from dataclasses import fields
from importlib import resources
from pathlib import Path
from typing import Any

from neurotrack.infra.errors import ConfigError
from neurotrack.workflows.league.tuning import Tuned

SHIPPED = "tuned.toml"


def to_toml(tuned: dict[str, Tuned], meta: dict[str, Any]) -> str:
    import tomli_w

    pairs = {name: {k: v for k, v in t.to_dict().items() if k != "pair"} for name, t in sorted(tuned.items())}
    return tomli_w.dumps({"meta": meta, "pairs": pairs})


def from_toml(text: str, where: str) -> tuple[dict[str, Any], dict[str, Tuned]]:
    """(meta, pair name -> Tuned) of a tuned-gains file; a one-line error for one that is not."""
    try:
        doc = tomllib.loads(text)
        names = {f.name for f in fields(Tuned)}
        pairs = {name: Tuned(pair=name, **{k: v for k, v in t.items() if k in names})
                 for name, t in doc.get("pairs", {}).items()}
    except (tomllib.TOMLDecodeError, TypeError, AttributeError) as exc:
        raise ConfigError(f"{where}: not a tuned-gains file ({exc})") from None
    return dict(doc.get("meta", {})), pairs


def shipped_tuned() -> tuple[dict[str, Any], dict[str, Tuned]]:
    """The tuned gains that ship with neurotrack (none: an empty table)."""
    entry = resources.files("neurotrack.workflows.league").joinpath(SHIPPED)
    if not entry.is_file():
        return {}, {}
    return from_toml(entry.read_text(), f"neurotrack/workflows/league/{SHIPPED}")


def commit() -> str:
    """The repository's commit (``git describe --always --dirty``), or "unknown" outside a checkout."""
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True, text=True, timeout=10,
                             cwd=Path(__file__).parent)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else "unknown"
