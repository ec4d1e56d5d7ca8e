"""fit %, free-run simulation, k-step-ahead prediction and low-pass."""

import math
import warnings

import numpy as np
import pytest
import scipy.signal

from drake_cassie.sysid.errors import SysidDataError
from drake_cassie.sysid.metrics import (compare, fit_percent, k_step_ahead_prediction, lowpass,
                                        simulate)
from drake_cassie.sysid.model import IdentifiedTransferFunction, load_paper_cnn_model

from sysid_synthetic import make_record


def tf(numerator, denominator):
    return IdentifiedTransferFunction(np.array(numerator, float), np.array(denominator, float), "u", "y")


def test_fit_percent_matches_hand_computation():
    """y = [1, 2, 3, 4], yhat = [1, 2, 3, 5]: ||e|| = 1, ||y - mean|| = sqrt(5) -> 55.279 %."""
    assert fit_percent([1, 2, 3, 4], [1, 2, 3, 5]) == pytest.approx((1 - 1 / math.sqrt(5)) * 100)
    assert fit_percent([1, 2, 3, 4], [1, 2, 3, 4]) == 100.0
    assert fit_percent([1, 2, 3, 4], [2.5] * 4) == pytest.approx(0.0)


def test_fit_percent_is_per_column_and_rejects_constant_data():
    """2-D input gives one fit per column; a constant measurement raises SysidDataError."""
    measured = np.column_stack([[1, 2, 3, 4], [0, 1, 0, 1]])
    predicted = np.column_stack([[1, 2, 3, 5], [0, 1, 0, 1]])
    np.testing.assert_allclose(fit_percent(measured, predicted), [55.27864045, 100.0])
    with pytest.raises(SysidDataError, match="constant"):
        fit_percent([1.0, 1.0, 1.0], [1.0, 2.0, 3.0])


def test_simulate_matches_scipy_lsim():
    """Free-run simulation of the paper's vx model equals scipy.signal.lsim (linear interpolation)."""
    model = load_paper_cnn_model().channel("vx")
    t = np.arange(0.0, 20.0, 0.01)
    u = np.where(t > 1.0, 1.0, 0.0) + 0.3 * np.sin(1.7 * t) * (t > 5.0)
    _, expected, _ = scipy.signal.lsim((model.numerator, model.denominator), u, t)
    np.testing.assert_allclose(simulate(model, t, u), expected, atol=1e-6)


def test_simulate_starts_at_equilibrium():
    """A constant input gives the constant output G(0) u0 (state starts at rest)."""
    model = load_paper_cnn_model().channel("z")
    t = np.arange(0.0, 5.0, 0.001)
    np.testing.assert_allclose(simulate(model, t, np.full(t.size, 0.98)), model.dc_gain * 0.98,
                               rtol=1e-9)


def test_simulate_mimo_runs_each_channel():
    """The MIMO simulation equals the four SISO simulations side by side, with offsets."""
    mimo = load_paper_cnn_model()
    t = np.arange(0.0, 10.0, 0.01)
    inputs = np.column_stack([np.sin(k * t) for k in range(1, 5)])
    outputs = simulate(mimo, t, inputs, output_offset=[0.0, 0.1, 0.0, 0.0])
    for k, channel in enumerate(mimo.channels):
        np.testing.assert_allclose(outputs[:, k], simulate(channel, t, inputs[:, k]) + (0.1 if k == 1 else 0))


def test_k_step_prediction_uses_measurements():
    """With an unmodelled disturbance, 5-step prediction beats free-run and equals it at horizon None."""
    model = tf([2.0], [1.0, 1.0])
    record = make_record([2.0], [1.0, 1.0], seed=1, noise_sigma=0.01, oscillation_amplitude=0.3,
                         sample_rate_hz=200.0)
    free = simulate(model, record.timepts, record.inputs)
    five = k_step_ahead_prediction(model, record.timepts, record.inputs, record.outputs, 5)
    free_fit, five_fit = fit_percent(record.outputs, free), fit_percent(record.outputs, five)
    assert five_fit > free_fit + 10.0 and five_fit > 90.0
    np.testing.assert_array_equal(
        k_step_ahead_prediction(model, record.timepts, record.inputs, record.outputs, None), free)


def test_k_step_prediction_of_the_true_model_on_clean_data_is_exact():
    """Noise-free data: the k-step predictor of the true model reproduces the output."""
    record = make_record([1.0, 3.0], [1.0, 2.0, 5.0], seed=2, noise_sigma=0.0)
    predicted = k_step_ahead_prediction(tf([1.0, 3.0], [1.0, 2.0, 5.0]), record.timepts,
                                        record.inputs, record.outputs, 10)
    np.testing.assert_allclose(predicted, record.outputs, atol=1e-6)


def test_k_step_prediction_of_a_far_unstable_model_says_why_without_a_warning():
    """Overflowing free run: a ValueError names the cure, no RuntimeWarning; given noise levels, it runs."""
    record = make_record([1.0], [1.0, 1.0], seed=8, noise_sigma=0.01)
    far_unstable = tf([1.0], [1.0, -400.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="pass measurement_noise_variance"):
            k_step_ahead_prediction(far_unstable, record.timepts, record.inputs, record.outputs, 5)
        predicted = k_step_ahead_prediction(far_unstable, record.timepts, record.inputs,
                                            record.outputs, 5, measurement_noise_variance=1e-4,
                                            disturbance_variance=1e-4)
    assert np.all(np.isfinite(predicted))


def test_lowpass_keeps_slow_and_removes_fast_content():
    """5 Hz zero-phase low-pass keeps 0.5 Hz (no lag) and removes 40 Hz."""
    t = np.arange(0.0, 20.0, 0.001)
    slow = np.sin(2 * np.pi * 0.5 * t)
    filtered = lowpass(slow + 0.5 * np.sin(2 * np.pi * 40.0 * t), 1000.0, 5.0)
    np.testing.assert_allclose(filtered[2000:-2000], slow[2000:-2000], atol=2e-3)


def test_compare_with_lowpass_scores_the_filtered_output():
    """compare(..., lowpass_cutoff_hz=5) raises the fit when the output carries fast noise."""
    model = tf([2.0], [1.0, 1.0])
    record = make_record([2.0], [1.0, 1.0], seed=3, noise_sigma=0.2)
    raw, _ = compare(model, record.timepts, record.inputs, record.outputs)
    filtered, _ = compare(model, record.timepts, record.inputs, record.outputs, lowpass_cutoff_hz=5.0)
    assert filtered > raw + 1.0
