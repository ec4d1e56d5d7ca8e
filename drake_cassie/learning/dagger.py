"""Behaviour cloning followed by DAgger, resumable from a run directory.

Iteration 0 (behaviour cloning): the expert drives, with Gaussian noise on
its targets, from randomised commands; the network is fitted to the
expert's (noise-free) targets. Iterations 1..N (DAgger): the latest network
drives with the expert in shadow; the states it visits are relabelled with
the expert's targets, aggregated with all earlier data, and the network is
trained further (warm start, the same optimizer) on the aggregate.
Normalisation statistics are fitted once, on the iteration-0 data, and then
frozen (so warm-started weights keep their meaning).

A run may start from an earlier one (``initial_dataset``: its aggregate
joins iteration 0's data; ``initial_policy``: iteration 0 fine-tunes that
checkpoint, keeping its normalisation).

Run directory (everything written atomically after each iteration; the
progress file last, so an interrupted iteration is simply redone)::

    config.json            the TrainingConfig (a resumed run must match it)
    dataset.npz            all rollouts so far (learning.dataset.Dataset)
    training_state_<i>.pt  network + optimizer state after iteration i (tensors only;
                           only the last completed iteration's is kept)
    progress.json          completed iterations and one record per iteration
    policy.pt / .json      the latest policy checkpoint
    checkpoints/iteration_<i>_samples_<n>.pt / .json   each iteration's policy

Every draw is seeded from (seed, iteration, rollout index) so a resumed run
draws exactly what an uninterrupted one would.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from pydrake.systems.framework import DiagramBuilder
from tqdm import tqdm

from drake_cassie import names
from drake_cassie.excitation_protocol import LEAD_IN, excitation_commands
from drake_cassie.records import write_json_atomic, write_torch_atomic
from drake_cassie.learning.config import (COSINE_FINAL_SHARE, TrainingConfig, config_from_dict,
                                          config_to_dict)
from drake_cassie.learning.dataset import Dataset, TrainingArrays
from drake_cassie.learning import mirror
from drake_cassie.learning.experts import (expert_command_slew_limits,
                                           expert_heading_error_limit,
                                           expert_tracking_integrals, make_expert)
from drake_cassie.learning.rollout import RolloutCollector, RolloutData, RolloutTask
from drake_cassie.policy.checkpoint import (PolicyModel, load_policy, make_policy, save_policy,
                                            spec_for_plant)
from drake_cassie.policy.observation import ACTION_SIZE, StateFeatureExtractor
from drake_cassie.robot.cassie_plant import AddCassie

# Config fields a resumed run may change: more iterations, other workers.
RESUMABLE_CHANGES = ("dagger_iterations", "num_workers", "training_threads")
TRAINING_SEED_STREAM = 1_000_003  # keeps batch draws apart from rollout draws
EXCITATION_LENGTH = 500.0  # s, the composite excitation_window cuts its windows from


class RunDirectoryError(ValueError):
    """A run directory does not match the requested run."""


@dataclasses.dataclass
class IterationRecord:
    """What one iteration did (progress.json keeps one per iteration).

    on_policy_action_rms: rad, RMS difference between the network's and the
      expert's targets on the states the network visited (DAgger iterations).
    """

    iteration: int
    driver: str
    rollouts: int
    new_samples: int
    total_samples: int
    falls: int
    mean_rollout_duration: float
    on_policy_action_rms: float | None
    train_loss: float
    collection_wall_time: float
    training_wall_time: float
    checkpoint: str


@dataclasses.dataclass
class RunPaths:
    root: Path

    @property
    def config(self) -> Path:
        return self.root / "config.json"

    @property
    def progress(self) -> Path:
        return self.root / "progress.json"

    @property
    def dataset(self) -> Path:
        return self.root / "dataset.npz"

    def training_state(self, iteration: int) -> Path:
        return self.root / f"training_state_{iteration:03d}.pt"

    @property
    def policy(self) -> Path:
        return self.root / "policy"

    @property
    def checkpoints(self) -> Path:
        return self.root / "checkpoints"


_write_json = write_json_atomic  # the name refit and ship import


def rollout_tasks(config: TrainingConfig, iteration: int,
                  driver_checkpoint: Path | None) -> list[RolloutTask]:
    """The rollouts of an iteration: commands, noise and initial velocities drawn per rollout."""
    count = config.expert_rollouts if driver_checkpoint is None else config.rollouts_per_iteration
    ticks = int(np.ceil(config.rollout_duration / config.policy_period)) + 2
    holds = max(1, int(np.ceil(config.rollout_duration / config.command_hold)))
    tasks = []
    for index in range(count):
        rng = np.random.default_rng([config.seed, iteration, index])
        commands = config.command_box.sample(rng, holds)
        command_times = config.command_hold * np.arange(holds)
        velocity = rng.normal(0.0, config.initial_pelvis_velocity_std, 3)
        noise = None
        if driver_checkpoint is None:
            noise = rng.normal(0.0, config.action_noise_std, (ticks, ACTION_SIZE))
        if config.excitation_share > 0.0 and rng.random() < config.excitation_share:
            command_times, commands = excitation_window(
                rng, config.rollout_duration, channels=config.excitation_channels,
                chirp_share=config.excitation_chirp_share)
        tasks.append(RolloutTask(
            iteration=iteration, index=index, expert=config.expert, cassie=config.cassie,
            policy_period=config.policy_period, duration=config.rollout_duration,
            command_times=command_times, command_values=commands,
            action_noise=noise,
            driver_checkpoint=None if driver_checkpoint is None else str(driver_checkpoint),
            initial_pelvis_velocity=velocity,
            expert_share=0.0 if driver_checkpoint is None else config.expert_share(iteration)))
    return tasks


def excitation_window(rng: np.random.Generator, duration: float, *,
                      channels: Sequence[str] = names.COMMAND_CHANNELS,
                      chirp_share: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Command times (s, from 0) and values (K x 4) of a ``duration`` s window of the
    identification experiment's composite excitation on one of ``channels``
    drawn uniformly (:func:`drake_cassie.excitation_protocol.excitation_commands`,
    its own random levels); a ``chirp_share`` of the windows lie inside the
    closing chirp, the rest anywhere."""
    channel = names.COMMAND_CHANNELS.index(channels[int(rng.integers(len(channels)))])
    times, values, chirp = excitation_commands(channel, EXCITATION_LENGTH,
                                               int(rng.integers(2**31)))
    last_start = times[-1] - duration
    chirp_start = LEAD_IN + chirp.start_time
    start = (rng.uniform(min(chirp_start, last_start), last_start) if rng.random() < chirp_share
             else rng.uniform(0.0, last_start))
    inside = (times > start) & (times < start + duration)
    first = values[np.searchsorted(times, start, side="right") - 1]
    return (np.concatenate([[0.0], times[inside] - start]),
            np.vstack([first, values[inside]]))


def fit(model: PolicyModel, optimizer: torch.optim.Optimizer, arrays: TrainingArrays,
        config: TrainingConfig, iteration: int, *, progress: bool = True,
        steps: int | None = None, batch_size: int | None = None,
        scheduler: torch.optim.lr_scheduler.LRScheduler | None = None,
        seed_stream: int = TRAINING_SEED_STREAM, input_noise: float = 0.0) -> list[float]:
    """Adam steps of MSE on normalised targets (``config.gradient_steps`` of
    ``config.batch_size`` unless given; ``scheduler`` stepped after each;
    ``input_noise``: std of Gaussian noise added to the normalised inputs);
    returns every step's loss (see :func:`tail_loss`)."""
    network = model.network
    steps = config.gradient_steps if steps is None else steps
    batch_size = config.batch_size if batch_size is None else batch_size
    rng = np.random.default_rng([config.seed, iteration, seed_stream])
    torch.manual_seed(int(rng.integers(2**31)))
    network.train()
    losses = []
    bar = tqdm(range(steps), desc=f"iteration {iteration} training", disable=not progress,
               leave=False)
    for step in bar:
        indices = rng.integers(0, arrays.num_samples, size=batch_size)
        loss = batch_loss(network, arrays, indices, input_noise=input_noise)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        if scheduler is not None:
            scheduler.step()
        losses.append(loss.item())
        if step % 50 == 0:
            bar.set_postfix(loss=f"{losses[-1]:.4f}")
    network.eval()
    return losses


def iteration_scheduler(optimizer: torch.optim.Optimizer, config: TrainingConfig,
                        ) -> torch.optim.lr_scheduler.LRScheduler | None:
    """The learning-rate schedule of one iteration's gradient steps (None: constant rate).

    "cosine" restarts at ``config.learning_rate`` and decays to
    ``COSINE_FINAL_SHARE`` of it over ``config.gradient_steps``."""
    for group in optimizer.param_groups:
        group["lr"] = group["initial_lr"] = config.learning_rate
    if config.learning_rate_schedule == "constant":
        return None
    return cosine_schedule(optimizer, config.gradient_steps, config.learning_rate)


def cosine_schedule(optimizer: torch.optim.Optimizer, steps: int, learning_rate: float,
                    ) -> torch.optim.lr_scheduler.CosineAnnealingLR:
    """Cosine decay from ``learning_rate`` to ``COSINE_FINAL_SHARE`` of it over ``steps``
    (DAgger's cosine iterations and refits)."""
    return torch.optim.lr_scheduler.CosineAnnealingLR(
        optimizer, T_max=steps, eta_min=COSINE_FINAL_SHARE * learning_rate)


def batch_loss(network, arrays: TrainingArrays, indices: np.ndarray, *,
               input_noise: float = 0.0) -> torch.Tensor:
    """Mean squared error of the normalised targets of the samples ``indices``
    (``input_noise``: std of Gaussian noise on the normalised inputs, a
    regulariser; the labels stay the expert's at the true inputs)."""
    observation, history, labels = arrays.batch(indices)
    obs, hist = network.normalize_inputs(observation, history)
    if input_noise > 0.0:
        obs = obs + input_noise * torch.randn_like(obs)
        hist = None if hist is None else hist + input_noise * torch.randn_like(hist)
    return torch.mean((network.forward_normalized(obs, hist)
                       - network.normalize_actions(labels)) ** 2)


def tail_loss(losses: list[float]) -> float:
    """Mean loss of the last 10 % of the steps (what an iteration reports)."""
    return float(np.mean(losses[-max(1, len(losses) // 10):]))


def _check_config(paths: RunPaths, config: TrainingConfig) -> None:
    # Through the schema, so fields added since the run was made compare at their defaults.
    stored = config_to_dict(config_from_dict(TrainingConfig, json.loads(paths.config.read_text())))
    stored = json.loads(json.dumps(stored))
    requested = json.loads(json.dumps(config_to_dict(config)))
    differing = sorted(k for k in set(stored) | set(requested)
                       if k not in RESUMABLE_CHANGES and stored.get(k) != requested.get(k))
    if differing:
        details = "; ".join(f"{k}: run has {stored.get(k)!r}, requested {requested.get(k)!r}"
                            for k in differing)
        raise RunDirectoryError(
            f"{paths.root} holds a run with a different config ({details}). Resume with the "
            f"same settings, or use another --run-dir")


def new_policy_spec(plant, config: TrainingConfig, architecture: str | None = None):
    """The spec of a fresh network for ``config``'s run (``architecture`` overrides the run's):
    the run's rates and network sizes, observing its expert's shaped command, held heading and
    tracking-error integrals."""
    network = config.network if architecture is None else dataclasses.replace(
        config.network, architecture=architecture)
    return spec_for_plant(plant, network.architecture, policy_period=config.policy_period,
                          gait_period=config.gait_period, network=network,
                          command_slew_limits=expert_command_slew_limits(config.expert),
                          heading_error_limit=expert_heading_error_limit(config.expert),
                          tracking_integrals=expert_tracking_integrals(config.expert),
                          leg_contact=config.cassie.leg_contact)


def load_run_config(run_dir: Path) -> TrainingConfig:
    """The config stored in a run directory."""
    return config_from_dict(TrainingConfig, json.loads(RunPaths(Path(run_dir)).config.read_text()))


def run_training(config: TrainingConfig, run_dir: Path, *, progress: bool = True,
                 collector: RolloutCollector | None = None,
                 wall_budget_s: float | None = None) -> list[IterationRecord]:
    """Run (or resume) behaviour cloning + DAgger in ``run_dir``; returns all iteration records.

    ``wall_budget_s`` (s of the iterations' own wall time, summed over every
    session of a resumed run): no iteration starts that would, at 1.05 x the
    last one's duration, end past it.
    """
    config.validate()
    paths = RunPaths(Path(run_dir))
    paths.root.mkdir(parents=True, exist_ok=True)
    if paths.config.exists():
        _check_config(paths, config)
    _write_json(paths.config, config_to_dict(config))  # records a changed iteration count
    records: list[IterationRecord] = []
    completed = 0
    if paths.progress.exists():
        stored = json.loads(paths.progress.read_text())
        completed = stored["completed_iterations"]
        records = [IterationRecord(**r) for r in stored["iterations"]]
    if completed >= config.iterations:
        return records

    torch.set_num_threads(config.training_threads)
    plant = AddCassie(DiagramBuilder(), config.cassie).plant
    make_expert(config.expert, plant, config.policy_period)  # fail here, not in a worker
    features = StateFeatureExtractor(plant)
    training_data = mirror.training_data(plant, config.gait_period, config.mirror_images)
    if completed == 0:
        dataset = Dataset()
        if config.initial_dataset is not None:
            dataset.extend(Dataset.load(Path(config.initial_dataset).with_suffix(".npz")), 0)
        if config.initial_policy is not None:
            model = load_policy(config.initial_policy)
            if model.spec.network.architecture != config.network.architecture:
                raise RunDirectoryError(
                    f"initial_policy {config.initial_policy} is a "
                    f"{model.spec.network.architecture}; the run trains a "
                    f"{config.network.architecture}")
            # The run's checkpoints run on the run's plant, whatever step the start was
            # trained on (ship's record keeps the starting run's config and progress).
            model.spec.plant_time_step = config.cassie.time_step
            model.spec.plant_leg_contact = config.cassie.leg_contact
        else:
            model = make_policy(new_policy_spec(plant, config), seed=config.seed)
        optimizer = torch.optim.Adam(model.network.parameters(), lr=config.learning_rate)
        driver = None
    else:
        dataset = Dataset.load(paths.dataset).keep_iterations_before(completed)
        driver = paths.root / records[-1].checkpoint
        model = load_policy(driver)
        optimizer = torch.optim.Adam(model.network.parameters(), lr=config.learning_rate)
        state = torch.load(paths.training_state(completed - 1), map_location="cpu",
                           weights_only=True)
        model.network.load_state_dict(state["network"])
        optimizer.load_state_dict(state["optimizer"])

    own_collector = collector is None
    collector = collector or RolloutCollector(config.num_workers)
    finished = False
    try:
        for iteration in range(completed, config.iterations):
            if wall_budget_s is not None and budget_spent(records, wall_budget_s):
                break
            start = time.perf_counter()
            tasks = rollout_tasks(config, iteration, None if iteration == 0 else driver)
            bar = lambda it, total: tqdm(it, total=total, desc=f"iteration {iteration} rollouts",
                                         disable=not progress, leave=False)
            rollouts = collector.run(tasks, progress=bar)
            collection_wall = time.perf_counter() - start
            for rollout in rollouts:
                dataset.add(rollout)
            start = time.perf_counter()
            arrays = TrainingArrays(training_data(dataset), features, model.spec)
            if iteration == 0 and config.initial_policy is None:
                model.spec.normalization = arrays.fit_normalization()
                model.network.set_normalization(model.spec.normalization)
            loss = tail_loss(fit(model, optimizer, arrays, config, iteration, progress=progress,
                                 scheduler=iteration_scheduler(optimizer, config)))
            training_wall = time.perf_counter() - start
            model.spec.training = {
                "expert": config.expert, "iteration": iteration, "samples": dataset.num_samples,
                "expert_samples": sum(r.samples for r in dataset.rollouts if r.driver == "expert"),
                "seed": config.seed, "train_loss": loss,
                "mirror_images": config.mirror_images}
            name = f"iteration_{iteration:03d}_samples_{dataset.num_samples:07d}"
            checkpoint = paths.checkpoints / name
            dataset.save(paths.dataset)
            save_policy(model, checkpoint)
            save_policy(model, paths.policy)
            state_path = paths.training_state(iteration)
            write_torch_atomic(state_path, {"network": model.network.state_dict(),
                                            "optimizer": optimizer.state_dict(),
                                            "iteration": iteration})
            records.append(_record(iteration, rollouts, dataset, loss, collection_wall,
                                   training_wall, checkpoint.relative_to(paths.root)))
            _write_json(paths.progress, {"completed_iterations": iteration + 1,
                                         "iterations": [dataclasses.asdict(r) for r in records]})
            for old in paths.root.glob("training_state_*.pt"):
                if old != state_path:
                    old.unlink()
            if progress:
                print(format_record(records[-1]), flush=True)
            driver = checkpoint
        finished = True
    finally:
        if own_collector:
            collector.close() if finished else collector.terminate()
    return records


def budget_spent(records: Sequence[IterationRecord], wall_budget_s: float) -> bool:
    """Whether another iteration, as long as the last one x 1.05, would end past the budget."""
    if not records:
        return wall_budget_s <= 0
    elapsed = sum(r.collection_wall_time + r.training_wall_time for r in records)
    last = records[-1].collection_wall_time + records[-1].training_wall_time
    return elapsed + 1.05 * last > wall_budget_s


def _record(iteration: int, rollouts: list[RolloutData], dataset: Dataset, loss: float,
            collection_wall: float, training_wall: float, checkpoint: Path) -> IterationRecord:
    driver = rollouts[0].driver if rollouts else "expert"
    on_policy = None
    if driver == "policy":
        difference = np.concatenate([r.applied_targets - r.expert_targets for r in rollouts])
        on_policy = float(np.sqrt(np.mean(difference ** 2))) if len(difference) else None
    durations = [r.times[-1] + (r.times[1] - r.times[0] if len(r.times) > 1 else 0.0)
                 for r in rollouts if r.num_samples]
    return IterationRecord(
        iteration=iteration, driver=driver, rollouts=len(rollouts),
        new_samples=sum(r.num_samples for r in rollouts), total_samples=dataset.num_samples,
        falls=sum(r.fell_at is not None for r in rollouts),
        mean_rollout_duration=float(np.mean(durations)) if durations else 0.0,
        on_policy_action_rms=on_policy, train_loss=loss,
        collection_wall_time=collection_wall, training_wall_time=training_wall,
        checkpoint=str(checkpoint))


def format_record(r: IterationRecord) -> str:
    rms = "-" if r.on_policy_action_rms is None else f"{r.on_policy_action_rms:.4f} rad"
    return (f"iteration {r.iteration} ({r.driver} drove): {r.rollouts} rollouts, {r.falls} fell, "
            f"{r.new_samples} new / {r.total_samples} samples, loss {r.train_loss:.4f}, "
            f"on-policy action RMS {rms}, wall {r.collection_wall_time:.1f} s + "
            f"{r.training_wall_time:.1f} s -> {r.checkpoint}")
