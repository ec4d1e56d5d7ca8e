"""Footstep accuracy of the walking expert at fixed commands.

    python -m drake_cassie.experiments.footstep_accuracy [--actor expert[:{json}]]
        [--vx -0.3 0 0.25 0.5 0.75] [--height 0.9] [--duration 12] [--settle 4]
        [--workers 2] [--results results/footstep_accuracy]

For each commanded sagittal speed (vy = yaw rate = 0, pelvis height
``--height``) the expert walks ``--duration`` s from the standing fixed
point; after ``--settle`` s every step is scored in the pelvis heading
frame: the swing travel (planned footstep minus lift-off point, m) and the
landing miss (the sole centre 0.06 s into double support minus the planned
footstep, m). Printed per command: the walked speed (CoM displacement over
the scored time), the speed integral the gait carries (m/s: what its ALIP
momentum target needs beyond the command) and the miss; then a least-squares
fit ``miss = offset + ratio * travel`` over all scored steps. Run with
``touchdown_gain`` 0 and the landing model off (the defaults of
``WalkingControllerConfig`` for the model) and the fit is the landing model
(``LANDING_MODEL_SAGITTAL`` was measured so). Each command's result is
written as it finishes; a rerun skips finished ones.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from drake_cassie import names
from drake_cassie.records import write_json_atomic
from drake_cassie.experiments.evaluate_walking import results_name
from drake_cassie.parallel import parallel_map

LANDING_PROBE = 0.06  # s into double support at which the landed sole is read


def walk_fixed_command(actor: str, command, duration: float, settle: float) -> dict:
    """Walk one fixed command under the expert ``actor`` spec; score its steps (see module)."""
    from pydrake.math import RollPitchYaw

    from drake_cassie.control.walking import WalkingController
    from drake_cassie.experiments.walking_runs import build_walking_simulation
    from drake_cassie.robot.fall_detection import FallDetected

    if not actor.startswith("expert"):
        raise ValueError(f"footstep accuracy needs the expert (it plans footsteps); got '{actor}'")
    command = np.asarray(command, dtype=float)
    loop = build_walking_simulation(actor, [0.0, duration], [command, command])
    simulator, monitor = loop.simulator, loop.monitor
    controller: WalkingController = loop.actuated.actor
    plant = loop.actuated.cassie.plant
    root = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(root)
    controller_context = controller.GetMyContextFromRoot(root)
    config = controller.config
    period = config.policy_period
    pelvis = plant.GetBodyByName(names.PELVIS_BODY)

    steps, integrals, start = [], [], None
    plan = None
    fell_at = None
    try:
        for k in range(1, int(round(duration / period)) + 1):
            t = k * period
            monitor.advance(simulator, t + 1e-6)
            step, tau = controller.step_timing(t)
            if t < settle or step < 1:
                continue
            com = plant.CalcCenterOfMassPositionInWorld(plant_context)
            if start is None:
                start = (t, com.copy())
            end = (t, com.copy())
            current = controller.swing_plan(controller_context)
            integrals.append(current["speed_integral"])
            if tau < config.single_support:
                plan = current
            elif plan is not None and plan["step"] == step and \
                    tau >= config.single_support + LANDING_PROBE:
                swing = 1 - step % 2
                yaw = RollPitchYaw(plant.EvalBodyPoseInWorld(
                    plant_context, pelvis).rotation()).yaw_angle()
                c, s = np.cos(yaw), np.sin(yaw)
                R_HW = np.array([[c, s], [-s, c]])
                landed = controller.sole_centres(plant_context)[swing][:2]
                steps.append(np.concatenate([
                    R_HW @ (plan["footstep"][:2] - plan["lift_off"][:2]),
                    R_HW @ (landed - plan["footstep"][:2]), [swing]]))
                plan = None
    except FallDetected:
        fell_at = monitor.fall_time
    steps = np.array(steps).reshape(-1, 5)
    walked = [float("nan")] * 2
    if start is not None and end[0] > start[0]:
        displacement = (end[1] - start[1])[:2] / (end[0] - start[0])
        walked = displacement.tolist()
    return {"actor": actor, "command": command.tolist(), "walked_velocity": walked,
            "speed_integral": float(np.mean(integrals)) if integrals else float("nan"),
            "steps": steps.tolist(), "fell_at": fell_at}


def _job(args) -> dict:
    actor, command, duration, settle, path = args
    path = Path(path)
    if path.exists():
        return json.loads(path.read_text())
    result = walk_fixed_command(actor, command, duration, settle)
    write_json_atomic(path, result)
    return result


def landing_fit(results: list[dict]) -> tuple[float, float]:
    """Least-squares ``sagittal miss = offset + ratio * sagittal travel`` (m, -) over all steps."""
    steps = np.concatenate([np.array(r["steps"]).reshape(-1, 5) for r in results])
    if len(steps) < 2:
        raise ValueError("landing fit needs at least two scored steps")
    A = np.column_stack([np.ones(len(steps)), steps[:, 0]])
    (offset, ratio), *_ = np.linalg.lstsq(A, steps[:, 2], rcond=None)
    return float(offset), float(ratio)


def print_table(results: list[dict]) -> None:
    print(f"{'vx_d':>6} {'walked vx':>9} {'integral':>8} {'steps':>5} {'travel':>7} "
          f"{'miss x':>7} {'+-':>5} {'miss y':>7}  [m, m/s]")
    for r in results:
        steps = np.array(r["steps"]).reshape(-1, 5)
        fell = f"  fell at {r['fell_at']:.2f} s" if r["fell_at"] is not None else ""
        if len(steps) == 0:
            print(f"{r['command'][0]:6.2f}   no scored steps{fell}")
            continue
        print(f"{r['command'][0]:6.2f} {r['walked_velocity'][0]:9.3f} {r['speed_integral']:8.3f} "
              f"{len(steps):5d} {steps[:, 0].mean():7.3f} {steps[:, 2].mean():7.3f} "
              f"{steps[:, 2].std():5.3f} {steps[:, 3].mean():7.3f}{fell}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--actor", default="expert")
    parser.add_argument("--vx", type=float, nargs="+", default=[-0.3, 0.0, 0.25, 0.5, 0.75])
    parser.add_argument("--height", type=float, default=0.9)
    parser.add_argument("--duration", type=float, default=12.0)
    parser.add_argument("--settle", type=float, default=4.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--results", type=Path, default=Path("results/footstep_accuracy"))
    args = parser.parse_args(argv)
    (vx_low, vx_high), _, (z_low, z_high), _ = names.WALKING_COMMAND_BOX
    if not z_low <= args.height <= z_high:
        parser.error(f"--height must lie in the walking box [{z_low}, {z_high}] m; "
                     f"received {args.height}")
    outside = [vx for vx in args.vx if not vx_low <= vx <= vx_high]
    if outside:
        parser.error(f"--vx must lie in the walking box [{vx_low}, {vx_high}] m/s; "
                     f"received {outside}")
    if not 0.0 <= args.settle < args.duration:
        parser.error(f"--settle must be >= 0 s and below --duration; received --settle "
                     f"{args.settle}, --duration {args.duration}")
    if args.workers < 1:
        parser.error(f"--workers must be >= 1; received {args.workers}")
    directory = args.results / results_name(args.actor)
    jobs = [(args.actor, [vx, 0.0, args.height, 0.0], args.duration, args.settle,
             str(directory / f"vx_{vx:+.2f}_z_{args.height:.2f}.json")) for vx in args.vx]
    results = parallel_map(_job, jobs, args.workers)
    print(f"actor: {args.actor}")
    print_table(results)
    offset, ratio = landing_fit(results)
    print(f"landing fit: sagittal miss = {offset:+.4f} m + {ratio:.3f} * travel")
    return 0


if __name__ == "__main__":
    sys.exit(main())
