"""``neurotrack export NAME --format onnx|stablehlo|c --out DIR``: the controller's one-step function for C++ and
embedded targets, with a JSON sidecar naming every tensor; ``--format c`` writes C99 (``--target avr``: with the
ATmega328p firmware of a per-wheel law)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def register(app: typer.Typer) -> None:
    @app.command()
    def export(
        name: Annotated[str, typer.Argument(metavar="NAME", help="bundled scenario name or TOML file")],
        format_: Annotated[str, typer.Option("--format", metavar="onnx|stablehlo|c",
                                             help="ONNX model (jax2onnx), serialized StableHLO (jax.export) or "
                                                  "C99 source (the runtime's period: nt_init, nt_step)")],
        out: Annotated[Path, typer.Option(metavar="DIR", help="directory for the model and export.json")],
        set_: Annotated[list[str] | None, typer.Option("--set", metavar="KEY=VALUE",
                                                       help="dotted override KEY=VALUE (repeatable)")] = None,
        set_file: Annotated[Path | None, typer.Option("--set-file", metavar="FILE",
                                                      help="TOML file of overrides, applied before --set")] = None,
        prefix: Annotated[str, typer.Option(metavar="PREFIX", help="--format c: prefix of the C names "
                                                                  "(macros in upper case)")] = "nt_",
        state: Annotated[Path | None, typer.Option(metavar="FILE", help="--format c: start from this "
                                                   "ControllerRuntime.save_state file")] = None,
        target: Annotated[str, typer.Option(metavar="host|avr", help="--format c: avr adds main.c and "
                                            "firmware.ino (ATmega328p, a per-wheel firmware law)")] = "host",
    ) -> None:
        """Export the controller's step (state, measurement, reference sample, t) -> (u, next state), float32,
        with export.json: every input and output tensor, its shape, units and order, and the initial state.
        --format c: the runtime's whole period as C99 (the reference's state included), nt_step(s, y, t, u)."""
        from neurotrack.infra.errors import ConfigError
        from neurotrack.infra.outdir import output_dir
        from neurotrack.scenarios.loader import read_set_file

        overrides = [*(read_set_file(set_file) if set_file is not None else []), *(set_ or [])]
        if format_ == "c":
            from neurotrack.scenarios.loader import load_scenario
            from neurotrack.workflows.export.to_c import TARGETS, check_prefix, write_c

            if target not in TARGETS:
                raise ConfigError(f"--target: {target!r} is not one of {', '.join(TARGETS)}")
            check_prefix(prefix)
            with output_dir(out) as tmp:
                info = write_c(load_scenario(name, overrides), tmp, prefix, state, target)
            files = [info["c"]["file"], info["c"]["source"], *info.get("avr", {}).get("files", [])]
            typer.echo(f"{info['scenario']}: {info['prefix']}step(s, y[{len(info['measurement']['names'])}], t, "
                       f"u[{len(info['input']['names'])}]) every {info['sample_time']:g} s, "
                       f"{info['c']['lines']} lines of C99")
            typer.echo(f"wrote {', '.join(f'{out}/{f}' for f in files)} and {out}/export.json")
            return
        if prefix != "nt_" or state is not None or target != "host":
            raise ConfigError("--prefix, --state and --target: only with --format c")
        from neurotrack.workflows.export import check_format, export_controller

        check_format(format_)  # before any work
        from neurotrack.infra.extras import require_extra

        # ONNX: jax2onnx; StableHLO: jax.export's serialization, which imports flatbuffers
        require_extra("export", f"neurotrack export --format {format_}",
                      ["jax2onnx", "onnx"] if format_ == "onnx" else ["flatbuffers"])
        with output_dir(out) as tmp:
            info = export_controller(name, overrides, format_, tmp)
        inputs = ", ".join(f"{t['name']}{tuple(t['shape'])}" for t in info["inputs"])
        outputs = ", ".join(f"{t['name']}{tuple(t['shape'])}" for t in info["outputs"])
        typer.echo(f"{info['scenario']}: ({inputs}) -> ({outputs}) every {info['sample_time']:g} s")
        typer.echo(f"wrote {out}/{info[format_]['file']} and {out}/export.json")
