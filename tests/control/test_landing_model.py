"""The swing-foot landing model: its inversion, and the landing it buys in simulation."""

import json

import numpy as np
import pytest

from drake_cassie.control.walking import LANDING_MODEL_SAGITTAL, landing_aim


def _heading(yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, s], [-s, c]])


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.5])
def test_aim_lands_on_the_footstep_under_the_model(yaw):
    rng = np.random.default_rng(3)
    R = _heading(yaw)
    offset, ratio = np.array([-0.027, 0.01]), np.array([0.21, 0.05])
    for _ in range(20):
        lift_off = rng.uniform(-1, 1, 2)
        footstep = lift_off + R.T @ rng.uniform([-0.3, -0.2], [0.3, 0.2])
        aim = landing_aim(lift_off, footstep, R, offset, ratio, limit=1.0)
        landed_H = R @ (aim - lift_off) * (1 + ratio) + offset
        np.testing.assert_allclose(lift_off + R.T @ landed_H, footstep, atol=1e-12)


def test_aim_shift_is_clipped_per_axis_and_zero_model_keeps_the_footstep():
    R = _heading(0.3)
    lift_off, footstep = np.zeros(2), R.T @ np.array([0.8, 0.0])
    aim = landing_aim(lift_off, footstep, R, [-0.027, 0.0], [0.21, 0.0], limit=0.06)
    np.testing.assert_allclose(R @ (footstep - aim), [0.06, 0.0], atol=1e-12)
    np.testing.assert_allclose(landing_aim(lift_off, footstep, R, [0, 0], [0, 0], 0.06),
                               footstep, atol=1e-12)


@pytest.mark.slow
def test_landing_model_puts_the_stepping_foot_on_its_footstep():
    """At 0.5 m/s the plain swing lands ~4 cm long; aimed by the model, within 1 cm."""
    from drake_cassie.experiments.footstep_accuracy import walk_fixed_command
    misses = {}
    plain = {"landing_offset": [0.0, 0.0], "landing_ratio": [0.0, 0.0]}
    for name, overrides in (("plain", plain), ("model", LANDING_MODEL_SAGITTAL)):
        actor = "expert:" + json.dumps({"touchdown_gain": 0.0, **overrides})
        result = walk_fixed_command(actor, [0.5, 0.0, 0.9, 0.0], duration=6.0, settle=3.0)
        assert result["fell_at"] is None
        steps = np.array(result["steps"])
        assert len(steps) >= 5
        misses[name] = steps[:, 2].mean()
    assert misses["plain"] > 0.025
    assert abs(misses["model"]) < 0.01
