"""Seed a dataset with rollouts of given drivers, the current expert in shadow.

    python -m drake_cassie.learning.collect --expert walking --run-dir runs/seed \\
        --drivers expert models/policies/cnn_walking models/policies/mlp_walking \\
        --chunks 30 [--rollouts-per-iteration 8] [--rollout-duration 30] \\
        [--command-hold 3.5] [--command-low ...] [--command-high ...] [--workers 2] [--quiet]

When the expert changes, DAgger would start again from behaviour cloning.
The shipped policies already walk the expert's command box, so the states
they visit, labelled by the expert as it is now, are a good start: this
collects ``--chunks`` chunks of ``--rollouts-per-iteration`` rollouts, chunk
c driven by ``drivers[c mod len(drivers)]`` (``expert``: the noisy expert,
as in behaviour cloning; otherwise a policy checkpoint, the expert in
shadow), each chunk's commands drawn from the command box with its own seed.
Expert rollouts are tagged iteration 0 (normalisation is fitted on them),
the others iteration 1.

The run directory is a run like ``learning.train``'s, so ``learning.refit
--fresh`` and ``learning.train --initial-dataset`` take it: ``config.json``,
``dataset.npz``, ``progress.json`` and ``collect.json`` (one record per
chunk: driver, rollouts, samples, falls, wall time), written after every
chunk; running the command again resumes after the last written chunk.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path

from tqdm import tqdm

from drake_cassie.learning.config import config_to_dict
from drake_cassie.learning.dagger import RunPaths, _check_config, _write_json, rollout_tasks
from drake_cassie.learning.dataset import Dataset
from drake_cassie.learning.rollout import RolloutCollector
from drake_cassie.learning.train import _parser, parse_config
from drake_cassie.policy.checkpoint import load_policy

EXPERT_DRIVER = "expert"
CHUNK_SEED_OFFSET = 10_000  # chunk c draws as iteration CHUNK_SEED_OFFSET + c of the run's seed


def collect(config, run_dir: Path, drivers: list[str], chunks: int, *,
            progress: bool = True) -> list[dict]:
    """Collect (or resume collecting) ``chunks`` chunks into ``run_dir``; returns the chunk records."""
    if EXPERT_DRIVER not in drivers:
        raise ValueError("collect needs 'expert' among the drivers: normalisation is fitted "
                         "on the expert's rollouts")
    for driver in drivers:
        if driver != EXPERT_DRIVER:
            load_policy(driver)  # a bad checkpoint fails here, not in a worker
    config.expert_rollouts = config.rollouts_per_iteration
    config.validate()
    paths = RunPaths(Path(run_dir))
    paths.root.mkdir(parents=True, exist_ok=True)
    if paths.config.exists():
        _check_config(paths, config)
    log = paths.root / "collect.json"
    records = json.loads(log.read_text())["chunks"] if log.exists() else []
    if records and [r["driver"] for r in records] != [
            drivers[c % len(drivers)] for c in range(len(records))]:
        raise ValueError(f"{run_dir} was collected with other drivers "
                         f"({sorted(set(r['driver'] for r in records))}); use another --run-dir")
    _write_json(paths.config, config_to_dict(config))
    dataset = Dataset.load(paths.dataset) if records else Dataset()
    with RolloutCollector(config.num_workers) as collector:
        for chunk in range(len(records), chunks):
            driver = drivers[chunk % len(drivers)]
            checkpoint = None if driver == EXPERT_DRIVER else Path(driver)
            tag = 0 if checkpoint is None else 1
            tasks = [dataclasses.replace(task, iteration=tag) for task in
                     rollout_tasks(config, CHUNK_SEED_OFFSET + chunk, checkpoint)]
            start = time.perf_counter()
            bar = lambda it, total: tqdm(it, total=total, desc=f"chunk {chunk} ({driver})",
                                         disable=not progress, leave=False)
            rollouts = collector.run(tasks, progress=bar)
            for rollout in rollouts:
                dataset.add(rollout)
            records.append({"chunk": chunk, "driver": driver, "rollouts": len(rollouts),
                            "samples": sum(r.num_samples for r in rollouts),
                            "falls": sum(r.fell_at is not None for r in rollouts),
                            "total_samples": dataset.num_samples,
                            "wall_time": time.perf_counter() - start})
            dataset.save(paths.dataset)
            _write_progress(paths, dataset)
            _write_json(log, {"drivers": drivers, "chunks": records})
            if progress:
                r = records[-1]
                print(f"chunk {chunk} ({driver}): {r['rollouts']} rollouts, {r['falls']} fell, "
                      f"{r['samples']} new / {r['total_samples']} samples, "
                      f"{r['wall_time']:.0f} s", flush=True)
    return records


def _write_progress(paths: RunPaths, dataset: Dataset) -> None:
    """progress.json as a run has it: one record per tag (0 expert, 1 policies), no training."""
    records = []
    for tag in sorted({r.iteration for r in dataset.rollouts}):
        rollouts = [r for r in dataset.rollouts if r.iteration == tag]
        records.append({
            "iteration": tag, "driver": "expert" if tag == 0 else "policy",
            "rollouts": len(rollouts), "new_samples": sum(r.samples for r in rollouts),
            "total_samples": dataset.num_samples,
            "falls": sum(r.fell_at is not None for r in rollouts),
            "mean_rollout_duration": None, "on_policy_action_rms": None, "train_loss": None,
            "checkpoint": None, "collected": True})
    _write_json(paths.progress, {"completed_iterations": records[-1]["iteration"] + 1,
                                 "iterations": records})


def main(argv=None) -> int:
    parser = _parser()
    parser.description = __doc__
    parser.add_argument("--drivers", nargs="+", required=True,
                        help="'expert' and/or policy checkpoint paths, used in turn per chunk")
    parser.add_argument("--chunks", type=int, required=True,
                        help="chunks of --rollouts-per-iteration rollouts to collect in all")
    config, run_dir, progress = parse_config(argv, parser)
    args = parser.parse_args(argv)
    try:
        records = collect(config, run_dir, args.drivers, args.chunks, progress=progress)
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"{run_dir}: {len(records)} chunks, {records[-1]['total_samples'] if records else 0} "
          f"samples, {sum(r['falls'] for r in records)} falls")
    return 0


if __name__ == "__main__":
    sys.exit(main())
