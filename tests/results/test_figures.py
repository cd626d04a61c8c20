"""A run's figures of one column of axes: laid out in a fixed frame, drawn once, cropped to what was drawn with
its pad; one that reaches the frame's edge is laid out by tight_layout instead, and nothing is cut off."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from neurotrack.results import figures
from neurotrack.results.figures import DPI, EDGE_PX, FRAMED, PAD_IN, FigureData, draw_all, figure_names


def _data(labels: dict[str, str] | None = None) -> FigureData:
    t = np.linspace(0.0, 30.0, 3001)
    s = {"t": t, "x": np.cos(t), "y": np.sin(t), "x_r": np.cos(t), "y_r": np.sin(t), "e_x": np.exp(-t),
         "e_y": 1e-4 * np.sin(t), "u1": 3 * np.cos(t), "u2": -np.sin(t), "norm_W": 1 - np.exp(-t),
         "lyapunov": np.exp(-t) + 1e-6}
    return FigureData("hand", s, ("e_x", "e_y"), ("u1", "u2"), labels or {}, {"u1": (-4.0, 4.0)})


def _ink_margins(path) -> tuple[int, int, int, int]:
    """Pixels of background above, left of, below and right of what the PNG shows."""
    img = np.asarray(Image.open(path).convert("RGB"))
    ink = (img != 255).any(axis=2)
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    return rows[0], cols[0], ink.shape[0] - 1 - rows[-1], ink.shape[1] - 1 - cols[-1]


@pytest.fixture
def spied(monkeypatch):
    """{figure: whether the fixed frame held it} of the figures saved meanwhile."""
    framed: dict[str, bool] = {}
    real = figures.save_framed

    def spy(fig, path):
        framed[path.stem] = real(fig, path)
        return framed[path.stem]

    monkeypatch.setattr(figures, "save_framed", spy)
    return framed


def test_one_column_figures_are_cropped_to_their_drawing_with_the_pad(tmp_path, spied):
    d = _data()
    made = draw_all(d, tmp_path)
    assert [p.stem for p in made] == figure_names(d) == ["path", "errors", "inputs", "weights", "lyapunov"]
    assert spied == dict.fromkeys(FRAMED, True)
    pad = round(PAD_IN * DPI)
    for p in made:
        assert all(abs(m - pad) <= 1 for m in _ink_margins(p)), p.name   # the pad, all round: nothing more
        assert Image.open(p).info["dpi"] == pytest.approx((DPI, DPI), abs=0.01)


def test_a_label_wider_than_its_margin_is_laid_out_again_and_not_cut_off(tmp_path, spied):
    wide = "\n".join(["a label of", "six lines,", "far wider", "than the", "frame's left", "margin (m)"])
    made = draw_all(_data({"e_x": wide}), tmp_path, ["errors", "inputs"])
    assert spied == {"errors": False, "inputs": True}          # reached the frame's edge: tight_layout's turn
    assert min(_ink_margins(made[0])) > EDGE_PX                 # all of it drawn, clear of the image's edge


def test_side_by_side_axes_keep_tight_layout(tmp_path, spied):
    t = np.linspace(0.0, 5.0, 501)
    s = {"t": t, **{k: np.sin(t + i) for i, k in enumerate(("q1", "dq1", "q1_r", "dq1_r", "q2", "dq2", "q2_r",
                                                             "dq2_r"))}}
    made = draw_all(FigureData("hand", s, (), ()), tmp_path)
    assert [p.stem for p in made] == ["phase"] and spied == {}
    assert min(_ink_margins(made[0])) > EDGE_PX


def _lyapunov_png(d: FigureData, out) -> bytes:
    out.mkdir()
    return draw_all(d, out, ["lyapunov"])[0].read_bytes()


def test_the_log_axis_labels_are_parsed_once_for_every_figure_and_drawn_the_same(tmp_path, monkeypatch):
    from matplotlib.mathtext import MathTextParser

    d = _data()
    shared = figures._mathtext_parser()
    shared._parse_cached.cache_clear()
    first = _lyapunov_png(d, tmp_path / "first")
    misses = shared._parse_cached.cache_info().misses
    assert misses > 0                                          # its tick labels are mathtext, parsed here
    again = _lyapunov_png(d, tmp_path / "again")
    info = shared._parse_cached.cache_info()
    assert info.misses == misses and info.hits >= misses       # the second figure parsed none of them again
    monkeypatch.setattr(figures, "_mathtext_parser", lambda: MathTextParser("path"))  # a renderer's own, as Agg has
    assert first == again == _lyapunov_png(d, tmp_path / "fresh")
