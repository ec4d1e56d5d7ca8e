"""Refitting a DAgger run's aggregate: warm start, another architecture, held-out rollouts, ship."""

import dataclasses
import json

import numpy as np
import pytest
import torch

from drake_cassie.learning.config import TrainingConfig
from drake_cassie.learning.dagger import run_training
from drake_cassie.learning.dataset import Dataset
from drake_cassie.learning.refit import LOG_EVERY, refit
from drake_cassie.learning.ship import ship
from drake_cassie.policy.checkpoint import load_policy
from drake_cassie.robot.cassie_plant import CassieConfig


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    """Behaviour cloning of 4 short standing rollouts (one worker)."""
    run = tmp_path_factory.mktemp("refit") / "run"
    config = TrainingConfig(expert="standing", seed=7, dagger_iterations=0, expert_rollouts=4,
                            rollout_duration=2.0, command_hold=2.0, gradient_steps=50,
                            batch_size=64, num_workers=1)
    run_training(config, run, progress=False)
    return run


def test_warm_refit_keeps_the_normalisation_and_holds_out_whole_rollouts(toy_run):
    record = refit(toy_run, steps=2 * LOG_EVERY, batch_size=64, held_out=0.25, progress=False)
    source = load_policy(toy_run / "policy")
    refitted = load_policy(toy_run / record.checkpoint)
    assert record.warm_start and record.architecture == "mlp" and record.from_iteration == 0
    # One of the four rollouts is held out: its samples are scored, never trained on.
    assert record.held_out_samples > 0
    assert record.train_samples + record.held_out_samples == source.spec.training["samples"]
    assert refitted.spec.training["trained_samples"] == record.train_samples
    assert len(record.loss_curve) == len(record.held_out_curve) == 2
    assert np.isfinite(record.held_out_loss)
    for name, mean in source.spec.normalization.mean.items():
        np.testing.assert_array_equal(refitted.spec.normalization.mean[name], mean)
    changed = [not torch.equal(a, b) for a, b in zip(source.network.state_dict().values(),
                                                     refitted.network.state_dict().values())]
    assert any(changed)
    log = json.loads((toy_run / "refits.json").read_text())
    assert [r["checkpoint"] for r in log].count(record.checkpoint) == 1


def test_refit_into_another_architecture_learns_from_scratch(toy_run):
    """A fresh CNN fitted on the MLP run's data: its training loss falls by more than half."""
    record = refit(toy_run, architecture="cnn", steps=3 * LOG_EVERY, batch_size=64,
                   held_out=0.0, progress=False)
    model = load_policy(toy_run / record.checkpoint)
    assert not record.warm_start and model.network.uses_encoder
    assert record.held_out_curve is None and record.held_out_samples == 0
    assert record.loss_curve[-1] < 0.5 * record.loss_curve[0]


def test_regularised_refit_records_its_settings_and_fits_differently(toy_run):
    """Weight decay and input noise change the fit (same seed, same batches) and are recorded."""
    plain = refit(toy_run, fresh=True, steps=LOG_EVERY, batch_size=64, held_out=0.0,
                  progress=False)
    noisy = refit(toy_run, fresh=True, steps=LOG_EVERY, batch_size=64, held_out=0.0,
                  weight_decay=1e-3, input_noise=0.1, progress=False)
    assert noisy.checkpoint != plain.checkpoint and "_wd0.001_noise0.1" in noisy.checkpoint
    assert (noisy.weight_decay, noisy.input_noise) == (1e-3, 0.1)
    model = load_policy(toy_run / noisy.checkpoint)
    assert model.spec.training["refit"]["input_noise"] == 0.1
    a = load_policy(toy_run / plain.checkpoint).network.state_dict()
    b = model.network.state_dict()
    assert any(not torch.equal(a[k], b[k]) for k in a)
    with pytest.raises(ValueError, match="input_noise"):
        refit(toy_run, fresh=True, steps=LOG_EVERY, input_noise=-0.1, progress=False)


def test_refit_and_ship_name_what_is_missing(toy_run, tmp_path):
    with pytest.raises(ValueError, match="iteration 5 is not in"):
        refit(toy_run, iteration=5, steps=LOG_EVERY, progress=False)
    with pytest.raises(ValueError, match="leaves no training rollouts"):
        refit(toy_run, held_out=1.0, steps=LOG_EVERY, progress=False)
    with pytest.raises(ValueError, match="refit 'refits/none' not in"):
        ship(toy_run, "toy", destination=tmp_path, refit="refits/none")


def test_ship_copies_a_refit_with_its_record(toy_run, tmp_path):
    """Ship keeps the refit's weights, and its sidecar says which commands training drew."""
    record = refit(toy_run, steps=LOG_EVERY, batch_size=32, held_out=0.25, seed=3,
                   progress=False)
    ship(toy_run, "toy", destination=tmp_path, refit=record.checkpoint)
    shipped_model = load_policy(tmp_path / "toy")
    source = load_policy(toy_run / record.checkpoint)
    for name, tensor in source.network.state_dict().items():
        torch.testing.assert_close(shipped_model.network.state_dict()[name], tensor, rtol=0, atol=0)
    distribution = shipped_model.spec.training["command_distribution"]
    run_config = json.loads((toy_run / "config.json").read_text())
    assert distribution["command_box"] == run_config["command_box"]
    assert distribution["excitation_share"] == run_config["excitation_share"]
    training = shipped_model.spec.training
    assert (training["seed"], training["refit"]["seed"]) == (run_config["seed"], 3)
    shipped = json.loads((tmp_path / "toy_training.json").read_text())
    assert shipped["refit"]["checkpoint"] == record.checkpoint
    assert shipped["shipped_iteration"] == 0 and (tmp_path / "toy_training.png").exists()


def test_ship_for_another_plant_step_keeps_the_weights_and_records_the_training_step(
        toy_run, tmp_path):
    trained = load_policy(ship(toy_run, "as_trained", destination=tmp_path))
    path = ship(toy_run, "coarse", destination=tmp_path, plant_time_step=0.001)
    shipped = load_policy(path)
    assert trained.spec.plant_time_step == 0.0005
    assert shipped.spec.plant_time_step == 0.001
    assert shipped.spec.training["trained_plant_time_step"] == 0.0005
    for key, value in trained.network.state_dict().items():
        assert torch.equal(value, shipped.network.state_dict()[key]), key
    with pytest.raises(ValueError, match=r"not a whole number of plant time steps \(0.0007 s\)"):
        ship(toy_run, "uneven", destination=tmp_path, plant_time_step=0.0007)
    assert not list(tmp_path.glob("uneven*"))


def test_training_observations_use_the_shaped_command_when_the_spec_asks(toy_run):
    """A spec with slew limits sees the command ramp from rest; one without, the raw command."""
    from pydrake.systems.framework import DiagramBuilder

    from drake_cassie.control.command_shaping import WALKING_SLEW_LIMITS
    from drake_cassie.learning.dataset import Dataset, TrainingArrays
    from drake_cassie.policy.checkpoint import spec_for_plant
    from drake_cassie.policy.observation import StateFeatureExtractor
    from drake_cassie.robot.cassie_plant import AddCassie

    plant = AddCassie(DiagramBuilder()).plant
    features = StateFeatureExtractor(plant)
    dataset = Dataset.load(toy_run / "dataset.npz")
    raw = TrainingArrays(dataset, features, spec_for_plant(plant))
    shaped = TrainingArrays(dataset, features,
                            spec_for_plant(plant, command_slew_limits=WALKING_SLEW_LIMITS))
    np.testing.assert_array_equal(raw.commands, dataset.arrays()["commands"])
    first = np.flatnonzero(raw.rollout_start == np.arange(raw.num_samples))
    heights = features.pelvis_height(dataset.arrays()["plant_states"][first])
    # Each rollout's first tick moves from rest at its pelvis height toward z_d by <= 9 mm.
    step = shaped.commands[first, 2] - heights
    assert np.all(np.abs(step) <= 0.3 * 0.03 + 1e-12)
    assert np.any(np.abs(shaped.commands[:, 2] - raw.commands[:, 2]) > 1e-3)


def test_a_run_can_start_from_an_earlier_runs_data_and_policy(toy_run, tmp_path):
    """initial_dataset joins iteration 0's data; initial_policy is fine-tuned, its stats kept,
    on the new run's plant step; the shipped record keeps the earlier run's iterations."""
    source = load_policy(toy_run / "policy")
    config = TrainingConfig(expert="standing", seed=9, dagger_iterations=0, expert_rollouts=1,
                            rollout_duration=1.0, command_hold=1.0, gradient_steps=20,
                            batch_size=32, num_workers=1,
                            cassie=CassieConfig(time_step=2 * source.spec.plant_time_step),
                            initial_dataset=str(toy_run / "dataset.npz"),
                            initial_policy=str(toy_run / "policy"))
    records = run_training(config, tmp_path / "next", progress=False)
    earlier = Dataset.load(toy_run / "dataset.npz")
    dataset = Dataset.load(tmp_path / "next" / "dataset.npz")
    assert len(dataset.rollouts) == len(earlier.rollouts) + 1
    assert {r.iteration for r in dataset.rollouts} == {0}
    assert records[0].total_samples == dataset.num_samples > earlier.num_samples
    tuned = load_policy(tmp_path / "next" / "policy")
    for name, mean in source.spec.normalization.mean.items():
        np.testing.assert_array_equal(tuned.spec.normalization.mean[name], mean)
    assert any(not torch.equal(a, b) for a, b in zip(source.network.state_dict().values(),
                                                     tuned.network.state_dict().values()))
    ship(tmp_path / "next", "next", destination=tmp_path / "shipped")
    shipped = json.loads((tmp_path / "shipped" / "next_training.json").read_text())
    assert tuned.spec.plant_time_step == 2 * source.spec.plant_time_step
    earlier_progress = json.loads((toy_run / "progress.json").read_text())
    assert shipped["initial_policy"] == {
        "checkpoint": str(toy_run / "policy"),
        "source_run_config": json.loads((toy_run / "config.json").read_text()),
        "source_run_iterations": earlier_progress["iterations"]}
    with pytest.raises(ValueError, match="initial_dataset .* does not exist"):
        run_training(dataclasses.replace(config, initial_dataset=str(tmp_path / "none.npz")),
                     tmp_path / "other", progress=False)
