"""Seeding a dataset with rollouts of several drivers, the expert in shadow."""

import json

import numpy as np
import pytest

from drake_cassie.learning.collect import collect
from drake_cassie.learning.config import TrainingConfig
from drake_cassie.learning.dagger import run_training
from drake_cassie.learning.dataset import Dataset
from drake_cassie.learning.refit import LOG_EVERY, refit
from drake_cassie.learning.ship import ship


def _config(**changes):
    base = dict(expert="standing", seed=5, dagger_iterations=0, expert_rollouts=2,
                rollouts_per_iteration=2, rollout_duration=0.6, command_hold=0.3,
                gradient_steps=20, batch_size=32, num_workers=1)
    return TrainingConfig(**dict(base, **changes))


@pytest.fixture(scope="module")
def driver_checkpoint(tmp_path_factory):
    """A (barely trained) standing policy to drive rollouts."""
    run = tmp_path_factory.mktemp("collect") / "bc"
    run_training(_config(), run, progress=False)
    return str(run / "policy")


def test_collect_alternates_drivers_tags_them_and_resumes(driver_checkpoint, tmp_path):
    run = tmp_path / "seed"
    drivers = ["expert", driver_checkpoint]
    records = collect(_config(), run, drivers, 3, progress=False)
    assert [r["driver"] for r in records] == ["expert", driver_checkpoint, "expert"]
    dataset = Dataset.load(run / "dataset.npz")
    assert [(r.iteration, r.driver) for r in dataset.rollouts] == [
        (0, "expert"), (0, "expert"), (1, "policy"), (1, "policy"), (0, "expert"), (0, "expert")]
    arrays = dataset.rollout_arrays()
    # Each chunk draws its own commands; the policy's rollouts carry the expert's labels.
    assert not np.allclose(arrays[0]["commands"], arrays[4]["commands"])
    policy = arrays[2]
    assert np.abs(policy["applied_targets"] - policy["expert_targets"]).max() > 1e-4
    assert records[-1]["total_samples"] == dataset.num_samples

    more = collect(_config(), run, drivers, 4, progress=False)
    assert len(more) == 4 and more[:3] == records
    resumed = Dataset.load(run / "dataset.npz").rollout_arrays()
    assert len(resumed) == 8
    for before, after in zip(arrays, resumed):
        np.testing.assert_array_equal(before["plant_states"], after["plant_states"])
    assert json.loads((run / "collect.json").read_text())["drivers"] == drivers

    # The directory is a run: a fresh refit takes it, and ship ships that refit.
    fitted = refit(run, fresh=True, steps=LOG_EVERY, batch_size=32, held_out=0.0,
                   progress=False)
    assert fitted.train_samples == dataset.num_samples + sum(
        r["samples"] for r in more[3:])
    shipped = ship(run, "seeded", refit=fitted.checkpoint, destination=tmp_path / "policies")
    record = json.loads((tmp_path / "policies" / "seeded_training.json").read_text())
    assert shipped.exists() and record["samples"] == fitted.train_samples
    assert [r["driver"] for r in record["iterations"]] == ["expert", "policy"]


def test_collect_refuses_other_drivers_and_a_driver_list_without_the_expert(
        driver_checkpoint, tmp_path):
    run = tmp_path / "seed"
    collect(_config(), run, ["expert"], 1, progress=False)
    with pytest.raises(ValueError, match="other drivers"):
        collect(_config(), run, [driver_checkpoint, "expert"], 2, progress=False)
    with pytest.raises(ValueError, match="'expert' among the drivers"):
        collect(_config(), tmp_path / "other", [driver_checkpoint], 1, progress=False)
    with pytest.raises(ValueError, match="different config"):
        collect(_config(seed=6), run, ["expert"], 2, progress=False)
