"""Cost of the walking closed loop: real-time factor and the controller's share.

    python benchmarks/benchmark_walking.py [--duration 20] [--time-step 0.0005]

Simulates (one process, one core) ``duration`` seconds of Cassie walking
at 0.5 m/s under the model-based walking controller, and the bare plant
standing with its joint PD holding constant targets (no controller
system). Prints both real-time factors, the wall time spent inside the
controller's 33 Hz update (median per call and share of the run), and the
closed loop's overhead over the bare plant. Target: controller overhead
<= 15 %.
"""

from __future__ import annotations

import argparse
import time

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_cassie.control.walking import WalkingController, walking_cassie_config
from drake_cassie.diagrams import AddActuatedCassie, MakeHeldPostureDiagram
from drake_cassie.robot.cassie_plant import CassieConfig
from drake_cassie.robot.fixed_point import SolveStandingFixedPoint

HEIGHT = 0.95  # m


def walking(duration: float, time_step: float):
    builder = DiagramBuilder()
    actuated = AddActuatedCassie(builder, walking_cassie_config(time_step=time_step),
                                 WalkingController)
    command = builder.AddSystem(ConstantVectorSource([0.5, 0.0, HEIGHT, 0.0]))
    builder.Connect(command.get_output_port(), actuated.actor.GetInputPort("command"))
    simulator = Simulator(builder.Build())
    plant = actuated.cassie.plant
    plant.SetPositions(plant.GetMyContextFromRoot(simulator.get_mutable_context()),
                       SolveStandingFixedPoint(plant, HEIGHT).positions)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    controller = actuated.actor
    return duration / wall, wall, controller.update_wall_time, controller.update_count


def bare_plant(duration: float, time_step: float):
    # Stiff standing gains keep it upright for the whole run (same cost per step).
    held = MakeHeldPostureDiagram(CassieConfig(time_step=time_step), HEIGHT)
    simulator = Simulator(held.diagram)
    held.cassie.plant.SetPositions(
        held.cassie.plant.GetMyContextFromRoot(simulator.get_mutable_context()), held.positions)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    return duration / wall, wall


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--time-step", type=float, default=0.0005)
    args = parser.parse_args(argv)
    rtf_walk, wall_walk, controller_wall, calls = walking(args.duration, args.time_step)
    rtf_bare, wall_bare = bare_plant(args.duration, args.time_step)
    share = controller_wall / wall_walk
    print(f"{'loop':>22} {'sim [s]':>8} {'wall [s]':>9} {'RTF':>6}")
    print(f"{'bare plant (standing)':>22} {args.duration:8.1f} {wall_bare:9.2f} {rtf_bare:6.2f}")
    print(f"{'walking closed loop':>22} {args.duration:8.1f} {wall_walk:9.2f} {rtf_walk:6.2f}")
    print(f"controller: {calls} updates, {1e3 * controller_wall / calls:.2f} ms per update, "
          f"{100 * share:.1f} % of the closed loop's wall time "
          f"(target <= 15 %)")
    print(f"closed loop / bare plant wall time: {wall_walk / wall_bare:.2f} "
          f"(includes the plant's extra cost of contact switching while walking)")


if __name__ == "__main__":
    main()
