"""The hand-written matrix exponential: accurate, and quiet when it overflows."""

import warnings

import numpy as np
import scipy.linalg

from drake_cassie.sysid._lti import _expm


def test_expm_matches_scipy_on_a_stable_block():
    """A lightly damped 3-state block's exponential agrees with scipy.linalg.expm to 1e-12."""
    A = np.array([[-0.5, 2.0, 0.0], [-2.0, -0.5, 1.0], [0.0, 0.0, -3.0]]) * 0.7
    np.testing.assert_allclose(_expm(A), scipy.linalg.expm(A), rtol=1e-12, atol=1e-14)


def test_expm_beyond_float_range_is_non_finite_without_a_warning():
    """exp(800) overflows: the result is non-finite and no RuntimeWarning reaches the user."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = _expm(np.array([[800.0, 1.0], [0.0, 800.0]]))
    assert not np.all(np.isfinite(result))
