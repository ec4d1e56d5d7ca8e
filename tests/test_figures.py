"""Figures are written as small palette PNGs that still show the plot."""

import io

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from drake_cassie.figures import PALETTE_COLOURS, save_figure_png


def _figure():
    figure = Figure(figsize=(6, 4))
    axes = figure.subplots()
    t = np.linspace(0, 10, 2000)
    for k in range(4):
        axes.plot(t, np.sin((k + 1) * t), label=f"sin {k + 1}t")
    axes.legend()
    axes.grid(True)
    return figure


def test_a_saved_figure_is_a_smaller_palette_png_of_the_same_picture(tmp_path):
    figure = _figure()
    full = io.BytesIO()
    figure.savefig(full, format="png", dpi=100)
    path = save_figure_png(figure, tmp_path / "deep" / "plot.png", dpi=100)
    small = path.read_bytes()
    assert len(small) < 0.6 * len(full.getvalue())
    image = Image.open(path)
    assert image.mode == "P" and len(image.getcolors()) <= PALETTE_COLOURS
    reference = np.asarray(Image.open(full).convert("RGB"), dtype=float)
    mine = np.asarray(image.convert("RGB"), dtype=float)
    assert mine.shape == reference.shape
    assert np.mean(np.abs(mine - reference)) < 3.0  # of 255: the same picture
