"""Slew-rate limiting of the walking command [vx_d, vy_d, z_d, yaw_rate_d].

The walking expert does not track a raw command step: it tracks the
command moved toward it by at most ``limit * period`` per tick, starting
from rest at the pelvis height of its first tick. The learned policy sees
the same shaped command (its checkpoint records the limits), so the
expert's labels do not depend on a ramp the network cannot see. One
definition serves both, online (one tick) and offline (a dataset's ticks).

Units of the limits: vx, vy m/s^2; z m/s; yaw rate rad/s^2.
"""

from __future__ import annotations

import numpy as np

# What the walking expert tracks (WalkingControllerConfig.command_slew_limits).
WALKING_SLEW_LIMITS = (1.0, 0.6, 0.2, 1.5)


def command_at_rest(pelvis_height: float) -> np.ndarray:
    """The shaped command before the first tick: standing still at ``pelvis_height`` (m)."""
    return np.array([0.0, 0.0, float(pelvis_height), 0.0])


def slew_limit_step(shaped: np.ndarray, command: np.ndarray, limits, period: float) -> np.ndarray:
    """The shaped command one tick (``period`` s) later, moved toward ``command``."""
    max_change = np.asarray(limits, dtype=float) * period
    return shaped + np.clip(command - shaped, -max_change, max_change)


def slew_limited_commands(commands: np.ndarray, rollout_start: np.ndarray,
                          pelvis_heights: np.ndarray, limits, period: float) -> np.ndarray:
    """Shaped commands (N, 4) of logged ticks, each rollout starting at rest.

    ``commands`` (N, 4) are the raw commands of consecutive ticks of one or
    more rollouts, ``rollout_start`` (N,) the index of each tick's rollout's
    first tick, ``pelvis_heights`` (N,) the pelvis height (m) each tick saw.
    """
    commands = np.asarray(commands, dtype=float)
    shaped = np.empty_like(commands)
    current = None  # the first tick starts a rollout (rollout_start[0] == 0)
    for k in range(len(commands)):
        if rollout_start[k] == k:
            current = command_at_rest(pelvis_heights[k])
        current = slew_limit_step(current, commands[k], limits, period)
        shaped[k] = current
    return shaped
