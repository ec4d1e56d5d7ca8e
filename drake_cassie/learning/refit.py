"""Refit a policy on a DAgger run's whole aggregated dataset, to convergence.

    python -m drake_cassie.learning.refit --run-dir runs/walking_mlp_v2 \\
        [--iteration N] [--architecture mlp|cnn] [--steps 30000] [--batch-size 1024] \\
        [--learning-rate 1e-3] [--held-out 0.05] [--seed 0] [--fresh | --from-policy CKPT]
        [--quiet]

DAgger trains each iteration for a fixed number of Adam steps at a constant
learning rate while the aggregate keeps growing with harder (recovery)
states, so late iterations are under-fitted: their training loss rises
with the data. A refit takes the data of iterations 0..N and fits it for
``--steps`` more steps with a cosine-decayed learning rate, scoring a
held-out share of whole rollouts (never trained on) as it goes.

* Same architecture as the run (default): warm start from iteration N's
  weights and normalisation.
* Another architecture (``--architecture cnn`` on an MLP run) or
  ``--fresh``: a new network, normalisation fitted on the run's iteration-0
  (expert) data as DAgger does, observing the expert's shaped command
  (:mod:`drake_cassie.control.command_shaping`); the DAgger states were
  visited by the run's own network, labelled by the same expert.

Writes ``<run>/refits/<architecture>_iteration_<N>_steps_<S>_samples_<n>.{pt,json}``
and appends a record (losses every ``LOG_EVERY`` steps, held-out loss, wall
time) to ``<run>/refits.json``; ``learning.ship --refit`` ships it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
from pydrake.systems.framework import DiagramBuilder

from drake_cassie.learning.dagger import (RunPaths, _write_json, batch_loss, cosine_schedule, fit,
                                          load_run_config, new_policy_spec, tail_loss)
from drake_cassie.learning.dataset import Dataset, TrainingArrays
from drake_cassie.learning.mirror import training_data
from drake_cassie.learning.ship import iteration_record
from drake_cassie.policy.checkpoint import checkpoint_stem, load_policy, make_policy, save_policy
from drake_cassie.policy.networks import ARCHITECTURES
from drake_cassie.policy.observation import StateFeatureExtractor
from drake_cassie.robot.cassie_plant import AddCassie

LOG_EVERY = 100  # steps per entry of the recorded loss curve
REFIT_SEED_STREAM = 2_000_003  # keeps the refit's batches apart from DAgger's
HELD_OUT_BATCH = 4096  # samples per held-out evaluation


@dataclasses.dataclass
class RefitRecord:
    """One refit (``refits.json`` keeps a list of them).

    loss_curve: mean training loss (normalised MSE) of each block of
      LOG_EVERY steps; held_out_curve: held-out loss at the end of each
      block (None without a held-out share).
    """

    architecture: str
    warm_start: bool
    from_iteration: int
    steps: int
    batch_size: int
    learning_rate: float
    train_samples: int
    held_out_samples: int
    train_loss: float
    held_out_loss: float | None
    loss_curve: list[float]
    held_out_curve: list[float] | None
    wall_time: float
    checkpoint: str
    weight_decay: float = 0.0
    input_noise: float = 0.0
    from_policy: str | None = None
    mirror_images: bool = False


def _held_out_split(dataset: Dataset, fraction: float, rng: np.random.Generator):
    count = len(dataset.rollouts)
    held = int(round(fraction * count))
    if not 0 <= held < count:
        raise ValueError(f"held-out fraction {fraction} leaves no training rollouts of {count}")
    order = rng.permutation(count)
    return dataset.select_rollouts(order[held:]), (dataset.select_rollouts(order[:held])
                                                   if held else None)


def _held_out_loss(network, arrays: TrainingArrays | None, rng) -> float | None:
    if arrays is None:
        return None
    indices = rng.choice(arrays.num_samples, size=min(HELD_OUT_BATCH, arrays.num_samples),
                         replace=False)
    with torch.no_grad():
        return float(batch_loss(network, arrays, indices))


def refit(run_dir: Path, *, iteration: int | None = None, architecture: str | None = None,
          steps: int = 30000, batch_size: int = 1024, learning_rate: float = 1e-3,
          held_out: float = 0.05, seed: int = 0, fresh: bool = False,
          weight_decay: float = 0.0, input_noise: float = 0.0,
          from_policy: Path | None = None, mirror: bool = False,
          threads: int = 1, progress: bool = True, name: str | None = None) -> RefitRecord:
    """Refit iteration ``iteration`` (default: the last completed) of the run in ``run_dir``.

    ``fresh`` (or another ``architecture``) fits a new network instead of
    warm-starting from the iteration's. ``weight_decay`` > 0 uses AdamW with
    that decoupled decay; ``input_noise`` is the std of Gaussian noise added
    to the normalised inputs of every training batch (not the held-out's).
    ``from_policy`` warm-starts from that checkpoint instead of the run's.
    ``mirror`` adds every rollout's left-right mirror image
    (:mod:`drake_cassie.learning.mirror`; a held-out rollout's image is held
    out too); ``threads`` is torch's intra-op thread count. ``name`` is the
    checkpoint's name under ``refits/`` (default: one spelling out the
    settings, which the sidecar records either way).
    """
    if steps < LOG_EVERY or batch_size < 1 or not learning_rate > 0:
        raise ValueError(f"refit needs steps >= {LOG_EVERY}, batch_size >= 1 and a positive "
                         f"learning rate; got {steps}, {batch_size}, {learning_rate}")
    if not (weight_decay >= 0.0 and input_noise >= 0.0):
        raise ValueError(f"weight_decay and input_noise must be >= 0; got {weight_decay}, "
                         f"{input_noise}")
    paths = RunPaths(Path(run_dir))
    config = load_run_config(paths.root)
    source = iteration_record(paths.root, iteration)
    iteration = source["iteration"]
    start_model = None
    if from_policy is not None:
        if fresh:
            raise ValueError("--fresh and --from-policy exclude each other")
        start_model = load_policy(from_policy)
        own = start_model.spec.network.architecture
        if architecture not in (None, own):
            raise ValueError(f"--from-policy {from_policy} is a {own}; asked for {architecture}")
        architecture = own
    architecture = architecture or config.network.architecture
    if architecture not in ARCHITECTURES:
        raise ValueError(f"architecture must be one of {ARCHITECTURES}; got {architecture!r}")
    warm_start = start_model is not None or (architecture == config.network.architecture
                                             and not fresh)
    if warm_start and start_model is None and source.get("checkpoint") is None:
        raise ValueError(f"iteration {iteration} of {run_dir} has no network to warm-start "
                         f"from (a collected or pooled run); use --fresh or --from-policy")

    if threads < 1:
        raise ValueError(f"threads must be >= 1; got {threads}")
    torch.set_num_threads(threads)
    plant = AddCassie(DiagramBuilder(), config.cassie).plant
    features = StateFeatureExtractor(plant)
    dataset = Dataset.load(paths.dataset).keep_iterations_before(iteration + 1)
    mirrored = training_data(plant, config.gait_period, mirror)
    if start_model is not None:
        model = start_model
    elif warm_start:
        model = load_policy(paths.root / source["checkpoint"])
    else:
        spec = new_policy_spec(plant, config, architecture)
        expert_data = mirrored(dataset.keep_iterations_before(1))
        spec.normalization = TrainingArrays(expert_data, features, spec).fit_normalization()
        model = make_policy(spec, seed=seed)
    rng = np.random.default_rng([seed, iteration, REFIT_SEED_STREAM])
    train_data, held_data = _held_out_split(dataset, held_out, rng)
    train_data = mirrored(train_data)
    held_data = None if held_data is None else mirrored(held_data)
    arrays = TrainingArrays(train_data, features, model.spec)
    held_arrays = None if held_data is None else TrainingArrays(held_data, features, model.spec)

    optimizer = (torch.optim.AdamW(model.network.parameters(), lr=learning_rate,
                                   weight_decay=weight_decay) if weight_decay > 0.0
                 else torch.optim.Adam(model.network.parameters(), lr=learning_rate))
    scheduler = cosine_schedule(optimizer, steps, learning_rate)
    fit_config = dataclasses.replace(config, seed=seed)
    start = time.perf_counter()
    loss_curve, held_curve = [], []
    blocks = steps // LOG_EVERY
    for block in range(blocks):
        if progress and loss_curve and block % max(1, blocks // 20) == 0:
            held = "-" if held_curve[-1] is None else f"{held_curve[-1]:.5f}"
            print(f"refit step {block * LOG_EVERY}/{steps}: train {loss_curve[-1]:.5f}, "
                  f"held-out {held}", flush=True)
        losses = fit(model, optimizer, arrays, fit_config, iteration * 100_000 + block,
                     progress=False, steps=LOG_EVERY, batch_size=batch_size,
                     scheduler=scheduler, seed_stream=REFIT_SEED_STREAM,
                     input_noise=input_noise)
        loss_curve.append(float(np.mean(losses)))
        held_curve.append(_held_out_loss(model.network, held_arrays, rng))
    wall = time.perf_counter() - start

    model.spec.training = dict(model.spec.training, **{
        "expert": config.expert, "iteration": iteration, "samples": dataset.num_samples,
        "trained_samples": arrays.num_samples, "mirror_images": mirror,
        "expert_samples": sum(r.samples for r in dataset.rollouts if r.driver == "expert"),
        "seed": config.seed, "train_loss": tail_loss(loss_curve),
        "refit": {"seed": seed, "steps": steps, "batch_size": batch_size,
                  "learning_rate": learning_rate,
                  "warm_start": warm_start, "held_out_loss": held_curve[-1],
                  "weight_decay": weight_decay, "input_noise": input_noise,
                  "from_policy": None if from_policy is None else str(from_policy),
                  "source_architecture": config.network.architecture}})
    regularised = (f"_wd{weight_decay:g}" if weight_decay else "") + (
        f"_noise{input_noise:g}" if input_noise else "") + ("_mirror" if mirror else "")
    origin = ("_fresh" if not warm_start else
              "" if from_policy is None else f"_from_{checkpoint_stem(from_policy).name}")
    name = name or (f"{architecture}{origin}_iteration_{iteration:03d}_steps_"
                    f"{steps}_samples_{dataset.num_samples:07d}{regularised}")
    checkpoint = paths.root / "refits" / name
    save_policy(model, checkpoint)
    record = RefitRecord(
        architecture=architecture, warm_start=warm_start, from_iteration=iteration, steps=steps,
        batch_size=batch_size, learning_rate=learning_rate, train_samples=arrays.num_samples,
        held_out_samples=0 if held_arrays is None else held_arrays.num_samples,
        train_loss=tail_loss(loss_curve), held_out_loss=held_curve[-1], loss_curve=loss_curve,
        held_out_curve=None if held_arrays is None else held_curve, wall_time=wall,
        checkpoint=str(checkpoint.relative_to(paths.root)), weight_decay=weight_decay,
        input_noise=input_noise, from_policy=None if from_policy is None else str(from_policy),
        mirror_images=mirror)
    log = paths.root / "refits.json"
    stored = json.loads(log.read_text()) if log.exists() else []
    stored = [r for r in stored if r["checkpoint"] != record.checkpoint]
    _write_json(log, stored + [dataclasses.asdict(record)])
    return record


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run-dir", type=Path, required=True)
    parser.add_argument("--iteration", type=int, default=None,
                        help="the run's iteration to refit (default: the last completed)")
    parser.add_argument("--architecture", choices=ARCHITECTURES, default=None,
                        help="default: the run's (warm start)")
    parser.add_argument("--steps", type=int, default=30000)
    parser.add_argument("--batch-size", type=int, default=1024)
    parser.add_argument("--learning-rate", type=float, default=1e-3,
                        help="initial; cosine decay to 1 %% of it")
    parser.add_argument("--held-out", type=float, default=0.05,
                        help="share of whole rollouts kept out of training and scored")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fresh", action="store_true",
                        help="fit a new network even for the run's own architecture")
    parser.add_argument("--weight-decay", type=float, default=0.0,
                        help="AdamW's decoupled weight decay (0: Adam)")
    parser.add_argument("--input-noise", type=float, default=0.0,
                        help="std of Gaussian noise on the normalised training inputs")
    parser.add_argument("--from-policy", type=Path, default=None,
                        help="warm start from this checkpoint instead of the run's network")
    parser.add_argument("--mirror", action="store_true",
                        help="also train on each rollout's left-right mirror image")
    parser.add_argument("--threads", type=int, default=1,
                        help="torch intra-op threads (1 leaves a core to a running collect)")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    try:
        record = refit(args.run_dir, iteration=args.iteration, architecture=args.architecture,
                       steps=args.steps, batch_size=args.batch_size,
                       learning_rate=args.learning_rate, held_out=args.held_out, seed=args.seed,
                       fresh=args.fresh, weight_decay=args.weight_decay,
                       input_noise=args.input_noise, from_policy=args.from_policy,
                       mirror=args.mirror, threads=args.threads, progress=not args.quiet)
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    held = "-" if record.held_out_loss is None else f"{record.held_out_loss:.5f}"
    print(f"{record.architecture} refit of iteration {record.from_iteration}: "
          f"{record.train_samples} training samples, loss {record.train_loss:.5f}, held-out "
          f"{held}, {record.wall_time:.0f} s -> {args.run_dir / record.checkpoint}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
