"""Training as a typed recipe: ``drake-cassie train models/recipes/<policy>.yaml``.

A recipe (YAML, loaded into :class:`TrainingRecipe` with Drake's
``yaml_load_typed``) is three stages run in order in one run directory:

1. **dagger**: behaviour cloning + DAgger (:func:`~drake_cassie.learning.dagger.run_training`)
   with its ``TrainingConfig``, stopped by itself before an iteration that
   would end past ``budget_s`` of wall time (summed over interruptions);
2. **refits**: each refit fits the network further on the run's whole
   aggregate, warm-started from the one before (the first from the last
   DAgger iteration); checkpoints are ``refits/refit_<i>``, their settings
   in the sidecar;
3. **ship**: the last refit (or the last iteration, with no refits) becomes
   ``models/policies/<name>`` at the plant step it is evaluated on;
4. **stages**: training-stage checkpoints for the cross-policy study, the
   DAgger iterations nearest given fractions of the final sample count and
   the refits before the last, as ``<destination>/<name>_<samples>`` (and
   ``..._refit_<i>``), weights in float16 (half the size; the study
   identifies the stored policy).

Each stage writes its record to ``<run_dir>/recipe_progress.json`` when it
ends; rerunning the recipe skips finished stages and resumes an interrupted
DAgger stage where it stopped (a resumed run must keep its training config).
"""

import argparse
import dataclasses
import json
import sys
import time
import typing
from pathlib import Path


from drake_cassie.learning.config import TrainingConfig
from drake_cassie.paths import POLICIES_DIR, REPOSITORY_ROOT
from drake_cassie.records import load_typed_yaml, write_json_atomic

STAGES = ("dagger", "refits", "ship", "stages")


@dataclasses.dataclass
class DaggerStage:
    """Behaviour cloning + DAgger within a wall-clock budget.

    Attributes:
      budget_s: wall time (s) the stage's iterations may take in all.
      training: the run's TrainingConfig (``dagger_iterations`` caps it).
    """

    budget_s: float = 6000.0
    training: TrainingConfig = dataclasses.field(default_factory=TrainingConfig)


@dataclasses.dataclass
class RefitStage:
    """One refit on the run's aggregate (see :func:`drake_cassie.learning.refit.refit`).

    Attributes:
      steps: gradient steps; batch_size: states per step; learning_rate: Adam's.
      threads: torch intra-op threads; seed: held-out split and batch order.
    """

    steps: int = 15000
    batch_size: int = 1024
    learning_rate: float = 3e-4
    threads: int = 2
    seed: int = 0


@dataclasses.dataclass
class ShipStage:
    """Where the trained policy goes.

    Attributes:
      name: ``models/policies/<name>.pt`` / ``.json``.
      plant_time_step: plant step (s) the shipped policy runs with (Cassie's
        standard 0.5 ms), or None for the training plant's.
    """

    name: str = "mlp_walking"
    plant_time_step: typing.Optional[float] = None


@dataclasses.dataclass
class StageCheckpoints:
    """Training stages kept for study (``drake-cassie campaign``'s cross-policy table).

    Attributes:
      destination: folder (relative to the repository) the checkpoints go to.
      sample_fractions: fractions of the final DAgger sample count; the
        iteration nearest each is kept (empty: none).
      refits: also keep every refit but the last (which is the shipped policy).
    """

    destination: str = "models/policies/stages"
    sample_fractions: list[float] = dataclasses.field(default_factory=list)
    refits: bool = False


@dataclasses.dataclass
class TrainingRecipe:
    """A whole training run: DAgger stage, refits, ship step (paths relative to the repository)."""

    run_dir: str = "runs/mlp_walking"
    dagger: DaggerStage = dataclasses.field(default_factory=DaggerStage)
    refits: list[RefitStage] = dataclasses.field(default_factory=list)
    ship: ShipStage = dataclasses.field(default_factory=ShipStage)
    stages: StageCheckpoints = dataclasses.field(default_factory=StageCheckpoints)

    def validate(self) -> None:
        bad = [f for f in self.stages.sample_fractions if not 0 < f <= 1]
        if bad:
            raise ValueError(f"stages.sample_fractions must lie in (0, 1]; got {bad}")
        if not self.dagger.budget_s > 0:
            raise ValueError(f"dagger.budget_s must be a positive number of seconds; "
                             f"got {self.dagger.budget_s}")
        for i, stage in enumerate(self.refits):
            if stage.steps < 1 or stage.batch_size < 1 or not stage.learning_rate > 0:
                raise ValueError(f"refits[{i}] needs steps >= 1, batch_size >= 1 and a "
                                 f"positive learning_rate; got {stage}")
        if not self.ship.name or "/" in self.ship.name:
            raise ValueError(f"ship.name must be a plain file name; got {self.ship.name!r}")
        self.dagger.training.validate()


def load_recipe(path: Path) -> TrainingRecipe:
    """The recipe in a YAML file (unknown keys are errors), validated."""
    return load_typed_yaml(path, TrainingRecipe, "recipe")


def _resolve(path: str) -> Path:
    path = Path(path)
    return path if path.is_absolute() else REPOSITORY_ROOT / path


class RecipeProgress:
    """``<run_dir>/recipe_progress.json``: one record per finished stage."""

    def __init__(self, run_dir: Path):
        self.path = run_dir / "recipe_progress.json"
        self.records = json.loads(self.path.read_text()) if self.path.exists() else {}

    def done(self, stage: str) -> bool:
        return stage in self.records

    def finish(self, stage: str, record) -> None:
        self.records[stage] = record
        write_json_atomic(self.path, self.records)


def run_recipe(recipe: TrainingRecipe, *, stages=STAGES, progress: bool = True,
               policies_dir: Path = POLICIES_DIR, log=print) -> dict:
    """Run (or resume) the recipe's ``stages``; returns the recipe progress records."""
    from drake_cassie.learning.dagger import format_record, run_training
    from drake_cassie.learning.refit import refit
    from drake_cassie.learning.ship import iteration_record, ship

    unknown = [s for s in stages if s not in STAGES]
    if unknown:
        raise ValueError(f"Unknown stages {unknown}. Valid stages are: {list(STAGES)}")
    run_dir = _resolve(recipe.run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    state = RecipeProgress(run_dir)
    if "dagger" in stages and not state.done("dagger"):
        start = time.perf_counter()
        records = run_training(recipe.dagger.training, run_dir, progress=progress,
                               wall_budget_s=recipe.dagger.budget_s)
        wall = sum(r.collection_wall_time + r.training_wall_time for r in records)
        capped = len(records) < recipe.dagger.training.dagger_iterations + 1
        state.finish("dagger", {
            "iterations": len(records), "samples": records[-1].total_samples if records else 0,
            "iterations_wall_s": wall, "stopped_by_budget": capped,
            "budget_s": recipe.dagger.budget_s, "this_session_wall_s": time.perf_counter() - start})
        if records:
            log(format_record(records[-1]))
        log(f"dagger: {len(records)} iterations, {wall:.0f} s of iteration wall time"
            + (" (stopped at the budget)" if capped else ""))
    refit_records = state.records.get("refits", [])
    if "refits" in stages and len(refit_records) < len(recipe.refits):
        if not state.done("dagger"):
            raise ValueError("the refits need the dagger stage finished first")
        for i, stage in enumerate(recipe.refits):
            if i < len(refit_records):
                continue
            previous = (run_dir / refit_records[-1]["checkpoint"]) if refit_records else None
            record = refit(run_dir, steps=stage.steps, batch_size=stage.batch_size,
                           learning_rate=stage.learning_rate, seed=stage.seed,
                           threads=stage.threads, from_policy=previous, progress=progress,
                           name=f"refit_{i + 1}")
            refit_records.append({"checkpoint": record.checkpoint, "wall_s": record.wall_time,
                                  "held_out_loss": record.held_out_loss,
                                  "settings": dataclasses.asdict(stage)})
            state.finish("refits", refit_records)
            held_out = ("-" if record.held_out_loss is None
                        else f"{record.held_out_loss:.4f}")
            log(f"refit {i + 1}: {record.wall_time:.1f} s, held-out loss {held_out} "
                f"-> {record.checkpoint}")
    if "ship" in stages and not state.done("ship"):
        if not state.done("dagger") or len(refit_records) < len(recipe.refits):
            raise ValueError("ship needs the dagger stage and every refit finished first")
        chosen = refit_records[-1]["checkpoint"] if refit_records else None
        path = ship(run_dir, recipe.ship.name, refit=chosen,
                    plant_time_step=recipe.ship.plant_time_step, destination=policies_dir)
        state.finish("ship", {"policy": str(path), "refit": chosen})
        log(f"shipped {path}")
    if "stages" in stages and not state.done("stages"):
        if not state.done("ship"):
            raise ValueError("the stage checkpoints need the ship step finished first")
        from drake_cassie.learning.ship import stage_iterations
        destination = _resolve(recipe.stages.destination)
        kept = []
        for iteration in stage_iterations(run_dir, recipe.stages.sample_fractions):
            samples = iteration_record(run_dir, iteration)["total_samples"]
            kept.append(ship(run_dir, f"{recipe.ship.name}_{samples:07d}", iteration,
                             destination=destination,
                             plant_time_step=recipe.ship.plant_time_step,
                             weights_dtype="float16", training_record=False))
        if recipe.stages.refits:
            for i, record in enumerate(refit_records[:-1]):
                kept.append(ship(run_dir, f"{recipe.ship.name}_refit_{i + 1}",
                                 refit=record["checkpoint"], destination=destination,
                                 plant_time_step=recipe.ship.plant_time_step,
                                 weights_dtype="float16", training_record=False))
        state.finish("stages", {"checkpoints": [str(p) for p in kept]})
        for path in kept:
            log(f"kept stage {path}")
    return state.records


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="drake-cassie train", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("recipe", type=Path, help="models/recipes/<policy>.yaml")
    parser.add_argument("--stages", nargs="+", default=list(STAGES), metavar="STAGE",
                        help=f"stages to run, of {list(STAGES)} (default: all)")
    parser.add_argument("--run-dir", default=None,
                        help="override the recipe's run directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    try:
        recipe = load_recipe(args.recipe)
        if args.run_dir is not None:
            recipe.run_dir = args.run_dir
        bad = [s for s in args.stages if s not in STAGES]
        if bad:
            raise ValueError(f"Unknown stages {bad}. Valid stages are: {list(STAGES)}")
        records = run_recipe(recipe, stages=args.stages, progress=not args.quiet)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(json.dumps(records, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
