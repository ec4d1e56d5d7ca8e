"""``drake-cassie <verb>``: the project's runnable studies.

Verbs:
  main             the main job on the shipped defaults (see README)
  stand            Cassie stands (drake_cassie.experiments.stand)
  evaluate-walking falls and tracking of a walking actor
  navigate         MPC-DCBF navigation on the identified surrogate
  identify         identify the closed loop of a walking actor (transfer functions)
  train-policy     behaviour cloning + DAgger of a walking policy from an expert
  export-diagrams  write diagrams/*.dot and *.svg
"""

from __future__ import annotations

import argparse
import importlib
import sys

VERBS = {
    "stand": "drake_cassie.experiments.stand",
    "evaluate-walking": "drake_cassie.experiments.evaluate_walking",
    "navigate": "drake_cassie.experiments.navigate",
    "identify": "drake_cassie.experiments.identify",
    "train-policy": "drake_cassie.learning.train",
    "export-diagrams": "drake_cassie.experiments.export_diagrams",
}


def run_main_job() -> int:
    """Simulate Cassie standing 20 s at 0.9 m and 1.0 m, write the system diagrams."""
    from drake_cassie.experiments import export_diagrams, stand
    export_diagrams.main([])
    return stand.main([])


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog="drake-cassie", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("verb", choices=["main", *VERBS])
    args, rest = parser.parse_known_args(argv)
    if args.verb == "main":
        return run_main_job()
    result = importlib.import_module(VERBS[args.verb]).main(rest)
    return 0 if result is None else int(result)


if __name__ == "__main__":
    sys.exit(main())
