"""Slew-rate limiting of the walking command, online (one tick) and offline (logged ticks)."""

import numpy as np

from drake_cassie.control.command_shaping import (command_at_rest, slew_limit_step,
                                                  slew_limited_commands)

LIMITS = (1.0, 0.6, 0.3, 1.5)


def test_one_step_moves_each_channel_by_at_most_its_limit():
    shaped = slew_limit_step(command_at_rest(0.95), np.array([0.01, -1.0, 0.8, 2.0]), LIMITS,
                             0.03)
    np.testing.assert_allclose(shaped, [0.01, -0.018, 0.941, 0.045])


def test_offline_shaping_restarts_from_rest_at_each_rollout():
    """Two rollouts of 3 ticks: the second starts again from rest at its own first height."""
    commands = np.tile([0.5, 0.0, 0.9, 0.0], (6, 1))
    starts = np.array([0, 0, 0, 3, 3, 3])
    heights = np.array([0.95, 0.9, 0.9, 0.85, 0.9, 0.9])
    shaped = slew_limited_commands(commands, starts, heights, LIMITS, 0.03)
    np.testing.assert_allclose(shaped[:, 0], [0.03, 0.06, 0.09] * 2)
    np.testing.assert_allclose(shaped[:, 2], [0.941, 0.932, 0.923, 0.859, 0.868, 0.877])
    online = command_at_rest(0.85)
    for k in range(3, 6):
        online = slew_limit_step(online, commands[k], LIMITS, 0.03)
        np.testing.assert_array_equal(shaped[k], online)
