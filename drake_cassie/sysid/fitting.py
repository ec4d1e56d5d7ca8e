"""Fit a continuous-time transfer function to one sampled input/output channel.

Model structure (output error): y(t) = B(s)/A(s) u(t) + c + e(t), with
A monic of degree ``num_poles``, B of degree ``num_zeros`` and an optional
constant output offset c; e is whatever the model does not explain
(measurement noise, stepping oscillation), not modelled.

Method:
1. Anti-aliased decimation (polyphase FIR, ``scipy.signal.resample_poly``)
   to ``fit_sample_rate_hz`` (default 100 Hz). Both u and y pass the same
   filter, so the input/output relation is unchanged below the new Nyquist.
2. SRIVC (simplified refined instrumental variable for continuous-time
   models, Young & Jakeman): least squares with state-variable filters
   s^k / A_j(s), iterated with the model's own noise-free output as the
   instrument until A_j stops changing. Its fixed point is the
   output-error estimate for white or coloured noise uncorrelated with u.
   The first pass uses a fixed prefilter with distinct poles.
3. Optional continuous-time output-error refinement: Levenberg-Marquardt
   (``scipy.optimize.least_squares``) on the free-run simulation error at the
   fit rate, from the SRIVC estimate.

The record is assumed to start at rest (equilibrium for the first input
sample). No stability constraint is imposed; unstable fits are flagged in the
diagnostics. Simulation treats the input as linear between samples
(first-order hold) and runs as second-order sections, so 1e6 samples at
2 kHz are routine.
"""

from __future__ import annotations

import dataclasses
import time
import warnings as _warnings

import numpy as np
import scipy.optimize
import scipy.signal

from drake_cassie.sysid import _lti
from drake_cassie.sysid.errors import (FitFailedError, InsufficientDataError, SysidDataError,
                                       check_signal, check_timepts)
from drake_cassie.sysid.metrics import fit_percent
from drake_cassie.sysid.model import IdentifiedTransferFunction

DEFAULT_FIT_SAMPLE_RATE_HZ = 100.0
"""Rate the data is decimated to before fitting (Hz); None fits at the record's rate."""

MIN_SAMPLES_PER_PARAMETER = 10
"""At the fit rate, at least this many samples per estimated parameter."""

MAX_POLES = 10
"""Largest number of poles accepted (coefficient fits beyond this are ill-conditioned)."""

COST_TOLERANCE = 1e-6
"""SRIVC also stops when the free-run squared error changes by less than this fraction."""

FULL_RATE_MAX_PASSES = 2
"""Full-rate SRIVC passes after starting from the decimated fit (each pass filters the whole record)."""

MAX_DIVERGING_PASSES = 5
"""SRIVC gives up after this many consecutive estimates whose free run diverges."""

REFINE_GAIN = 1e-5
"""The refinement replaces SRIVC only if it lowers the squared error by more than this fraction."""

FULL_RATE_REFINE_LIMIT = 200_000
"""With ``refine=None``, the output-error refinement runs only up to this many fit-rate samples."""

_INITIAL_PREFILTER_SPREAD = 1.6
"""Ratio between successive poles of the first-pass prefilter (distinct, real)."""


@dataclasses.dataclass
class FitDiagnostics:
    """What a fit did and how well it did it.

    Attributes:
        method: ``"srivc"`` or ``"srivc+oe"`` (SRIVC then output-error refinement).
        fit_percent: free-run fit % on the full-rate record (MATLAB compare convention).
        fit_percent_at_fit_rate: free-run fit % on the decimated record the fit used.
        output_offset: constant c such that y ~= G(s) u + c with the state
            starting at equilibrium for u[0] (output units).
        sample_rate_hz: rate of the record (Hz).
        fit_sample_rate_hz: rate the fit ran at after decimation (Hz).
        decimation_factor: record rate / fit rate.
        num_samples: samples in the record.
        duration_s: record length (s).
        srivc_iterations: SRIVC passes (the first is the least-squares pass).
        srivc_converged: whether the SRIVC parameters settled to ``tolerance``.
        refine_evaluations: free-run simulations spent by the refinement (0 if none).
        wall_time_s: wall-clock time of the whole fit, decimation included (s).
        is_stable, is_minimum_phase: of the returned model.
        warnings: human-readable flags (unstable fit, no convergence, ...).
        predicted_outputs: free-run prediction on the full-rate record.
    """

    method: str
    fit_percent: float
    fit_percent_at_fit_rate: float
    output_offset: float
    sample_rate_hz: float
    fit_sample_rate_hz: float
    decimation_factor: int
    num_samples: int
    duration_s: float
    srivc_iterations: int
    srivc_converged: bool
    refine_evaluations: int
    wall_time_s: float
    is_stable: bool
    is_minimum_phase: bool
    warnings: list[str] = dataclasses.field(default_factory=list)
    predicted_outputs: np.ndarray | None = dataclasses.field(default=None, repr=False)


def fit_transfer_function(timepts, inputs, outputs, num_poles: int, num_zeros: int | None = None,
                          *, fit_sample_rate_hz: float | None = DEFAULT_FIT_SAMPLE_RATE_HZ,
                          refine: bool | None = None, estimate_offset: bool = True,
                          input_name: str = "u", output_name: str = "y",
                          provenance: dict | None = None, max_iterations: int = 20,
                          tolerance: float = 1e-5, initial_denominator=None,
                          initial_model: IdentifiedTransferFunction | None = None,
                          score_full_rate: bool = True,
                          ) -> tuple[IdentifiedTransferFunction, FitDiagnostics]:
    """Fit G(s) = B(s)/A(s) with ``num_poles`` poles and ``num_zeros`` zeros.

    Args:
        timepts: uniformly spaced sample times, shape (N,) (s).
        inputs: input samples u, shape (N,) (input units).
        outputs: output samples y, shape (N,) (output units).
        num_poles: degree of A (1 .. 10).
        num_zeros: degree of B (0 .. num_poles); default num_poles - 1
            (MATLAB tfest's default).
        fit_sample_rate_hz: decimate to about this rate before fitting (Hz);
            None fits at the record's own rate. Keep it well above the fastest
            pole of interest (100 Hz resolves poles up to ~ 2 pi 20 rad/s well).
        refine: run the output-error refinement after SRIVC; None (default)
            runs it when the fit-rate record has at most
            FULL_RATE_REFINE_LIMIT samples (it costs ~ 2 (p + 1) simulations
            per iteration, p = number of parameters).
        estimate_offset: estimate a constant output offset c (else c = 0
            relative to the equilibrium of the first input sample).
        input_name, output_name: signal names stored in the model.
        provenance: extra entries for the model's provenance (e.g. seed,
            experiment name); JSON-serialisable.
        max_iterations: SRIVC iteration limit.
        tolerance: SRIVC stops when the relative parameter change is below this.
        initial_denominator: optional monic A(s) coefficients for the first
            prefilter. Default: at full rate on a long record, the
            denominator of a quick SRIVC fit at DEFAULT_FIT_SAMPLE_RATE_HZ;
            otherwise distinct real poles spread around the record's bandwidth.
        initial_model: optional starting model (any structure with at most
            num_poles poles and num_zeros zeros, e.g. a lower-order fit): its
            coefficients, padded with a fast pole at 3 x its largest pole
            magnitude, start both SRIVC and the refinement.
        score_full_rate: also simulate on the full-rate record for
            ``fit_percent`` and ``predicted_outputs`` (else both refer to the
            fit rate).

    Returns:
        (model, diagnostics). The model's ``fit_percent`` is the full-rate
        free-run fit; its provenance records the data and the method.

    Raises:
        SysidDataError: shapes differ, NaN/inf, a constant input or output.
        FitFailedError: the estimator produced no finite model.
        NonUniformSamplingError: timepts not uniform.
        InsufficientDataError: fewer than MIN_SAMPLES_PER_PARAMETER samples
            per parameter at the fit rate.
        ValueError: invalid orders or rates.
    """
    start_clock = time.perf_counter()
    timepts, dt = check_timepts(timepts)
    inputs = check_signal(inputs, "inputs", length=timepts.size)
    outputs = check_signal(outputs, "outputs", length=timepts.size)
    num_poles, num_zeros = _check_orders(num_poles, num_zeros)
    sample_rate_hz = 1.0 / dt
    factor = 1
    if fit_sample_rate_hz is not None:
        if not fit_sample_rate_hz > 0.0:
            raise ValueError(f"fit_sample_rate_hz must be > 0 Hz or None; received {fit_sample_rate_hz}")
        factor = max(1, int(round(sample_rate_hz / fit_sample_rate_hz)))
    num_parameters = num_poles + num_zeros + 1 + int(estimate_offset)
    needed = MIN_SAMPLES_PER_PARAMETER * num_parameters
    available = -(-timepts.size // factor)
    if available < needed:
        raise InsufficientDataError(
            f"too few samples for {num_poles} poles and {num_zeros} zeros: expected at least "
            f"{needed} samples at the fit rate ({MIN_SAMPLES_PER_PARAMETER} per parameter); "
            f"received {available} ({timepts.size} at {sample_rate_hz:g} Hz, decimation factor "
            f"{factor})")
    if np.ptp(inputs) == 0.0:
        raise InsufficientDataError("inputs are constant: the record carries no excitation")
    if np.ptp(outputs) == 0.0:
        raise InsufficientDataError("outputs are constant: nothing to identify")

    u0 = float(inputs[0])
    u_fit, y_fit = decimate(inputs, factor), decimate(outputs, factor)
    dt_fit = dt * factor
    u_dev = u_fit - u0
    flags: list[str] = []

    iteration_limit = max_iterations
    start_theta = None                  # a complete parameter guess, if one is known
    if initial_model is not None:
        if initial_denominator is not None:
            raise ValueError("pass initial_model or initial_denominator, not both")
        start_theta = _theta_from_model(initial_model, num_poles, num_zeros, u0, estimate_offset)
        initial_denominator, initial_numerator, initial_offset = _unpack(start_theta, num_poles,
                                                                         num_zeros)
    elif initial_denominator is None:
        coarse = max(1, int(round(sample_rate_hz / DEFAULT_FIT_SAMPLE_RATE_HZ)))
        if factor == 1 and coarse > 1 and -(-timepts.size // coarse) >= 5 * needed:
            # Full-rate fit of a long record: start from the cheap decimated fit,
            # then polish with a few full-rate passes.
            start_theta, _, _ = _srivc(decimate(inputs, coarse) - u0, decimate(outputs, coarse),
                                       dt * coarse, num_poles, num_zeros, estimate_offset,
                                       _default_prefilter(num_poles, None, decimate(outputs, coarse),
                                                          dt * coarse),
                                       max_iterations, tolerance)
            initial_denominator, initial_numerator, initial_offset = _unpack(
                start_theta, num_poles, num_zeros)
            iteration_limit = min(max_iterations, FULL_RATE_MAX_PASSES)
        else:
            initial_denominator = _default_prefilter(num_poles, u_dev, y_fit, dt_fit)
            initial_numerator = initial_offset = None
    else:
        initial_denominator = np.asarray(initial_denominator, dtype=float)
        if initial_denominator.size != num_poles + 1:
            raise ValueError(f"initial_denominator must have {num_poles + 1} coefficients; "
                             f"received {initial_denominator.size}")
        initial_denominator = initial_denominator / initial_denominator[0]
        initial_numerator = initial_offset = None
    theta, iterations, converged = _srivc(u_dev, y_fit, dt_fit, num_poles, num_zeros,
                                          estimate_offset, initial_denominator,
                                          iteration_limit, tolerance, initial_numerator,
                                          initial_offset)
    if start_theta is not None and (_cost(start_theta, u_dev, y_fit, dt_fit, num_poles)
                                    < _cost(theta, u_dev, y_fit, dt_fit, num_poles)):
        theta = start_theta             # SRIVC wandered off a better starting model
    if not converged and iteration_limit == max_iterations:
        flags.append(f"SRIVC did not converge in {max_iterations} iterations")
    method = "srivc"
    evaluations = 0
    if refine is None:
        refine = y_fit.size <= FULL_RATE_REFINE_LIMIT
    if refine:
        refined, evaluations = _refine_output_error(theta, u_dev, y_fit, dt_fit, num_poles,
                                                    num_zeros, estimate_offset)
        # Keep the refinement only if it lowers the error noticeably: along the
        # flat valley of a near-cancelling pole/zero pair it would otherwise
        # trade a well-placed pole for an equally good but arbitrary one.
        srivc_cost = _cost(theta, u_dev, y_fit, dt_fit, num_poles)
        if _cost(refined, u_dev, y_fit, dt_fit, num_poles) < (1.0 - REFINE_GAIN) * srivc_cost:
            theta = refined
        method = "srivc+oe"

    denominator, numerator, offset = _unpack(theta, num_poles, num_zeros)
    predicted_fit_rate = _simulate_deviation(numerator, denominator, dt_fit, u_dev) + offset
    fit_at_fit_rate = fit_percent(y_fit, predicted_fit_rate)
    provisional = IdentifiedTransferFunction(numerator, denominator, input_name, output_name)
    dc_gain = provisional.dc_gain
    output_offset = offset - dc_gain * u0 if np.isfinite(dc_gain) else offset
    if score_full_rate and factor > 1:
        predicted = _simulate_deviation(numerator, denominator, dt, inputs - u0) + offset
        full_fit = fit_percent(outputs, predicted)
    else:
        predicted, full_fit = predicted_fit_rate, fit_at_fit_rate
    if not provisional.is_stable:
        flags.append("unstable fit: poles " + ", ".join(
            f"{p:.4g}" for p in provisional.poles if p.real >= 0.0))
    wall_time = time.perf_counter() - start_clock

    record = {
        "method": method,
        "num_poles": num_poles,
        "num_zeros": num_zeros,
        "input_name": input_name,
        "output_name": output_name,
        "sample_rate_hz": sample_rate_hz,
        "fit_sample_rate_hz": sample_rate_hz / factor,
        "num_samples": int(timepts.size),
        "duration_s": float(timepts[-1] - timepts[0] + dt),
        "start_time_s": float(timepts[0]),
        "output_offset": float(output_offset),
        "fit_percent_at_fit_rate": float(fit_at_fit_rate),
    }
    record.update(provenance or {})
    model = IdentifiedTransferFunction(numerator, denominator, input_name, output_name,
                                       fit_percent=float(full_fit), provenance=record)
    diagnostics = FitDiagnostics(
        method=method, fit_percent=float(full_fit), fit_percent_at_fit_rate=float(fit_at_fit_rate),
        output_offset=float(output_offset), sample_rate_hz=sample_rate_hz,
        fit_sample_rate_hz=sample_rate_hz / factor, decimation_factor=factor,
        num_samples=int(timepts.size), duration_s=record["duration_s"],
        srivc_iterations=iterations, srivc_converged=converged, refine_evaluations=evaluations,
        wall_time_s=wall_time, is_stable=model.is_stable, is_minimum_phase=model.is_minimum_phase,
        warnings=flags, predicted_outputs=predicted)
    return model, diagnostics


def decimate(signal: np.ndarray, factor: int) -> np.ndarray:
    """Anti-aliased downsampling by an integer factor (zero-phase polyphase FIR).

    Keeps samples 0, factor, 2 factor, ...; the first and last samples are
    padded by linear extrapolation so the ends carry no filter transient.
    """
    if factor == 1:
        return np.asarray(signal, dtype=float)
    return scipy.signal.resample_poly(signal, 1, factor, padtype="line")


# ----- SRIVC -------------------------------------------------------------------------
def _srivc(u, y, dt, n, m, estimate_offset, prefilter, max_iterations, tolerance,
           initial_numerator=None, initial_offset=None):
    """SRIVC iterations; returns (theta = [a_1..a_n, b_0..b_m, c], iterations, converged).

    The state-variable filters start at rest, so the output they see must
    start near zero: the offset estimate is removed from y before filtering
    and refined by a constant regressor at each pass (a filtered jump of y at
    t = 0 would otherwise bias every pass whose prefilter differs from A).
    """
    offset = _initial_level(y, dt) if estimate_offset else 0.0
    if estimate_offset and initial_offset is not None:
        offset = float(initial_offset)
    theta = None
    numerator = initial_numerator
    converged = False
    iterations = 0
    best_theta, best_cost, previous_cost = None, np.inf, np.inf
    last_theta = None
    diverging = 0                       # consecutive passes whose free run blows up
    # One work array, W = [target | Y_(n-1..0) | U_(m..0) | (1) | X_(n-1..0)], with
    # target = s^n/A y, Y = s^k/A y, U = s^k/A u, X = s^k/A x (instrument);
    # regressors [-Y, U, 1], instruments [-X, U, 1]. Normal equations from one
    # Gram matrix W^T W: the long arrays are written once and read once.
    e = int(estimate_offset)
    width = 1 + n + (m + 1) + e + n
    work = np.empty((width, y.size)).T          # column-major: each column contiguous
    if e:
        work[:, 1 + n + m + 1] = 1.0
    y_columns = slice(0, n + 1)
    u_columns = slice(n + 1, n + m + 2)
    x_columns = slice(n + m + 2 + e, width)
    signs = np.ones(width)
    signs[1:n + 1] = -1.0
    signs[x_columns] = -1.0
    regressor_index = np.arange(1, n + m + 2 + e)
    instrument_index = np.concatenate([np.arange(x_columns.start, width),
                                       np.arange(n + 1, n + m + 2 + e)])
    for iterations in range(1, max_iterations + 1):
        stable_prefilter = _stabilised(prefilter)
        bank = _lti.derivative_filter_bank(stable_prefilter, dt)
        # Instrument: a noise-free output built from u alone. Before any model
        # exists, the prefilter's unit-gain low-pass of u (basic IV); least
        # squares there would fit coloured output noise (e.g. a stepping
        # oscillation) with lightly damped poles.
        instrument_numerator = (numerator if numerator is not None
                                else stable_prefilter[-1:])
        with np.errstate(over="ignore", invalid="ignore"):
            bank.simulate(y - offset, from_rest=True, out=work[:, y_columns])
            bank.simulate(u, from_rest=True, rows=slice(n - m, n + 1), out=work[:, u_columns])
            noise_free = _simulate_deviation(instrument_numerator, stable_prefilter, dt, u)
            bank.simulate(noise_free, from_rest=True, rows=slice(1, n + 1),
                          out=work[:, x_columns])
            gram = work.T @ work
        gram *= signs[:, None] * signs[None, :]
        solution = _instrumental_solve(gram[np.ix_(instrument_index, regressor_index)],
                                       gram[instrument_index, 0],
                                       np.sqrt(np.diag(gram)[regressor_index]))
        if estimate_offset:
            offset += float(solution[-1])
            solution = solution[:-1]
        new_theta = np.append(solution, offset)
        if not np.all(np.isfinite(new_theta)):
            break
        last_theta = new_theta
        cost = _cost(new_theta, u, y, dt, n)
        diverging = diverging + 1 if not np.isfinite(cost) else 0
        if diverging >= MAX_DIVERGING_PASSES:
            break
        if cost < best_cost:
            best_theta, best_cost = new_theta, cost
        if theta is not None:
            change = np.linalg.norm(new_theta - theta) / max(np.linalg.norm(theta), 1e-12)
            # Parameters settled, or the free-run cost no longer moves (a
            # near-cancelling pole/zero pair can drift without changing the fit).
            if change < tolerance or (np.isfinite(cost) and
                                      abs(previous_cost - cost) <= COST_TOLERANCE * cost):
                converged = True
                theta = new_theta
                break
        theta, previous_cost = new_theta, cost
        prefilter, numerator, _ = _unpack(theta, n, m)
    if best_theta is None:
        if last_theta is None:
            raise FitFailedError(f"SRIVC found no finite estimate for {n} poles and {m} zeros "
                                 "(singular normal equations: the input may not excite this order)")
        best_theta, converged = last_theta, False     # every estimate diverges in free run
    return best_theta, iterations, converged


def _initial_level(y, dt):
    """Mean output over the first 0.5 s (at most 5 % of the record): the resting level."""
    count = int(np.clip(round(0.5 / dt), 1, max(1, y.size // 20)))
    return float(np.mean(y[:count]))


def _instrumental_solve(normal, right, scale):
    """theta from the IV normal equations normal @ theta = right, column-scaled by ``scale``."""
    scale = np.where(scale > 0.0, scale, 1.0)
    normal = normal / scale[None, :] / scale[:, None]
    right = right / scale
    if not np.all(np.isfinite(normal)) or not np.all(np.isfinite(right)):
        return None
    try:
        solution = np.linalg.solve(normal, right)
    except np.linalg.LinAlgError:
        solution = np.linalg.lstsq(normal, right, rcond=None)[0]
    return solution / scale


def _default_prefilter(n, u, y, dt):
    """Monic A_0(s) with distinct real poles centred on the record's bandwidth (rad/s)."""
    frequency, power = scipy.signal.welch(y - np.mean(y), fs=1.0 / dt,
                                          nperseg=min(y.size, 4096))
    cumulative = np.cumsum(power)
    if cumulative[-1] > 0.0:
        bandwidth_hz = frequency[np.searchsorted(cumulative, 0.9 * cumulative[-1])]
    else:
        bandwidth_hz = 0.0
    centre = 2.0 * np.pi * float(np.clip(bandwidth_hz, 0.05, 0.1 / dt))
    centre = max(centre, 2.0)                      # rad/s: not slower than the records allow
    poles = centre * _INITIAL_PREFILTER_SPREAD ** (np.arange(n) - 0.5 * (n - 1))
    return np.poly(-poles)


def _stabilised(denominator):
    """The same polynomial with right-half-plane roots mirrored into the left half plane."""
    roots = np.roots(denominator)
    if np.all(roots.real < 0.0):
        return np.asarray(denominator, dtype=float)
    mirrored = np.where(roots.real >= 0.0, -np.abs(roots.real) - 1e-6 + 1j * roots.imag, roots)
    return np.real(np.poly(mirrored))


# ----- output-error refinement -----------------------------------------------------------
def _refine_output_error(theta, u, y, dt, n, m, estimate_offset):
    scale = max(float(np.std(y)), 1e-12)
    evaluations = 0

    def residual(parameters):
        nonlocal evaluations
        evaluations += 1
        full = parameters if estimate_offset else np.append(parameters, 0.0)
        denominator, numerator, offset = _unpack(full, n, m)
        with np.errstate(over="ignore", invalid="ignore"):
            error = (_simulate_deviation(numerator, denominator, dt, u) + offset - y) / scale
        bad = ~np.isfinite(error)
        if bad.any():
            error[bad] = 1e6
        return np.clip(error, -1e6, 1e6)

    start = theta if estimate_offset else theta[:-1]
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore", RuntimeWarning)
        result = scipy.optimize.least_squares(residual, start, method="lm", x_scale="jac",
                                              xtol=1e-10, ftol=1e-10, max_nfev=40 * start.size)
    refined = result.x if estimate_offset else np.append(result.x, 0.0)
    return refined, evaluations


def _cost(theta, u, y, dt, n):
    m = theta.size - n - 2
    denominator, numerator, offset = _unpack(theta, n, m)
    with np.errstate(over="ignore", invalid="ignore"):
        error = _simulate_deviation(numerator, denominator, dt, u) + offset - y
        value = float(np.dot(error, error))
    return value if np.isfinite(value) else np.inf


# ----- helpers -----------------------------------------------------------------------------
def _simulate_deviation(numerator, denominator, dt, u_deviation):
    """Free run from rest of num/den for a deviation input (zero at t = 0); NaN if it cannot run."""
    if not (np.all(np.isfinite(numerator)) and np.all(np.isfinite(denominator))):
        return np.full(np.shape(u_deviation), np.nan)
    try:
        return _lti.simulate_tf(numerator, denominator, dt, u_deviation, from_rest=True)
    except (ValueError, np.linalg.LinAlgError):
        return np.full(np.shape(u_deviation), np.nan)


def _theta_from_model(model, n, m, u0, estimate_offset):
    """Parameters [a, b, c] of ``model`` extended to n poles and m zeros by fast poles."""
    if model.num_poles > n or model.num_zeros > m:
        raise ValueError(f"initial_model has {model.num_poles} poles and {model.num_zeros} zeros; "
                         f"expected at most {n} poles and {m} zeros")
    denominator, numerator = model.denominator, model.numerator
    fast = 3.0 * max(1.0, float(np.max(np.abs(model.poles)))) if model.num_poles else 1.0
    for _ in range(n - model.num_poles):
        denominator = np.polymul(denominator, [1.0, fast])
        numerator = numerator * fast
    numerator = np.concatenate([np.zeros(m + 1 - numerator.size), numerator])
    offset = 0.0
    if estimate_offset:
        gain = model.dc_gain if np.isfinite(model.dc_gain) else 0.0
        offset = float(model.provenance.get("output_offset", 0.0)) + gain * u0
    return np.concatenate([denominator[1:], numerator, [offset]])


def _unpack(theta, n, m, has_offset=True):
    denominator = np.concatenate([[1.0], theta[:n]])
    numerator = np.asarray(theta[n:n + m + 1], dtype=float)
    offset = float(theta[n + m + 1]) if has_offset and theta.size > n + m + 1 else 0.0
    return denominator, numerator, offset


def _check_orders(num_poles, num_zeros):
    if int(num_poles) != num_poles or not 1 <= num_poles <= MAX_POLES:
        raise ValueError(f"num_poles must be an integer in [1, {MAX_POLES}]; received {num_poles}")
    num_poles = int(num_poles)
    if num_zeros is None:
        num_zeros = num_poles - 1
    if int(num_zeros) != num_zeros or not 0 <= num_zeros <= num_poles:
        raise ValueError(f"num_zeros must be an integer in [0, num_poles = {num_poles}]; "
                         f"received {num_zeros}")
    return num_poles, int(num_zeros)


__all__ = ["FitDiagnostics", "fit_transfer_function", "decimate", "DEFAULT_FIT_SAMPLE_RATE_HZ",
           "MIN_SAMPLES_PER_PARAMETER", "SysidDataError"]
