"""The controller step as serialized StableHLO (``jax.export``), with its MLIR text beside it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jax

from neurotrack.workflows.export.step import ControllerStep, specs

FILE = "controller.stablehlo"
TEXT = "controller.mlir"
PLATFORMS = ("cpu",)


def exported(step: ControllerStep) -> Any:
    """The ``jax.export.Exported`` of the step: every input kept (``keep_unused``), so the module's arguments
    are the sidecar's inputs one for one."""
    with jax.enable_x64(False):
        return jax.export.export(jax.jit(step.fn, keep_unused=True), platforms=PLATFORMS)(*specs(step))


def write_stablehlo(step: ControllerStep, out_dir: Path, sidecar: dict[str, Any]) -> dict[str, Any]:
    """Write ``controller.stablehlo`` (``Exported.serialize()``; ``jax.export.deserialize`` reads it back) and
    ``controller.mlir`` (the module as text, for other StableHLO toolchains); what the sidecar says of them."""
    exp = exported(step)
    (out_dir / FILE).write_bytes(bytes(exp.serialize()))
    (out_dir / TEXT).write_text(exp.mlir_module())
    return {"file": FILE, "mlir": TEXT, "platforms": list(exp.platforms),
            "calling_convention_version": exp.calling_convention_version,
            "load": "jax.export.deserialize(open(file, 'rb').read()).call(*inputs)"}
