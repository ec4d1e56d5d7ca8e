"""The one run record: arrays then a stamped sidecar, written atomically; finished runs skipped."""

import json

import numpy as np
import pytest

from drake_cassie import __version__, records, walkers
from drake_cassie.experiments.walking_runs import WalkingRun


def _walking_run(fell_at=None) -> WalkingRun:
    t = np.arange(0.0, 1.0, 0.1)
    return WalkingRun("expert", t, np.ones((t.size, 4)), np.full((t.size, 4), 0.5),
                      np.zeros((t.size, 3)), 1.0, fell_at,
                      None if fell_at is None else "pelvis too low", wall_time=2.0)


def test_a_run_round_trips_with_its_stamp_and_head(tmp_path):
    stem = tmp_path / "runs" / "episode_000"
    head = records.run_sidecar(actor="expert", actor_sha256="ab", seed=3,
                               config={"duration": np.float64(1.5)}, wall_time=2.0,
                               outcome="completed", rmse=np.array([0.1, 0.2]))
    records.write_run(stem, {"time": np.arange(3.0)}, head)
    assert records.run_finished(stem)
    stored = json.loads(stem.with_name("episode_000.json").read_text())
    assert stored["record"]["format"] == records.RUN_FORMAT
    assert stored["record"]["package_version"] == __version__
    arrays, sidecar = records.read_run(stem)
    np.testing.assert_array_equal(arrays["time"], [0.0, 1.0, 2.0])
    assert sidecar == {"actor": "expert", "actor_sha256": "ab", "seed": 3,
                       "config": {"duration": 1.5}, "wall_time": 2.0, "outcome": "completed",
                       "rmse": [0.1, 0.2]}
    assert not list(tmp_path.rglob("*.tmp*"))


def test_a_run_without_its_sidecar_is_not_finished(tmp_path):
    """The arrays are written first: an interruption before the sidecar leaves the run to redo."""
    stem = tmp_path / "run"
    records.write_npz_atomic(stem.with_name("run.npz"), {"time": np.arange(2.0)})
    assert not records.run_finished(stem)


def test_an_empty_outcome_is_refused():
    with pytest.raises(ValueError, match="outcome"):
        records.run_sidecar(actor="expert", actor_sha256=None, seed=None, config=None,
                            wall_time=0.0, outcome="")


def test_a_walking_run_record_names_its_actor_checksum_and_outcome(tmp_path):
    run = _walking_run(fell_at=0.75)
    run.save(tmp_path / "fell", seed=7, config={"experiment": "test"})
    _, sidecar = records.read_run(tmp_path / "fell")
    assert sidecar["actor_sha256"] == walkers.walker_sha256("expert")
    assert sidecar["seed"] == 7 and sidecar["outcome"].startswith("fell at t = 0.75 s")
    loaded = WalkingRun.load(tmp_path / "fell")
    assert loaded.fell_at == 0.75 and loaded.fall_reason == "pelvis too low"
    np.testing.assert_array_equal(loaded.measured_outputs, run.measured_outputs)


def test_walker_checksums_tell_walkers_apart():
    assert walkers.walker_sha256("expert") != walkers.walker_sha256(
        'expert:{"sagittal_feedback_scale": 0.6}')
    assert walkers.walker_sha256("expert") == walkers.walker_sha256("expert")
