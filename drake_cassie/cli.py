"""``drake-cassie <verb>``: the project's runnable studies.

Verbs:
  main             diagrams + identification of the default walker (see README)
  stand            Cassie stands (drake_cassie.experiments.stand)
  evaluate-walking falls and tracking of a walking actor
  navigate         MPC-DCBF navigation: the identified surrogate or Cassie in the loop (--walker)
  navigation-margin  the DCBF margin measured from a walker's navigation drift
  identify         identify the closed loop of a walking actor (transfer functions)
  compare          validate a walker's identified surrogate against Cassie on fresh commands
  campaign         the system-identification campaign over several actors (models/campaigns/*.yaml)
  train            run a training recipe (models/recipes/<policy>.yaml): DAgger, refits, ship
  train-policy     one behaviour cloning + DAgger run from command-line flags
  finetune         PPO fine-tuning of a walking policy on its reward (models/recipes/*_ppo.yaml)
  export-diagrams  write diagrams/*.dot and *.svg
  crosscheck       the same actor in MuJoCo (Agility's Cassie MJCF) and in Drake, side by side
  replay           a Meshcat HTML replay of Cassie walking under an actor
  footstep-accuracy  the expert's footstep travel and landing miss at fixed commands
  refit            refit a policy on a DAgger run's aggregated dataset
  ship             a DAgger or refit checkpoint to models/policies/ with its training record
  collect          seed a dataset with rollouts of given drivers, the expert in shadow
  pool             pool the datasets of several runs into one, each rollout once
  relabel          relabel a run's aggregated dataset with the expert as it is now
  manifest         rewrite or --check models/MANIFEST.json (sha256 of every shipped file)
  identified-summary  diagrams/identification/summary.md from models/identified/*.json
  walking-report   diagrams/walking/report.md from the walking evaluations' record
  campaign-report  diagrams/campaign/report.md from campaign analysis files
  benchmark        one of the checkout's benchmarks/benchmark_<name>.py (speed, accuracy)
"""

from __future__ import annotations

import argparse
import importlib
import sys

from drake_cassie.paths import DEFAULT_POLICY_SPEC

VERBS = {
    "stand": "drake_cassie.experiments.stand",
    "evaluate-walking": "drake_cassie.experiments.evaluate_walking",
    "navigate": "drake_cassie.experiments.navigate",
    "navigation-margin": "drake_cassie.experiments.navigation_margin",
    "identify": "drake_cassie.experiments.identify",
    "compare": "drake_cassie.experiments.compare",
    "campaign": "drake_cassie.experiments.campaign",
    "train": "drake_cassie.learning.recipe",
    "train-policy": "drake_cassie.learning.train",
    "finetune": "drake_cassie.learning.ppo",
    "export-diagrams": "drake_cassie.experiments.export_diagrams",
    "crosscheck": "drake_cassie.experiments.crosscheck",
    "replay": "drake_cassie.experiments.replay",
    "footstep-accuracy": "drake_cassie.experiments.footstep_accuracy",
    "refit": "drake_cassie.learning.refit",
    "ship": "drake_cassie.learning.ship",
    "collect": "drake_cassie.learning.collect",
    "pool": "drake_cassie.learning.pool",
    "relabel": "drake_cassie.learning.relabel",
    "manifest": "drake_cassie.manifest",
    "identified-summary": "drake_cassie.experiments.identified_summary",
    "walking-report": "drake_cassie.experiments.walking_report",
    "campaign-report": "drake_cassie.experiments.campaign_report",
    "benchmark": "drake_cassie.experiments.benchmark",
}


# The actor the main job identifies: the shipped default learned policy (the
# paper's question is the closed loop of a policy). It walks the composite
# excitation as far as the expert does (both fall only in the z channel's
# last seconds, at the ~1 Hz end of the chirp); "--actor expert" with
# ``drake-cassie identify`` identifies the expert instead.
DEFAULT_ACTOR = DEFAULT_POLICY_SPEC


def run_main_job() -> int:
    """Write the system diagrams, then identify the default actor's closed loop.

    500 s of composite excitation per command channel (about 10 minutes on
    two cores), four transfer functions with order selection, written to
    models/identified/<actor>.json and diagrams/identification/.
    """
    from drake_cassie.experiments import export_diagrams, identify
    export_diagrams.main([])
    return identify.main(["--actor", DEFAULT_ACTOR])


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in VERBS:  # the verb parses its own options (and --help)
        sys.argv[0] = f"drake-cassie {argv[0]}"
        result = importlib.import_module(VERBS[argv[0]]).main(argv[1:])
        return 0 if result is None else int(result)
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
