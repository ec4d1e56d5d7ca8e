"""Pooling runs' datasets (each rollout once) and refitting a given policy on the pool."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from drake_cassie.learning.collect import collect
from drake_cassie.learning.config import TrainingConfig
from drake_cassie.learning.dagger import run_training
from drake_cassie.learning.dataset import Dataset
from drake_cassie.learning.pool import main, pool
from drake_cassie.learning.refit import LOG_EVERY, refit
from drake_cassie.learning.ship import ship
from drake_cassie.policy.checkpoint import load_policy


TINY_STANDING_RUN = dict(expert="standing", expert_rollouts=2, rollouts_per_iteration=2,
                        rollout_duration=0.6, command_hold=0.3, gradient_steps=20,
                        batch_size=32, num_workers=1)


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """A collected seed run, and a DAgger run that starts from its dataset (so holds it)."""
    root = tmp_path_factory.mktemp("pool")
    collect(TrainingConfig(seed=3, dagger_iterations=0, **TINY_STANDING_RUN), root / "seed",
            ["expert"], 1, progress=False)
    run_training(TrainingConfig(seed=4, dagger_iterations=1, **TINY_STANDING_RUN,
                                initial_dataset=str(root / "seed" / "dataset.npz")),
                 root / "dagger", progress=False)
    return root / "seed", root / "dagger"


def test_pool_keeps_each_rollout_once_and_tags_drivers(two_runs, tmp_path):
    seed, dagger = two_runs
    record = pool(tmp_path / "pooled", [seed, dagger])
    seed_data, dagger_data = Dataset.load(seed / "dataset.npz"), Dataset.load(dagger / "dataset.npz")
    # The DAgger run holds the seed's 2 rollouts, its own 2 expert and 2 policy rollouts.
    assert len(dagger_data.rollouts) == 6
    assert [r["duplicates_skipped"] for r in record["sources"]] == [0, 2]
    pooled = Dataset.load(tmp_path / "pooled" / "dataset.npz")
    assert len(pooled.rollouts) == record["rollouts"] == 6
    assert pooled.num_samples == record["samples"] == dagger_data.num_samples
    assert [(r.iteration, r.driver) for r in pooled.rollouts] == [
        (0, "expert")] * 4 + [(1, "policy")] * 2
    for kept, original in zip(pooled.rollout_arrays(), seed_data.rollout_arrays()):
        np.testing.assert_array_equal(kept["plant_states"], original["plant_states"])
    config = json.loads((tmp_path / "pooled" / "config.json").read_text())
    assert config["initial_dataset"] is None and config["seed"] == 3
    assert record["expert_samples"] == sum(r.samples for r in pooled.rollouts[:4])

    # A pooled run has no network: a warm refit needs --from-policy, which keeps that
    # policy's normalisation and changes its weights.
    with pytest.raises(ValueError, match="no network to warm-start"):
        refit(tmp_path / "pooled", steps=LOG_EVERY, batch_size=32, progress=False)
    start = load_policy(dagger / "policy")
    fitted = refit(tmp_path / "pooled", from_policy=dagger / "policy", steps=LOG_EVERY,
                   batch_size=32, held_out=0.0, progress=False)
    tuned = load_policy(tmp_path / "pooled" / fitted.checkpoint)
    assert fitted.warm_start and fitted.from_policy == str(dagger / "policy")
    assert Path(fitted.checkpoint).name.startswith("mlp_from_policy_iteration_")
    assert fitted.train_samples == pooled.num_samples
    for name, mean in start.spec.normalization.mean.items():
        np.testing.assert_array_equal(tuned.spec.normalization.mean[name], mean)
    assert any(not torch.equal(a, b) for a, b in zip(start.network.state_dict().values(),
                                                     tuned.network.state_dict().values()))
    ship(tmp_path / "pooled", "pooled", refit=fitted.checkpoint,
         destination=tmp_path / "policies")
    shipped = json.loads((tmp_path / "policies" / "pooled_training.json").read_text())
    assert shipped["pool"] == record and shipped["refit"]["from_policy"] == str(dagger / "policy")
    # The same checkpoint named by its weights file gives the refit the same name.
    again = refit(tmp_path / "pooled", from_policy=dagger / "policy.pt", steps=LOG_EVERY,
                  batch_size=32, held_out=0.0, progress=False)
    assert again.checkpoint == fitted.checkpoint
    with pytest.raises(ValueError, match="is a mlp; asked for cnn"):
        refit(tmp_path / "pooled", from_policy=dagger / "policy", architecture="cnn",
              steps=LOG_EVERY, progress=False)


def test_pool_refuses_other_experts_a_used_directory_and_missing_runs(two_runs, tmp_path,
                                                                      capsys):
    seed, dagger = two_runs
    other = tmp_path / "other"
    other.mkdir()
    config = json.loads((seed / "config.json").read_text())
    (other / "config.json").write_text(json.dumps(dict(config, expert="walking")))
    (other / "dataset.npz").write_bytes((seed / "dataset.npz").read_bytes())
    with pytest.raises(ValueError, match="has expert 'walking'"):
        pool(tmp_path / "a", [seed, other])
    pool(tmp_path / "b", [seed])
    with pytest.raises(ValueError, match="already holds a dataset"):
        pool(tmp_path / "b", [dagger])
    assert main(["--run-dir", str(tmp_path / "c"), "--sources", str(tmp_path / "none")]) == 2
    assert "has no config.json" in capsys.readouterr().err
