"""Scaling of the campaign's engines: the same simulations on Ray with 1 and 2 workers and on
the local process pool with 2 workers.

    python benchmarks/benchmark_campaign_engines.py [--actor policy:models/policies/mlp_walking]
        [--tasks 8] [--duration 20]

The tasks are the campaign's validation step records (one per seed, vx channel,
project nominal) of ``--duration`` simulated s each, on Cassie's standard 0.5 ms
plant: each is a whole walking simulation, so the work is what a campaign
spends its time on. Each engine writes the records to its own temporary folder;
Ray starts locally with as many CPUs as workers before each of its timings
(its start-up is printed apart). Printed: wall time per engine, Ray's speedup from 1 to 2 workers
(target >= 1.8x) and Ray's overhead against the local pool at 2 workers
(target <= 10 %). Run it on idle cores. Eight tasks by default: with four,
each worker's first task (importing pydrake and torch, building the plant)
weighs on every figure.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from drake_cassie import names
from drake_cassie.experiments import campaign
from drake_cassie.paths import POLICIES_DIR


def validation_tasks(actor: str, count: int, duration: float) -> list[campaign.SimulationTask]:
    """``count`` step-validation records of the vx channel at the project nominal."""
    config = campaign.CampaignConfig(
        channels=["vx"], nominals=[campaign.NominalCommand("project", [0.3, 0.0, 0.92, 0.0])],
        validation=campaign.ValidationStudy(kinds=["steps"], seeds=list(range(100, 100 + count)),
                                            duration=duration))
    tasks = campaign.campaign_tasks(actor, config, np.array(names.WALKING_COMMAND_BOX))
    return [task for task in tasks if task.kind == "steps"]


def timed(tasks, engine: str, workers: int) -> float:
    """Wall time (s) of simulating ``tasks`` into a fresh folder; fails loudly on a failed run."""
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        summary = campaign.run_tasks(tasks, Path(folder), engine=engine, workers=workers)
        wall = time.perf_counter() - start
    if summary.failed or len(summary.ran) != len(tasks):
        raise RuntimeError(f"{engine} x {workers}: {len(summary.ran)} of {len(tasks)} ran; "
                           f"failed: {summary.failed}")
    return wall


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--actor", default=f"policy:{POLICIES_DIR / 'mlp_walking'}")
    parser.add_argument("--tasks", type=int, default=8, help="simulations per timing")
    parser.add_argument("--duration", type=float, default=20.0,
                        help="simulated s of excitation per simulation")
    args = parser.parse_args(argv)
    if args.tasks < 2 or not args.duration > 0:
        parser.error(f"--tasks must be >= 2 and --duration > 0; got {args.tasks}, "
                     f"{args.duration}")
    try:
        import ray
    except ImportError:
        print("benchmark_campaign_engines: needs ray: pip install -e '.[scale]'", file=sys.stderr)
        return 2
    tasks = validation_tasks(args.actor, args.tasks, args.duration)
    print(f"{len(tasks)} simulations of {args.duration:g} s (+ lead-in) under {args.actor}")
    local = timed(tasks, "local", 2)
    print(f"local pool, 2 workers: {local:7.1f} s")
    ray_walls = {}
    for workers in (1, 2):
        start = time.perf_counter()
        ray.init(num_cpus=workers, log_to_driver=False, include_dashboard=False,
                 runtime_env={"env_vars": {"PYTHONPATH": os.pathsep.join(sys.path)}})
        started = time.perf_counter() - start
        try:
            ray_walls[workers] = timed(tasks, "ray", workers)
        finally:
            ray.shutdown()
        print(f"ray, {workers} worker{'s' if workers > 1 else ' '}:        "
              f"{ray_walls[workers]:7.1f} s (start-up {started:.1f} s apart)")
    one, two = ray_walls[1], ray_walls[2]
    speedup, overhead = one / two, two / local - 1.0
    print(f"ray speedup 1 -> 2 workers: {speedup:.2f}x (target >= 1.8x: "
          f"{'met' if speedup >= 1.8 else 'missed'})")
    print(f"ray overhead against the local pool: {100 * overhead:+.1f} % (target <= 10 %: "
          f"{'met' if overhead <= 0.10 else 'missed'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
