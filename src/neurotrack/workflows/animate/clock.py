"""The time stamp of a blitted animation, painted from pre-rendered glyphs instead of laid out every frame.

Laying out and rasterizing a text costs more than drawing every robot of a frame. The stamp is monospaced
and of fixed width, so each character position is a fixed column band of the stamp's (opaque) box: the box
is rendered once per character that can appear, holding that character at every position, and a frame's
stamp is the bands of those renderings, copied into the canvas.
"""

from __future__ import annotations

import numpy as np

DIGITS = "0123456789.- "


class GlyphClock:
    """Paints ``scene``'s stamp (its ``clock`` text over its ``clock_box``) for any time up to the fixed width."""

    def __init__(self, scene: object, template: str) -> None:
        self.scene = scene
        canvas = scene.canvas  # type: ignore[attr-defined]
        clock, box = scene.clock, scene.clock_box  # type: ignore[attr-defined]
        renderer = canvas.get_renderer()
        self.n = len(template)
        clock.set_text(template)
        text = clock.get_window_extent(renderer)
        frame = box.get_bbox_patch().get_window_extent(renderer)
        height = canvas.get_width_height()[1]
        # pixel rows and columns of the box (image rows count from the top)
        self.rows = slice(max(0, int(np.floor(height - frame.y1))), int(np.ceil(height - frame.y0)))
        self.cols = slice(max(0, int(np.floor(frame.x0))), int(np.ceil(frame.x1)))
        advance = text.width / self.n
        edges = np.round(text.x0 + advance * np.arange(self.n + 1) - self.cols.start).astype(int)
        self.bands = [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]
        background = canvas.copy_from_bbox(scene.fig.bbox)  # type: ignore[attr-defined]
        self.glyphs: dict[str, np.ndarray] = {}
        for ch in sorted(set(template) | set(DIGITS)):
            canvas.restore_region(background)
            clock.set_text(ch * self.n)
            scene.ax.draw_artist(box)  # type: ignore[attr-defined]
            scene.ax.draw_artist(clock)  # type: ignore[attr-defined]
            self.glyphs[ch] = np.asarray(canvas.buffer_rgba())[self.rows, self.cols].copy()
        canvas.restore_region(background)
        self.blank = self.glyphs[" "]

    def paint(self, stamp: str) -> None:
        """Copy ``stamp`` (at most the template's length) into the canvas, over whatever was drawn there."""
        out = self.blank.copy()
        for band, ch in zip(self.bands, stamp.ljust(self.n)[: self.n], strict=True):
            glyph = self.glyphs.get(ch)
            if glyph is not None:
                out[:, band] = glyph[:, band]
        np.asarray(self.scene.canvas.buffer_rgba())[self.rows, self.cols] = out  # type: ignore[attr-defined]
