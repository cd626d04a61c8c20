"""``neurotrack replay-log``: a simulated Mecanum run next to the Nexus robot's experiment log (López & Llama),
or next to a ROS 2 recording of a Mecanum run (``--log run.mcap``, made by ``neurotrack ros2 / ros2-sim --record``)."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Annotated, Any

import typer


def print_table(data: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    from neurotrack.workflows.replay_log import COLUMNS

    recorded = f", a recording of {data['log_scenario']}" if data.get("log_scenario") else ""
    table = Table(title=f"{data['scenario']} vs log{recorded} (steady: t ≥ {data['steady_from_s']:.3g} s)")
    cols = [(k, h) for k, h in COLUMNS if k in data["wheels"][0]]
    for _, h in cols:
        table.add_column(h, justify="right")
    for row in data["wheels"]:
        table.add_row(*(str(row[k]) if k == "wheel" else f"{row[k]:.3g}" for k, _ in cols))
    console = Console()
    console.print(table)
    if "chip" in data:
        ch = data["chip"]
        fw = ch["firmware"]
        console.print(f"on the {ch['mcu']} (simavr, 16 MHz): {ch['cycles_per_step_max']} cycles a step at most "
                      f"({ch['cycles_per_step_max'] / 16e3:.3g} ms), firmware {fw['flash']} B flash, {fw['ram']} B RAM")
    for src, p in data["pose_rms"].items():
        console.print(f"pose RMS, {src}: " + ", ".join(
            f"{n} {v['rms'] * (100 if n != 'theta' else 1):.3g} {'cm' if n != 'theta' else 'rad'}"
            for n, v in p.items()) + " (whole run)")
    pc = data["log_power_check"]
    console.print(f"log, linear motor model: steady shaft power {pc['shaft_power_W']:.3g} W "
                  f"(< 0 is impossible for u = PWM·supply/254; zero at a supply of "
                  f"{pc['supply_for_zero_power_V']:.3g} V)")
    if data["diverged"]:
        from neurotrack.commands._console import err_console

        err_console.print("[bold red]the simulation diverged[/bold red]")


def register(app: typer.Typer) -> None:
    @app.command("replay-log")
    def replay_log(
        scenario: Annotated[str, typer.Argument(help="scenario name or TOML file")] = "mecanum-tlnac-wheels",
        log: Annotated[str | None, typer.Option("--log", help="experiment log (.mat), or a ROS 2 recording "
                                                              "(.mcap) of a Mecanum run; default: the bundled "
                                                              ".mat")] = None,
        set_: Annotated[list[str] | None, typer.Option("--set", metavar="KEY=VALUE",
                                                       help="dotted override KEY=VALUE")] = None,
        out: Annotated[Path | None, typer.Option(metavar="DIR",
                                                 help="directory for the table, JSON and figures")] = None,
        no_plots: Annotated[bool, typer.Option("--no-plots", help="skip the PNG figures")] = False,
        chip: Annotated[bool, typer.Option("--chip", help="also replay the log through the law's exported C on a "
                                           "simulated ATmega328p (avr-gcc, simavr)")] = False,
    ) -> None:
        """Simulate a Mecanum scenario and compare wheel speeds and PWM with the robot's experiment log."""
        from neurotrack.infra.outdir import output_dir
        from neurotrack.workflows.replay_log import replay, write_outputs

        if log is not None and Path(log).suffix == ".mcap":
            from neurotrack.infra.extras import require_extra

            require_extra("ros", "neurotrack replay-log --log FILE.mcap", ["mcap", "mcap_ros2"])
        if chip:
            from neurotrack.workflows.export.chip import require_tools

            require_tools()
        with output_dir(out) as tmp, tempfile.TemporaryDirectory(prefix="neurotrack-chip-") as chip_dir:
            data = replay(scenario, set_ or [], log, Path(chip_dir) if chip else None)
            print_table(data)
            if tmp is not None:
                write_outputs(data, tmp, plots=not no_plots)
        if out is not None:
            typer.echo(f"wrote {out}/")
