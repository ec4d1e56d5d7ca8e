"""The policy's observation: state features, heading reference, history, layout, statistics."""

import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from drake_cassie import names
from drake_cassie.policy.observation import (
    PAIR_SIZE, STATE_SIZE, Normalization, ObservationConfig, ObservationLayoutError,
    StateFeatureExtractor, check_layout_description, flat_observation, gather_history,
    initial_history, layout_description, limit_heading, push_history, reference_headings,
    wrap_angle)
from drake_cassie.robot.cassie_plant import AddCassie


@pytest.fixture(scope="module")
def plant():
    return AddCassie(DiagramBuilder()).plant


def _state(plant, roll, pitch, yaw, w_WP_P, v_WP_H, joint_angle=0.0):
    """Plant state with the pelvis at (roll, pitch, yaw), angular velocity in P, velocity in H."""
    context = plant.CreateDefaultContext()
    pelvis = plant.GetBodyByName(names.PELVIS_BODY)
    R_WP = RollPitchYaw(roll, pitch, yaw).ToRotationMatrix()
    plant.SetFreeBodyPose(context, pelvis, RigidTransform(R_WP, [0.3, -0.2, 0.9]))
    plant.GetJointByName("left_knee").set_angle(context, -1.2 + joint_angle)
    x = plant.GetPositionsAndVelocities(context)
    v_start = plant.num_positions() + pelvis.floating_velocities_start_in_v()
    x[v_start:v_start + 3] = R_WP.multiply(np.asarray(w_WP_P))
    x[v_start + 3:v_start + 6] = RollPitchYaw(0, 0, yaw).ToRotationMatrix().multiply(
        np.asarray(v_WP_H))
    return x


def test_state_features_recover_pose_and_velocities_in_their_frames(plant):
    """Roll/pitch come back from the heading-frame quaternion; w in P and v in H exactly."""
    w_P, v_H = [0.3, -0.1, 0.7], [0.5, 0.2, -0.1]
    s = StateFeatureExtractor(plant)(_state(plant, 0.1, -0.2, 2.5, w_P, v_H))
    assert s.shape == (STATE_SIZE,)
    assert s[0] > 0 and np.isclose(np.linalg.norm(s[:4]), 1.0, atol=1e-12)
    np.testing.assert_allclose(RollPitchYaw(Quaternion(s[:4])).vector(), [0.1, -0.2, 0.0],
                               atol=1e-12)
    np.testing.assert_allclose(s[4:7], w_P, atol=1e-12)
    np.testing.assert_allclose(s[7:10], v_H, atol=1e-12)
    knee = names.MOTOR_JOINTS.index("left_knee")
    assert np.isclose(s[10 + knee], -1.2)


def test_state_features_do_not_depend_on_heading(plant):
    """Turning the robot about world z (same body-frame motion) leaves every feature unchanged."""
    extractor = StateFeatureExtractor(plant)
    a = extractor(_state(plant, 0.05, 0.1, -3.0, [0.1, 0.2, 0.3], [0.4, -0.1, 0.0]))
    b = extractor(_state(plant, 0.05, 0.1, 1.3, [0.1, 0.2, 0.3], [0.4, -0.1, 0.0]))
    np.testing.assert_allclose(a, b, atol=1e-12)


def test_batched_features_equal_one_at_a_time(plant):
    """The numpy batch path (training) gives the float path's (online) numbers to 1e-12."""
    extractor = StateFeatureExtractor(plant)
    rng = np.random.default_rng(0)
    states = np.array([_state(plant, *rng.uniform(-0.3, 0.3, 2), rng.uniform(-3, 3),
                              rng.normal(size=3), rng.normal(size=3), rng.uniform(-0.2, 0.2))
                       for _ in range(5)])
    batch = extractor(states)
    for x, row in zip(states, batch):
        np.testing.assert_allclose(extractor(x), row, atol=1e-12)
    np.testing.assert_allclose(extractor.yaw(states), [extractor.yaw(x) for x in states],
                               atol=1e-12)


def test_wrong_state_size_is_named(plant):
    """A state vector of the wrong size raises an error stating expected and received sizes."""
    with pytest.raises(ObservationLayoutError, match="has 48 entries; expected 49"):
        StateFeatureExtractor(plant)(np.zeros(48))


def test_history_shifts_newest_first_and_drops_the_oldest():
    """push_history puts [s_k, a_k] in row 0, moves every row down one, and drops the last."""
    s0, nominal = np.full(STATE_SIZE, 0.5), np.full(10, -1.0)
    history = initial_history(s0, nominal, 4)
    assert history.shape == (4, PAIR_SIZE)
    np.testing.assert_array_equal(history, np.tile(np.r_[s0, nominal], (4, 1)))
    pairs = [np.r_[np.full(STATE_SIZE, k), np.full(10, 10.0 + k)] for k in range(6)]
    for pair in pairs:
        previous = history.copy()
        history = push_history(history, pair[:STATE_SIZE], pair[STATE_SIZE:])
        np.testing.assert_array_equal(history[0], pair)
        np.testing.assert_array_equal(history[1:], previous[:-1])
    np.testing.assert_array_equal(history, np.array(pairs[::-1][:4]))


def test_offline_windows_equal_the_online_buffer():
    """gather_history rebuilds, over two rollouts, the buffers push_history keeps online."""
    rng = np.random.default_rng(1)
    lengths, length, nominal = (7, 5), 6, rng.normal(size=10)
    states, actions = rng.normal(size=(12, STATE_SIZE)), rng.normal(size=(12, 10))
    starts = np.repeat([0, 7], lengths)
    windows = gather_history(states, actions, starts, np.arange(12), length, nominal)
    for start, count in ((0, 7), (7, 5)):
        history = initial_history(states[start], nominal, length)
        for k in range(start, start + count):
            np.testing.assert_array_equal(windows[k], history)
            history = push_history(history, states[k], actions[k])


def test_reference_heading_integrates_the_yaw_rate_per_rollout():
    """psi_k = yaw at the rollout's first tick + dt * cumulative commanded yaw rate (inclusive)."""
    yaw = np.array([0.1, 0.5, 0.9, -1.0, -0.7])
    rates = np.array([1.0, 2.0, 3.0, 0.5, 0.5])
    psi = reference_headings(yaw, rates, np.array([0, 0, 0, 3, 3]), 0.1)
    np.testing.assert_allclose(psi, [0.2, 0.4, 0.7, -0.95, -0.9])
    assert np.isclose(wrap_angle(3 * np.pi / 2), -np.pi / 2)


def test_held_reference_heading_stays_near_the_yaw_and_replays_online():
    """With a limit the reference never leaves yaw +- limit; offline equals a tick-by-tick replay."""
    rng = np.random.default_rng(4)
    yaw = np.cumsum(rng.normal(0.0, 0.02, 40))  # turns slower than commanded
    rates = np.full(40, 0.6)
    starts = np.repeat([0, 25], [25, 15])
    psi = reference_headings(yaw, rates, starts, 0.03, heading_error_limit=0.15)
    assert np.all(np.abs(wrap_angle(psi - yaw)) <= 0.15 + 1e-12)
    assert np.isclose(psi[-1] - yaw[-1], 0.15)  # saturated: the command outruns the turn
    heading = None
    for k in range(40):
        heading = yaw[k] if starts[k] == k else heading
        heading = limit_heading(heading + 0.03 * rates[k], yaw[k], 0.15)
        assert heading == psi[k]
    free = reference_headings(yaw, rates, starts, 0.03)
    assert np.isclose(free[24] - yaw[0], 25 * 0.03 * 0.6)
    assert limit_heading(1.0, 0.0, None) == 1.0


def test_flat_observation_order_and_size():
    """The flat observation is [command, heading error, clock, state, 4 pairs] = 217 entries."""
    config = ObservationConfig()
    history = np.arange(4 * PAIR_SIZE, dtype=float).reshape(4, PAIR_SIZE)
    obs = flat_observation(np.arange(4.0), np.array([9.0]), np.array([0.0, 1.0]),
                           np.full(STATE_SIZE, 7.0), history, 4)
    assert obs.shape == (config.observation_size,) == (217,)
    np.testing.assert_array_equal(obs[:5], [0, 1, 2, 3, 9])
    np.testing.assert_array_equal(obs[-4 * PAIR_SIZE:], history.ravel())


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["fields"].pop(1), "missing field 'heading_error'"),
    (lambda d: d["fields"][0].update(size=5), "'command': expected size 4, received 5"),
    (lambda d: d["fields"].insert(0, d["fields"].pop(2)), "out of order"),
    (lambda d: d["fields"].append({"name": "extra"}), r"unknown fields \['extra'\]"),
], ids=["missing", "size", "order", "extra"])
def test_layout_check_names_the_offending_field(edit, message):
    """A sidecar layout that differs from the code's is rejected with the field named."""
    description = layout_description(ObservationConfig())
    check_layout_description(description, ObservationConfig())
    edit(description)
    with pytest.raises(ObservationLayoutError, match=message):
        check_layout_description(description, ObservationConfig())


def test_fitted_statistics_floor_the_std_per_field():
    """A channel that barely varies gets its field's std floor, others their sample std."""
    rng = np.random.default_rng(2)
    commands = np.column_stack([np.zeros(50), np.zeros(50), rng.uniform(0.85, 1.0, 50),
                                np.zeros(50)])
    stats = Normalization.fit(commands, rng.normal(size=50), rng.normal(size=(50, 2)),
                              rng.normal(size=(50, STATE_SIZE)), rng.normal(size=(50, 10)))
    stats.check()
    np.testing.assert_allclose(stats.std["command"], [0.1, 0.1, commands[:, 2].std(), 0.1])
    np.testing.assert_allclose(stats.std["motor_velocities"], 1.0, atol=0.5)  # sample std, N(0,1)
    stats.std["motor_velocities"][3] = np.nan
    with pytest.raises(ObservationLayoutError, match="'motor_velocities' is not finite"):
        stats.check()


def test_tracking_integrals_integrate_clip_and_restart_per_rollout():
    """I_v and I_w integrate gain * error * period, stay within their limits and restart at
    each rollout's first tick; the field sits after the heading error."""
    from drake_cassie.policy.observation import tracking_integrals

    period, gains = 0.03, [2.0, 0.1, 1.0, 0.6]
    commands = np.tile([0.5, 0.0, 0.9, 0.4], (6, 1))
    speeds, yaw_rates = np.zeros(6), np.full(6, 0.1)
    start = np.array([0, 0, 0, 3, 3, 3])
    out = tracking_integrals(commands, speeds, yaw_rates, start, period, gains)
    np.testing.assert_allclose(out[:3, 1], 0.3 * period * np.arange(1, 4))
    np.testing.assert_allclose(out[3:, 1], out[:3, 1])
    np.testing.assert_allclose(out[:3, 0], [0.03, 0.06, 0.09])
    assert np.all(out[:, 0] <= 0.1)
    out = tracking_integrals(np.tile([1.0, 0, 0.9, 0], (10, 1)), np.zeros(10), np.zeros(10),
                             np.zeros(10, int), period, gains)
    np.testing.assert_allclose(out[-1, 0], 0.1)  # held at the limit
    config = ObservationConfig(tracking_integrals=gains)
    assert [f.name for f in config.tick_fields][:4] == [
        "command", "heading_error", "tracking_integral", "gait_clock"]
    assert config.observation_size == ObservationConfig().observation_size + 2
    with pytest.raises(ObservationLayoutError, match="tracking_integrals"):
        ObservationConfig(tracking_integrals=[1.0, 0.1]).validate()
