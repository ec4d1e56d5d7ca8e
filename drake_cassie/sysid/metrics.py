"""Scoring identified models: fit %, free-run simulation, k-step-ahead prediction.

Fit % follows MATLAB ``compare``: ``(1 - NRMSE) x 100`` with
``NRMSE = ||y - yhat||_2 / ||y - mean(y)||_2``; 100 is perfect, 0 is no
better than the mean, and it is unbounded below.

Free-run simulation starts the model at the equilibrium for the first input
sample (the record is assumed to start at rest) and treats the input as
linear between samples (first-order hold), so it is exact for the
piecewise-linear excitations of :mod:`.excitation`.

k-step-ahead prediction: an output-error model (y = G u + e, no noise model)
predicts the same at every horizon; its k-step predictor *is* the free-run
simulation up to initial conditions (MATLAB's ``compare(data, sys, k)`` on a
tfest model). A distinct k-step figure needs the state reset from measured
outputs; :func:`k_step_ahead_prediction` does that with a steady-state
Kalman filter on the model plus a random-walk output disturbance, whose noise
levels are tuning choices stated in its docstring.
The paper's "1 measured step + 5-step-ahead prediction at 2 kHz" (2.5 ms
horizon) is reproduced in that sense only.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.signal

from drake_cassie.sysid import _lti
from drake_cassie.sysid.errors import SysidDataError, check_signal, check_timepts
from drake_cassie.sysid.model import IdentifiedMimoModel, IdentifiedTransferFunction

PAPER_LOWPASS_CUTOFF_HZ = 5.0
"""Cut-off of the low-pass the paper applies to measured vy / yaw rate before scoring (Hz)."""


def fit_percent(measured, predicted):
    """Fit % = (1 - ||y - yhat|| / ||y - mean(y)||) x 100 (MATLAB ``compare`` convention).

    Args:
        measured: measured output, shape (N,) or (N, k).
        predicted: model output, same shape.

    Returns:
        A float for 1-D input, an array of k fits for 2-D input (per column).
    """
    measured = np.asarray(measured, dtype=float)
    predicted = np.asarray(predicted, dtype=float)
    if measured.shape != predicted.shape:
        raise SysidDataError(f"measured and predicted must have the same shape; received "
                             f"{measured.shape} and {predicted.shape}")
    if measured.shape[0] < 2:
        raise SysidDataError(f"need at least 2 samples to score a fit; received {measured.shape[0]}")
    spread = np.linalg.norm(measured - measured.mean(axis=0), axis=0)
    if np.any(spread == 0.0):
        raise SysidDataError("measured output is constant: fit % is undefined")
    with np.errstate(over="ignore", invalid="ignore"):
        error = np.linalg.norm(measured - predicted, axis=0)
    fit = (1.0 - error / spread) * 100.0
    fit = np.where(np.isfinite(fit), fit, -np.inf)
    return float(fit) if fit.ndim == 0 else fit


def simulate(model, timepts, inputs, *, output_offset=0.0) -> np.ndarray:
    """Free-run output of a model for sampled inputs, starting at rest.

    Args:
        model: an IdentifiedTransferFunction (inputs shape (N,)) or an
            IdentifiedMimoModel (inputs shape (N, num_inputs)).
        timepts: uniform sample times (s), shape (N,).
        inputs: input samples in the model's input units.
        output_offset: constant added to the output (scalar, or one per
            channel for a MIMO model); a fit stores its estimate under
            ``provenance["output_offset"]``.

    Returns:
        Output samples, shape (N,) or (N, num_outputs). The state starts at
        the equilibrium for ``inputs[0]`` (zero for a model with a pole at 0).
    """
    timepts, dt = check_timepts(timepts)
    if isinstance(model, IdentifiedMimoModel):
        inputs = _check_mimo_inputs(inputs, timepts.size, model.num_inputs)
        offsets = np.broadcast_to(np.asarray(output_offset, dtype=float), (model.num_outputs,))
        return np.column_stack([
            _simulate_siso(channel, dt, inputs[:, index]) + offsets[index]
            for index, channel in enumerate(model.channels)])
    _check_siso_model(model)
    inputs = check_signal(inputs, "inputs", length=timepts.size)
    return _simulate_siso(model, dt, inputs) + float(output_offset)


def k_step_ahead_prediction(model: IdentifiedTransferFunction, timepts, inputs, outputs,
                            horizon_steps: int | None, *, output_offset: float = 0.0,
                            measurement_noise_variance: float | None = None,
                            disturbance_variance: float | None = None) -> np.ndarray:
    """Predict y[j] from measured outputs up to j - horizon_steps and inputs up to j.

    The model is discretised at the data rate (first-order hold) and
    augmented with a random-walk output disturbance d (y = G u + d + noise),
    the usual offset-free predictor. A steady-state Kalman filter estimates
    the model state and d from the measured output; the prediction runs the
    model open loop for ``horizon_steps`` from that estimate and holds d.
    Vectorised (a few IIR filters), so 1e6 samples take well under a second.

    Kalman tuning (an output-error model has no noise model of its own, so
    these are choices): white measurement noise of variance
    ``measurement_noise_variance`` (default: half the variance of the first
    difference of the free-run residual, i.e. its white-noise level) and a
    disturbance random walk with per-sample variance
    ``disturbance_variance`` (default: equal to the measurement noise
    variance). Units: output units^2.

    Args:
        model: the SISO model.
        timepts, inputs, outputs: uniform sample times (s) and the record.
        horizon_steps: prediction horizon in samples (>= 1). ``None`` or
            ``math.inf`` gives the free-run simulation.
        output_offset: constant added to the model output (see :func:`simulate`).

    Returns:
        Predicted outputs, shape (N,). The first ``horizon_steps`` samples
        use no measurement (free-run from rest).
    """
    _check_siso_model(model)
    timepts, dt = check_timepts(timepts)
    inputs = check_signal(inputs, "inputs", length=timepts.size)
    outputs = check_signal(outputs, "outputs", length=timepts.size)
    free_run = _simulate_siso(model, dt, inputs) + output_offset
    if horizon_steps is None or horizon_steps == math.inf:
        return free_run
    if int(horizon_steps) != horizon_steps or horizon_steps < 1:
        raise ValueError(f"horizon_steps must be an integer >= 1 sample; received {horizon_steps}")
    horizon_steps = int(horizon_steps)
    if horizon_steps >= timepts.size:
        return free_run
    residual = outputs - free_run
    if measurement_noise_variance is None:
        with np.errstate(over="ignore", invalid="ignore"):     # a diverging free run
            white_level = 0.5 * float(np.var(np.diff(residual)))
        if not np.isfinite(white_level):
            raise ValueError("k-step prediction: the model's free run does not stay finite on "
                             "this record (far-unstable model), so the noise level cannot be "
                             "estimated; pass measurement_noise_variance and disturbance_variance")
        measurement_noise_variance = max(white_level, 1e-14)
    if disturbance_variance is None:
        disturbance_variance = measurement_noise_variance
    if model.num_poles == 0:
        A_m, B_m, C_m = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))
        D_m = np.array([[model.numerator[-1]]])
    else:
        A_m, B_m, C_m, D_m = _lti.foh_discretize(*model.to_state_space(), dt)
    n = A_m.shape[0]
    # Augmented with the output disturbance d (last state).
    Ad = np.zeros((n + 1, n + 1))
    Ad[:n, :n] = A_m
    Ad[n, n] = 1.0
    Bd = np.vstack([B_m, [[0.0]]])
    Cd = np.hstack([C_m, [[1.0]]])
    Dd = D_m
    Q = np.zeros((n + 1, n + 1))
    Q[:n, :n] = 1e-9 * disturbance_variance * np.eye(n)
    Q[n, n] = disturbance_variance
    R = np.array([[measurement_noise_variance]])
    P = scipy.linalg.solve_discrete_are(Ad.T, Cd.T, Q, R)
    L = P @ Cd.T @ np.linalg.inv(Cd @ P @ Cd.T + R)            # measurement-update gain
    # Deviations from the starting equilibrium, so every filter starts at rest.
    u0 = inputs[0]
    gain = model.dc_gain if np.isfinite(model.dc_gain) else 0.0
    u_dev = inputs - u0
    y_dev = outputs - output_offset - gain * u0
    # Prior state xbar[t+1] = F xbar[t] + G_y y[t] + G_u u[t].
    F = Ad @ (np.eye(n + 1) - L @ Cd)
    G_y = Ad @ L
    G_u = Bd - Ad @ L @ Dd
    reach = Cd @ np.linalg.matrix_power(Ad, horizon_steps - 1)
    from_measured = _lti.DiscreteLti(F, G_y, reach @ F, reach @ G_y).simulate(y_dev, from_rest=True)
    from_inputs = _lti.DiscreteLti(F, G_u, reach @ F, reach @ G_u).simulate(u_dev, from_rest=True)
    corrected = (from_measured + from_inputs)[:, 0]           # C A^(k-1) xbar[t+1]
    prediction = np.zeros_like(outputs)
    prediction[horizon_steps:] = corrected[:-horizon_steps]
    # Inputs between the last measurement and the predicted sample.
    taps = [Dd[0, 0]] + [(Cd @ np.linalg.matrix_power(Ad, lag - 1) @ Bd)[0, 0]
                         for lag in range(1, horizon_steps)]
    prediction += np.convolve(u_dev, taps)[: u_dev.size]
    prediction += output_offset + gain * u0
    prediction[:horizon_steps] = free_run[:horizon_steps]
    return prediction


def lowpass(signal, sample_rate_hz: float, cutoff_hz: float = PAPER_LOWPASS_CUTOFF_HZ,
            order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass of a sampled signal.

    Args:
        signal: samples, shape (N,) or (N, k) (filtered along axis 0).
        sample_rate_hz: sample rate (Hz).
        cutoff_hz: -3 dB frequency of each pass (Hz); the paper uses 5 Hz.
        order: filter order (the forward-backward pass doubles it).
    """
    signal = np.asarray(signal, dtype=float)
    nyquist = 0.5 * sample_rate_hz
    if not 0.0 < cutoff_hz < nyquist:
        raise ValueError(f"cutoff_hz must be in (0, {nyquist}) Hz for a {sample_rate_hz} Hz record; "
                         f"received {cutoff_hz}")
    sos = scipy.signal.butter(order, cutoff_hz, btype="low", fs=sample_rate_hz, output="sos")
    return scipy.signal.sosfiltfilt(sos, signal, axis=0)


def compare(model: IdentifiedTransferFunction, timepts, inputs, outputs, *,
            horizon_steps: int | None = None, output_offset: float = 0.0,
            lowpass_cutoff_hz: float | None = None) -> tuple[float, np.ndarray]:
    """Fit % of a model on a record, like MATLAB ``compare``.

    Args:
        horizon_steps: None for free-run simulation, else k-step-ahead
            prediction (see :func:`k_step_ahead_prediction`).
        lowpass_cutoff_hz: if given, low-pass the measured output at this
            frequency (Hz) before predicting and scoring (paper: 5 Hz).

    Returns:
        (fit %, predicted outputs).
    """
    timepts, dt = check_timepts(timepts)
    outputs = check_signal(outputs, "outputs", length=timepts.size)
    if lowpass_cutoff_hz is not None:
        outputs = lowpass(outputs, 1.0 / dt, lowpass_cutoff_hz)
    predicted = k_step_ahead_prediction(model, timepts, inputs, outputs, horizon_steps,
                                        output_offset=output_offset)
    return fit_percent(outputs, predicted), predicted


# ----- helpers ---------------------------------------------------------------------
def _simulate_siso(model: IdentifiedTransferFunction, dt: float, inputs: np.ndarray) -> np.ndarray:
    with np.errstate(over="ignore", invalid="ignore"):
        return _lti.simulate_tf(model.numerator, model.denominator, dt, inputs)


def _check_siso_model(model) -> None:
    if not isinstance(model, IdentifiedTransferFunction):
        raise TypeError(f"expected an IdentifiedTransferFunction; received {type(model).__name__}")


def _check_mimo_inputs(inputs, num_samples: int, num_inputs: int) -> np.ndarray:
    inputs = np.asarray(inputs, dtype=float)
    if inputs.ndim == 1 and num_inputs == 1:
        inputs = inputs[:, None]
    if inputs.shape != (num_samples, num_inputs):
        raise SysidDataError(f"inputs must have shape ({num_samples}, {num_inputs}); received "
                             f"{inputs.shape}")
    if not np.all(np.isfinite(inputs)):
        raise SysidDataError("inputs contain NaN/inf")
    return inputs
