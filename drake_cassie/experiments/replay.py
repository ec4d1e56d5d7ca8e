"""Record a standalone Meshcat HTML replay of Cassie walking under an actor.

    python -m drake_cassie.experiments.replay [--actor expert]
        [--command 0.5 0.0 0.95 0.3] [--duration 5] [--output diagrams/walking_replay.html]

Simulates the walk (constant command [vx_d, vy_d, z_d, yaw_rate_d]) with
a Meshcat visualizer recording, then writes ``Meshcat.StaticHtml()``: one
self-contained HTML file that plays the run in a browser, offline.
"""

import argparse
import math
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat

from drake_cassie import walkers
from drake_cassie.experiments.walking_runs import run_walking
from drake_cassie.paths import DIAGRAMS_DIR


def main(argv=None):
    parser = argparse.ArgumentParser(prog="drake-cassie replay", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--actor", default="expert")
    parser.add_argument("--command", type=float, nargs=4, default=[0.5, 0.0, 0.95, 0.3],
                        metavar=("VX", "VY", "Z", "YAW_RATE"))
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--output", type=Path, default=DIAGRAMS_DIR / "walking_replay.html")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.duration) and args.duration > 0.0):
        parser.error(f"--duration must be a positive finite number of seconds; "
                     f"received {args.duration}")
    if not all(math.isfinite(v) for v in args.command):
        parser.error(f"--command must be four finite numbers; received {args.command}")
    try:
        walkers.make_actor_factory(args.actor)
    except walkers.WalkerSpecError as error:
        parser.error(f"--actor: {error}")
    meshcat = Meshcat()
    run = run_walking(args.actor, [0.0, args.duration], np.array([args.command] * 2),
                      meshcat=meshcat)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(meshcat.StaticHtml())
    outcome = "no fall" if run.fell_at is None else f"fell at {run.fell_at:.2f} s"
    print(f"wrote {args.output} ({args.duration:g} s, {outcome})")


if __name__ == "__main__":
    main()
