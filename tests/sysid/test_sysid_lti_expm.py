"""The hand-written matrix exponential and FOH: as accurate as scipy's, and quiet when they overflow."""

import warnings

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from drake_cassie.sysid._lti import _expm, foh_discretize, simulate_tf

SIX_POLES = np.array([-1 + 30j, -1 - 30j, -2 + 20j, -2 - 20j, -40.0, -25.0])  # rad/s


def _companion_foh_block(poles, dt):
    """The augmented FOH matrix [[A dt, B dt, 0], [0, 0, 1], [0, 0, 0]] of 1 / prod(s - p)."""
    A, B, _, _ = scipy.signal.tf2ss([1.0], np.real(np.poly(poles)))
    n = A.shape[0]
    block = np.zeros((n + 2, n + 2))
    block[:n, :n], block[:n, n:n + 1], block[n, n + 1] = A * dt, B * dt, 1.0
    return block


def _normwise_relative_error(value, reference):
    return np.max(np.abs(value - reference)) / np.max(np.abs(reference))


def test_expm_matches_scipy_on_a_stable_block():
    """A lightly damped 3-state block's exponential agrees with scipy.linalg.expm to 1e-12."""
    A = np.array([[-0.5, 2.0, 0.0], [-2.0, -0.5, 1.0], [0.0, 0.0, -3.0]]) * 0.7
    np.testing.assert_allclose(_expm(A), scipy.linalg.expm(A), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("dt", [0.0005, 0.01, 0.1], ids=lambda dt: f"dt={dt}s")
def test_expm_of_a_companion_matrix_matches_scipy(dt):
    """A 6-pole companion block agrees with scipy.linalg.expm to 1e-12 (normwise)."""
    # Without balancing, the squarings its large 1-norm asks for left 2e-9 at dt = 0.1 s.
    block = _companion_foh_block(SIX_POLES, dt)
    assert _normwise_relative_error(_expm(block), scipy.linalg.expm(block)) < 1e-12


@pytest.mark.parametrize("dt", [0.0005, 0.01, 0.2], ids=lambda dt: f"dt={dt}s")
def test_foh_discretize_matches_scipy_cont2discrete(dt):
    """foh_discretize equals scipy.signal.cont2discrete(method='foh') to 1e-11 (each matrix)."""
    numerator = [0.5, -1.0, 3.0, 0.2, 8.0, 1.0, 2.0]       # biproper: D != 0
    state_space = scipy.signal.tf2ss(numerator, np.real(np.poly(SIX_POLES)))
    expected = scipy.signal.cont2discrete(state_space, dt, method="foh")[:4]
    for value, reference in zip(foh_discretize(*state_space, dt), expected):
        assert _normwise_relative_error(value, reference) < 1e-11


def test_expm_beyond_float_range_is_non_finite_without_a_warning():
    """exp(800) overflows: the result is non-finite and no RuntimeWarning reaches the user."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = _expm(np.array([[800.0, 1.0], [0.0, 800.0]]))
    assert not np.all(np.isfinite(result))


def test_far_unstable_discretisation_is_silent():
    """1/(s - 400) at dt = 5 s overflows: FOH is non-finite, simulation refuses, no RuntimeWarning."""
    state_space = scipy.signal.tf2ss([1.0], [1.0, -400.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Ad, Bd, _, Dd = foh_discretize(*state_space, 5.0)
        with pytest.raises(np.linalg.LinAlgError):
            simulate_tf([1.0], [1.0, -400.0], 5.0, np.ones(50))
    assert not np.all(np.isfinite(np.concatenate([Ad.ravel(), Bd.ravel(), Dd.ravel()])))
