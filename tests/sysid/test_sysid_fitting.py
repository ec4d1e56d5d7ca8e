"""fit_transfer_function recovers known systems and rejects bad data clearly."""

import warnings

import numpy as np
import pytest

from drake_cassie.sysid.errors import InsufficientDataError, NonUniformSamplingError, SysidDataError
from drake_cassie.sysid.fitting import fit_transfer_function
from drake_cassie.sysid.metrics import fit_percent

from sysid_synthetic import make_record

PAPER_VX = ([0.4694, 6.089, 8.697], [1, 6.432, 11.03, 8.274])


def max_relative_pole_error(estimated, true):
    return max(np.min(np.abs(estimated - p)) / abs(p) for p in true)


def test_recovers_paper_vx_under_stepping_oscillation():
    """Paper vx with noise + 1.25 Hz oscillation: complex pair within 1 %, fit within 0.05 of truth."""
    record = make_record(*PAPER_VX, seed=1, noise_sigma=0.02, oscillation_amplitude=0.05)
    model, diagnostics = fit_transfer_function(record.timepts, record.inputs, record.outputs, 3, 2)
    true_fit = fit_percent(record.outputs, record.clean_outputs)
    assert diagnostics.fit_percent == pytest.approx(true_fit, abs=0.05)
    complex_pair = np.roots(PAPER_VX[1])[np.abs(np.roots(PAPER_VX[1]).imag) > 0]
    assert max_relative_pole_error(model.poles, complex_pair) < 0.01
    assert model.is_stable and model.fit_percent == diagnostics.fit_percent
    assert model.provenance["sample_rate_hz"] == 200.0 and model.provenance["num_samples"] == 20_000


def test_recovers_lightly_damped_system():
    """A zeta = 0.05, 3 rad/s resonance is recovered to 0.5 % in poles and 1 % in gain."""
    denominator = [1.0, 2 * 0.05 * 3.0, 9.0]
    record = make_record([9.0], denominator, seed=2, noise_sigma=0.02)
    model, _ = fit_transfer_function(record.timepts, record.inputs, record.outputs, 2, 0)
    assert max_relative_pole_error(model.poles, np.roots(denominator)) < 0.005
    assert model.dc_gain == pytest.approx(1.0, rel=0.01)


def test_recovers_non_minimum_phase_zero():
    """G = 4(2 - s)/((s + 1)(s + 4)): the right-half-plane zero at +2 within 2 %, flagged nmp."""
    numerator, denominator = [-4.0, 8.0], [1.0, 5.0, 4.0]
    record = make_record(numerator, denominator, seed=3, noise_sigma=0.02)
    model, diagnostics = fit_transfer_function(record.timepts, record.inputs, record.outputs, 2, 1)
    assert model.zeros[0].real == pytest.approx(2.0, rel=0.02)
    assert not model.is_minimum_phase and not diagnostics.is_minimum_phase
    assert max_relative_pole_error(model.poles, [-1.0, -4.0]) < 0.02


def test_noise_free_first_order_is_exact():
    """Noise-free 2/(s + 0.5) data gives the coefficients to 1e-4 relative."""
    record = make_record([2.0], [1.0, 0.5], seed=4, noise_sigma=0.0)
    model, diagnostics = fit_transfer_function(record.timepts, record.inputs, record.outputs, 1, 0)
    np.testing.assert_allclose(model.denominator, [1.0, 0.5], rtol=1e-4)
    np.testing.assert_allclose(model.numerator, [2.0], rtol=1e-4)
    assert diagnostics.fit_percent > 99.9


def test_full_rate_fit_agrees_with_decimated_fit():
    """Fitting at the record's own rate finds the same model as the 100 Hz fit."""
    record = make_record([3.0, 6.0], [1.0, 3.0, 6.0], seed=5, noise_sigma=0.02, sample_rate_hz=400.0)
    decimated, d1 = fit_transfer_function(record.timepts, record.inputs, record.outputs, 2, 1)
    full, d2 = fit_transfer_function(record.timepts, record.inputs, record.outputs, 2, 1,
                                     fit_sample_rate_hz=None)
    assert (d1.decimation_factor, d2.decimation_factor) == (4, 1)
    np.testing.assert_allclose(full.denominator, decimated.denominator, rtol=0.02)
    assert d2.fit_percent == pytest.approx(d1.fit_percent, abs=0.02)


def test_output_offset_is_estimated():
    """A constant output bias of 0.3 is returned as output_offset, not absorbed in G."""
    record = make_record([1.0], [1.0, 1.0], seed=6, noise_sigma=0.01, nominal=0.98,
                         amplitude_range=(-0.2, 0.2), output_bias=0.3)
    model, diagnostics = fit_transfer_function(record.timepts, record.inputs, record.outputs, 1, 0)
    assert diagnostics.output_offset == pytest.approx(0.3, abs=0.01)
    assert model.dc_gain == pytest.approx(1.0, rel=0.01)
    assert model.provenance["output_offset"] == diagnostics.output_offset


def test_unstable_system_is_fitted_and_flagged():
    """Data from 1/(s - 0.1) is fitted without a stability constraint and flagged unstable."""
    schedule_record = make_record([1.0], [1.0, -0.1], seed=7, noise_sigma=0.01,
                                  amplitude_range=(-0.05, 0.05))
    model, diagnostics = fit_transfer_function(schedule_record.timepts[:4000],
                                               schedule_record.inputs[:4000],
                                               schedule_record.outputs[:4000], 1, 0)
    assert model.poles[0].real == pytest.approx(0.1, rel=0.05)
    assert not diagnostics.is_stable and any("unstable" in w for w in diagnostics.warnings)


def test_fit_that_ends_on_a_far_unstable_candidate_warns_nothing():
    """A 4-pole, 1-zero fit of 2 Hz data ends far unstable (pole ~ +378 rad/s) and prints nothing."""
    # Its free run overflows in the discretised model's gain; that used to print
    # numpy's "overflow encountered in scalar multiply" from sysid/_lti.py.
    record = make_record([9.0], [1.0, 0.3, 9.0], seed=2, noise_sigma=0.02, sample_rate_hz=2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model, diagnostics = fit_transfer_function(record.timepts, record.inputs, record.outputs,
                                                   4, 1)
    assert np.max(model.poles.real) > 100.0
    assert not diagnostics.is_stable and any("unstable" in w for w in diagnostics.warnings)


@pytest.fixture
def small_record():
    return make_record([1.0], [1.0, 1.0], seed=8, noise_sigma=0.01)


def test_length_mismatch_is_rejected(small_record):
    """inputs shorter than timepts raises SysidDataError with expected vs received."""
    with pytest.raises(SysidDataError, match=r"expected 20000 samples; received 19999"):
        fit_transfer_function(small_record.timepts, small_record.inputs[:-1], small_record.outputs, 1, 0)


def test_nan_is_rejected(small_record):
    """A NaN output sample raises SysidDataError naming its index."""
    outputs = small_record.outputs.copy()
    outputs[123] = np.nan
    with pytest.raises(SysidDataError, match="NaN/inf samples \\(first at index 123\\)"):
        fit_transfer_function(small_record.timepts, small_record.inputs, outputs, 1, 0)


def test_too_few_samples_for_the_order_is_rejected(small_record):
    """Fifty samples cannot support 5 poles and 4 zeros: InsufficientDataError with counts."""
    with pytest.raises(InsufficientDataError, match="expected at least 110 samples"):
        fit_transfer_function(small_record.timepts[:50], small_record.inputs[:50],
                              small_record.outputs[:50], 5, 4, fit_sample_rate_hz=None)


def test_non_uniform_time_is_rejected(small_record):
    """A jittered sample time raises NonUniformSamplingError naming the interval."""
    timepts = small_record.timepts.copy()
    timepts[500] += 0.001
    with pytest.raises(NonUniformSamplingError, match="uniformly spaced"):
        fit_transfer_function(timepts, small_record.inputs, small_record.outputs, 1, 0)


def test_invalid_orders_and_constant_input_are_rejected(small_record):
    """More zeros than poles, zero poles, or a constant input raise ValueError subclasses."""
    t, u, y = small_record.timepts, small_record.inputs, small_record.outputs
    with pytest.raises(ValueError, match="num_zeros"):
        fit_transfer_function(t, u, y, 2, 3)
    with pytest.raises(ValueError, match="num_poles"):
        fit_transfer_function(t, u, y, 0, 0)
    with pytest.raises(InsufficientDataError, match="constant"):
        fit_transfer_function(t, np.ones_like(u), y, 1, 0)


def test_initial_model_of_lower_order_starts_the_fit():
    """Starting a 2-pole fit from a 1-pole model (plus a fast pole) recovers the 2-pole system."""
    record = make_record([6.0], [1.0, 5.0, 6.0], seed=9, noise_sigma=0.02)
    lower, _ = fit_transfer_function(record.timepts, record.inputs, record.outputs, 1, 0)
    model, _ = fit_transfer_function(record.timepts, record.inputs, record.outputs, 2, 0,
                                     initial_model=lower)
    assert max_relative_pole_error(model.poles, [-2.0, -3.0]) < 0.03
    with pytest.raises(ValueError, match="at most 1 poles"):
        fit_transfer_function(record.timepts, record.inputs, record.outputs, 1, 0, initial_model=model)
