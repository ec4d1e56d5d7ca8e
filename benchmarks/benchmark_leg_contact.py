"""Cost of leg-leg contact: the walking closed loop with and without it, same run.

    python benchmarks/benchmark_leg_contact.py [--actor expert]
        [--duration 10] [--repeats 2]

Simulates (one process, one core) the same command sequence, which turns
and steps sideways so that the legs come close, with the plant's leg-leg
contact on and off (``CassieConfig.leg_contact``), alternating
``repeats`` times, and prints each wall time, the real-time factors and the
cost of the contact as a share of the closed loop's wall time per simulated
second (a run that falls counts up to its fall). Target: at most 10 %.
"""

from __future__ import annotations

import argparse

import numpy as np

from drake_cassie.experiments.walking_runs import run_walking
from drake_cassie.paths import POLICIES_DIR

# s, [vx (m/s), vy (m/s), z (m), yaw rate (rad/s)]: forward, turn, sideways, turn back
SEQUENCE = ((0.0, (0.5, 0.0, 0.95, 0.0)), (2.0, (0.3, 0.0, 0.9, 0.6)),
            (4.0, (0.0, 0.3, 0.9, 0.0)), (6.0, (0.2, -0.3, 0.85, -0.6)),
            (8.0, (0.6, 0.0, 0.95, 0.0)))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--actor", default="expert",
                        help=f"actor spec, e.g. expert or policy:{POLICIES_DIR / 'mlp_walking'}")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated s per run")
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args(argv)
    if not args.duration > 0 or args.repeats < 1:
        parser.error(f"--duration must be > 0 and --repeats >= 1; got {args.duration}, "
                     f"{args.repeats}")
    times = [t for t, _ in SEQUENCE if t < args.duration] + [args.duration]
    commands = [c for t, c in SEQUENCE if t < args.duration]
    commands.append(commands[-1])
    walls = {True: [], False: []}
    for repeat in range(args.repeats):
        for leg_contact in (False, True):
            run = run_walking(args.actor, times, commands, leg_contact=leg_contact)
            walls[leg_contact].append(run.wall_time / run.time[-1])
            fell = f"fell at {run.fell_at:.2f} s" if run.fell_at is not None else "upright"
            print(f"repeat {repeat}  leg contact {'on ' if leg_contact else 'off'}  "
                  f"wall {run.wall_time:6.2f} s  real-time factor {run.real_time_factor:.3f}  {fell}")
    off, on = np.median(walls[False]), np.median(walls[True])
    print(f"{args.actor}: median {off:.3f} s without, {on:.3f} s with leg contact per simulated "
          f"second: leg contact costs {100 * (on - off) / on:+.1f} % of the closed loop's wall "
          f"time (target <= 10 %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
