"""Errors raised by drake_cassie.sysid (all subclass built-ins)."""

from __future__ import annotations

import numpy as np


class SysidDataError(ValueError):
    """Recorded input/output data cannot be used as given (shape, NaN, length...)."""


class NonUniformSamplingError(SysidDataError):
    """Sample times are not uniformly spaced."""


class InsufficientDataError(SysidDataError):
    """Too few samples (or too little excitation) for the requested model order."""


class FitFailedError(RuntimeError):
    """The estimator produced no usable model for the requested structure."""


UNIFORM_SAMPLING_RTOL = 1e-6
"""Largest relative deviation of a sample interval from the mean interval."""


def check_signal(values, name: str, *, length: int | None = None) -> np.ndarray:
    """A finite 1-D float array, or a SysidDataError naming ``name``."""
    array = np.asarray(values, dtype=float)
    if array.ndim == 2 and 1 in array.shape:
        array = array.ravel()
    if array.ndim != 1:
        raise SysidDataError(f"{name} must be a 1-D array (one channel); received shape {array.shape}")
    if length is not None and array.size != length:
        raise SysidDataError(f"{name} must have the same length as timepts: expected {length} "
                             f"samples; received {array.size}")
    bad = ~np.isfinite(array)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise SysidDataError(f"{name} contains {int(bad.sum())} NaN/inf samples (first at index "
                             f"{first}); remove or interpolate them before identification")
    return array


def check_timepts(timepts) -> tuple[np.ndarray, float]:
    """(timepts, dt) for strictly increasing, uniformly spaced sample times (s)."""
    timepts = np.asarray(timepts, dtype=float)
    if timepts.ndim != 1:
        raise SysidDataError(f"timepts must be a 1-D array; received shape {timepts.shape}")
    if timepts.size < 2:
        raise InsufficientDataError(f"need at least 2 samples; received {timepts.size}")
    if not np.all(np.isfinite(timepts)):
        raise SysidDataError("timepts contains NaN/inf")
    intervals = np.diff(timepts)
    dt = (timepts[-1] - timepts[0]) / (timepts.size - 1)
    if not dt > 0.0 or np.any(intervals <= 0.0):
        raise NonUniformSamplingError("timepts must be strictly increasing")
    worst = int(np.argmax(np.abs(intervals - dt)))
    if abs(intervals[worst] - dt) > UNIFORM_SAMPLING_RTOL * dt:
        raise NonUniformSamplingError(
            f"timepts must be uniformly spaced: expected every interval = {dt:.9g} s "
            f"(rtol {UNIFORM_SAMPLING_RTOL:g}); received {intervals[worst]:.9g} s between samples "
            f"{worst} and {worst + 1}. Resample onto a uniform grid first")
    return timepts, float(dt)
