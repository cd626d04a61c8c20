"""``neurotrack export``: a scenario's controller step as ONNX or serialized StableHLO, with a JSON sidecar.

    from neurotrack.workflows.export import export_controller
    info = export_controller("wmr-torque-rbf", [], "onnx", out_dir)    # writes controller.onnx, export.json

The step is ``(state..., measurement, reference..., t) -> (u, next_state...)`` in float32 (``step.py``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from neurotrack.infra.errors import ConfigError
from neurotrack.scenarios.loader import Scenario, load_scenario
from neurotrack.workflows.export.sidecar import FILE as SIDECAR
from neurotrack.workflows.export.sidecar import sidecar
from neurotrack.workflows.export.step import ControllerStep, controller_step
from neurotrack.workflows.export.to_onnx import write_onnx
from neurotrack.workflows.export.to_stablehlo import write_stablehlo

FORMATS = {"onnx": write_onnx, "stablehlo": write_stablehlo}

__all__ = ["FORMATS", "SIDECAR", "ControllerStep", "check_format", "controller_step", "export_controller"]


def check_format(fmt: str) -> str:
    if fmt not in FORMATS:
        raise ConfigError(f"--format: {fmt!r} is not one of {', '.join(FORMATS)}, c")
    return fmt


def export_controller(scenario: Scenario | str, overrides: list[Any] | None, fmt: str, out_dir: Path
                      ) -> dict[str, Any]:
    """Export ``scenario``'s controller step as ``fmt`` into ``out_dir`` (which exists); the sidecar written."""
    check_format(fmt)
    sc = load_scenario(scenario, overrides) if isinstance(scenario, str) else scenario
    step = controller_step(sc)
    info = sidecar(step, fmt)
    info[fmt] = FORMATS[fmt](step, Path(out_dir), info)
    (Path(out_dir) / SIDECAR).write_text(json.dumps(info, indent=2))
    return info
