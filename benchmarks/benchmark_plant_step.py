"""Does a coarser plant step change the identified closed loop? (the campaign's plant step)

    drake-cassie benchmark plant_step [--actor policy:models/policies/mlp_walking]
        [--time-steps 0.0005 0.001] [--duration 500] [--seed 0] [--workers 2]
        [--results results/plant_step] [--output diagrams/campaign/plant_step.json]

Simulation is the campaign's whole cost, and a coarser plant step is the
cheapest way to cut it. Per plant step (s), this runs the identification
composite of ``drake-cassie identify`` on every channel (same commands,
same seed; only ``CassieConfig.time_step`` differs), fits each channel as
``identify`` does, and prints the fit % per channel, the falls and the wall
time summed over the workers. The first step is the reference; a later one
is fit to replace it if no channel's fit moves by more than
``MAX_FIT_CHANGE`` points and no record falls that did not fall at the
reference. Records are written as they end and reused on a rerun
(``--results``); the figures and the verdict go to ``--output``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from drake_cassie import names, walkers
from drake_cassie.experiments.campaign import actor_name
from drake_cassie.experiments.identify import identify_channel, run_identification
from drake_cassie.paths import DIAGRAMS_DIR

MAX_FIT_CHANGE = 1.0  # fit-% points, the tolerance


def step_directory(results: Path, actor: str, time_step: float, duration: float,
                   seed: int) -> Path:
    """``<results>/<actor name>/dt<microseconds>us_<duration>s_seed<seed>``."""
    return (Path(results) / actor_name(actor)
            / f"dt{round(time_step * 1e6)}us_{int(duration)}s_seed{seed}")


def compare_to_reference(rows: list[dict]) -> None:
    """Add to each row (``fit_percent`` and ``fell_at_s`` per channel, ``wall_s``) its
    ``max_fit_change`` (points) and ``falls_not_at_reference`` against the first row, its
    ``speed_up`` and whether it is ``fit_for_campaign``."""
    reference = rows[0]
    for row in rows:
        change = max(abs(row["fit_percent"][c] - reference["fit_percent"][c])
                     for c in names.OUTPUT_CHANNELS)
        row["max_fit_change"] = round(change, 2)
        row["falls_not_at_reference"] = [
            c for c in names.OUTPUT_CHANNELS
            if row["fell_at_s"][c] is not None and reference["fell_at_s"][c] is None]
        row["speed_up"] = round(reference["wall_s"] / row["wall_s"], 2)
        row["fit_for_campaign"] = change <= MAX_FIT_CHANGE and not row["falls_not_at_reference"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="drake-cassie benchmark plant_step",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--actor", default="policy:models/policies/mlp_walking")
    parser.add_argument("--time-steps", type=float, nargs="+", default=[0.0005, 0.001],
                        help="plant steps (s); the first is the reference")
    parser.add_argument("--duration", type=float, default=500.0, help="s per channel")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--results", type=Path, default=Path("results/plant_step"))
    parser.add_argument("--output", type=Path, default=DIAGRAMS_DIR / "campaign" / "plant_step.json")
    args = parser.parse_args(argv)
    if len(args.time_steps) < 2 or not all(math.isfinite(s) and s > 0 for s in args.time_steps):
        parser.error(f"--time-steps: give at least two finite steps > 0 s (the first is the "
                     f"reference); received {args.time_steps}")
    if not (math.isfinite(args.duration) and args.duration >= 50.0):
        parser.error(f"--duration must be a finite number of seconds >= 50; "
                     f"received {args.duration}")
    if args.workers < 1:
        parser.error(f"--workers must be >= 1; received {args.workers}")
    try:
        walkers.make_actor_factory(args.actor)
    except walkers.WalkerSpecError as error:
        parser.error(f"--actor: {error}")

    directories = [step_directory(args.results, args.actor, s, args.duration, args.seed)
                   for s in args.time_steps]
    rows = []
    for time_step, directory in zip(args.time_steps, directories):
        runs = run_identification(args.actor, args.duration, args.seed, args.workers, directory,
                                  time_step=time_step)
        fits = [identify_channel(run, c, args.duration, args.seed) for c, run in enumerate(runs)]
        rows.append({"time_step_s": time_step,
                     "fit_percent": {f.channel: round(f.fit_percent, 2) for f in fits},
                     "fell_at_s": {f.channel: f.fell_at for f in fits},
                     "wall_s": round(sum(r.wall_time for r in runs), 1),
                     "simulated_s": round(sum(float(r.time[-1]) for r in runs), 1)})
    compare_to_reference(rows)
    reference = rows[0]
    print(f"{args.actor}: identification composite, {args.duration:g} s per channel, seed "
          f"{args.seed}")
    header = " ".join(f"{c:>9}" for c in names.OUTPUT_CHANNELS)
    print(f"{'step (s)':>9} {header} {'falls':>6} {'wall s':>8} {'speed-up':>8}  max |change|")
    for row in rows:
        new_falls = row["falls_not_at_reference"]
        fits = " ".join(f"{row['fit_percent'][c]:9.2f}" for c in names.OUTPUT_CHANNELS)
        falls = sum(v is not None for v in row["fell_at_s"].values())
        print(f"{row['time_step_s']:9.4f} {fits} {falls:6d} {row['wall_s']:8.0f} "
              f"{row['speed_up']:8.2f}  {row['max_fit_change']:.2f}"
              + ("" if row is reference else
                 f"  -> {'fit' if row['fit_for_campaign'] else 'not fit'} for the campaign"
                 + (f" (falls on {', '.join(new_falls)})" if new_falls else "")))
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(
        {"actor": args.actor, "duration_s": args.duration, "seed": args.seed,
         "max_fit_change_allowed": MAX_FIT_CHANGE, "reference_time_step_s": args.time_steps[0],
         "rows": rows,
         "records": [str(d) for d in directories]}, indent=1) + "\n")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
