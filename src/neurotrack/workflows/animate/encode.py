"""Frames to files: MP4 (H.264 through the ffmpeg binary of ``imageio-ffmpeg``: nothing to install on the system)
and GIF (Pillow), both written whole or not at all (a temporary sibling renamed into place)."""

from __future__ import annotations

import contextlib
import os
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

GIF_FPS = 10.0      # GIFs show every k-th frame, about this often: a GIF's delays are whole centiseconds
MACRO_BLOCK = 16    # H.264 frames are whole macroblocks: sizes are rounded to a multiple of 16


def even_size(size: tuple[int, int]) -> tuple[int, int]:
    """``size`` rounded to whole macroblocks (at least one)."""
    return tuple(max(MACRO_BLOCK, MACRO_BLOCK * round(int(s) / MACRO_BLOCK)) for s in size)  # type: ignore[return-value]


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary sibling to write, renamed to ``path`` when the block ends normally (if it was written),
    removed otherwise."""
    tmp = path.parent / f".{path.name}.tmp-{os.getpid()}{path.suffix}"
    try:
        yield tmp
        if tmp.exists():
            os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


class Mp4Writer:
    """Frames piped to ffmpeg (libx264, yuv420p, +faststart for browsers)."""

    def __init__(self, path: Path, size: tuple[int, int], fps: float) -> None:
        import imageio_ffmpeg

        self._gen = imageio_ffmpeg.write_frames(str(path), size, pix_fmt_in="rgba", fps=fps, codec="libx264", quality=7,
                                                macro_block_size=MACRO_BLOCK, ffmpeg_log_level="error",
                                                output_params=["-movflags", "+faststart", "-preset", "veryfast"])
        with warnings.catch_warnings():  # JAX warns of any fork; this one execs ffmpeg at once
            warnings.filterwarnings("ignore", message=r"os\.fork\(\) was called", category=RuntimeWarning)
            self._gen.send(None)
        self.count = 0

    def add(self, frame: np.ndarray) -> None:
        """One (height, width, 4) RGBA frame."""
        self._gen.send(np.ascontiguousarray(frame))
        self.count += 1

    def close(self) -> None:
        self._gen.close()


def gif_step(fps: float, gif_fps: float = GIF_FPS) -> int:
    """A GIF shows every k-th frame of a video at ``fps``: about ``gif_fps`` frames a second."""
    return max(1, round(fps / gif_fps))


class GifWriter:
    """Frames ``interval_ms`` apart on one palette (taken from the first frame, where every robot already
    stands), with delays in whole centiseconds that add up to the right duration."""

    def __init__(self, interval_ms: float) -> None:
        self.interval_ms = float(interval_ms)
        self._frames: list[Any] = []
        self._palette: Any = None

    def add(self, frame: np.ndarray) -> None:
        """One (height, width, 3 or 4) uint8 frame."""
        from PIL import Image

        im = Image.fromarray(np.ascontiguousarray(frame[:, :, :3]))
        if self._palette is None:
            self._palette = im.quantize(colors=96, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
            self._frames.append(self._palette)
        else:
            self._frames.append(im.quantize(palette=self._palette, dither=Image.Dither.NONE))

    @property
    def count(self) -> int:
        return len(self._frames)

    def durations(self) -> list[int]:
        """Delays in whole centiseconds (as ms) whose running sum stays on the true frame times."""
        ends = np.round(np.arange(1, self.count + 1) * self.interval_ms / 10.0) * 10.0
        return np.diff(np.concatenate([[0.0], ends])).astype(int).clip(min=10).tolist()

    def save(self, path: Path | Any) -> None:
        if not self._frames:
            raise ValueError("no frames")
        first, *rest = self._frames
        first.save(path, format="GIF", save_all=True, append_images=rest, duration=self.durations(), loop=0,
                   optimize=False, disposal=1)
