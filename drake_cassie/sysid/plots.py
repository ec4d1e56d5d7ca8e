"""Plots of identification results, saved as small PNG files.

Uses matplotlib's object API with the Agg canvas (no pyplot state, no
display needed). Each function writes one PNG and returns its path.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from drake_cassie.figures import save_figure_png
from drake_cassie.sysid.analysis import DecouplingTable, FitVersusFrequency
from drake_cassie.sysid.model import IdentifiedTransferFunction

DPI = 90
"""Resolution of saved figures (dots per inch); keeps PNGs small enough to commit."""


def _save(figure: Figure, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(figure)
    figure.tight_layout()
    return save_figure_png(figure, path, dpi=DPI)


def plot_measured_vs_predicted(timepts, measured, predicted, path, *, title: str = "",
                               fit_percent: float | None = None, output_label: str = "output",
                               time_window: tuple[float, float] | None = None) -> Path:
    """Measured and predicted output against time (s), optionally over a window."""
    timepts = np.asarray(timepts)
    mask = np.ones(timepts.size, dtype=bool)
    if time_window is not None:
        mask = (timepts >= time_window[0]) & (timepts <= time_window[1])
    stride = max(1, int(mask.sum() // 4000))
    figure = Figure(figsize=(7.0, 3.0))
    axes = figure.add_subplot()
    axes.plot(timepts[mask][::stride], np.asarray(measured)[mask][::stride], lw=0.6,
              color="0.55", label="measured")
    label = "model" if fit_percent is None else f"model (fit {fit_percent:.2f} %)"
    axes.plot(timepts[mask][::stride], np.asarray(predicted)[mask][::stride], lw=1.0,
              color="C0", label=label)
    axes.set_xlabel("time (s)")
    axes.set_ylabel(output_label)
    axes.set_title(title)
    axes.legend(loc="upper right", fontsize=8)
    axes.grid(alpha=0.3)
    return _save(figure, path)


def plot_pole_zero_map(models: Sequence[IdentifiedTransferFunction], path, *,
                       labels: Sequence[str] | None = None, group_size: int = 1,
                       title: str = "Pole-zero map") -> Path:
    """Poles and zeros of several models in the s-plane (rad/s).

    With ``group_size`` = g, models come in groups of g that share a colour
    (e.g. g = 2: each channel's reference and recovered model); within a
    group the k-th model uses the k-th marker style (x / + for poles, o /
    square for zeros).
    """
    labels = list(labels) if labels is not None else [f"{m.output_name}/{m.input_name}" for m in models]
    pole_markers, zero_markers = ("x", "+", "1", "2"), ("o", "s", "D", "^")
    figure = Figure(figsize=(5.5, 4.0))
    axes = figure.add_subplot()
    for index, (model, label) in enumerate(zip(models, labels)):
        color = f"C{(index // group_size) % 10}"
        style = index % group_size
        axes.plot(model.poles.real, model.poles.imag, pole_markers[style % 4], color=color, ms=9,
                  mew=1.6, label=label)
        if model.zeros.size:
            axes.plot(model.zeros.real, model.zeros.imag, zero_markers[style % 4], mfc="none",
                      color=color, ms=7 + 2 * style)
    axes.axvline(0.0, color="k", lw=0.8)
    axes.axhline(0.0, color="k", lw=0.5)
    axes.set_xscale("symlog", linthresh=1.0)
    axes.set_xlabel("real (rad/s, symlog)")
    axes.set_ylabel("imaginary (rad/s)")
    axes.set_title(title)
    axes.legend(fontsize=7, loc="best")
    axes.grid(alpha=0.3)
    return _save(figure, path)


def plot_bode(models: Sequence[IdentifiedTransferFunction], path, *,
              labels: Sequence[str] | None = None, frequency_range_hz=(0.01, 20.0),
              styles: Sequence[str] | None = None, title: str = "Bode") -> Path:
    """Magnitude (dB) and phase (deg) of several models against frequency (Hz)."""
    labels = list(labels) if labels is not None else [f"{m.output_name}/{m.input_name}" for m in models]
    styles = list(styles) if styles is not None else ["-"] * len(models)
    frequency_hz = np.logspace(np.log10(frequency_range_hz[0]), np.log10(frequency_range_hz[1]), 400)
    figure = Figure(figsize=(6.0, 5.0))
    magnitude_axes = figure.add_subplot(2, 1, 1)
    phase_axes = figure.add_subplot(2, 1, 2, sharex=magnitude_axes)
    for index, (model, label, style) in enumerate(zip(models, labels, styles)):
        response = model.frequency_response(2.0 * np.pi * frequency_hz)
        color = f"C{(index // 2 if len(set(styles)) > 1 else index) % 10}"
        magnitude_axes.semilogx(frequency_hz, 20.0 * np.log10(np.abs(response)), style,
                                color=color, label=label)
        phase_axes.semilogx(frequency_hz, np.degrees(np.unwrap(np.angle(response))), style,
                            color=color)
    magnitude_axes.set_ylabel("magnitude (dB)")
    magnitude_axes.set_title(title)
    magnitude_axes.legend(fontsize=7)
    phase_axes.set_ylabel("phase (deg)")
    phase_axes.set_xlabel("frequency (Hz)")
    for axes in (magnitude_axes, phase_axes):
        axes.grid(alpha=0.3, which="both")
    return _save(figure, path)


def plot_fit_versus_frequency(curves: Sequence[FitVersusFrequency], path, *,
                              labels: Sequence[str], cutoffs_hz: Sequence[float] | None = None,
                              reference_cutoff_hz: float | None = None,
                              title: str = "Fit on chirp windows") -> Path:
    """Window fit % against chirp frequency (Hz), with estimated cutoffs marked."""
    figure = Figure(figsize=(6.0, 3.6))
    axes = figure.add_subplot()
    for index, (curve, label) in enumerate(zip(curves, labels)):
        color = f"C{index % 10}"
        axes.plot(curve.frequency_hz, curve.fit_percent, "o-", ms=3, color=color, label=label)
        if cutoffs_hz is not None and np.isfinite(cutoffs_hz[index]):
            axes.axvline(cutoffs_hz[index], color=color, ls=":", lw=1.2)
    if reference_cutoff_hz is not None:
        axes.axvline(reference_cutoff_hz, color="r", lw=1.5, label=f"{reference_cutoff_hz:g} Hz (paper)")
    axes.set_xlabel("chirp frequency (Hz)")
    axes.set_ylabel("fit (%)")
    axes.set_title(title)
    axes.legend(fontsize=7)
    axes.grid(alpha=0.3)
    return _save(figure, path)


def plot_decoupling_table(table: DecouplingTable, path, *, before_cutoff: bool = False,
                          title: str | None = None) -> Path:
    """The decoupling table as an annotated heat map (fit %)."""
    values = table.fit_percent_before_cutoff if before_cutoff else table.fit_percent
    figure = Figure(figsize=(6.2, 4.6))
    axes = figure.add_subplot()
    image = axes.imshow(values, vmin=0.0, vmax=100.0, cmap="viridis")
    names = [n.removesuffix("_desired") for n in table.channel_names]
    axes.set_xticks(range(len(names)), [f"{n}\nchirp" for n in names], fontsize=8)
    axes.set_yticks(range(len(names)), names, fontsize=8)
    for i in range(values.shape[0]):
        for j in range(values.shape[1]):
            axes.text(j, i, f"{values[i, j]:.1f}", ha="center", va="center",
                      color="w" if values[i, j] < 60 else "k", fontsize=9)
    axes.set_xlabel("additional chirp during testing")
    axes.set_ylabel("fitted channel")
    axes.set_title(title or ("Decoupling (before cutoff)" if before_cutoff else "Decoupling"),
                   fontsize=10)
    figure.colorbar(image, ax=axes, label="fit (%)")
    return _save(figure, path)
