"""Structure summary, linearity versus frequency, cutoff estimate and the decoupling table."""

import numpy as np
import pytest

from drake_cassie.sysid import _lti
from drake_cassie.sysid.analysis import (bandwidth, dominant_poles, estimate_cutoff_frequency,
                                         fit_versus_frequency, run_decoupling_study,
                                         summarize_model)
from drake_cassie.sysid.excitation import ChannelExcitation, ChirpSpec, linear_chirp, uniform_timepts
from drake_cassie.sysid.model import IdentifiedTransferFunction, load_paper_cnn_model


def tf(numerator, denominator):
    return IdentifiedTransferFunction(np.array(numerator, float), np.array(denominator, float), "u", "y")


def test_bandwidth_of_first_order_system():
    """a / (s + a) has its -3 dB bandwidth at a rad/s."""
    assert bandwidth(tf([2.5], [1.0, 2.5])) == pytest.approx(2.5, rel=1e-6)


def test_summary_reports_damping_gain_and_stability():
    """A zeta = 0.3, 2 rad/s pair: damping, natural frequency, DC gain, stability, minimum phase."""
    summary = summarize_model(tf([8.0], [1.0, 1.2, 4.0]))
    np.testing.assert_allclose(summary.damping_ratios, [0.3, 0.3])
    np.testing.assert_allclose(summary.natural_frequencies_rad_s, [2.0, 2.0])
    assert summary.dc_gain == pytest.approx(2.0)
    assert summary.is_stable and summary.is_minimum_phase
    assert "dominant poles" in summary.format()


def test_dominant_pole_skips_a_cancelled_pole():
    """Paper z model: the pole at -0.2574 is cancelled by its zero, so -3.494 dominates."""
    poles = dominant_poles(load_paper_cnn_model().channel("z"))
    np.testing.assert_allclose(poles, [-3.4939], rtol=1e-4)


def _rate_limited(values, rate_limit, dt):
    limited = np.empty_like(values)
    limited[0] = values[0]
    step = rate_limit * dt
    for k in range(1, values.size):
        limited[k] = limited[k - 1] + np.clip(values[k] - limited[k - 1], -step, step)
    return limited


def test_cutoff_frequency_of_a_rate_limited_loop():
    """A unit-amplitude chirp through a 2 pi 0.6 /s rate limit: linearity breaks just above 0.6 Hz."""
    sample_rate_hz = 100.0
    t = uniform_timepts(100.0, sample_rate_hz)
    chirp = ChirpSpec(start_time=0.0, duration=100.0)
    u = linear_chirp(t, amplitude=1.0, chirp=chirp)
    model = tf([6.0], [1.0, 5.0, 6.0])
    limited = _rate_limited(u, 2 * np.pi * 0.6, 1.0 / sample_rate_hz)
    y = _lti.simulate_tf(model.numerator, model.denominator, 0.01, limited)
    curve = fit_versus_frequency(model, t, u, y, chirp, window_duration=5.0)
    cutoff = estimate_cutoff_frequency(curve)
    assert 0.6 <= cutoff <= 0.85
    assert np.all(curve.fit_percent[curve.frequency_hz < 0.55] > 99.0)
    # A linear loop has no cutoff within the sweep.
    linear = _lti.simulate_tf(model.numerator, model.denominator, 0.01, u)
    assert np.isnan(estimate_cutoff_frequency(fit_versus_frequency(model, t, u, linear, chirp)))


def test_decoupling_table_detects_coupling():
    """Channel b leaks into output a: row a drops in column b; row b is unaffected by a."""
    g_a, g_b, g_leak = ([2.0], [1.0, 2.0]), ([3.0], [1.0, 1.5, 3.0]), ([0.5], [1.0, 1.0])
    rng = np.random.default_rng(0)

    def walker(timepts, inputs):
        dt = timepts[1] - timepts[0]
        out_a = _lti.simulate_tf(*g_a, dt, inputs[:, 0]) + _lti.simulate_tf(*g_leak, dt, inputs[:, 1])
        out_b = _lti.simulate_tf(*g_b, dt, inputs[:, 1])
        return np.column_stack([out_a, out_b]) + rng.normal(0.0, 0.01, (timepts.size, 2))

    channels = [ChannelExcitation("a_desired", 0.0, (-1, 1)), ChannelExcitation("b_desired", 0.0, (-1, 1))]
    table, models = run_decoupling_study(walker, channels, [(1, 0), (2, 0)], sample_rate_hz=50.0,
                                         duration=60.0, cutoff_hz=0.6)
    fits = table.fit_percent
    assert fits[0, 0] > 95.0 and fits[1, 1] > 95.0
    assert fits[0, 1] < fits[0, 0] - 20.0
    assert fits[1, 0] == pytest.approx(fits[1, 1], abs=0.5)
    assert np.all(np.isfinite(table.fit_percent_before_cutoff))
    assert [m.output_name for m in models] == ["a", "b"]
    assert "b_desired chirp" in table.format()
