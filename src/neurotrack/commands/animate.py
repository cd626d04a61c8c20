"""``neurotrack animate DIR [--speed S] [--fps F] [--from T0] [--to T1] [--out DIR2]``: MP4 and GIF of a run.

The robot drawn to scale with its trail and the reference's ghost; a comparison's variants in one frame with a
legend; a sweep's worst run; a log replay's simulated run. Writes ``animation.mp4`` and ``animation.gif``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def animate_cmd(
    directory: Annotated[Path, typer.Argument(metavar="DIR", help="an output directory with a run's time series "
                                              "(run, compare, sweep, identify, replay-log)")],
    speed: Annotated[float, typer.Option("--speed", help="real-time factor: simulated seconds per second of video")]
    = 1.0,
    fps: Annotated[float, typer.Option("--fps", help="frames per second of the MP4 (the GIF shows about 10)")] = 30.0,
    t_from: Annotated[float | None, typer.Option("--from", metavar="T0", help="start at this simulated time, s")]
    = None,
    t_to: Annotated[float | None, typer.Option("--to", metavar="T1", help="end at this simulated time, s")] = None,
    size: Annotated[int, typer.Option("--size", metavar="PX", help="MP4 frame width and height, pixels (a multiple "
                                      "of 16)")] = 800,
    gif_width: Annotated[int, typer.Option("--gif-width", metavar="PX", help="GIF width, pixels")] = 480,
    no_mp4: Annotated[bool, typer.Option("--no-mp4", help="write only the GIF")] = False,
    no_gif: Annotated[bool, typer.Option("--no-gif", help="write only the MP4")] = False,
    out: Annotated[Path | None, typer.Option("--out", metavar="DIR2", help="where to write animation.mp4/.gif "
                                             "(default DIR)")] = None,
) -> None:
    """Animate the robots of DIR: MP4 (ffmpeg of imageio-ffmpeg) and GIF, drawn to scale, blitted."""
    from neurotrack.commands.report import require_report_extras

    require_report_extras("neurotrack animate")
    from neurotrack.workflows.animate import animate

    a = animate(directory, out, speed=speed, fps=fps, t_from=t_from, t_to=t_to, mp4=not no_mp4, gif=not no_gif,
                size=(size, size), gif_width=gif_width)
    for path in a.files:
        what = (f"{a.frames} frames, {a.size[0]}x{a.size[1]}, {fps:g} fps" if path.suffix == ".mp4"
                else f"{a.gif_frames} frames, {gif_width} px wide")
        typer.echo(f"wrote {path} ({what}, {path.stat().st_size / 1e6:.2f} MB)")
    typer.echo(f"rendered in {a.seconds:.1f} s")


def register(app: typer.Typer) -> None:
    app.command("animate")(animate_cmd)
