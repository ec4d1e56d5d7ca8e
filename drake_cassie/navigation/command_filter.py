"""Command low-pass filter between the local planner and the walker.

The paper passes the planner's command through a low-pass filter with a
0.5 Hz cutoff, below the ~0.6 Hz linearity criterion of the identified
closed loop, so the walker is never excited where the linear model stops
holding. Here it is a first-order filter per channel,

    tau * d(command_filtered)/dt = command - command_filtered,
    tau = 1 / (2 pi f_c)   (|H(j 2 pi f_c)| = 1/sqrt(2), i.e. -3 dB at f_c),

built from Drake's ``FirstOrderLowPassFilter``. Its ports:

    command [vx_d m/s, vy_d m/s, z_d m, yawrate_d rad/s]
        -> FirstOrderLowPassFilter (ports "u0" -> "y0")
        -> filtered command, same units
"""

import math

import numpy as np

from pydrake.systems.primitives import FirstOrderLowPassFilter

PAPER_COMMAND_CUTOFF_FREQUENCY_HZ = 0.5
"""Hz, the paper's low-pass filter on the planner output (Li et al., RSS 2022)."""


def low_pass_time_constant(cutoff_frequency_hz: float) -> float:
    """Time constant tau (s) of the first-order filter with -3 dB corner at the given Hz."""
    if not (math.isfinite(cutoff_frequency_hz) and cutoff_frequency_hz > 0.0):
        raise ValueError(f"cutoff frequency must be > 0 Hz; received {cutoff_frequency_hz}")
    return 1.0 / (2.0 * math.pi * cutoff_frequency_hz)


def MakeCommandFilter(cutoff_frequency_hz: float = PAPER_COMMAND_CUTOFF_FREQUENCY_HZ,
                      size: int = 4) -> FirstOrderLowPassFilter:
    """A first-order low-pass filter of ``size`` channels with corner ``cutoff_frequency_hz``."""
    if size < 1:
        raise ValueError(f"size must be >= 1; received {size}")
    return FirstOrderLowPassFilter(time_constant=low_pass_time_constant(cutoff_frequency_hz),
                                   size=size)


def AddCommandFilter(builder, cutoff_frequency_hz: float = PAPER_COMMAND_CUTOFF_FREQUENCY_HZ,
                     size: int = 4, name: str = "command_filter") -> FirstOrderLowPassFilter:
    """Add a named :func:`MakeCommandFilter` to ``builder``; returns the filter."""
    return builder.AddNamedSystem(name, MakeCommandFilter(cutoff_frequency_hz, size))


def filter_state_space(cutoff_frequency_hz: float, size: int = 4):
    """(A, B, C, D) of the filter bank, for planners that predict through it."""
    tau = low_pass_time_constant(cutoff_frequency_hz)
    identity = np.eye(size)
    return -identity / tau, identity / tau, identity.copy(), np.zeros((size, size))
