"""Ship a trained checkpoint to models/policies/ with its training record.

    python -m drake_cassie.learning.ship --run-dir runs/walking_mlp --name mlp_walking
        [--iteration N]   (default: the latest)
        [--refit refits/<name>]   (a refit of iteration N, see learning.refit)
        [--plant-time-step S]     (the plant step the shipped policy runs with)

Copies ``<run>/checkpoints/iteration_<N>_samples_<n>.{pt,json}`` (or the
refit checkpoint) to ``models/policies/<name>.{pt,json}`` and writes
``<name>_training.json`` (iterations, samples, losses, falls of the
network's own rollouts, wall times, the refit's record) and
``<name>_training.png`` (loss and on-policy rollout length versus training
samples; the refit's loss curves) beside it.

A run may collect its rollouts on a coarser plant than the one its policy
is meant for (``train --time-step 0.001``: 1 ms steps simulate about 1.7x
faster than Cassie's standard 0.5 ms). ``--plant-time-step`` then ships the
policy for the given step: the sidecar's ``plant.time_step`` (what
evaluations build the plant with) is set to it, and
``training.trained_plant_time_step`` keeps the step it was trained on.
The policy's ticks must stay whole multiples of the new step.
"""

import argparse
import json
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from drake_cassie.figures import save_figure_png
from drake_cassie.paths import POLICIES_DIR
from drake_cassie.policy.checkpoint import (PolicyModel, check_plant_time_step, checkpoint_stem,
                                           load_policy, save_policy)


# TrainingConfig fields that describe the command distribution of the rollouts.
COMMAND_DISTRIBUTION_KEYS = ("command_box", "command_hold", "excitation_share",
                             "excitation_channels", "excitation_chirp_share")


def iteration_record(run_dir: Path, iteration: int | None = None) -> dict:
    """progress.json's record of ``iteration`` (default: the last completed) of a run."""
    records = json.loads((Path(run_dir) / "progress.json").read_text())["iterations"]
    if iteration is None:
        iteration = records[-1]["iteration"]
    chosen = next((r for r in records if r["iteration"] == iteration), None)
    if chosen is None:
        raise ValueError(f"iteration {iteration} is not in {run_dir}; it has "
                         f"{[r['iteration'] for r in records]}")
    return chosen


def ship(run_dir: Path, name: str, iteration: int | None = None,
         destination: Path = POLICIES_DIR, refit: str | None = None,
         plant_time_step: float | None = None, *, weights_dtype: str = "float32",
         training_record: bool = True) -> Path:
    """Copy iteration ``iteration`` (or ``refit``) of the run to ``destination/<name>``;
    ``training_record`` also writes ``<name>_training.json`` / ``.png`` beside it.
    ``weights_dtype`` is :func:`save_policy`'s (float16 for stage checkpoints)."""
    progress = json.loads((run_dir / "progress.json").read_text())
    records = progress["iterations"]
    refit_record = None
    if refit is not None:
        refits_path = run_dir / "refits.json"
        refits = json.loads(refits_path.read_text()) if refits_path.exists() else []
        refit_record = next((r for r in refits if r["checkpoint"] == refit), None)
        if refit_record is None:
            raise ValueError(f"refit {refit!r} not in {run_dir / 'refits.json'}; it has "
                             f"{[r['checkpoint'] for r in refits]}")
        iteration = refit_record["from_iteration"]
    chosen = iteration_record(run_dir, iteration)
    iteration = chosen["iteration"]
    destination.mkdir(parents=True, exist_ok=True)
    stem = run_dir / (chosen["checkpoint"] if refit_record is None else refit)
    run_config = json.loads((run_dir / "config.json").read_text())
    model = load_policy(stem)
    if plant_time_step is not None:
        model = for_plant_time_step(model, plant_time_step)
    # The sidecar says which commands the policy saw in training.
    model.spec.training = dict(model.spec.training or {}, command_distribution={
        key: run_config.get(key) for key in COMMAND_DISTRIBUTION_KEYS})
    model.spec.training["stage"] = {"run": run_dir.name, "iteration": iteration,
                                    "refit": refit, "samples": chosen["total_samples"]}
    save_policy(model, destination / name, weights_dtype=weights_dtype)
    if not training_record:
        return destination / f"{name}.pt"
    history = [r for r in records if r["iteration"] <= iteration]
    record = {"run_config": run_config,
              "shipped_iteration": iteration, "samples": chosen["total_samples"],
              "iterations": history, "refit": refit_record,
              "initial_policy": _initial_policy_record(run_config.get("initial_policy"))}
    pooled = run_dir / "pool.json"  # a pooled run (learning.pool): where its rollouts came from
    if pooled.exists():
        record["pool"] = json.loads(pooled.read_text())
    (destination / f"{name}_training.json").write_text(json.dumps(record, indent=1))
    # The refit shipped, or the one the run started from (its own panel).
    shown_refit = refit_record or (record["initial_policy"] or {}).get("refit")
    figure = Figure(figsize=(7.0 if shown_refit is None else 10.5, 3.2))
    loss_axes, length_axes, *refit_axes = figure.subplots(1, 2 if shown_refit is None else 3)
    trained = [r for r in history if r["train_loss"] is not None]  # not collected-only data
    loss_axes.plot([r["total_samples"] for r in trained], [r["train_loss"] for r in trained],
                   "o-")
    loss_axes.set(xlabel="training samples", ylabel="training loss (normalised MSE)",
                  title=f"{name}: loss")
    on_policy = [r for r in trained if r["driver"] == "policy"]
    length_axes.plot([r["total_samples"] for r in on_policy],
                     [r["mean_rollout_duration"] for r in on_policy], "o-")
    length_axes.set(xlabel="training samples", ylabel="mean on-policy rollout (s)",
                    title="DAgger rollouts before a fall")
    if shown_refit is not None:
        axes, = refit_axes
        steps = (1 + np.arange(len(shown_refit["loss_curve"]))) * (
            shown_refit["steps"] / len(shown_refit["loss_curve"]))
        axes.semilogy(steps, shown_refit["loss_curve"], label="training")
        if shown_refit["held_out_curve"] is not None:
            axes.semilogy(steps, shown_refit["held_out_curve"], label="held-out rollouts")
        axes.set(xlabel="refit step", ylabel="loss (normalised MSE)",
                 title=f"{'refit' if refit_record else 'starting refit'} on "
                       f"{shown_refit['train_samples']} samples")
        axes.legend()
    figure.tight_layout()
    save_figure_png(figure, destination / f"{name}_training.png", dpi=100)
    return destination / f"{name}.pt"


def stage_iterations(run_dir: Path, sample_fractions) -> list[int]:
    """The DAgger iterations whose aggregate is nearest each fraction of the run's final
    sample count (distinct, in order)."""
    records = json.loads((Path(run_dir) / "progress.json").read_text())["iterations"]
    final = records[-1]["total_samples"]
    chosen = []
    for fraction in sample_fractions:
        best = min(records, key=lambda r: abs(r["total_samples"] - fraction * final))
        if best["iteration"] not in chosen:
            chosen.append(best["iteration"])
    return chosen


def for_plant_time_step(model: PolicyModel, time_step: float) -> PolicyModel:
    """``model`` set to run on a plant of ``time_step`` s (weights unchanged; the step it
    was trained on kept as ``training['trained_plant_time_step']``)."""
    if not (np.isfinite(time_step) and time_step > 0):
        raise ValueError(f"plant time step must be a positive number of seconds; got "
                         f"{time_step}")
    check_plant_time_step(model.spec.policy_period, time_step)
    spec = model.spec
    if spec.plant_time_step != time_step:
        spec.training = {**spec.training, "trained_plant_time_step": spec.plant_time_step}
        spec.plant_time_step = time_step
    return model


def _initial_policy_record(initial_policy: str | None) -> dict | None:
    """Where a run's starting checkpoint came from: its refit record and run config, if it
    was a refit; the run's config and iterations, if it was a run's ``policy`` or one of
    its checkpoints."""
    if initial_policy is None:
        return None
    path = Path(initial_policy)
    stem = checkpoint_stem(path).name
    record = {"checkpoint": initial_policy}
    if path.parent.name in ("refits", "checkpoints"):
        run = path.parent.parent
    elif stem == "policy":
        run = path.parent
    else:
        return record
    config, progress, refits = (run / "config.json", run / "progress.json",
                                run / "refits.json")
    if path.parent.name == "refits":
        entry = next((e for e in json.loads(refits.read_text()) if e["checkpoint"] ==
                      f"refits/{stem}"), None) if refits.exists() else None
        if entry is None:
            return record
        return {**record, "refit": entry, "source_run_config": json.loads(config.read_text())}
    if config.exists() and progress.exists():
        record.update(source_run_config=json.loads(config.read_text()),
                      source_run_iterations=json.loads(progress.read_text())["iterations"])
    return record


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run-dir", type=Path, required=True)
    parser.add_argument("--name", required=True)
    parser.add_argument("--iteration", type=int, default=None)
    parser.add_argument("--refit", default=None,
                        help="a refit checkpoint of the run, e.g. refits/mlp_iteration_052_...")
    parser.add_argument("--plant-time-step", type=float, default=None,
                        help="s, plant step the shipped policy runs with (default: the one "
                             "it was trained on)")
    args = parser.parse_args(argv)
    if not (args.run_dir / "progress.json").is_file():
        parser.error(f"--run-dir {args.run_dir} is not a training run (it has no progress.json)")
    try:
        path = ship(args.run_dir, args.name, args.iteration, refit=args.refit,
                    plant_time_step=args.plant_time_step)
    except (FileNotFoundError, ValueError) as error:
        parser.error(str(error).splitlines()[0])
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
