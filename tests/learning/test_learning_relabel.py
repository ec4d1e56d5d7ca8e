"""Relabelling a dataset with the expert: the replay reproduces the logged labels exactly."""

import dataclasses
import json

import numpy as np
import pytest

import drake_cassie.control.walking as walking
from drake_cassie.learning.config import CommandBox, TrainingConfig
from drake_cassie.learning.dagger import rollout_tasks, run_training
from drake_cassie.learning.dataset import Dataset
from drake_cassie.learning.refit import LOG_EVERY, refit
from drake_cassie.learning.relabel import ExpertReplay, relabel
from drake_cassie.learning.rollout import run_rollout

WALK = TrainingConfig(expert="walking", expert_rollouts=1, rollout_duration=1.5,
                      command_hold=0.5,
                      command_box=CommandBox([0.2, -0.1, 0.9, -0.3], [0.5, 0.1, 0.95, 0.3]))


@pytest.fixture(scope="module")
def walking_rollout():
    """1.5 s of the noisy walking expert under three commands."""
    rollout = run_rollout(rollout_tasks(WALK, 0, None)[0])
    assert rollout.fell_at is None and rollout.num_samples == 50
    return rollout


def test_replaying_the_walking_expert_reproduces_its_logged_targets(walking_rollout):
    r = walking_rollout
    labels = ExpertReplay(WALK).labels(r.times, r.plant_states, r.commands)
    np.testing.assert_allclose(labels, r.expert_targets, atol=1e-9, rtol=0)
    # Labels are the expert's, not the noisy targets that drove the plant.
    assert np.abs(r.applied_targets - r.expert_targets).max() > 1e-4


def test_a_retuned_expert_gives_new_labels_on_the_same_states(walking_rollout, monkeypatch):
    r = walking_rollout
    retuned = dataclasses.replace(walking.WalkingControllerConfig(),
                                  command_slew_limits=(0.2, 0.6, 0.2, 1.5))
    monkeypatch.setattr(walking, "WalkingControllerConfig",
                        lambda **kw: dataclasses.replace(retuned, **kw))
    labels = ExpertReplay(WALK).labels(r.times, r.plant_states, r.commands)
    assert np.abs(labels - r.expert_targets).max() > 1e-3


def test_replay_names_a_wrong_state_size(walking_rollout):
    r = walking_rollout
    with pytest.raises(ValueError, match="plant_states"):
        ExpertReplay(WALK).labels(r.times, r.plant_states[:, :10], r.commands)


@pytest.fixture(scope="module")
def standing_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("relabel") / "run"
    config = TrainingConfig(expert="standing", seed=3, dagger_iterations=0, expert_rollouts=3,
                            rollout_duration=1.0, command_hold=1.0, gradient_steps=20,
                            batch_size=32, num_workers=1)
    run_training(config, run, progress=False)
    return run


def test_relabel_writes_a_run_directory_that_refits(standing_run, tmp_path):
    out = tmp_path / "relabelled"
    record = relabel(standing_run, out, workers=1, progress=False)
    source, relabelled = Dataset.load(standing_run / "dataset.npz"), Dataset.load(
        out / "dataset.npz")
    assert record.rollouts == 3 and record.samples == source.num_samples
    assert record.label_change_max < 1e-9  # same expert, same labels
    for a, b in zip(source.rollout_arrays(), relabelled.rollout_arrays()):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])
    assert json.loads((out / "relabel.json").read_text())["samples"] == source.num_samples
    fitted = refit(out, fresh=True, steps=LOG_EVERY, batch_size=32, held_out=0.0,
                   progress=False)
    assert (out / fitted.checkpoint).with_suffix(".pt").exists()
    with pytest.raises(ValueError, match="exists"):
        relabel(standing_run, out, workers=1, progress=False)
    with pytest.raises(ValueError, match="must differ"):
        relabel(standing_run, standing_run, workers=1, progress=False)
