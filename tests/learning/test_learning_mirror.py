"""Left-right mirror images of Cassie's states and of logged walking, and refits on them."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_cassie.learning.config import CommandBox, TrainingConfig
from drake_cassie.learning.dagger import rollout_tasks, run_training
from drake_cassie.learning.dataset import Dataset
from drake_cassie.learning.mirror import (SYMMETRY_TOLERANCE, MirrorError, SagittalMirror,
                                          with_mirror_images)
from drake_cassie.learning.refit import LOG_EVERY, refit
from drake_cassie.learning.relabel import ExpertReplay
from drake_cassie.learning.rollout import run_rollout
from drake_cassie.names import MOTOR_JOINTS
from drake_cassie.policy.checkpoint import load_policy
from drake_cassie.policy.observation import StateFeatureExtractor
from drake_cassie.robot.cassie_plant import AddCassie, CassieConfig

WALK = TrainingConfig(expert="walking", expert_rollouts=1, rollout_duration=1.5,
                      command_hold=0.5, seed=5,
                      command_box=CommandBox([0.2, -0.2, 0.85, -0.4], [0.6, 0.2, 0.95, 0.4]))


@pytest.fixture(scope="module")
def plant():
    return AddCassie(DiagramBuilder(), CassieConfig()).plant


@pytest.fixture(scope="module")
def mirror(plant):
    return SagittalMirror(plant)


def random_state(plant, rng):
    q = plant.GetDefaultPositions()
    q[7:] += rng.normal(0.0, 0.2, plant.num_positions() - 7)
    quaternion = rng.normal(size=4)
    q[:4] = quaternion / np.linalg.norm(quaternion)
    q[4:7] = rng.normal(0.0, 1.0, 3)
    return np.concatenate([q, rng.normal(0.0, 1.0, plant.num_velocities())])


def test_the_mirrored_left_leg_lies_where_the_right_leg_is(plant, mirror):
    rng = np.random.default_rng(0)
    nq = plant.num_positions()
    for _ in range(3):
        x = random_state(plant, rng)
        before = mirror.body_points(x[:nq])
        after = mirror.body_points(mirror.plant_states(x)[:nq])
        for name, points in before.items():
            partner = name.replace("left_", "@").replace("right_", "left_").replace("@", "right_")
            mirrored = points * [1.0, -1.0, 1.0]
            np.testing.assert_allclose(mirrored[0], after[partner][0], atol=1e-9)  # origins
            np.testing.assert_allclose(mirrored[1], after[partner][1],
                                       atol=SYMMETRY_TOLERANCE)  # centres of mass
    # Hip roll and hip yaw turn the other way on the other side; the sagittal joints alike.
    signs = {name: mirror.joint_signs[name] for name in MOTOR_JOINTS}
    assert [signs[f"left_{j}"] for j in ("hip_roll", "hip_yaw", "hip_pitch", "knee", "foot")] == [
        -1.0, -1.0, 1.0, 1.0, 1.0]


def test_mirrored_velocities_are_the_rates_of_the_mirrored_positions(plant, mirror):
    rng = np.random.default_rng(1)
    context = plant.CreateDefaultContext()
    nq = plant.num_positions()
    x = random_state(plant, rng)
    plant.SetPositionsAndVelocities(context, x)
    qdot = plant.MapVelocityToQDot(context, x[nq:])
    mirrored = mirror.plant_states(x)
    plant.SetPositionsAndVelocities(context, mirrored)
    np.testing.assert_allclose(plant.MapVelocityToQDot(context, mirrored[nq:]),
                               mirror.plant_states(np.concatenate([qdot, x[nq:]]))[:nq],
                               atol=1e-12)
    # Twice is the identity.
    np.testing.assert_array_equal(mirror.plant_states(mirrored), x)
    targets = rng.normal(size=(3, 10))
    np.testing.assert_array_equal(mirror.motor_targets(mirror.motor_targets(targets)), targets)


def test_the_policy_sees_a_mirrored_state_as_the_mirror_image(plant, mirror):
    rng = np.random.default_rng(2)
    features = StateFeatureExtractor(plant)
    x = random_state(plant, rng)
    x[:4] = [np.cos(0.2), 0.0, 0.0, np.sin(0.2)]  # yawed, level pelvis
    s, m = features(x), features(mirror.plant_states(x))
    np.testing.assert_allclose(m[7:10], s[7:10] * [1.0, -1.0, 1.0], atol=1e-12)  # velocity in H
    np.testing.assert_allclose(m[4:7], s[4:7] * [-1.0, 1.0, -1.0], atol=1e-12)  # gyro
    np.testing.assert_allclose(m[10:20], mirror.motor_targets(s[10:20]), atol=1e-12)
    np.testing.assert_allclose(features.yaw(mirror.plant_states(x)), -0.4, atol=1e-12)


def test_wrong_sizes_are_named(mirror):
    with pytest.raises(MirrorError, match="plant states have 10"):
        mirror.plant_states(np.zeros(10))
    with pytest.raises(MirrorError, match="motor targets have 9"):
        mirror.motor_targets(np.zeros(9))
    with pytest.raises(MirrorError, match="commands have 3"):
        mirror.commands(np.zeros(3))


def test_the_walking_expert_labels_a_mirrored_rollout_with_the_mirrored_targets(mirror):
    """Replaying the expert on a mirrored walk (clock half a gait period on) gives the
    mirror image of its logged targets, once launched (the launch always starts on the left)
    and away from ticks on a step's timing boundary, where a half-period shift rounds the
    step index the other way. What remains is about a milliradian: Agility's published
    pelvis centre of mass lies 0.35 mm off the plane of symmetry, so the mirrored robot's
    centre of mass is not quite the mirror image of the robot's."""
    rollout = run_rollout(rollout_tasks(WALK, 0, None)[0])
    assert rollout.fell_at is None
    arrays = {k: getattr(rollout, k) for k in ("times", "plant_states", "commands",
                                               "applied_targets", "expert_targets")}
    image = mirror.rollout(arrays, WALK.gait_period)
    labels = ExpertReplay(WALK).labels(image["times"], image["plant_states"], image["commands"])
    walking = rollout.times > 0.45
    error = np.abs(labels - image["expert_targets"]).max(axis=1)[walking]
    assert np.median(error) < 3e-3
    assert np.mean(error < 1e-2) > 0.9
    # Not a map that mirrors nothing: the image's targets differ from the logged ones.
    assert np.abs(image["expert_targets"] - rollout.expert_targets).max() > 0.05


def test_a_mirrored_refit_trains_on_both_images_and_holds_both_out(tmp_path):
    run = tmp_path / "run"
    config = TrainingConfig(expert="standing", seed=7, dagger_iterations=0, expert_rollouts=4,
                            rollout_duration=1.0, command_hold=1.0, gradient_steps=20,
                            batch_size=32, num_workers=1)
    run_training(config, run, progress=False)
    plain = refit(run, fresh=True, steps=LOG_EVERY, batch_size=32, held_out=0.25,
                  progress=False)
    mirrored = refit(run, fresh=True, steps=LOG_EVERY, batch_size=32, held_out=0.25,
                     mirror=True, threads=2, progress=False)
    assert (mirrored.train_samples, mirrored.held_out_samples) == (
        2 * plain.train_samples, 2 * plain.held_out_samples)
    assert mirrored.mirror_images and mirrored.checkpoint.endswith("_mirror")
    model = load_policy(run / mirrored.checkpoint)
    assert model.spec.training["mirror_images"] is True
    # The normalisation saw both images: the mean lateral command is 0.
    assert model.spec.normalization.mean["command"][1] == pytest.approx(0.0, abs=1e-12)

    dataset = Dataset.load(run / "dataset.npz")
    both = with_mirror_images(dataset, SagittalMirror(AddCassie(DiagramBuilder(),
                                                                config.cassie).plant),
                              config.gait_period)
    assert len(both.rollouts) == 8 and both.num_samples == 2 * dataset.num_samples
    with pytest.raises(ValueError, match="must return"):
        dataset.mapped(lambda arrays: {"times": arrays["times"]})


def test_dagger_with_mirror_images_fits_both_images_from_behaviour_cloning_on(tmp_path):
    config = TrainingConfig(expert="standing", seed=8, dagger_iterations=1, expert_rollouts=2,
                            rollouts_per_iteration=1, rollout_duration=0.6, command_hold=0.3,
                            gradient_steps=20, batch_size=32, num_workers=1,
                            mirror_images=True, training_threads=2)
    records = run_training(config, tmp_path / "run", progress=False)
    assert [r.iteration for r in records] == [0, 1]
    model = load_policy(tmp_path / "run" / "policy")
    assert model.spec.training["mirror_images"] is True
    # Normalised on the behaviour-cloning rollouts and their images: no mean lateral command,
    # no mean hip roll left of the symmetric posture.
    mean = model.spec.normalization.mean
    assert mean["command"][1] == pytest.approx(0.0, abs=1e-12)
    assert mean["motor_position_targets"][0] == pytest.approx(
        -mean["motor_position_targets"][5], abs=1e-12)
    # The dataset keeps what was logged, once.
    assert Dataset.load(tmp_path / "run" / "dataset.npz").num_samples == records[-1].total_samples
