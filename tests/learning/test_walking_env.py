"""The RL environment: the network's own action reproduces WalkingPolicy's closed loop."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_cassie.diagrams import AddMotorTargetsToCassie
from drake_cassie.learning.walking_env import (REWARD_TERMS, CassieWalkingEnv, RewardConfig, RewardTerm,
                                               WalkingEnvConfig)
from drake_cassie.paths import POLICIES_DIR
from drake_cassie.policy.checkpoint import load_policy
from drake_cassie.policy.walking_policy import WalkingPolicy
from drake_cassie.robot.cassie_plant import AddCassie

POLICY = str(POLICIES_DIR / "mlp_walking")


@pytest.fixture(scope="module")
def env():
    return CassieWalkingEnv(WalkingEnvConfig(policy=POLICY, leg_contact=False,
                                             episode_duration=1.5, command_hold=0.75))


def test_network_action_walks_as_the_policy_does(env):
    """Each tick's observation equals that of the policy acting by itself (same plant,
    same commands), so the environment adds no delay and changes nothing."""
    observation, _ = env.reset(seed=4)
    schedule = env._schedule.copy()
    observations = [env._tick.observation]
    while True:
        _, reward, terminated, truncated, info = env.step(env.network_action())
        assert 0.0 < reward <= 1.0
        assert set(info["reward_terms"]) == set(REWARD_TERMS)
        if terminated or truncated:
            break
        observations.append(env._tick.observation)
    assert not terminated and len(observations) == 50  # 1.5 s of 0.03 s ticks
    builder = DiagramBuilder()
    cassie = AddCassie(builder, env._cassie.config)
    seen = []
    def network(tick):
        seen.append(tick.observation)
        return policy.infer(tick.observation, None)
    policy = builder.AddNamedSystem("policy", WalkingPolicy(
        cassie.plant, load_policy(POLICY), action_source=network))
    times = np.arange(len(schedule) + 1) * 0.75
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(
        times, np.vstack([schedule, schedule[-1]]).T)))
    builder.Connect(source.get_output_port(), policy.GetInputPort("command"))
    builder.Connect(cassie.state_output, policy.GetInputPort("cassie_state"))
    AddMotorTargetsToCassie(builder, cassie, policy.GetOutputPort("motor_position_targets"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(1.5 - 0.01)
    assert len(seen) == len(observations)
    np.testing.assert_allclose(np.array(observations), np.array(seen), rtol=0, atol=1e-9)


def test_a_wild_action_ends_the_episode_with_a_fall(env):
    env.reset(seed=1)
    for _ in range(200):
        _, reward, terminated, truncated, info = env.step(np.full(10, 4.0))
        if terminated or truncated:
            break
    assert terminated and not truncated and reward == 0.0
    assert "fall_reason" in info


def test_reward_weights_must_sum_to_one():
    config = RewardConfig(vx=RewardTerm(0.5, 0.25))
    with pytest.raises(ValueError, match="sum to 1"):
        config.validate()
    with pytest.raises(ValueError, match="scale > 0"):
        RewardConfig(vx=RewardTerm(0.2, 0.0)).validate()


def test_a_cnn_policy_is_refused():
    with pytest.raises(ValueError, match="CNN-encoder policy"):
        CassieWalkingEnv(WalkingEnvConfig(policy=str(POLICIES_DIR / "cnn_walking")))


def test_a_non_finite_observation_or_reward_is_named(env):
    """The first non-finite value is named by its observation field or reward term."""
    observation = np.zeros(env.observation_space.shape, np.float32)
    terms = {name: 0.1 for name in REWARD_TERMS}
    assert env.non_finite_field(observation, terms) is None
    offsets = {name: offset for name, offset, _ in env._observation_fields}
    observation[offsets["motor_positions"] + 3] = np.nan
    assert env.non_finite_field(observation, terms) == "observation field 'motor_positions'"
    assert env.non_finite_field(np.zeros_like(observation), {**terms, "vy": np.inf}) == \
        "reward term 'vy'"
