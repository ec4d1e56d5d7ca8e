"""Rollouts: what is logged lines up with what the actors saw, noise, falls, experts."""

import sys

import numpy as np
import pytest
import torch
from pydrake.systems.framework import DiagramBuilder

from drake_cassie.control.command_shaping import WALKING_SLEW_LIMITS
from drake_cassie.control.standing import StandingController
from drake_cassie.learning.config import CommandBox, TrainingConfig
from drake_cassie.learning.dagger import rollout_tasks
from drake_cassie.learning.dataset import Dataset, TrainingArrays
from drake_cassie.learning.experts import ExpertError, check_actor, make_expert
from drake_cassie.learning.rollout import run_rollout
from drake_cassie.policy.checkpoint import load_policy, make_policy, save_policy, spec_for_plant
from drake_cassie.policy.networks import NetworkConfig
from drake_cassie.policy.observation import StateFeatureExtractor
from drake_cassie.robot.cassie_plant import AddCassie

CONFIG = TrainingConfig(expert="standing", expert_rollouts=1, rollouts_per_iteration=1,
                        rollout_duration=0.6, command_hold=0.3,
                        command_box=CommandBox([0, 0, 0.88, -0.3], [0, 0, 0.95, 0.3]))


@pytest.fixture(scope="module")
def plant():
    return AddCassie(DiagramBuilder()).plant


@pytest.fixture(scope="module")
def random_policy(plant, tmp_path_factory):
    spec = spec_for_plant(plant, "cnn", network=NetworkConfig(
        architecture="cnn", hidden_sizes=[32, 32], encoder_channels=[8, 8]))
    return save_policy(make_policy(spec, seed=1), tmp_path_factory.mktemp("policy") / "random")


@pytest.fixture(scope="module")
def shaped_random_policy(plant, tmp_path_factory):
    """A random MLP observing the slew-limited command and a held heading reference."""
    spec = spec_for_plant(plant, "mlp", network=NetworkConfig(hidden_sizes=[32, 32]),
                          command_slew_limits=WALKING_SLEW_LIMITS, heading_error_limit=0.02)
    return save_policy(make_policy(spec, seed=2), tmp_path_factory.mktemp("policy") / "shaped")


@pytest.fixture(scope="module")
def integrating_random_policy(plant, tmp_path_factory):
    """A random MLP that also observes tracking-error integrals (strong gains: they move)."""
    spec = spec_for_plant(plant, "mlp", network=NetworkConfig(hidden_sizes=[32, 32]),
                          command_slew_limits=WALKING_SLEW_LIMITS, heading_error_limit=0.02,
                          tracking_integrals=[5.0, 1.0, 5.0, 0.6])
    return save_policy(make_policy(spec, seed=3), tmp_path_factory.mktemp("policy") / "integral")


@pytest.mark.parametrize("policy_fixture", ["random_policy", "shaped_random_policy",
                                            "integrating_random_policy"])
def test_offline_observations_reproduce_the_online_targets(plant, policy_fixture, request):
    """Observations rebuilt from a network-driven rollout give back the network's targets (1e-5).

    Also for a policy observing the shaped command and a held heading
    reference, and one observing tracking-error integrals: the offline
    shaping, heading and integrals replay what it saw online.
    """
    checkpoint = request.getfixturevalue(policy_fixture)
    task = rollout_tasks(CONFIG, 1, checkpoint)[0]
    rollout = run_rollout(task)
    assert rollout.num_samples == 20 and rollout.fell_at is None
    dataset = Dataset()
    dataset.add(rollout)
    model = load_policy(checkpoint)
    arrays = TrainingArrays(dataset, StateFeatureExtractor(plant), model.spec)
    observation, history, _ = arrays.batch(np.arange(arrays.num_samples))
    with torch.no_grad():
        targets = model.network(observation, history).numpy()
    np.testing.assert_allclose(targets, rollout.applied_targets, atol=1e-5, rtol=0)
    if model.spec.observation.tracking_integrals is not None:
        assert np.abs(arrays.tracking_integrals).max() > 1e-3  # the field carried something
    # The expert ran in shadow: its targets are logged and differ from the network's.
    assert np.all(np.isfinite(rollout.expert_targets))
    assert np.abs(rollout.expert_targets - rollout.applied_targets).max() > 1e-3


def test_expert_rollout_applies_the_drawn_noise_and_repeats_exactly():
    """Applied minus expert targets is the drawn noise at each tick; a rerun repeats exactly."""
    task = rollout_tasks(CONFIG, 0, None)[0]
    first, second = run_rollout(task), run_rollout(task)
    assert first.driver == "expert" and first.num_samples == 20
    np.testing.assert_allclose(first.applied_targets - first.expert_targets,
                               task.action_noise[:20], atol=1e-12)
    np.testing.assert_allclose(first.times, 0.03 * np.arange(20), atol=1e-12)
    for name in ("plant_states", "commands", "applied_targets", "expert_targets"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name))
    # The commands change at the hold times, as drawn.
    np.testing.assert_allclose(first.commands[0], task.command_values[0])
    np.testing.assert_allclose(first.commands[-1], task.command_values[1])


def test_a_fall_ends_the_rollout_and_keeps_the_ticks_before_it():
    """With large action noise Cassie falls; the rollout stops there and keeps the earlier ticks."""
    task = rollout_tasks(CONFIG, 0, None)[0]
    task.duration = 3.0
    task.action_noise = np.random.default_rng(0).normal(0.0, 0.15, (102, 10))
    rollout = run_rollout(task)
    assert rollout.fell_at is not None and rollout.fell_at < 3.0
    assert rollout.fall_reason
    assert rollout.num_samples == pytest.approx(rollout.fell_at / 0.03, abs=1.5)
    assert np.all(np.isfinite(rollout.plant_states))


def test_actor_contract_is_checked(plant):
    """An expert ticking at another period than the policy's is rejected with both periods."""
    check_actor(make_expert("standing", plant, 0.03), plant, 0.03)
    with pytest.raises(ExpertError, match="every 0.03 s .* received period 0.01 s"):
        check_actor(StandingController(plant), plant, 0.03)
    with pytest.raises(ExpertError, match=r"Valid experts are: \['standing', 'walking'\]"):
        make_expert("running", plant, 0.03)


def test_missing_walking_expert_gives_a_clear_error(plant, monkeypatch):
    """If drake_cassie.control.walking cannot be imported, the error says so and what to use."""
    monkeypatch.setitem(sys.modules, "drake_cassie.control.walking", None)
    with pytest.raises(ExpertError, match="WalkingController is not available.*--expert standing"):
        make_expert("walking", plant, 0.03)


def test_expert_share_mixes_the_expert_into_the_applied_targets(random_policy):
    """With beta = 1 the plant gets exactly the expert's targets though a network 'drives'."""
    import dataclasses
    task = dataclasses.replace(rollout_tasks(CONFIG, 1, random_policy)[0], expert_share=1.0)
    rollout = run_rollout(task)
    assert rollout.driver == "policy"
    np.testing.assert_allclose(rollout.applied_targets, rollout.expert_targets, atol=1e-12)


def test_expert_share_schedule_falls_linearly_to_zero():
    config = TrainingConfig(expert_share_start=0.6, expert_share_iterations=3)
    shares = [config.expert_share(i) for i in range(6)]
    np.testing.assert_allclose(shares, [0.0, 0.6, 0.4, 0.2, 0.0, 0.0])
    assert rollout_tasks(config, 2, "some/policy")[0].expert_share == pytest.approx(0.4)
    with pytest.raises(ValueError, match="expert_share_start"):
        TrainingConfig(expert_share_start=1.5).validate()
