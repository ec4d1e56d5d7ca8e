"""Evaluate a walking actor (the expert, or a learned policy): falls and tracking.

    python -m drake_cassie.experiments.evaluate_walking [--actor expert]
        [--episodes 20] [--duration 30] [--seed 0] [--workers 2]
        [--results results/evaluate_walking] [--record diagrams/walking/evaluations.json]

Each episode holds random piecewise-constant commands drawn uniformly from
the command box (vx [-0.5, 1.0] m/s, vy [-0.3, 0.3] m/s, z [0.80, 1.00] m,
yaw rate [-0.6, 0.6] rad/s), each for 2-5 s, and starts from the standing
fixed point. Reported: falls; steady-state tracking RMSE per channel,
computed from 1 s averages of the measured outputs after 1 s of settling
following each command change (stepping oscillation averaged out), versus
the command. Each episode is saved as it finishes (``.npz`` + ``.json``, in
``<results>/<actor>/seed_<seed>/``); a rerun skips finished episodes (and
refuses a stored episode whose logged commands are not this schedule's).
Targets: 0 falls, RMSE vx <= 0.10 m/s, vy <= 0.08 m/s, z <= 0.02 m, yaw
rate <= 0.10 rad/s. The figures (and pushes survived) are added to
``--record`` (``diagrams/walking/evaluations.json``) and the report beside
it (``report.md``) is regenerated (:mod:`walking_report`).
"""

from __future__ import annotations

import argparse
import hashlib
import dataclasses
import sys
from pathlib import Path

import numpy as np

from drake_cassie import names, records
from drake_cassie.experiments import walking_report
from drake_cassie.experiments.walking_runs import WalkingRun, run_walking
from drake_cassie.parallel import parallel_map

COMMAND_BOX = np.array(names.WALKING_COMMAND_BOX)
HOLD_RANGE = (2.0, 5.0)  # s
RMSE_TARGETS = np.array(walking_report.RMSE_TARGETS)


def random_command_schedule(rng: np.random.Generator, duration: float,
                            box: np.ndarray = COMMAND_BOX, hold=HOLD_RANGE):
    """Change times (s, starting at 0, ending at ``duration``) and commands (K x 4)."""
    times, commands = [0.0], []
    while True:
        commands.append(rng.uniform(box[:, 0], box[:, 1]))
        t = times[-1] + rng.uniform(*hold)
        if t >= duration:
            break
        times.append(t)
    times.append(duration)
    commands.append(commands[-1])
    return np.array(times), np.array(commands)


def settled_windows(run: WalkingRun, change_times, settle: float = 1.0,
                    window: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """1 s averages after ``settle`` s per command segment: (commanded, measured), M x 4 each."""
    commanded, measured = [], []
    end = run.time[-1] if len(run.time) else 0.0
    if run.fell_at is not None:
        end = min(end, run.fell_at)
    bounds = list(change_times)
    for t0, t1 in zip(bounds[:-1], bounds[1:]):
        start = t0 + settle
        while start + window <= min(t1, end) + 1e-9:
            mask = (run.time > start) & (run.time <= start + window)
            if mask.any():
                commanded.append(run.command[mask].mean(axis=0))
                measured.append(run.measured_outputs[mask].mean(axis=0))
            start += window
    return np.array(commanded).reshape(-1, 4), np.array(measured).reshape(-1, 4)


def settled_window_errors(run: WalkingRun, change_times, settle: float = 1.0,
                          window: float = 1.0) -> np.ndarray:
    """(M x 4) errors of 1 s output averages vs command, after ``settle`` s per segment."""
    commanded, measured = settled_windows(run, change_times, settle, window)
    return measured - commanded


# Commanded-speed bins of the tracking-envelope table (m/s).
ENVELOPE_BINS = {0: [-0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0],  # vx
                 1: [-0.3, -0.15, 0.0, 0.15, 0.3]}  # vy


@dataclasses.dataclass
class EpisodeResult:
    index: int
    fell_at: float | None
    fall_reason: str | None
    commanded: np.ndarray  # M x 4 settled 1 s command averages
    measured: np.ndarray  # M x 4 the measured outputs' averages over the same windows
    real_time_factor: float

    @property
    def errors(self) -> np.ndarray:
        return self.measured - self.commanded


def _episode(args) -> EpisodeResult:
    actor, index, seed, duration, results_dir, leg_contact = args
    stem = Path(results_dir) / f"episode_{index:03d}"
    rng = np.random.default_rng([seed, index])
    times, commands = random_command_schedule(rng, duration)
    if records.run_finished(stem):
        run = WalkingRun.load(stem)
        check_stored_commands(run, times, commands, stem)
    else:
        run = run_walking(actor, times, commands, leg_contact=leg_contact)
        run.save(stem, seed=seed, config={"experiment": "walking evaluation episode",
                                          "episode": index, "duration": duration,
                                          "leg_contact": leg_contact})
    return EpisodeResult(index, run.fell_at, run.fall_reason, *settled_windows(run, times),
                         run.real_time_factor)


def check_stored_commands(run: WalkingRun, times, commands, stem) -> None:
    """Raise if a stored episode was not driven by this schedule (another seed or duration):
    its logged command must be the schedule's piecewise-constant command at every log time."""
    segment = np.minimum(np.searchsorted(times, run.time, side="right") - 1, len(commands) - 1)
    if len(run.time) == 0 or not np.allclose(run.command, commands[segment], atol=1e-9):
        raise ValueError(f"{stem}.npz holds an episode driven by other commands than this "
                         f"evaluation's (another --seed or --duration?); remove it or use "
                         f"another --results")


def evaluate(actor: str, episodes: int, duration: float, seed: int, workers: int,
             results_dir: Path, leg_contact: bool | None = None) -> list[EpisodeResult]:
    """Run (or load) ``episodes`` seeded episodes; ``leg_contact`` overrides the plant's."""
    jobs = [(actor, i, seed, duration, str(results_dir), leg_contact) for i in range(episodes)]
    results_dir.mkdir(parents=True, exist_ok=True)
    return parallel_map(_episode, jobs, workers)


def summarize(results: list[EpisodeResult]) -> dict:
    errors = np.concatenate([r.errors for r in results]) if results else np.zeros((0, 4))
    rmse = np.sqrt(np.mean(errors ** 2, axis=0)) if len(errors) else np.full(4, np.nan)
    return {
        "episodes": len(results),
        "falls": sum(r.fell_at is not None for r in results),
        "fall_times": [r.fell_at for r in results if r.fell_at is not None],
        "windows": len(errors),
        "rmse": rmse,
        "envelope": tracking_envelope(results),
        "real_time_factor": float(np.mean([r.real_time_factor for r in results]))
        if results else float("nan"),
    }


def tracking_envelope(results: list[EpisodeResult], bins=ENVELOPE_BINS) -> list[dict]:
    """Per commanded-speed bin (``bins``: channel index -> edges; the last bin includes its
    upper edge): windows, mean commanded and measured speed, RMSE (m/s)."""
    if not results:
        return []
    commanded = np.concatenate([r.commanded for r in results])
    measured = np.concatenate([r.measured for r in results])
    rows = []
    for i, edges in bins.items():
        channel = names.OUTPUT_CHANNELS[i]
        for low, high in zip(edges[:-1], edges[1:]):
            value = commanded[:, i]
            last = high == edges[-1]
            inside = (value >= low) & ((value < high) | (last & (value <= high + 1e-9)))
            if not inside.any():
                continue
            error = measured[inside, i] - value[inside]
            rows.append({"channel": channel, "low": low, "high": high,
                         "windows": int(inside.sum()),
                         "commanded": float(value[inside].mean()),
                         "measured": float(measured[inside, i].mean()),
                         "rmse": float(np.sqrt(np.mean(error ** 2)))})
    return rows


def print_summary(actor: str, summary: dict) -> None:
    rmse = summary["rmse"]
    print(f"actor: {actor}")
    print(f"episodes {summary['episodes']}, falls {summary['falls']} "
          f"{summary['fall_times'] if summary['falls'] else ''}")
    print(f"{'channel':>10} {'RMSE':>8} {'target':>8} {'met':>5}")
    for name, unit, value, target in zip(names.OUTPUT_CHANNELS, names.OUTPUT_UNITS, rmse,
                                         RMSE_TARGETS):
        print(f"{name:>10} {value:8.4f} {target:8.3f} {str(bool(value <= target)):>5}  {unit}")
    print(f"1-s windows: {summary['windows']}, mean real-time factor "
          f"{summary['real_time_factor']:.2f}")
    print("tracking envelope (settled 1 s windows binned by the commanded speed):")
    print(f"{'channel':>10} {'bin [m/s]':>14} {'windows':>8} {'commanded':>10} {'measured':>9} "
          f"{'RMSE':>7}")
    for row in summary["envelope"]:
        print(f"{row['channel']:>10} [{row['low']:5.2f}, {row['high']:5.2f}] {row['windows']:8d} "
              f"{row['commanded']:10.3f} {row['measured']:9.3f} {row['rmse']:7.3f}")


PUSH_WALKING_COMMAND = np.array([0.5, 0.0, 0.95, 0.0])
PUSH_DURATION = 0.2  # s


def _push_trial(args):
    actor, force, index, seed, results_dir = args
    stem = Path(results_dir) / f"push_{int(force)}N_{index:02d}"
    if records.run_finished(stem):
        return float(force), WalkingRun.load(stem).fell_at is None
    rng = np.random.default_rng([seed, 1000 + index])
    start = rng.uniform(3.0, 4.0)
    side = 1.0 if index % 2 == 0 else -1.0
    times = np.array([0.0, start + 3.0])
    commands = np.array([PUSH_WALKING_COMMAND, PUSH_WALKING_COMMAND])
    # Lateral in the robot's heading (it walks along +x from rest).
    run = run_walking(actor, times, commands, push=([0.0, side * force, 0.0], start,
                                                    PUSH_DURATION))
    run.save(stem, seed=seed, config={"experiment": "lateral push", "force_N": float(force),
                                      "trial": index, "start_s": float(start),
                                      "duration_s": PUSH_DURATION})
    return float(force), run.fell_at is None


def push_robustness(actor: str, forces, trials: int, seed: int, workers: int,
                    results_dir: Path) -> dict[float, int]:
    """Survivals per force (N) of ``trials`` 0.2 s lateral pelvis pushes at 0.5 m/s."""
    jobs = [(actor, f, i, seed, str(results_dir)) for f in forces for i in range(trials)]
    results_dir.mkdir(parents=True, exist_ok=True)
    outcomes = parallel_map(_push_trial, jobs, workers)
    survived = {float(f): 0 for f in forces}
    for force, ok in outcomes:
        survived[force] += int(ok)
    return survived


def results_name(actor: str, limit: int = 80) -> str:
    """A directory name for an actor spec; long specs keep a hash so they stay distinct."""
    name = actor.replace(":", "_").replace("/", "_")
    if len(name) <= limit:
        return name
    return f"{name[:limit - 9]}_{hashlib.sha1(actor.encode()).hexdigest()[:8]}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--actor", default="expert")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--results", type=Path, default=Path("results/evaluate_walking"))
    parser.add_argument("--push-forces", type=float, nargs="*", default=[],
                        help="also push 0.2 s laterally at the pelvis while walking at "
                             "0.5 m/s with these forces (N), --push-trials times each")
    parser.add_argument("--push-trials", type=int, default=10)
    parser.add_argument("--record", type=Path, default=walking_report.RECORD_FILE,
                        help="evaluation record the figures are added to (the report "
                             "report.md beside it is regenerated)")
    parser.add_argument("--no-record", action="store_true",
                        help="print only; add nothing to the record")
    parser.add_argument("--leg-contact", choices=("on", "off"), default=None,
                        help="legs collide with each other (default: the actor's plant, "
                             "CassieConfig.leg_contact)")
    args = parser.parse_args(argv)
    if args.episodes < 0 or (args.episodes == 0 and not args.push_forces):
        parser.error(f"--episodes must be >= 1 (0 only with --push-forces); got {args.episodes}")
    if not (np.isfinite(args.duration) and args.duration > 0):
        parser.error(f"--duration must be a positive number of seconds; got {args.duration}")
    if args.workers < 1 or args.push_trials < 1:
        parser.error(f"--workers and --push-trials must be >= 1; got {args.workers}, "
                     f"{args.push_trials}")
    bad_forces = [f for f in args.push_forces if not (np.isfinite(f) and f >= 0)]
    if bad_forces:
        parser.error(f"--push-forces must be finite and >= 0 N; got {bad_forces}")
    leg_contact = None if args.leg_contact is None else args.leg_contact == "on"
    plant_name = "" if leg_contact is None else f"__leg_contact_{args.leg_contact}"
    results_dir = args.results / (results_name(args.actor) + plant_name) / f"seed_{args.seed}"
    results = evaluate(args.actor, args.episodes, args.duration, args.seed, args.workers,
                       results_dir, leg_contact) if args.episodes > 0 else []
    summary = summarize(results)
    if results:
        print_summary(args.actor, summary)
    survived = None
    if args.push_forces:
        survived = push_robustness(args.actor, args.push_forces, args.push_trials, args.seed,
                                   args.workers, results_dir)
        print(f"{'push force [N]':>14} {'survived':>9}")
        for force, count in survived.items():
            print(f"{force:14.0f} {count:>4}/{args.push_trials}")
        passed = [f for f, c in survived.items() if c == args.push_trials]
        print(f"largest force survived in all {args.push_trials} pushes: "
              f"{max(passed) if passed else 'none'} N")
    if not args.no_record:
        walking_report.add_evaluation(walking_report.evaluation_entry(
            args.actor, seed=args.seed, episodes=args.episodes, duration=args.duration,
            leg_contact=leg_contact, summary=summary if results else None,
            pushes=survived, push_trials=args.push_trials), args.record)
        print(f"added to {args.record} (report: {args.record.with_name('report.md')})")
    return 0 if summary["falls"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
