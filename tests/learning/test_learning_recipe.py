"""Training recipes: typed YAML, budget stop, resume, refits and ship in one command."""

import json

import pytest
from pydrake.common.yaml import yaml_dump_typed

from drake_cassie.learning import recipe as recipes
from drake_cassie.learning.config import TrainingConfig
from drake_cassie.learning.dagger import IterationRecord, budget_spent
from drake_cassie.paths import MODELS_DIR
from drake_cassie.policy.checkpoint import load_policy

TOY = TrainingConfig(expert="standing", seed=7, dagger_iterations=3, expert_rollouts=1,
                     rollouts_per_iteration=1, rollout_duration=0.3, command_hold=2.0,
                     gradient_steps=5, batch_size=32, num_workers=1)


def _record(wall):
    return IterationRecord(iteration=0, driver="expert", rollouts=1, new_samples=1,
                           total_samples=1, falls=0, mean_rollout_duration=1.0,
                           on_policy_action_rms=None, train_loss=0.0,
                           collection_wall_time=wall / 2, training_wall_time=wall / 2,
                           checkpoint="x")


def test_budget_stops_before_an_iteration_that_would_overrun():
    """Another iteration starts only if elapsed + 1.05 x the last iteration fits the budget."""
    assert not budget_spent([], 100.0)
    assert not budget_spent([_record(40.0), _record(40.0)], 125.0)  # 80 + 42 <= 125
    assert budget_spent([_record(40.0), _record(40.0)], 121.0)      # 80 + 42 > 121


def test_shipped_recipes_load_and_validate():
    """Every committed imitation recipe parses into the typed schema and passes validation
    (the PPO recipes, ``*_ppo.yaml``, are tests/learning/test_ppo.py's)."""
    paths = sorted(p for p in (MODELS_DIR / "recipes").glob("*.yaml")
                   if not p.stem.endswith("_ppo"))
    assert paths
    for path in paths:
        recipe = recipes.load_recipe(path)
        assert recipe.dagger.training.expert == "walking"
        assert recipe.dagger.training.excitation_share == 0.0  # a clean subject


@pytest.mark.parametrize("text, message", [
    ("dagger: {budget_s: -1}", "budget_s"),
    ("dagger: {training: {no_such_field: 1}}", "no_such_field"),
    ("ship: {name: a/b}", "ship.name"),
    ("stages: {sample_fractions: [0.5, 1.5]}", "sample_fractions"),
], ids=["negative_budget", "unknown_field", "bad_ship_name", "bad_stage_fraction"])
def test_bad_recipes_name_the_value(tmp_path, text, message):
    """A bad recipe gets a ValueError naming the offending key or value."""
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        recipes.load_recipe(path)


def test_a_recipe_runs_every_stage_and_a_rerun_skips_them(tmp_path):
    """Dagger (stopped by its budget), two chained refits, ship and the stage checkpoints;
    a rerun does nothing new."""
    recipe = recipes.TrainingRecipe(
        run_dir=str(tmp_path / "run"),
        dagger=recipes.DaggerStage(budget_s=1e-6, training=TOY),
        refits=[recipes.RefitStage(steps=100, batch_size=32, learning_rate=1e-3, threads=1),
                recipes.RefitStage(steps=100, batch_size=32, learning_rate=1e-4, threads=1)],
        ship=recipes.ShipStage(name="toy_policy", plant_time_step=None),
        stages=recipes.StageCheckpoints(destination=str(tmp_path / "stages"),
                                        sample_fractions=[0.5, 1.0], refits=True))
    path = tmp_path / "toy.yaml"
    path.write_text(yaml_dump_typed(recipe))
    loaded = recipes.load_recipe(path)
    assert loaded == recipe
    policies = tmp_path / "policies"
    records = recipes.run_recipe(loaded, progress=False, policies_dir=policies, log=lambda *_: 0)
    assert records["dagger"]["iterations"] == 1 and records["dagger"]["stopped_by_budget"]
    assert [r["checkpoint"] for r in records["refits"]] == ["refits/refit_1", "refits/refit_2"]
    refits = json.loads((tmp_path / "run" / "refits.json").read_text())
    assert refits[1]["from_policy"].endswith("refits/refit_1")  # chained warm starts
    shipped = load_policy(policies / "toy_policy")
    assert shipped.spec.training["refit"]["learning_rate"] == 1e-4
    assert shipped.spec.training["command_distribution"]["excitation_share"] == 0.0
    # One DAgger iteration: both fractions pick it; the first refit is kept, the last shipped.
    samples = records["dagger"]["samples"]
    assert sorted(p.name for p in (tmp_path / "stages").glob("*.pt")) == [
        f"toy_policy_{samples:07d}.pt", "toy_policy_refit_1.pt"]
    stage = load_policy(tmp_path / "stages" / f"toy_policy_{samples:07d}")
    assert stage.spec.training["stage"] == {"run": "run", "iteration": 0, "refit": None,
                                            "samples": samples}
    sidecar = json.loads((tmp_path / "stages" / "toy_policy_refit_1.json").read_text())
    assert sidecar["weights"]["dtype"] == "float16"
    assert sidecar["training"]["stage"]["refit"] == "refits/refit_1"
    before = (policies / "toy_policy.pt").stat().st_mtime_ns
    again = recipes.run_recipe(loaded, progress=False, policies_dir=policies, log=lambda *_: 0)
    assert again == records
    assert (policies / "toy_policy.pt").stat().st_mtime_ns == before
