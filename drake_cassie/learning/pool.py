"""Pool the datasets of several runs into one run, each rollout once.

    python -m drake_cassie.learning.pool --run-dir runs/pool \\
        --sources runs/walking_cnn_v12c runs/walking_mlp_v12 runs/seed_v11 ...

A DAgger run's dataset holds its initial dataset as well as the rollouts
it drove, so the runs made from one seed collection share that seed's
rollouts. Pooling keeps every distinct rollout once (rollouts are the same
when their logged arrays are identical) and tags it as ``learning.collect``
does: expert-driven rollouts iteration 0 (the normalisation of a fresh
network is fitted on them), network-driven ones iteration 1.

The sources must share the expert that labelled them, the plant
(``cassie``) and the policy and gait periods: the labels are then one
expert's targets on one robot. The run directory is a run like
``learning.collect``'s, so ``learning.refit --fresh`` and ``learning.train
--initial-dataset`` take it: ``config.json`` (the first source's, with no
initial dataset or policy), ``dataset.npz``, ``progress.json`` and
``pool.json`` (per source: rollouts and samples taken, duplicates skipped).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import sys
from pathlib import Path

from drake_cassie.learning.collect import _write_progress
from drake_cassie.learning.config import config_to_dict
from drake_cassie.learning.dagger import RunPaths, _write_json, load_run_config
from drake_cassie.learning.dataset import ARRAYS, Dataset

SHARED_FIELDS = ("expert", "cassie", "policy_period", "gait_period")
EXPERT_TAG, POLICY_TAG = 0, 1


def rollout_digest(arrays: dict) -> str:
    """A digest of one rollout's logged arrays (shapes and bytes of ``ARRAYS``)."""
    digest = hashlib.sha256()
    for key in ARRAYS:
        value = arrays[key]
        digest.update(f"{key}{value.shape}{value.dtype}".encode())
        digest.update(value.tobytes())
    return digest.hexdigest()


def pool(run_dir: Path, sources: list[Path]) -> dict:
    """Write the pooled run to ``run_dir``; returns the record written to ``pool.json``."""
    if not sources:
        raise ValueError("pool needs at least one source run")
    paths = RunPaths(Path(run_dir))
    if paths.dataset.exists():
        raise ValueError(f"{paths.root} already holds a dataset; pool into another --run-dir")
    for source in sources:
        source_paths = RunPaths(Path(source))
        for needed in (source_paths.config, source_paths.dataset):
            if not needed.exists():
                raise FileNotFoundError(f"source run {source} has no {needed.name}")
    first = load_run_config(Path(sources[0]))
    configs = [config_to_dict(first)] + [config_to_dict(load_run_config(Path(source)))
                                         for source in sources[1:]]
    for source, config in zip(sources[1:], configs[1:]):
        for field in SHARED_FIELDS:
            if json.dumps(config[field], sort_keys=True) != json.dumps(configs[0][field],
                                                                       sort_keys=True):
                raise ValueError(
                    f"source run {source} has {field} {config[field]!r}, {sources[0]} has "
                    f"{configs[0][field]!r}: pooled labels must come from one expert on one "
                    f"robot")

    pooled, seen, records = Dataset(), set(), []
    for source in sources:
        dataset = Dataset.load(RunPaths(Path(source)).dataset)
        taken = samples = 0
        for position, (arrays, summary) in enumerate(zip(dataset.rollout_arrays(),
                                                         dataset.rollouts)):
            digest = rollout_digest(arrays)
            if digest in seen:
                continue
            seen.add(digest)
            taken += 1
            samples += summary.samples
            tag = EXPERT_TAG if summary.driver == "expert" else POLICY_TAG
            pooled.extend(dataset.select_rollouts([position]), tag)
        records.append({"source": str(source), "rollouts": taken, "samples": samples,
                        "duplicates_skipped": len(dataset.rollouts) - taken})
    if not any(r.iteration == EXPERT_TAG for r in pooled.rollouts):
        raise ValueError("the sources hold no expert-driven rollout: a fresh network's "
                         "normalisation is fitted on them")

    config = dataclasses.replace(first, initial_dataset=None, initial_policy=None)
    paths.root.mkdir(parents=True, exist_ok=True)
    _write_json(paths.config, config_to_dict(config))
    pooled.save(paths.dataset)
    _write_progress(paths, pooled)
    record = {"sources": records, "rollouts": len(pooled.rollouts),
              "samples": pooled.num_samples,
              "expert_samples": sum(r.samples for r in pooled.rollouts
                                    if r.iteration == EXPERT_TAG)}
    _write_json(paths.root / "pool.json", record)
    return record


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run-dir", type=Path, required=True, help="the pooled run to write")
    parser.add_argument("--sources", type=Path, nargs="+", required=True,
                        help="run directories (learning.train or learning.collect) to pool")
    args = parser.parse_args(argv)
    try:
        record = pool(args.run_dir, args.sources)
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    for r in record["sources"]:
        print(f"{r['source']}: {r['rollouts']} rollouts, {r['samples']} samples "
              f"({r['duplicates_skipped']} duplicate rollouts skipped)")
    print(f"{args.run_dir}: {record['rollouts']} rollouts, {record['samples']} samples "
          f"({record['expert_samples']} expert-driven)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
