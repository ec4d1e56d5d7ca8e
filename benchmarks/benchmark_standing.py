"""Real-time factor of the Cassie plant standing, at 0.5 ms and 1 ms steps.

    python benchmarks/benchmark_standing.py [--duration 20]

Two loops per time step, each simulated ``duration`` seconds on one core
from the standing fixed point at 0.9 m:
  plant:  the plant with its joint PD holding constant fixed-point targets
          and feed-forward torques (no controller system);
  stand:  the plant under the standing controller (100 Hz balance term)
          and the fall monitor, as in ``drake_cassie.experiments.stand``.
Prints simulated time / wall time, microseconds of wall time per plant
step, and whether Cassie stayed upright (both loops run the fall monitor). Reference measured with a throwaway prototype: ~2.5 at 0.5 ms, ~5 at
1 ms (~200 us per step).
"""

from __future__ import annotations

import argparse
import time

from pydrake.systems.analysis import Simulator

from drake_cassie.diagrams import (MakeHeldPostureDiagram, MakeStandingDiagram,
                                   StandingDiagramConfig)
from drake_cassie.robot.cassie_plant import CassieConfig
from drake_cassie.robot.fall_detection import FallMonitor
from drake_cassie.robot.fixed_point import SolveStandingFixedPoint

PELVIS_HEIGHT = 0.9  # m


def _time(simulator: Simulator, duration: float) -> tuple[float, float, str]:
    """RTF, wall time (s) and the outcome ("upright" or the fall message)."""
    simulator.Initialize()
    start = time.perf_counter()
    outcome = "upright"
    try:
        simulator.AdvanceTo(duration)
    except RuntimeError as error:
        outcome = str(error).split("message: ")[-1].strip('"')
    wall = time.perf_counter() - start
    simulated = simulator.get_context().get_time()
    return simulated / wall, wall, outcome


def plant_only(time_step: float, duration: float) -> tuple[float, float, str]:
    held = MakeHeldPostureDiagram(CassieConfig(time_step=time_step), PELVIS_HEIGHT)
    simulator = Simulator(held.diagram)
    held.cassie.plant.SetPositions(
        held.cassie.plant.GetMyContextFromRoot(simulator.get_mutable_context()), held.positions)
    simulator.set_monitor(FallMonitor(held.diagram, held.cassie))
    return _time(simulator, duration)


def standing_loop(time_step: float, duration: float) -> tuple[float, float, str]:
    built = MakeStandingDiagram(StandingDiagramConfig(
        cassie=CassieConfig(time_step=time_step), pelvis_height=PELVIS_HEIGHT))
    simulator = Simulator(built.diagram)
    plant = built.cassie.plant
    plant.SetPositions(plant.GetMyContextFromRoot(simulator.get_mutable_context()),
                       SolveStandingFixedPoint(plant, PELVIS_HEIGHT).positions)
    simulator.set_monitor(FallMonitor(built.diagram, built.cassie))
    return _time(simulator, duration)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args(argv)
    print(f"{'loop':>6} {'time step [ms]':>14} {'sim [s]':>8} {'wall [s]':>8} "
          f"{'RTF':>6} {'us/step':>8}  outcome")
    for name, run in (("plant", plant_only), ("stand", standing_loop)):
        for time_step in (0.0005, 0.001):
            rtf, wall, outcome = run(time_step, args.duration)
            per_step = time_step / rtf * 1e6
            print(f"{name:>6} {time_step * 1e3:14.1f} {rtf * wall:8.1f} {wall:8.2f} "
                  f"{rtf:6.2f} {per_step:8.1f}  {outcome}", flush=True)


if __name__ == "__main__":
    main()
