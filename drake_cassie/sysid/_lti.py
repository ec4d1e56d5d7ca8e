"""Fast, well-conditioned simulation of small LTI systems on long uniform records.

Private helpers shared by fitting and metrics. A continuous system is
discretised exactly for piecewise-linear input (first-order hold, FOH), each
output is turned into second-order sections from its discrete poles and
zeros (zeros from the Rosenbrock pencil, not from polynomial roots, so poles
clustered near z = 1 at 2 kHz stay accurate) and run through
``scipy.signal.sosfilt``. Direct-form ``lfilter`` on the same model loses
several digits at 2 kHz from third order up. Several outputs that share the
state (the derivative filters s^k / A(s) of SRIVC) share one discretisation.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg
import scipy.signal


def continuous_state_space(numerator, denominator):
    """Control canonical (A, B, C, D) of numerator/denominator (scipy ``tf2ss``)."""
    with warnings.catch_warnings():
        # Leading numerator coefficients ~ 0 are legitimate here (fewer zeros).
        warnings.simplefilter("ignore", scipy.signal.BadCoefficients)
        A, B, C, D = scipy.signal.tf2ss(numerator, denominator)
    return (np.atleast_2d(A).astype(float), np.atleast_2d(B).astype(float),
            np.atleast_2d(C).astype(float), np.atleast_2d(D).astype(float))


def foh_discretize(A, B, C, D, dt: float):
    """First-order-hold (triangle-hold) discretisation, as scipy's ``cont2discrete(..., 'foh')``.

    Exact when the input is linear between samples. One matrix exponential of
    the augmented (n + 2m) matrix, the same as scipy's (agreement to 1e-11 is
    tested); by hand only so that it goes through :func:`_expm`. A far-unstable
    system (exponential beyond the float range) gives non-finite matrices,
    silently.
    """
    n, m = B.shape
    if n == 0:
        return A, B, C, D
    augmented = np.zeros((n + 2 * m, n + 2 * m))
    augmented[:n, :n] = A * dt
    augmented[:n, n:n + m] = B * dt
    augmented[n:n + m, n + m:] = np.eye(m)
    exponential = _expm(augmented)
    phi = exponential[:n, :n]
    gamma1 = exponential[:n, n:n + m]
    gamma2 = exponential[:n, n + m:]
    with np.errstate(over="ignore", invalid="ignore"):
        Bd = gamma1 - gamma2 + phi @ gamma2
        Dd = D + C @ gamma2
    return phi, Bd, C, Dd


class DiscreteLti:
    """Single-input, multi-output discrete system (x+ = Ad x + Bd u, y = Cd x + Dd u).

    Each output row is simulated as second-order sections with a pure delay
    for the zeros at infinity.
    """

    def __init__(self, Ad, Bd, Cd, Dd):
        self.Ad, self.Bd = np.asarray(Ad, float), np.asarray(Bd, float)
        self.Cd, self.Dd = np.atleast_2d(np.asarray(Cd, float)), np.atleast_2d(np.asarray(Dd, float))
        self.order = self.Ad.shape[0]
        self.num_outputs = self.Cd.shape[0]
        self._sections = []      # per output: (sos or None, delay)
        if self.order == 0:
            return
        self.poles = np.linalg.eigvals(self.Ad)
        pole_pairs = _pair_roots(self.poles)
        identity = np.eye(self.order)
        for row in range(self.num_outputs):
            c_row, d_value = self.Cd[row:row + 1], self.Dd[row:row + 1, :1]
            zeros = _pencil_zeros(self.Ad, self.Bd, c_row, d_value)
            z0 = _evaluation_point(self.poles, zeros)
            # A far-unstable candidate's gain overflows: that row outputs zero, silently.
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                response = (c_row @ np.linalg.solve(z0 * identity - self.Ad, self.Bd) + d_value)[0, 0]
                gain = response * np.prod(z0 - self.poles) / np.prod(z0 - zeros)
            if not np.isfinite(gain) or abs(gain) == 0.0:
                self._sections.append((None, 0))
                continue
            delay = self.order - zeros.size
            zero_pairs = _pair_roots(np.concatenate([zeros, np.zeros(delay)]))
            sos = np.zeros((len(pole_pairs), 6))
            for index, (poles_in, zeros_in) in enumerate(zip(pole_pairs, zero_pairs)):
                sos[index, :3] = _section_polynomial(zeros_in)
                sos[index, 3:] = _section_polynomial(poles_in)
            sos[0, :3] *= float(np.real(gain))
            self._sections.append((sos, delay))

    def steady_state_gains(self) -> np.ndarray:
        """H_i(z = 1) per output; nan where there is a pole at z = 1."""
        if self.order == 0:
            return self.Dd[:, 0].copy()
        matrix = np.eye(self.order) - self.Ad
        if np.linalg.cond(matrix) > 1e13:
            return np.full(self.num_outputs, np.nan)
        return (self.Cd @ np.linalg.solve(matrix, self.Bd) + self.Dd)[:, 0]

    def simulate(self, inputs, *, from_rest: bool = False, rows=None, out=None) -> np.ndarray:
        """Outputs, shape (N, num_outputs), starting at the equilibrium for inputs[0].

        With ``from_rest`` (or for a system with a pole at z = 1) the state
        starts at zero instead. ``rows`` (a slice or index list) computes only
        those outputs, in that order; ``out`` (shape (N, len(rows))) receives
        them without an extra copy.
        """
        inputs = np.asarray(inputs, dtype=float)
        selected = list(range(self.num_outputs))
        if rows is not None:
            selected = selected[rows] if isinstance(rows, slice) else list(rows)
        outputs = np.empty((inputs.size, len(selected))) if out is None else out
        if self.order == 0:
            outputs[:] = inputs[:, None] * self.Dd[selected, 0][None, :]
            return outputs
        gains = self.steady_state_gains()[selected]
        u0 = 0.0 if (from_rest or not np.all(np.isfinite(gains))) else float(inputs[0])
        deviation = inputs - u0 if u0 != 0.0 else inputs
        for row, (sos, delay) in enumerate(self._sections[k] for k in selected):
            if sos is None:
                outputs[:, row] = 0.0
                continue
            response = scipy.signal.sosfilt(sos, deviation)
            if delay:
                outputs[:delay, row] = 0.0
                outputs[delay:, row] = response[:-delay]
            else:
                outputs[:, row] = response
            if u0 != 0.0:
                with np.errstate(over="ignore", invalid="ignore"):   # a diverging free run
                    outputs[:, row] += gains[row] * u0
        return outputs


def discrete_from_tf(numerator, denominator, dt: float) -> DiscreteLti:
    """FOH discretisation of the continuous numerator/denominator at period dt (s)."""
    numerator = np.atleast_1d(np.asarray(numerator, dtype=float))
    denominator = np.atleast_1d(np.asarray(denominator, dtype=float))
    if denominator.size == 1:
        gain = numerator[-1] / denominator[0]
        return DiscreteLti(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[gain]]))
    return DiscreteLti(*foh_discretize(*continuous_state_space(numerator, denominator), dt))


def simulate_tf(numerator, denominator, dt: float, inputs, *, from_rest: bool = False) -> np.ndarray:
    """Free-run output of the continuous numerator/denominator, FOH at period dt (s)."""
    return discrete_from_tf(numerator, denominator, dt).simulate(inputs, from_rest=from_rest)[:, 0]


def derivative_filter_bank(denominator, dt: float) -> DiscreteLti:
    """Outputs s^k / A(s) v for k = n, n-1, ..., 0 (column order), FOH at period dt (s).

    The states of the control canonical form of 1 / A(s) are exactly
    s^(n-1)/A v ... 1/A v; the k = n row is -a . x + v.
    """
    denominator = np.asarray(denominator, dtype=float)
    denominator = denominator / denominator[0]
    n = denominator.size - 1
    A = np.zeros((n, n))
    A[0, :] = -denominator[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = np.vstack([-denominator[1:][None, :], np.eye(n)])
    D = np.zeros((n + 1, 1))
    D[0, 0] = 1.0
    return DiscreteLti(*foh_discretize(A, B, C, D, dt))


def _expm(matrix: np.ndarray) -> np.ndarray:
    """Matrix exponential of a small matrix: balancing, Taylor series, scaling and squaring.

    Kept instead of ``scipy.linalg.expm`` for speed, measured on the 2-core
    machine with a background job: with pydrake loaded (as in every fit),
    scipy's expm costs 5-8 ms per 8 x 8 call (its LAPACK calls wait on
    OpenBLAS threads; 15-30 us with OPENBLAS_NUM_THREADS=1) against ~0.1 ms
    here, and ``select_order`` on a 100 s, 2 kHz record takes 44 s, not 8 s.

    The matrix is first balanced (LAPACK ``gebal`` through
    ``scipy.linalg.matrix_balance``; a power-of-2 diagonal similarity, so
    exact): a companion matrix's 1-norm is far above its spectral radius, and
    the squarings that norm asks for lose up to 2e-9 relative accuracy
    (4e-14 once balanced, against a 40-digit reference; tested). The series
    is truncated at order 16 after scaling the norm below 0.25 (remainder
    < 0.25^17 / 17! ~ 1e-25 relative). An exponential beyond the float range
    (a far-unstable candidate met during a structure search) comes back
    non-finite, silently: the fit scores such a candidate as no fit.
    """
    if matrix.size == 0:
        return np.eye(matrix.shape[0])
    if not np.all(np.isfinite(matrix)):
        return np.full(matrix.shape, np.nan)
    balanced, (scale, _) = scipy.linalg.matrix_balance(matrix, permute=False, separate=True)
    norm = float(np.max(np.sum(np.abs(balanced), axis=1)))
    squarings = max(0, int(np.ceil(np.log2(norm / 0.25)))) if norm > 0.25 else 0
    scaled = balanced / (2.0 ** squarings)
    term = np.eye(matrix.shape[0])
    result = term.copy()
    for order in range(1, 17):
        term = term @ scaled / order
        result += term
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(squarings):
            result = result @ result
        return result * (scale[:, None] / scale[None, :])


def _pencil_zeros(Ad, Bd, c_row, d_value) -> np.ndarray:
    n = Ad.shape[0]
    pencil_a = np.block([[Ad, Bd], [c_row, d_value]])
    pencil_b = np.zeros_like(pencil_a)
    pencil_b[:n, :n] = np.eye(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        eigenvalues = scipy.linalg.eigvals(pencil_a, pencil_b)
    return eigenvalues[np.isfinite(eigenvalues) & (np.abs(eigenvalues) < 1e8)][:n]


def _evaluation_point(poles: np.ndarray, zeros: np.ndarray) -> complex:
    candidates = (1.0, -1.0, 2.0, 1j, -2.0, 0.5 + 0.5j)
    roots = np.concatenate([poles, zeros])
    if roots.size == 0:
        return complex(candidates[0])
    distances = [np.min(np.abs(c - roots)) for c in candidates]
    for candidate, distance in zip(candidates, distances):
        if distance > 1e-3:
            return complex(candidate)
    return complex(candidates[int(np.argmax(distances))])


def _pair_roots(roots: np.ndarray) -> list[np.ndarray]:
    """Group roots into real-coefficient sections: conjugate pairs, then pairs of reals.

    An odd root count leaves one real root alone in the last section.
    """
    roots = np.asarray(roots, dtype=complex)
    tolerance = 1e-9 * np.maximum(1.0, np.abs(roots))
    is_real = np.abs(roots.imag) <= tolerance
    reals = list(np.sort(roots[is_real].real))
    upper = sorted(roots[~is_real & (roots.imag > 0)], key=abs)
    lower = list(roots[~is_real & (roots.imag < 0)])
    groups = []
    for root in upper:
        if lower:
            partner = min(range(len(lower)), key=lambda k: abs(lower[k] - np.conj(root)))
            mean = 0.5 * (root + np.conj(lower.pop(partner)))
        else:
            mean = root
        groups.append(np.array([mean, np.conj(mean)]))
    reals.extend(r.real for r in lower)  # unmatched (should not happen for real systems)
    reals.sort()
    for index in range(0, len(reals) - 1, 2):
        groups.append(np.array([reals[index], reals[index + 1]], dtype=complex))
    if len(reals) % 2:
        groups.append(np.array([reals[-1]], dtype=complex))
    return groups


def _section_polynomial(roots: np.ndarray) -> np.ndarray:
    """[1, c1, c2] in powers of z^-1 of prod(1 - r z^-1) over at most two roots."""
    if roots.size == 0:
        return np.array([1.0, 0.0, 0.0])
    if roots.size == 1:
        return np.array([1.0, -roots[0].real, 0.0])
    return np.array([1.0, -(roots[0] + roots[1]).real, (roots[0] * roots[1]).real])
