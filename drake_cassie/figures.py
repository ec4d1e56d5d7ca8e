"""Figures saved as small PNG files, so the generated plots can be committed.

A matplotlib figure is rendered at the given resolution, reduced to a
64-colour palette (line plots lose nothing visible; files shrink about 3x)
and written atomically.
"""

import io
from pathlib import Path

from PIL import Image

from drake_cassie.records import write_bytes_atomic

PALETTE_COLOURS = 64


def small_png_bytes(png: bytes, colours: int = PALETTE_COLOURS) -> bytes:
    """The PNG image ``png`` re-encoded with a ``colours``-entry palette."""
    image = Image.open(io.BytesIO(png)).convert("RGB")
    buffer = io.BytesIO()
    image.quantize(colors=colours, method=Image.Quantize.MEDIANCUT).save(
        buffer, "PNG", optimize=True)
    return buffer.getvalue()


def save_figure_png(figure, path, *, dpi: float = 100) -> Path:
    """Write the matplotlib ``figure`` to ``path`` as a small PNG; returns the path."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi)
    path = Path(path)
    write_bytes_atomic(path, small_png_bytes(buffer.getvalue()))
    return path
