"""Plots are written as small, valid PNG files."""

import numpy as np

from drake_cassie.sysid.analysis import DecouplingTable, FitVersusFrequency
from drake_cassie.sysid.model import load_paper_cnn_model
from drake_cassie.sysid.plots import (plot_bode, plot_decoupling_table, plot_fit_versus_frequency,
                                      plot_measured_vs_predicted, plot_pole_zero_map)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_every_plot_writes_a_small_png(tmp_path):
    """Measured-vs-predicted, pole-zero, Bode, fit-vs-frequency and decoupling PNGs exist and are < 200 kB."""
    models = load_paper_cnn_model().channels
    t = np.linspace(0.0, 10.0, 1000)
    curve = FitVersusFrequency(np.arange(10.0), np.arange(1.0, 11.0), np.linspace(0.05, 0.95, 10),
                               np.linspace(0, 0.9, 10), np.linspace(0.1, 1.0, 10),
                               np.linspace(95, 40, 10))
    table = DecouplingTable(["vx", "vy"], np.array([[90.0, 50.0], [80.0, 85.0]]),
                            np.array([[91.0, 70.0], [81.0, 86.0]]), 0.6)
    paths = [
        plot_measured_vs_predicted(t, np.sin(t), np.sin(t) * 0.9, tmp_path / "a.png", fit_percent=90.0),
        plot_pole_zero_map(models, tmp_path / "b.png"),
        plot_bode(models, tmp_path / "c.png"),
        plot_fit_versus_frequency([curve], tmp_path / "d.png", labels=["vx"], cutoffs_hz=[0.6],
                                  reference_cutoff_hz=0.6),
        plot_decoupling_table(table, tmp_path / "e.png", before_cutoff=True),
    ]
    for path in paths:
        data = path.read_bytes()
        assert data.startswith(PNG_SIGNATURE) and 2_000 < len(data) < 200_000
