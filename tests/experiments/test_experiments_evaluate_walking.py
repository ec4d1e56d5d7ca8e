"""The walking evaluation's bookkeeping: settled windows, the tracking envelope, result names."""

import numpy as np
import pytest

from drake_cassie.experiments.evaluate_walking import (EpisodeResult, _episode,
                                                       random_command_schedule, results_name,
                                                       settled_windows, summarize,
                                                       tracking_envelope)
from drake_cassie.experiments.walking_runs import WalkingRun


def _run(speed_gain=0.5):
    """10 s at 100 Hz: vx command 0.8 then -0.4 (change at 5 s), vx walked at gain * command."""
    time = np.arange(1, 1001) * 0.01
    command = np.zeros((1000, 4))
    command[:, 0] = np.where(time <= 5.0, 0.8, -0.4)
    command[:, 2] = 0.9
    measured = command.copy()
    measured[:, 0] *= speed_gain
    return WalkingRun("test", time, command, measured, np.zeros((1000, 3)), 10.0, None, None, 1.0)


def test_settled_windows_skip_the_settling_second_of_each_segment():
    commanded, measured = settled_windows(_run(), [0.0, 5.0, 10.0])
    assert commanded.shape == measured.shape == (8, 4)  # 4 whole windows in each 4 s
    np.testing.assert_allclose(commanded[:, 0], [0.8] * 4 + [-0.4] * 4)
    np.testing.assert_allclose(measured[:, 0], [0.4] * 4 + [-0.2] * 4)


def test_tracking_envelope_reports_each_bins_speeds_and_rmse():
    commanded, measured = settled_windows(_run(), [0.0, 5.0, 10.0])
    result = EpisodeResult(0, None, None, commanded, measured, 1.0)
    rows = {(r["channel"], r["low"]): r for r in tracking_envelope([result])}
    fast, back = rows[("vx", 0.75)], rows[("vx", -0.5)]
    assert fast["windows"] == back["windows"] == 4
    assert np.isclose(fast["commanded"], 0.8) and np.isclose(fast["measured"], 0.4)
    assert np.isclose(fast["rmse"], 0.4) and np.isclose(back["rmse"], 0.2)
    assert ("vx", 0.0) not in rows  # no window commanded there
    assert rows[("vy", 0.0)]["windows"] == 8 and rows[("vy", 0.0)]["rmse"] == 0.0
    summary = summarize([result])
    assert np.isclose(summary["rmse"][0], np.sqrt((4 * 0.4**2 + 4 * 0.2**2) / 8))


def test_long_actor_specs_get_distinct_result_names():
    a = "expert:" + '{"gain": 1.0, "limit": 2.0, "more": [1, 2, 3], "x": "' + "y" * 60 + '"}'
    b = a.replace("1.0", "1.5")
    assert results_name("policy:models/policies/mlp_walking") == \
        "policy_models_policies_mlp_walking"
    assert len(results_name(a)) == 80 and results_name(a) != results_name(b)


def test_a_stored_episode_is_reused_only_for_the_schedule_that_drove_it(tmp_path):
    """Episode 0 of seed 0 stored; seed 0 reuses it without simulating, seed 1 refuses it."""
    times, commands = random_command_schedule(np.random.default_rng([0, 0]), 6.0)
    time = np.arange(1, 601) * 0.01
    segment = np.minimum(np.searchsorted(times, time, side="right") - 1, len(commands) - 1)
    logged = commands[segment]
    WalkingRun("expert", time, logged, logged.copy(), np.zeros((600, 3)), 6.0, None, None,
               1.0).save(tmp_path / "episode_000")
    result = _episode(("no-such-actor", 0, 0, 6.0, str(tmp_path), None))
    assert result.fell_at is None and len(result.errors) > 0
    np.testing.assert_allclose(result.errors, 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="driven by other commands"):
        _episode(("no-such-actor", 0, 1, 6.0, str(tmp_path), None))
