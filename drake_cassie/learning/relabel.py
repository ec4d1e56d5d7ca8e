"""Relabel a run's aggregated dataset with the expert as it is now.

    python -m drake_cassie.learning.relabel --run-dir runs/walking_mlp_v5 \\
        --out-dir runs/walking_mlp_v5_relabelled [--workers 2] [--quiet]

DAgger's labels are the expert's targets at the visited states. When the
expert changes (a retuned gait), the visited states are still good
training states but their labels are stale. The expert's targets at tick k
depend only on what it saw at ticks 0..k -- the plant state, the raw
command and the time -- and on its own discrete memory, all of which the
dataset keeps (``plant_states[k]`` is the state the expert read at tick k).
So each rollout is replayed through a fresh expert, tick by tick, without
simulating: its periodic update is evaluated on the logged inputs and its
new ``motor_position_targets`` replace the labels. States, commands and
applied targets are kept as they were.

Writes ``<out>/dataset.npz``, ``<out>/config.json`` and
``<out>/progress.json`` (copied, so ``learning.refit --fresh`` and
``learning.train --initial-dataset`` take the new directory like a run) and
``<out>/relabel.json`` (source, samples, how far the labels moved, wall
time). Warm refits need a checkpoint observing the new expert's shaped
command, so refit a relabelled run with ``--fresh``.
"""

from __future__ import annotations

import argparse
import dataclasses
import shutil
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_cassie.learning.config import TrainingConfig
from drake_cassie.learning.dagger import RunPaths, _write_json, load_run_config
from drake_cassie.learning.dataset import Dataset
from drake_cassie.learning.experts import expert_command_slew_limits, make_expert
from drake_cassie.parallel import WorkerPool
from drake_cassie.robot.cassie_plant import AddCassie


class ExpertReplay:
    """An expert driven by logged inputs instead of a simulation.

    ``labels(times, plant_states, commands)`` starts the expert from its
    default (launch) state and returns its targets after each tick (K x 10
    rad), exactly what it would have output in a simulation that visited
    those states.
    """

    def __init__(self, config: TrainingConfig):
        plant = AddCassie(DiagramBuilder(), config.cassie).plant
        self.expert: LeafSystem = make_expert(config.expert, plant, config.policy_period)
        self._nx = plant.num_positions() + plant.num_velocities()
        self._context = self.expert.CreateDefaultContext()
        self._state_port = self.expert.GetInputPort("cassie_state")
        self._command_port = self.expert.GetInputPort("command")
        self._targets_port = self.expert.GetOutputPort("motor_position_targets")

    def labels(self, times: np.ndarray, plant_states: np.ndarray,
               commands: np.ndarray) -> np.ndarray:
        times = np.asarray(times, dtype=float)
        if plant_states.shape != (len(times), self._nx) or commands.shape != (len(times), 4):
            raise ValueError(f"a rollout needs plant_states (K, {self._nx}) and commands (K, 4) "
                             f"for K = {len(times)} ticks; got {plant_states.shape} and "
                             f"{commands.shape}")
        context = self._context
        self.expert.SetDefaultContext(context)
        out = np.empty((len(times), 10))
        for k, t in enumerate(times):
            context.SetTime(float(t))
            self._state_port.FixValue(context, plant_states[k])
            self._command_port.FixValue(context, commands[k])
            update = self.expert.EvalUniquePeriodicDiscreteUpdate(context)
            context.SetDiscreteState(update)
            out[k] = self._targets_port.Eval(context)
        return out


@dataclasses.dataclass
class RelabelRecord:
    source: str
    expert: str
    command_slew_limits: list[float] | None
    rollouts: int
    samples: int
    label_change_rms: float  # rad, over all samples and motors
    label_change_max: float  # rad
    wall_time: float  # s


_worker_replay: ExpertReplay | None = None


def _init_worker(config: TrainingConfig) -> None:
    global _worker_replay
    _worker_replay = ExpertReplay(config)


def _relabel_chunk(chunk: dict[str, np.ndarray]) -> np.ndarray:
    return _worker_replay.labels(chunk["times"], chunk["plant_states"], chunk["commands"])


def relabel(run_dir: Path, out_dir: Path, *, workers: int = 2,
            progress: bool = True) -> RelabelRecord:
    """Relabel ``run_dir``'s dataset with its expert as now built; write ``out_dir``."""
    source, out = RunPaths(Path(run_dir)), RunPaths(Path(out_dir))
    if out.root.resolve() == source.root.resolve():
        raise ValueError("relabel writes a new directory; --out-dir must differ from --run-dir")
    if out.dataset.exists():
        raise ValueError(f"{out.dataset} exists; choose a new --out-dir")
    config = load_run_config(source.root)
    dataset = Dataset.load(source.dataset)
    chunks = dataset.rollout_arrays()
    start = time.perf_counter()
    pool = WorkerPool(max(1, workers), initializer=_init_worker, initargs=(config,))
    results = pool.imap(_relabel_chunk, chunks, chunksize=4)
    if progress:
        from tqdm import tqdm
        results = tqdm(results, total=len(chunks), desc="relabel rollouts")
    try:
        labels = list(results)
    finally:
        pool.close()
    change = np.concatenate([new - c["expert_targets"] for new, c in zip(labels, chunks)])
    relabelled = dataset.with_expert_targets(labels)
    out.root.mkdir(parents=True, exist_ok=True)
    relabelled.save(out.dataset)
    shutil.copyfile(source.config, out.config)
    if source.progress.exists():
        shutil.copyfile(source.progress, out.progress)
    record = RelabelRecord(
        source=str(source.root), expert=config.expert,
        command_slew_limits=expert_command_slew_limits(config.expert),
        rollouts=len(chunks), samples=relabelled.num_samples,
        label_change_rms=float(np.sqrt(np.mean(change ** 2))),
        label_change_max=float(np.abs(change).max()), wall_time=time.perf_counter() - start)
    _write_json(out.root / "relabel.json", dataclasses.asdict(record))
    return record


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run-dir", type=Path, required=True)
    parser.add_argument("--out-dir", type=Path, required=True)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    try:
        record = relabel(args.run_dir, args.out_dir, workers=args.workers,
                         progress=not args.quiet)
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"relabelled {record.rollouts} rollouts, {record.samples} samples with the "
          f"'{record.expert}' expert: labels moved {record.label_change_rms:.4f} rad RMS "
          f"(max {record.label_change_max:.3f}), {record.wall_time:.0f} s -> {args.out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
