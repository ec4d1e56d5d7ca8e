"""PPO fine-tuning: the actor starts as the checkpoint, the critic warm-up leaves it be,
a run resumes from its state, and the result is a WalkingPolicy checkpoint."""

import dataclasses
import json

import numpy as np
import pytest
import torch

pytest.importorskip("stable_baselines3")

from drake_cassie.learning import walking_env  # noqa: E402
from drake_cassie.learning.ppo import PpoConfig, PpoFault, PpoRun, load_ppo_config  # noqa: E402
from drake_cassie.learning.walking_env import WalkingEnvConfig  # noqa: E402
from drake_cassie.paths import POLICIES_DIR, REPOSITORY_ROOT  # noqa: E402
from drake_cassie.policy.checkpoint import load_policy  # noqa: E402


def small_config(run_dir, **overrides) -> PpoConfig:
    config = PpoConfig(
        run_dir=str(run_dir),
        env=WalkingEnvConfig(policy=str(POLICIES_DIR / "mlp_walking"), leg_contact=False,
                             episode_duration=1.0, command_hold=0.5),
        total_samples=128, num_envs=1, rollout_steps=32, batch_size=16, epochs=1,
        critic_warmup_samples=64, checkpoint_samples=32, stage_samples=[64, 128])
    return dataclasses.replace(config, **overrides)


def actor_weights(run: PpoRun) -> list[torch.Tensor]:
    policy = run.model.policy
    return [p.detach().clone() for p in list(policy.mlp_extractor.policy_net.parameters())
            + list(policy.action_net.parameters())]


def test_the_actor_starts_as_the_checkpoint_and_warm_up_leaves_it(tmp_path):
    run = PpoRun(small_config(tmp_path / "run", total_samples=64))
    try:
        env = run.env.envs[0]
        observation, _ = env.reset(seed=2)
        action, _ = run.model.predict(observation, deterministic=True)
        np.testing.assert_allclose(action, env.network_action(), atol=1e-5)
        before = actor_weights(run)
        progress = run.train()
        assert progress["samples"] == 64
        assert all(r["critic_warmup"] for r in progress["rollouts"])
        for a, b in zip(before, actor_weights(run)):
            assert torch.equal(a, b)
    finally:
        run.close()


def test_a_run_resumes_and_exports_stage_checkpoints(tmp_path):
    config = small_config(tmp_path / "run", total_samples=96,
                          stage_destination=str(tmp_path / "stages"), stage_name="ppo_test",
                          ship_destination=str(tmp_path / "shipped" / "ppo_test"))
    config.env.leg_contact = True  # the actor then walks on the leg-contact plant
    run = PpoRun(config)
    try:
        first = run.train()
    finally:
        run.close()
    assert first["samples"] == 96 and not first["rollouts"][-1]["critic_warmup"]
    assert [s["target"] for s in first["stages"]] == [64]
    resumed = PpoRun(dataclasses.replace(config, total_samples=128))
    try:
        moved = actor_weights(resumed)
        second = resumed.train()
    finally:
        resumed.close()
    assert second["samples"] == 128 and second["updates"] == 4
    assert [s["target"] for s in second["stages"]] == [64, 128]
    # The resumed run started from the first run's actor, not the checkpoint's.
    start = load_policy(POLICIES_DIR / "mlp_walking").network
    assert not torch.equal(moved[0], start.mlp[0].weight)
    final = load_policy(tmp_path / "run" / "final")
    assert final.spec.training["algorithm"].startswith("PPO")
    assert final.spec.training["samples"] == 128
    assert final.spec.plant_leg_contact is True
    assert (tmp_path / "run" / "progress.png").stat().st_size > 0
    # Each stage is also kept for study, in float16, named by its sample count.
    kept = sorted(p.name for p in (tmp_path / "stages").glob("*.json"))
    assert kept == ["ppo_test_0000064.json", "ppo_test_0000128.json"]
    stage = load_policy(tmp_path / "stages" / "ppo_test_0000128")
    rounded = final.network.mlp[0].weight.detach().to(torch.float16).float()
    assert torch.equal(stage.network.mlp[0].weight.detach(), rounded)
    assert stage.spec.plant_leg_contact is True
    # The final actor is shipped, float16, where the recipe says.
    shipped = load_policy(tmp_path / "shipped" / "ppo_test")
    assert shipped.spec.training["samples"] == 128
    assert torch.equal(shipped.network.mlp[0].weight.detach(), rounded)


def test_a_resumed_run_refuses_a_changed_recipe_unless_asked(tmp_path):
    run = PpoRun(small_config(tmp_path / "run", total_samples=32))
    try:
        run.train()
    finally:
        run.close()
    with pytest.raises(ValueError, match="seed"):
        PpoRun(small_config(tmp_path / "run", seed=5))
    with pytest.raises(ValueError, match="learning_rate: run has 3e-05, recipe 0.001"):
        PpoRun(small_config(tmp_path / "run", learning_rate=1e-3))
    # How far it trains may change; what it learns only when asked, and it is recorded.
    PpoRun(small_config(tmp_path / "run", total_samples=64)).close()
    PpoRun(small_config(tmp_path / "run", learning_rate=1e-3), allow_config_change=True).close()
    changes = json.loads((tmp_path / "run" / "progress.json").read_text())["config_changes"]
    assert changes == [{"samples": 32, "fields": ["learning_rate"]}]


def test_a_non_finite_reward_stops_the_run_and_keeps_the_last_checkpoint(tmp_path, monkeypatch):
    run = PpoRun(small_config(tmp_path / "run", total_samples=32))
    try:
        run.train()
    finally:
        run.close()
    state = (tmp_path / "run" / "state.pt").read_bytes()
    original = walking_env.reward_terms
    monkeypatch.setattr(walking_env, "reward_terms",
                        lambda *args: {**original(*args), "torque": float("nan")})
    resumed = PpoRun(small_config(tmp_path / "run", total_samples=64))
    try:
        with pytest.raises(PpoFault, match="sample 33: environment 0 returned a non-finite "
                                           "reward term 'torque'"):
            resumed.train()
    finally:
        resumed.close()
    assert (tmp_path / "run" / "state.pt").read_bytes() == state
    assert json.loads((tmp_path / "run" / "progress.json").read_text())["samples"] == 32


def test_the_shipped_recipe_loads_and_bad_values_are_named(tmp_path):
    config = load_ppo_config(REPOSITORY_ROOT / "models" / "recipes" / "mlp_walking_ppo.yaml")
    assert config.env.leg_contact and config.total_samples >= 5_000_000
    with pytest.raises(ValueError, match="action_std"):
        dataclasses.replace(config, action_std=0.0).validate()
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_ppo_config(tmp_path / "missing.yaml")
    recipe = (REPOSITORY_ROOT / "models" / "recipes" / "mlp_walking_ppo.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(recipe.replace("  leg_contact: true\n", "  leg_contact: true\n  reward:\n"
                                  "    speed: {weight: 0.1, scale: 0.2}\n"))
    with pytest.raises(ValueError, match=r"unknown field\(s\) \['speed'\] in 'env.reward'; "
                                         r"valid fields there: \['action_rate', 'foot_slip'"):
        load_ppo_config(bad)
