"""Cassie stands: simulate the standing controller and report how well it holds.

    python -m drake_cassie.experiments.stand [--heights 0.9 1.0] [--duration 20]
        [--start home|fixed_point] [--html diagrams/standing_replay.html]

For each commanded pelvis height it simulates ``duration`` seconds from
the start pose and prints, over the time after ``settle`` seconds: the
largest pelvis-height error (m), the largest pelvis tilt (deg), and the
real-time factor. A record per run (arrays .npz + JSON summary) is written
to ``results/stand/`` as soon as the run ends. Exit status 1 if any run
falls or misses the tolerances (height error < 1 cm, tilt < 2 deg).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_cassie.diagrams import MakeStandingDiagram, StandingDiagramConfig
from drake_cassie.robot.cassie_plant import CassieConfig
from drake_cassie.robot.fall_detection import FallDetected, FallMonitor, pelvis_tilt
from drake_cassie.robot.fixed_point import PELVIS_HEIGHT_RANGE, SolveStandingFixedPoint

HEIGHT_TOLERANCE = 0.01  # m
TILT_TOLERANCE_DEG = 2.0


@dataclasses.dataclass
class StandingRecord:
    pelvis_height_command: float
    time_step: float
    duration: float
    start: str
    fell_at: float | None
    fall_reason: str | None
    max_height_error: float  # m, after settling
    max_tilt_deg: float  # deg, after settling
    real_time_factor: float
    wall_time: float

    @property
    def passed(self) -> bool:
        return (self.fell_at is None and self.max_height_error < HEIGHT_TOLERANCE
                and self.max_tilt_deg < TILT_TOLERANCE_DEG)


def run_standing(pelvis_height: float, duration: float, *, start: str = "home",
                 settle: float = 2.0, time_step: float = 0.0005, log_period: float = 0.01,
                 meshcat=None, results_dir: Path | None = None) -> StandingRecord:
    """Simulate standing at ``pelvis_height`` (m) for ``duration`` (s)."""
    config = StandingDiagramConfig(cassie=CassieConfig(time_step=time_step),
                                   pelvis_height=pelvis_height)
    built = MakeStandingDiagram(config, meshcat=meshcat)
    plant = built.cassie.plant
    simulator = Simulator(built.diagram)
    root = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(root)
    if start == "fixed_point":
        plant.SetPositions(plant_context, SolveStandingFixedPoint(plant, pelvis_height).positions)
    elif start != "home":
        raise ValueError(f"Unknown start '{start}'. Valid starts are: ['home', 'fixed_point']")
    monitor = FallMonitor(built.diagram, built.cassie)
    simulator.set_monitor(monitor)
    simulator.Initialize()
    pelvis = plant.GetBodyByName("pelvis")
    diagram_context = built.diagram.GetMyContextFromRoot(root)
    outputs_port = built.diagram.GetOutputPort("measured_outputs")
    times, outputs, tilts = [], [], []
    if built.visualizer is not None:
        built.visualizer.StartRecording()
    wall_start = time.perf_counter()
    try:
        for t in np.arange(log_period, duration + 1e-9, log_period):
            monitor.advance(simulator, t)
            times.append(t)
            outputs.append(outputs_port.Eval(diagram_context).copy())
            tilts.append(pelvis_tilt(plant.EvalBodyPoseInWorld(plant_context, pelvis)
                                     .rotation().matrix()))
    except FallDetected:
        pass  # the record keeps what was simulated before the fall
    wall = time.perf_counter() - wall_start
    if built.visualizer is not None:
        built.visualizer.StopRecording()
        built.visualizer.PublishRecording()
    times, outputs, tilts = np.array(times), np.array(outputs), np.array(tilts)
    settled = times >= settle
    record = StandingRecord(
        pelvis_height_command=pelvis_height, time_step=time_step, duration=duration,
        start=start, fell_at=monitor.fall_time, fall_reason=monitor.reason,
        max_height_error=float(np.max(np.abs(outputs[settled, 2] - pelvis_height)))
        if settled.any() else float("nan"),
        max_tilt_deg=float(np.degrees(np.max(tilts[settled]))) if settled.any() else float("nan"),
        real_time_factor=float(root.get_time() / wall), wall_time=wall)
    if results_dir is not None:
        results_dir.mkdir(parents=True, exist_ok=True)
        stem = results_dir / f"stand_{round(pelvis_height * 1000)}mm_{start}_dt{round(time_step * 1e4)}e-4"
        np.savez(stem.with_suffix(".npz"), time=times, measured_outputs=outputs, tilt=tilts)
        stem.with_suffix(".json").write_text(json.dumps(dataclasses.asdict(record), indent=2))
    return record


def print_table(records) -> None:
    print(f"{'z_cmd [m]':>9} {'start':>11} {'fell at':>8} {'max |z err| [m]':>15} "
          f"{'max tilt [deg]':>14} {'RTF':>5} {'pass':>5}")
    for r in records:
        fell = "-" if r.fell_at is None else f"{r.fell_at:.2f}"
        print(f"{r.pelvis_height_command:9.3f} {r.start:>11} {fell:>8} "
              f"{r.max_height_error:15.5f} {r.max_tilt_deg:14.3f} "
              f"{r.real_time_factor:5.2f} {str(r.passed):>5}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--heights", type=float, nargs="+", default=[0.9, 1.0])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--start", choices=["home", "fixed_point"], default="home")
    parser.add_argument("--time-step", type=float, default=0.0005)
    parser.add_argument("--results", type=Path, default=Path("results/stand"))
    parser.add_argument("--html", type=Path, default=None,
                        help="write a standalone Meshcat replay of the first run here")
    args = parser.parse_args(argv)
    lo, hi = PELVIS_HEIGHT_RANGE
    bad = [h for h in args.heights if not lo <= h <= hi]
    if bad:
        parser.error(f"--heights must lie in the standing range [{lo}, {hi}] m; got {bad}")
    if not (np.isfinite(args.duration) and args.duration > 0):
        parser.error(f"--duration must be a positive number of seconds; got {args.duration}")
    if not (np.isfinite(args.time_step) and args.time_step > 0):
        parser.error(f"--time-step must be a positive number of seconds; got {args.time_step}")
    records = []
    for i, height in enumerate(args.heights):
        meshcat = None
        if args.html is not None and i == 0:
            from pydrake.geometry import Meshcat
            meshcat = Meshcat()
        records.append(run_standing(height, args.duration, start=args.start,
                                    time_step=args.time_step, meshcat=meshcat,
                                    results_dir=args.results))
        if meshcat is not None:
            args.html.parent.mkdir(parents=True, exist_ok=True)
            args.html.write_text(meshcat.StaticHtml())
            print(f"wrote {args.html}")
    print_table(records)
    return 0 if all(r.passed for r in records) else 1


if __name__ == "__main__":
    sys.exit(main())
