"""Per-call cost of the learned policy's update (target: < 0.2 ms).

    python benchmarks/benchmark_policy.py [--calls 2000]

For each architecture (mlp: 2 x 512 tanh on the 216-D observation; cnn:
the same MLP plus the 2-layer 1-D CNN over 66 history pairs), with random
weights, times on one thread:
  update:  one WalkingPolicy periodic update as the Simulator runs it
           (read ports, state features, observation, network, history
           shift), through ``EvalUniquePeriodicDiscreteUpdate``;
  network: the torch forward pass alone (``WalkingPolicy.infer``).
Prints the median, 95th percentile and minimum in microseconds, and the
load average (the machine may be shared: the minimum is the closest to an
idle core).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_cassie.policy.checkpoint import make_policy, spec_for_plant
from drake_cassie.policy.walking_policy import WalkingPolicy
from drake_cassie.robot.cassie_plant import AddCassie

TARGET_US = 200.0


def _percentiles(samples: list[float]) -> tuple[float, float, float]:
    us = np.asarray(samples) * 1e6
    return float(np.median(us)), float(np.percentile(us, 95)), float(np.min(us))


def time_policy(architecture: str, calls: int) -> dict[str, tuple[float, float, float]]:
    builder = DiagramBuilder()
    cassie = AddCassie(builder)
    plant = cassie.plant
    policy = WalkingPolicy(plant, make_policy(spec_for_plant(plant, architecture), seed=0))
    context = policy.CreateDefaultContext()
    x = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
    policy.GetInputPort("cassie_state").FixValue(context, x)
    policy.GetInputPort("command").FixValue(context, [0.3, 0.0, 0.9, 0.1])
    history = policy.history(context)
    observation = np.zeros(policy.model.spec.observation.observation_size)
    encoder = history[:policy.model.spec.observation.encoder_history_length]
    update, network = [], []
    for i in range(calls + 50):
        context.SetTime(0.03 * i)
        start = time.perf_counter()
        policy.EvalUniquePeriodicDiscreteUpdate(context)
        middle = time.perf_counter()
        policy.infer(observation, encoder)
        end = time.perf_counter()
        if i >= 50:  # warm-up
            update.append(middle - start)
            network.append(end - middle)
    return {"update": _percentiles(update), "network": _percentiles(network)}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--calls", type=int, default=2000)
    args = parser.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; "
          f"target < {TARGET_US:.0f} us per update")
    print(f"{'architecture':>12} {'part':>8} {'median [us]':>11} {'p95 [us]':>9} {'min [us]':>9}")
    for architecture in ("mlp", "cnn"):
        for part, (median, p95, best) in time_policy(architecture, args.calls).items():
            print(f"{architecture:>12} {part:>8} {median:11.1f} {p95:9.1f} {best:9.1f}",
                  flush=True)


if __name__ == "__main__":
    main()
